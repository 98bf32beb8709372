"""The border movements of the 2001 paper: goals far outside the workspace along the clinical
directions (skull frame, mm from the rest incisor), and the retruded contact position.

The sideways border is named clinically, *laterotrusion* (the paper says laterodeviation)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..analysis.condylar import movement_path_angles
from ..analysis.determinants import movement_limits
from ..analysis.statics import movement_holding
from ..model.dynamics import Kernel
from ..model.jaw import JawModel
from ..control.movement import Trajectory, simulate

#: clinical border (as the envelope metrics name it) -> the border movement that measures it
MOVEMENT_OF_BORDER = {"opening": "opening", "protrusion": "protrusion",
                      "retrusion": "retrusion", "laterotrusion_left": "laterotrusion_left",
                      "laterotrusion_right": "laterotrusion_right"}
#: movement name -> unit direction of its goal
BORDER_DIRECTIONS = {
    "opening": (0.0, 0.0, -1.0),
    "protrusion": (1.0, 0.0, 0.0),
    "retrusion": (-1.0, 0.0, 0.0),
    "laterotrusion_left": (0.0, 1.0, 0.0),
    "laterotrusion_right": (0.0, -1.0, 0.0),
}


def excursion_mm(name: str, displacement_mm: np.ndarray) -> float:
    """Clinical excursion of a border movement [mm]: opening = distance from rest, protrusion
    and retrusion = x (retrusion and the retruded contact positive backward), laterotrusion =
    |y|."""
    d = np.asarray(displacement_mm)
    if name == "opening":
        return float(np.linalg.norm(d))
    if name == "protrusion":
        return float(d[0])
    if name in ("retrusion", "retruded_contact"):
        return float(-d[0])
    return float(abs(d[1]))


#: the retruded contact position: from the end of the retrusion movement (condyles at their
#: most posterior, the jaw open on the hinge border) close back and up toward the teeth
RETRUDED_CONTACT_DIRECTION = (-math.sqrt(0.5), 0.0, math.sqrt(0.5))


def run_border(jaw: JawModel, distance_mm: float = 60.0) -> dict[str, Trajectory]:
    """Simulate the border movements toward goals ``distance_mm`` away, and the retruded
    contact position (``retruded_contact``: the retrusion movement continued by closing)."""
    out = {}
    for name, u in BORDER_DIRECTIONS.items():
        out[name] = simulate(jaw, np.array(u) * distance_mm / 1000.0)
    out["retruded_contact"] = simulate(
        jaw, np.array(RETRUDED_CONTACT_DIRECTION) * distance_mm / 1000.0,
        start=out["retrusion"].end_state)
    return out


def border_table(movements: dict[str, Trajectory], kernel: Kernel) -> pd.DataFrame:
    """``border.csv``: one row per movement, the end state, what limited it, every muscle's
    share, the condyles' path angles (``condyle_<side>_{inclination,medial}_deg``) and the least
    effort that holds the end posture (``holding_*``)."""
    rows = []
    for name, m in movements.items():
        d = m.final_displacement * 1000.0
        row = {"movement": name, "incisor_x_mm": d[0], "incisor_y_mm": d[1],
               "incisor_z_mm": d[2], "excursion_mm": excursion_mm(name, d),
               **{f"hyoid_{c}_mm": h for c, h in zip("xyz", (m.hyoid[-1] - m.rest_hyoid) * 1000)},
               "azimuth_deg": float(np.degrees(m.angles[-1, 0])),
               "elevation_deg": float(np.degrees(m.angles[-1, 1])),
               "roll_deg": float(np.degrees(m.angles[-1, 2])),
               "status": m.status.value, "end_time_s": float(m.time[-1]),
               "total_muscle_force_n": float(m.muscle_force[-1].sum()),
               "total_passive_force_n": float(m.muscle_passive[-1].sum()),
               **movement_path_angles(m), **movement_limits(m, kernel),
               **movement_holding(m, kernel)}
        for j, mus in enumerate(m.muscle_names):
            row[f"activation_{mus}"] = m.activation[-1, j]
            row[f"active_force_{mus}_n"] = m.muscle_active[-1, j]
            row[f"passive_force_{mus}_n"] = m.muscle_passive[-1, j]
        for j, lig in enumerate(m.ligament_names):
            row[f"ligament_force_{lig}_n"] = m.ligament_force[-1, j]
        rows.append(row)
    return pd.DataFrame(rows)


def border_extents(table: pd.DataFrame) -> dict[str, float]:
    """Clinical extents [mm] from the border movements, named as the envelope metrics."""
    e = dict(zip(table["movement"], table["excursion_mm"]))
    z = dict(zip(table["movement"], table["incisor_z_mm"]))
    return {"max_opening_mm": -z["opening"], "max_opening_distance_mm": e["opening"],
            **{f"{b}_mm": e[m] for b, m in MOVEMENT_OF_BORDER.items() if b != "opening"}}


def border_limits_of(table: pd.DataFrame) -> dict[str, str]:
    """``limits_<border>`` columns of metrics.csv from border.csv: what ended each movement."""
    by_name = dict(zip(table["movement"], table["limited_by"]))
    return {f"limits_{b}": by_name[m] for b, m in MOVEMENT_OF_BORDER.items()}
