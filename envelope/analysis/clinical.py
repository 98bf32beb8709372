"""Clinical measures and Posselt's landmarks of an envelope, as dentists read them.

Pure functions over a table of *points*: stopping points of movements and, where a measure
allows it, samples along the border movements' paths. Each point has the incisor's
displacement from the intercuspal position ``incisor_{x,y,z}_mm`` (skull frame: x anterior, y left, z superior),
``tooth_gap_mm`` (the smallest gap of a lower tooth point to its upper surface; 0 or below in
contact), the condyle centres' displacements ``condyle_{left,right}_{x,y,z}_mm`` and ``kind``
(:data:`STOP` for a stopping point, ``path:<movement>`` for a path sample).

Definitions (docs/posselt.md; tolerances are analysis choices, stated once here):

- ``interincisal_opening_mm``: the vertical incisor displacement at maximum opening (lowest
  stopping point) plus the overbite (clinicians measure between the incisal edges);
- ``protrusion_contact_mm``, ``laterotrusion_contact_{left,right}_mm``,
  ``retruded_contact_mm``: the farthest point forward, to the left, to the right and back with
  the teeth in contact (tooth gap within :data:`CONTACT_TOLERANCE_MM`), stopping points and
  border-movement path samples alike; forward and back in the midline (within
  :data:`MIDLINE_MM`);
- ``hinge_opening_mm``: the largest vertical opening reached before the condyle centres have
  moved more than :data:`HINGE_TRANSLATION_MM` from rest (the end of pure rotation).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..control.movement import Trajectory
from ..frame import INCISOR_COLUMNS

#: teeth within this gap count as in contact [mm]: below the 1 mm a patient's "teeth together"
#: leaves between cusps, above the penalty contacts' 0.2 mm sinking
CONTACT_TOLERANCE_MM = 0.5
#: condyle centres that moved less than this from rest have only rotated [mm]: the condyles'
#: retrusion from the intercuspal to the retruded contact position is 0.2-1 mm
HINGE_TRANSLATION_MM = 1.0
#: protrusion and the retruded contact are midline measures: points within this of the
#: midsagittal plane [mm] (the incisor's side shift in a straight protrusion is below 0.2 mm)
MIDLINE_MM = 0.5
STOP = "stop"
XYZ = list(INCISOR_COLUMNS)
MEASURES = ("interincisal_opening_mm", "protrusion_contact_mm",
            "laterotrusion_contact_left_mm", "laterotrusion_contact_right_mm",
            "retruded_contact_mm", "hinge_opening_mm")
MEASURE_DESCRIPTIONS = {
    "interincisal_opening_mm": "clinical maximal opening: the vertical incisor displacement at "
                               "the lowest stopping point plus the overbite (between the "
                               "incisal edges), mm",
    "protrusion_contact_mm": f"clinical protrusion: the most anterior point in the midline "
                             f"(|y| <= {MIDLINE_MM:g} mm) with the teeth in contact (tooth gap "
                             f"<= {CONTACT_TOLERANCE_MM:g} mm; stopping points and border-"
                             f"movement path samples), mm in front of the intercuspal position",
    "laterotrusion_contact_left_mm": f"clinical laterotrusion to the left: the farthest point "
                                     f"to the left with the teeth in contact (tooth gap <= "
                                     f"{CONTACT_TOLERANCE_MM:g} mm), mm",
    "laterotrusion_contact_right_mm": f"clinical laterotrusion to the right: the farthest point "
                                      f"to the right with the teeth in contact (tooth gap <= "
                                      f"{CONTACT_TOLERANCE_MM:g} mm), mm",
    "retruded_contact_mm": f"retruded contact position: the most posterior point in the "
                           f"midline (|y| <= {MIDLINE_MM:g} mm) with the teeth in contact (tooth "
                           f"gap <= {CONTACT_TOLERANCE_MM:g} mm), mm behind the intercuspal "
                           f"position",
    "hinge_opening_mm": f"end of pure rotation: the largest vertical opening reached before "
                        f"the condyle centres moved more than {HINGE_TRANSLATION_MM:g} mm from "
                        f"the intercuspal position (stopping points and border-movement path samples), mm",
}


POINT_COLUMNS = [*XYZ, "tooth_gap_mm", *(f"condyle_{s}_{c}_mm" for s in ("left", "right")
                                          for c in "xyz")]


def movement_points(m: Trajectory, name: str) -> pd.DataFrame:
    """Every sample of a movement's path as points (``kind`` = ``path:<name>``), and its end
    as a stopping point."""
    cols = {f"incisor_{c}_mm": m.displacement[:, i] * 1000.0 for i, c in enumerate("xyz")}
    cols["tooth_gap_mm"] = m.tooth_gap * 1000.0
    for k, side in enumerate(("left", "right")):
        d = (m.condyles[:, k] - m.rest_condyles[k]) * 1000.0
        cols.update({f"condyle_{side}_{c}_mm": d[:, i] for i, c in enumerate("xyz")})
    path = pd.DataFrame(cols).assign(kind=f"path:{name}")
    return pd.concat([path, path.iloc[[-1]].assign(kind=STOP)], ignore_index=True)


def incisal_edge_mm(anterior_mm, height_mm) -> tuple[float, float]:
    """(travel, overbite) [mm] of the edge-to-edge position on an incisal guidance profile:
    where its lowest height is first reached, and that depth below rest."""
    height = np.asarray(height_mm, dtype=float)
    k = int(np.argmin(height))
    return float(np.asarray(anterior_mm, dtype=float)[k]), float(-height[k])


def in_contact(points: pd.DataFrame) -> pd.DataFrame:
    """The points with the teeth in contact (tooth gap within :data:`CONTACT_TOLERANCE_MM`)."""
    return points[points["tooth_gap_mm"] <= CONTACT_TOLERANCE_MM]


def _hinge(points: pd.DataFrame) -> pd.DataFrame:
    left = np.linalg.norm(points[[f"condyle_left_{c}_mm" for c in "xyz"]].to_numpy(float), axis=1)
    right = np.linalg.norm(points[[f"condyle_right_{c}_mm" for c in "xyz"]].to_numpy(float),
                           axis=1)
    return points[(left <= HINGE_TRANSLATION_MM) & (right <= HINGE_TRANSLATION_MM)]


def _extreme(points: pd.DataFrame, column: str, sign: float) -> pd.Series | None:
    """The point where ``sign * column`` is largest, or None for no points."""
    if points.empty:
        return None
    return points.iloc[int(np.argmax(sign * points[column].to_numpy(dtype=float)))]


def _extremes(points: pd.DataFrame) -> dict[str, tuple[pd.Series | None, str, float]]:
    """Per measure: the point that defines it, the coordinate and its sign."""
    stops = points[points["kind"] == STOP]
    contact = in_contact(points)
    midline = contact[contact["incisor_y_mm"].abs() <= MIDLINE_MM]
    return {
        "interincisal_opening_mm": (_extreme(stops, "incisor_z_mm", -1.0), "incisor_z_mm", -1.0),
        "protrusion_contact_mm": (_extreme(midline, "incisor_x_mm", 1.0), "incisor_x_mm", 1.0),
        "laterotrusion_contact_left_mm": (_extreme(contact, "incisor_y_mm", 1.0),
                                          "incisor_y_mm", 1.0),
        "laterotrusion_contact_right_mm": (_extreme(contact, "incisor_y_mm", -1.0),
                                           "incisor_y_mm", -1.0),
        "retruded_contact_mm": (_extreme(midline, "incisor_x_mm", -1.0), "incisor_x_mm", -1.0),
        "hinge_opening_mm": (_extreme(_hinge(points), "incisor_z_mm", -1.0), "incisor_z_mm",
                             -1.0),
    }


def measures(points: pd.DataFrame, overbite_mm: float) -> dict[str, float]:
    """The clinical measures (:data:`MEASURES`, mm) of ``points``; NaN where no point
    qualifies (e.g. no stopping point with the teeth in contact)."""
    out = {}
    for name, (point, column, sign) in _extremes(points).items():
        out[name] = float("nan") if point is None else float(sign * point[column])
    out["interincisal_opening_mm"] += overbite_mm
    return out


#: landmark -> (measure whose point it is, how it is found)
LANDMARKS = {
    "intercuspal_position": (None, "the teeth together in maximal intercuspation, settled "
                                   "under gravity and the elevators' tone: every movement's "
                                   "start (not the clinical rest position, whose freeway space "
                                   "the model has no posture for)"),
    "retruded_contact_position": ("retruded_contact_mm", "most posterior midline point with the "
                                  "teeth in contact"),
    "edge_to_edge": (None, "the incisal guidance profile's lowest point (teeth.incisor_profile"
                     "_*), where the lower incisor reaches the upper incisal edges"),
    "maximum_protrusion": ("protrusion_contact_mm", "most anterior midline point with the teeth "
                           "in contact"),
    "maximum_laterotrusion_left": ("laterotrusion_contact_left_mm", "farthest point to the left "
                                   "with the teeth in contact"),
    "maximum_laterotrusion_right": ("laterotrusion_contact_right_mm", "farthest point to the "
                                    "right with the teeth in contact"),
    "end_of_hinge_rotation": ("hinge_opening_mm", f"lowest point reached before the condyles "
                              f"moved more than {HINGE_TRANSLATION_MM:g} mm"),
    "maximum_opening": ("interincisal_opening_mm", "lowest stopping point"),
}


def landmarks(points: pd.DataFrame, edge_to_edge_mm: tuple[float, float]) -> pd.DataFrame:
    """Posselt's landmarks (``landmarks.csv``): one row each with the incisor displacement
    [mm] and how it was found (``found_by``; the point's kind: a stopping point or the path of
    a border movement). ``edge_to_edge_mm`` = (travel, overbite) of :func:`incisal_edge_mm`.
    A landmark no point defines has NaN coordinates."""
    extremes = _extremes(points)
    rows = []
    for name, (measure, how) in LANDMARKS.items():
        if name == "intercuspal_position":
            xyz, kind = (0.0, 0.0, 0.0), "model"
        elif name == "edge_to_edge":
            xyz, kind = (edge_to_edge_mm[0], 0.0, -edge_to_edge_mm[1]), "config"
        else:
            point = extremes[measure][0]
            xyz = (np.full(3, np.nan) if point is None else point[XYZ].to_numpy(dtype=float))
            kind = "" if point is None else str(point["kind"])
        rows.append({"landmark": name, **dict(zip(XYZ, map(float, xyz))),
                     "found_by": f"{how} ({kind})" if kind else how})
    return pd.DataFrame(rows)
