"""Where and how the jaw bites: the bite points of the lower teeth, the occlusal normal, the
directions of the force cone, postures along the opening border at chosen gapes, and the force
measures of an envelope.

Bite points (mandible frame, from the config's ``[teeth]``): the lower incisor point (the
midline), the canine cusp tips and the first molars' bite points (left, right), and the second
premolars, which the config does not give: each is :data:`PREMOLAR_FROM_CANINE_M` from the
canine point on the straight line to the first molar's (docs/force.md). ``both`` sides bite
with one force shared equally by the left and right points.

The bite force is "vertical" along the *occlusal normal*: perpendicular to the lower occlusal
plane through the incisor and the two first-molar points, turning with the mandible (the axis
a tooth on the plane is loaded along). The cone of directions is centred on it.

Gape (``gape_mm``) is the incisal separation, as bite-force studies measure it: the vertical
distance between the upper and the lower incisal edges, the incisor's vertical displacement
less the overbite (0 with the edges level, ``-overbite`` closed).
"""

from __future__ import annotations

import math

import numpy as np

from ..config.parameters import JawConfig
from ..frame import INCISOR_COLUMNS
from ..control.movement import Trajectory, simulate
from ..model.jaw import JawModel, State
from ..model.rigid import quat_to_matrix
from .statics import Bite, Equilibrium, Posture, equilibrium, largest_bite

TEETH = ("incisor", "canine", "premolar", "molar")
SIDES = ("left", "right", "both")
MIDLINE = "midline"
#: the second premolar's bite point lies this far from the canine cusp tip toward the first
#: molar's bite point [m]: half the canine's, the whole first premolar's and half the second
#: premolar's mesiodistal crown width, 3.5 + 7.0 + 3.5 mm (mandibular canine and premolars
#: 7.0 mm each: Nelson 2015, Wheeler's Dental Anatomy, Physiology and Occlusion, 10th ed.,
#: table of crown measurements); on the dynjaw jaw mesh the second premolar's buccal cusp lies
#: 14.2 mm along that line, 1.8 mm buccal of it and 0.3 mm lower (docs/force.md)
PREMOLAR_FROM_CANINE_M = 0.014
#: the cone of bite directions about the occlusal normal [deg] (issue 24)
CONE_HALF_ANGLE_DEG = 40.0
#: the incisal force measure of an envelope is taken at this gape [mm] (issue 24), in the
#: middle of the plateau of Paphangkorakit & Osborn (1997) and the peak of Manns et al. (1979)
REFERENCE_GAPE_MM = 20.0
#: the force measures of an envelope sample the opening border every this many mm of gape (the
#: incisal peak then refined by a parabola through its neighbours): a movement to hold each
#: posture and 3 linear programs, about 1 s an envelope
MEASURE_STEP_MM = 5.0
FORCE_MEASURES = {
    "bite_force_molar_n": "largest unilateral first-molar bite force along the occlusal "
                          "normal over the postures of the opening border movement (every "
                          f"{MEASURE_STEP_MM:g} mm of incisal gape from 0), either side, N",
    "bite_force_incisor_20mm_n": f"incisal bite force along the occlusal normal at "
                                 f"{REFERENCE_GAPE_MM:g} mm incisal gape on the opening border "
                                 f"(interpolated; empty if the border opens less), N",
    "bite_force_incisor_peak_n": "largest incisal bite force along the occlusal normal over the "
                                 "postures of the opening border movement (the parabola "
                                 "through the largest and its neighbours), N",
    "bite_force_incisor_peak_gape_mm": "incisal gape (vertical distance between the incisal "
                                       "edges) of the largest incisal bite force on the "
                                       "opening border (the parabola's vertex), mm",
}


def cases(teeth, sides) -> list[tuple[str, str]]:
    """The (tooth, side) bite cases of the chosen teeth and sides: the incisor once, in the
    midline; each other tooth on each chosen side."""
    out = []
    for tooth in teeth:
        if tooth == "incisor":
            out.append((tooth, MIDLINE))
        else:
            out += [(tooth, side) for side in sides]
    return out


def tooth_point_m(cfg: JawConfig, tooth: str, side: str) -> np.ndarray:
    """The bite point of one tooth (skull frame at the closed position) [m]; ``side`` left or
    right (the incisor: midline)."""
    if tooth == "incisor":
        return np.array(cfg.incisor_m)
    s = 0 if side == "left" else 1
    canine, molar = np.array(cfg.canine_m[s]), np.array(cfg.molar_m[s])
    if tooth == "canine":
        return canine
    if tooth == "molar":
        return molar
    along = molar - canine
    return canine + PREMOLAR_FROM_CANINE_M * along / np.linalg.norm(along)


