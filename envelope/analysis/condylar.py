"""The condylar path of the border movements, as clinicians read it: the sagittal condylar
inclination (protrusion) and the Bennett angle of the orbiting condyle (laterotrusion), each
the angle of the chord of a condyle centre's first :data:`CONDYLAR_PATH_MM` of path
(displacements in mm, skull frame: x anterior, y left, z superior; docs/posselt.md).

Pure functions over arrays (no tables): the workers that draw the condylar figure import
only this, numpy and matplotlib.
"""

from __future__ import annotations

import numpy as np

from ..control.movement import Trajectory

#: the stretch of a condyle centre's path its angles are read over [mm]: clinicians read the
#: sagittal condylar inclination over the first ~5 mm of protrusion (axiographic and
#: check-bite registrations, e.g. 5 mm protrusive records)
CONDYLAR_PATH_MM = 5.0
#: a condyle centre that travelled less than this has no path angle [mm] (the retruded and
#: working condyles move less than 1-2 mm)
MIN_CONDYLAR_PATH_MM = 1.0
#: condylar measure -> (border movement, condyle side, angle): the sagittal condylar
#: inclination of each condyle in protrusion; the Bennett angle of the orbiting (non-working)
#: condyle in laterotrusion to the other side
CONDYLAR_MEASURES = {
    "condylar_inclination_left_deg": ("protrusion", "left", "inclination"),
    "condylar_inclination_right_deg": ("protrusion", "right", "inclination"),
    "bennett_angle_left_deg": ("laterotrusion_right", "left", "medial"),
    "bennett_angle_right_deg": ("laterotrusion_left", "right", "medial"),
}
_HORIZONTAL = ("below the skull frame's horizontal (its x-y plane, the data's horizontal: "
               "the tool has no Frankfort horizontal)")
CONDYLAR_DESCRIPTIONS = {
    **{f"condylar_inclination_{s}_deg": f"sagittal condylar inclination of the {s} condyle: "
       f"the angle of its centre's path in protrusion {_HORIZONTAL}, in the sagittal "
       f"projection, over the chord of its first {CONDYLAR_PATH_MM:g} mm (docs/posselt.md), "
       f"deg" for s in ("left", "right")},
    **{f"bennett_angle_{s}_deg": f"Bennett angle of the {s} condyle: the angle of its centre's "
       f"path from the sagittal plane toward the midline, seen from above, as the orbiting "
       f"condyle in laterotrusion to the {o}, over the chord of its first "
       f"{CONDYLAR_PATH_MM:g} mm (docs/posselt.md), deg"
       for s, o in (("left", "right"), ("right", "left"))},
}
PATH_ANGLE_DESCRIPTIONS = {
    **{f"condyle_{s}_inclination_deg": f"angle of the {s} condyle centre's path {_HORIZONTAL} "
       f"in the sagittal projection, over the chord of its first {CONDYLAR_PATH_MM:g} mm; "
       f"empty if it moved less than {MIN_CONDYLAR_PATH_MM:g} mm, deg"
       for s in ("left", "right")},
    **{f"condyle_{s}_medial_deg": f"angle of the {s} condyle centre's path from the sagittal "
       f"plane toward the midline seen from above, over the chord of its first "
       f"{CONDYLAR_PATH_MM:g} mm; empty if it moved less than {MIN_CONDYLAR_PATH_MM:g} mm, deg"
       for s in ("left", "right")},
}


def condylar_chord(path_mm: np.ndarray, length_mm: float = CONDYLAR_PATH_MM) -> np.ndarray | None:
    """The chord [mm] from the start of a condyle centre's path ``path_mm`` (k, 3;
    displacements, skull frame) to where its arc length first reaches ``length_mm`` (the end
    if it is shorter); None if the path is shorter than :data:`MIN_CONDYLAR_PATH_MM`."""
    p = np.asarray(path_mm, dtype=float)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    if arc[-1] < MIN_CONDYLAR_PATH_MM:
        return None
    k = int(np.searchsorted(arc, length_mm)) if arc[-1] >= length_mm else len(p) - 1
    return p[k] - p[0]


def path_angles_deg(chord_mm: np.ndarray | None, side: str) -> dict[str, float]:
    """(inclination, medial) [deg] of a condyle's path chord: the angle below the horizontal
    (x-y plane) in the sagittal projection, and the angle from the sagittal plane toward the
    midline (the left condyle's medial is -y) seen from above; NaN for no chord."""
    if chord_mm is None:
        return {"inclination": float("nan"), "medial": float("nan")}
    x, y, z = chord_mm
    medial = -y if side == "left" else y
    return {"inclination": float(np.degrees(np.arctan2(-z, x))),
            "medial": float(np.degrees(np.arctan2(medial, x)))}


def movement_path_angles(m: Trajectory) -> dict[str, float]:
    """``condyle_<side>_{inclination,medial}_deg`` of one movement (border.csv)."""
    out = {}
    for k, side in enumerate(("left", "right")):
        chord = condylar_chord((m.condyles[:, k] - m.rest_condyles[k]) * 1000.0)
        for angle, value in path_angles_deg(chord, side).items():
            out[f"condyle_{side}_{angle}_deg"] = value
    return out


def condylar_measures(movements: dict[str, Trajectory]) -> dict[str, float]:
    """The sagittal condylar inclinations and Bennett angles (:data:`CONDYLAR_MEASURES`, deg)
    of the border movements; NaN for a movement not run or a condyle that hardly moved."""
    out = {}
    for name, (movement, side, angle) in CONDYLAR_MEASURES.items():
        m = movements.get(movement)
        out[name] = float("nan") if m is None else movement_path_angles(m)[
            f"condyle_{side}_{angle}_deg"]
    return out
