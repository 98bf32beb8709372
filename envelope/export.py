"""Tables and records written to disk: trajectories, summaries, border and endpoint rows,
manifests. Units are in the column names; positions are mm displacements from rest in the skull
frame (x anterior, y left, z superior) unless a name says otherwise."""

from __future__ import annotations

import datetime as _dt
import importlib.metadata
import json
import platform
from pathlib import Path

import numpy as np
import pandas as pd

from .model.jaw import CONTACT_NAMES, WALL_NAMES
from .simulate import Movement

CONTACT_COLUMNS = [f"joint_force_{CONTACT_NAMES[0]}_n", f"joint_force_{CONTACT_NAMES[1]}_n",
                   *(f"tooth_force_{c}_n" for c in CONTACT_NAMES[2:])]
WALL_COLUMNS = [f"joint_wall_force_{w}_n" for w in WALL_NAMES]
DEPENDENCIES = ("numpy", "scipy", "numba", "joblib", "trimesh", "pandas", "matplotlib", "tqdm")


def _xyz(prefix: str, values_m: np.ndarray) -> dict[str, np.ndarray]:
    v = np.atleast_2d(values_m) * 1000.0
    return {f"{prefix}_{c}_mm": v[:, i] for i, c in enumerate("xyz")}


def trajectory_frame(m: Movement) -> pd.DataFrame:
    """One row per output sample (every control instant)."""
    cols: dict[str, np.ndarray] = {"time_s": m.time}
    cols.update(_xyz("incisor", m.incisor - m.rest_incisor))
    cols.update(_xyz("condyle_left", m.condyles[:, 0] - m.rest_condyles[0]))
    cols.update(_xyz("condyle_right", m.condyles[:, 1] - m.rest_condyles[1]))
    deg = np.degrees(m.angles)
    cols.update(azimuth_deg=deg[:, 0], elevation_deg=deg[:, 1], roll_deg=deg[:, 2])
    cols["incisor_speed_mm_per_s"] = m.speed * 1000.0
    for j, name in enumerate(m.muscle_names):
        cols[f"activation_{name}"] = m.activation[:, j]
    for j, name in enumerate(m.muscle_names):
        cols[f"excitation_{name}"] = m.excitation[:, j]
    for j, name in enumerate(m.muscle_names):
        cols[f"force_{name}_n"] = m.muscle_force[:, j]
    for j, name in enumerate(m.muscle_names):
        cols[f"passive_force_{name}_n"] = m.muscle_passive[:, j]
    for j, c in enumerate(CONTACT_COLUMNS):
        cols[c] = m.contact_force[:, j]
    for j, c in enumerate(WALL_COLUMNS):
        cols[c] = m.wall_force[:, j]
    for j, name in enumerate(m.ligament_names):
        cols[f"ligament_force_{name}_n"] = m.ligament_force[:, j]
    cols["max_penetration_mm"] = m.penetration * 1000.0
    return pd.DataFrame(cols)


def summary(m: Movement) -> dict:
    """The headline numbers of a movement (mm, s)."""
    final = m.final_displacement * 1000.0
    return {
        "goal_mm": [float(x) for x in m.goal * 1000.0],
        "final_displacement_mm": [float(x) for x in final],
        "distance_to_goal_mm": m.distance_to_goal * 1000.0,
        "status": m.status.value,
        "message": m.message,
        "end_time_s": float(m.time[-1]),
        "time_within_1mm_of_final_s": m.time_within(1e-3),
        "peak_speed_mm_per_s": float(m.speed.max() * 1000.0),
        "max_penetration_mm": float(m.penetration.max() * 1000.0),
        "muscles_at_upper_bound_at_end": [n for n, u in zip(m.muscle_names, m.upper_bound[-1])
                                          if u],
    }


def endpoint_row(m: Movement) -> dict:
    """Where the movement ended: the row of ``endpoints.csv`` without the direction columns."""
    row = {f"goal_{c}_mm": float(m.goal[i] * 1000.0) for i, c in enumerate("xyz")}
    for prefix, v in (("incisor", m.incisor[-1] - m.rest_incisor),
                      ("condyle_left", m.condyles[-1, 0] - m.rest_condyles[0]),
                      ("condyle_right", m.condyles[-1, 1] - m.rest_condyles[1])):
        row.update({f"{prefix}_{c}_mm": float(v[i] * 1000.0) for i, c in enumerate("xyz")})
    deg = np.degrees(m.angles[-1])
    row.update(azimuth_deg=float(deg[0]), elevation_deg=float(deg[1]), roll_deg=float(deg[2]))
    row.update(status=m.status.value, message=m.message,
               distance_to_goal_mm=m.distance_to_goal * 1000.0,
               time_to_stop_s=m.time_within(1e-3),
               total_muscle_force_n=float(m.muscle_force[-1].sum()),
               total_passive_force_n=float(m.muscle_passive[-1].sum()),
               muscles_at_upper_bound=";".join(
                   n for n, u in zip(m.muscle_names, m.upper_bound[-1]) if u))
    return row


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("envelope", *DEPENDENCIES):
        try:
            out[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def write_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=str) + "\n")
    tmp.replace(path)


def write_csv(path: Path, frame: pd.DataFrame) -> None:
    frame.to_csv(path, index=False, float_format="%.6g")