def bite_points(cfg: JawConfig, tooth: str, side: str) -> np.ndarray:
    """The points (k, 3) sharing a bite force, in the mandible frame about the centre of mass
    [m]: one, or the left and right ones for ``both``."""
    sides = ("left", "right") if side == "both" else (side,)
    com = np.array(cfg.centre_of_mass_m)
    return np.array([tooth_point_m(cfg, tooth, s) - com for s in sides])


def contact_elements(tooth: str, side: str) -> tuple[str, ...]:
    """The model's tooth contacts a bite on (tooth, side) replaces (the premolars have none)."""
    if tooth == "incisor":
        return ("incisor",)
    if tooth == "premolar":
        return ()
    sides = ("left", "right") if side == "both" else (side,)
    return tuple(f"{tooth}_{s}" for s in sides)


def occlusal_normal_body(cfg: JawConfig) -> np.ndarray:
    """The unit normal of the lower occlusal plane through the incisor and the two first-molar
    points (mandible frame, pointing up out of the teeth)."""
    inc = np.array(cfg.incisor_m)
    n = np.cross(np.array(cfg.molar_m[1]) - inc, np.array(cfg.molar_m[0]) - inc)
    n /= np.linalg.norm(n)
    return n if n[2] > 0 else -n


def cone_directions(axis: np.ndarray, anterior: np.ndarray, count: int,
                    half_angle_deg: float = CONE_HALF_ANGLE_DEG
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``count`` unit directions evenly spread over the cone of ``half_angle_deg`` about the
    unit ``axis`` (equal areas of the spherical cap, golden-angle turns; the first is the
    axis): (directions (count, 3), tilt from the axis [deg], azimuth about it from the
    ``anterior`` side toward the left [deg])."""
    e1 = anterior - (anterior @ axis) * axis
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    k = np.arange(count)
    cos_tilt = 1.0 - (1.0 - math.cos(math.radians(half_angle_deg))) * k / max(count - 1, 1)
    tilt = np.arccos(np.clip(cos_tilt, -1.0, 1.0))
    azimuth = (k * math.pi * (3.0 - math.sqrt(5.0))) % (2.0 * math.pi)
    dirs = (np.cos(tilt)[:, None] * axis + np.sin(tilt)[:, None]
            * (np.cos(azimuth)[:, None] * e1 + np.sin(azimuth)[:, None] * e2))
    return dirs, np.degrees(tilt), np.degrees(azimuth)


def gape_of(displacement_z_mm, overbite_mm: float):
    """Incisal gape [mm] of incisor vertical displacements [mm] (negative opens)."""
    return -np.asarray(displacement_z_mm, float) - overbite_mm


def opening_postures(jaw: JawModel, opening: Trajectory, gapes_mm, overbite_mm: float
                     ) -> list[tuple[float, tuple[float, float, State, str]]]:
    """Static postures on the opening border at incisal gapes ``gapes_mm``: for each gape the
    opening border movement ``opening`` reaches (ascending), the point of its path where it
    first does, held: a movement from rest to that point, settled there (the mobile hyoid at
    rest too; the path's own samples pass at up to 1.7 m/s). Returns ``(gape asked, (gape
    [mm], vertical incisor displacement [mm], state, how the holding movement ended))`` per
    gape (``stopped``: it settled short of the point, at the gape given); gapes beyond the
    border are left out."""
    gape = gape_of(opening.displacement[:, 2] * 1000.0, overbite_mm)
    out = []
    for g in sorted(set(float(v) for v in gapes_mm)):
        reached = np.flatnonzero(gape >= g - 1e-9)
        if reached.size:
            held = simulate(jaw, opening.displacement[reached[0]])
            dz = float(held.final_displacement[2] * 1000.0)
            out.append((g, (float(gape_of(dz, overbite_mm)), dz, held.end_state,
                            held.status.value)))
    return out


def measure_gapes(opening: Trajectory, overbite_mm: float) -> np.ndarray:
    """The gapes [mm] at which the force measures are taken: every :data:`MEASURE_STEP_MM`
    from 0 to the widest gape of the opening border movement."""
    widest = float(np.max(gape_of(opening.displacement[:, 2] * 1000.0, overbite_mm)))
    return np.arange(0.0, widest + 1e-9, MEASURE_STEP_MM) if widest >= 0 else np.zeros(0)


def measures_of(incisor: list[tuple[float, float]], molar: list[float]) -> dict[str, float]:
    """The force measures (:data:`FORCE_MEASURES`) from the incisal forces as (gape [mm],
    force [N]) and the unilateral molar forces [N] along the opening border."""
    nan = math.nan
    ok = [(g, f) for g, f in incisor if math.isfinite(f)]
    molar_ok = [f for f in molar if math.isfinite(f)]
    out = {"bite_force_molar_n": max(molar_ok) if molar_ok else nan,
           "bite_force_incisor_20mm_n": nan, "bite_force_incisor_peak_n": nan,
           "bite_force_incisor_peak_gape_mm": nan}
    if ok:
        g, f = np.array(ok).T
        out["bite_force_incisor_peak_gape_mm"], out["bite_force_incisor_peak_n"] = _peak(g, f)
        if g[0] <= REFERENCE_GAPE_MM <= g[-1]:
            out["bite_force_incisor_20mm_n"] = float(np.interp(REFERENCE_GAPE_MM, g, f))
    return out


def _peak(gape: np.ndarray, force: np.ndarray) -> tuple[float, float]:
    """(gape, force) of the largest force: the vertex of the parabola through the largest
    sample and its two neighbours, the sample itself at either end."""
    i = int(np.argmax(force))
    if 0 < i < len(force) - 1:
        a, b, c = np.polyfit(gape[i - 1:i + 2], force[i - 1:i + 2], 2)
        if a < 0:
            top = float(np.clip(-b / (2 * a), gape[i - 1], gape[i + 1]))
            return top, float(np.polyval((a, b, c), top))
    return float(gape[i]), float(force[i])


def occlusal_normal(cfg: JawConfig, rotation: np.ndarray) -> np.ndarray:
    """The occlusal normal (skull frame) of a mandible turned by ``rotation``."""
    return rotation @ occlusal_normal_body(cfg)


def vertical_bite(cfg: JawConfig, eq: Equilibrium, tooth: str, side: str) -> Bite:
    """The largest bite force along the occlusal normal at (tooth, side), the tooth's own
    contact replaced by the bite force."""
    sub = eq.without(contact_elements(tooth, side))
    return largest_bite(sub, bite_points(cfg, tooth, side), occlusal_normal(cfg, eq.rotation))


def force_measures(jaw: JawModel, opening: Trajectory, overbite_mm: float) -> dict[str, float]:
    """The force measures of a jaw (:data:`FORCE_MEASURES`) from its opening border movement
    ``opening``: the vertical incisal and unilateral first-molar forces at every
    :data:`MEASURE_STEP_MM` of gape."""
    cfg, kernel = jaw.config, jaw.kernel
    incisor, molar = [], []
    for _, (gape, _, state, _) in opening_postures(jaw, opening,
                                                   measure_gapes(opening, overbite_mm),
                                                   overbite_mm):
        eq = equilibrium(kernel, Posture.of(state), seat_condyles=True)
        incisor.append((gape, vertical_bite(cfg, eq, "incisor", MIDLINE).force_n))
        molar += [vertical_bite(cfg, eq, "molar", s).force_n for s in ("left", "right")]
    return measures_of(incisor, molar)


def quaternion_of_angles(azimuth: float, elevation: float, roll: float) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of ``R = Rz(azimuth) Ry(elevation) Rx(roll)`` [rad]
    (:func:`envelope.model.rigid.orientation_angles` inverted)."""
    def product(a, b):
        return np.array([a[0] * b[0] - a[1:] @ b[1:],
                         *(a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:]))])

    half = 0.5 * np.array([azimuth, elevation, roll])
    qz = np.array([math.cos(half[0]), 0.0, 0.0, math.sin(half[0])])
    qy = np.array([math.cos(half[1]), 0.0, math.sin(half[1]), 0.0])
    qx = np.array([math.cos(half[2]), math.sin(half[2]), 0.0, 0.0])
    return product(product(qz, qy), qx)


#: the endpoints.csv columns a stopping point's posture is rebuilt from (and, with a mobile
#: hyoid, the hyoid's orientation)
POSE_COLUMNS = (*INCISOR_COLUMNS, "azimuth_deg", "elevation_deg", "roll_deg", "hyoid_x_mm",
                "hyoid_y_mm", "hyoid_z_mm")
HYOID_ANGLE_COLUMNS = ("hyoid_azimuth_deg", "hyoid_elevation_deg", "hyoid_roll_deg")


def stop_posture(jaw: JawModel, rest: State, row) -> Posture:
    """The posture of a stopping point from its ``endpoints.csv`` row (mm displacements from
    ``rest``, the settled rest state, and degrees): the mandible turned by its angles with its
    incisor where the row says; the hyoid moved and, when mobile, turned by its angles."""
    deg = [math.radians(float(row[c])) for c in ("azimuth_deg", "elevation_deg", "roll_deg")]
    q = quaternion_of_angles(*deg)
    R = quat_to_matrix(q)
    rest_incisor = rest.p + quat_to_matrix(rest.q) @ jaw.incisor_body
    incisor = rest_incisor + np.array([float(row[f"incisor_{c}_mm"]) for c in "xyz"]) / 1000.0
    hyoid = rest.hyoid[:7].copy()
    if jaw.kernel.hyoid_mobile:
        hyoid[:3] += np.array([float(row[f"hyoid_{c}_mm"]) for c in "xyz"]) / 1000.0
        hyoid[3:7] = quaternion_of_angles(*(math.radians(float(row[c]))
                                            for c in HYOID_ANGLE_COLUMNS))
    return Posture(incisor - R @ jaw.incisor_body, q, hyoid)
