"""Build the configs from the published data: ``configs/default.toml`` (the most realistic
jaw the data support: mobile hyoid, muscle architecture from the fibre and sarcomere lengths),
``configs/koolstra2001.toml`` (the 2001 model: fixed hyoid, dynjaw's architecture; the default
of earlier versions, every number unchanged), ``configs/mobile_hyoid.toml`` (that jaw with a
mobile hyoid, as issue 6 added it) and ``configs/cey.toml``.

Developer tool, not part of the installed package: it reads the parameter tables in
``../shared/data`` (dynjaw, cey, exosim, literature), converts every position once into the
project's skull frame (x anterior, y left, z superior, mm) and writes the configs with a
``source`` on every table.  Run it from the repository root::

    python tools/build_configs.py ../shared/data

The modelling choices that are not in the data (joint and tooth profiles, stiffnesses, resting
tone, controller settings) are written here once, each with its rationale (docs/model.md), and
each value of the jaw that is not in the data gets a stated range (``[[assumed]]``, with its
reason: docs/parameters.md).
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np
import trimesh

from envelope.config.loader import architecture

DYNJAW = "artisynth/artisynth_models@bcda205032fb src/artisynth/models/dynjaw"
CEY = "artisynth/artisynth_models@bcda205032fb src/artisynth/models/mandibleOpening"
EXOSIM = "paulotto/exosim@b0678ec13ef5 resources/json/jaw_2"

#: dynjaw/cey frame (x left, y posterior, z superior) -> project frame (x anterior, y left, z up)
R_DATA = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
#: exosim frame (x left, y superior, z anterior) -> project frame
R_EXOSIM = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])

DYNJAW_NAMES = {
    "anterior temporalis": "anterior_temporalis",
    "middle temporalis": "middle_temporalis",
    "posterior temporalis": "posterior_temporalis",
    "superficial masseter": "superficial_masseter",
    "deep masseter": "deep_masseter",
    "medial pterygoid": "medial_pterygoid",
    "superior lateral pterygoid": "superior_lateral_pterygoid",
    "inferior lateral pterygoid": "inferior_lateral_pterygoid",
    "anterior digastric": "anterior_digastric",
    "anterior mylohyoid": "anterior_mylohyoid",
    "posterior mylohyoid": "posterior_mylohyoid",
    "geniohyoid": "geniohyoid",
}
CEY_NAMES = {
    "superficial_masseter": "superficial_masseter",
    "deep_masseter": "deep_masseter",
    "anterior_temporal": "anterior_temporalis",
    "middle_temporal": "middle_temporalis",
    "posterior_temporal": "posterior_temporalis",
    "medial_pterygoid": "medial_pterygoid",
    "superior_lateral_pterygoid": "superior_lateral_pterygoid",
    "inferior_lateral_pterygoid": "inferior_lateral_pterygoid",
    "digastric": "anterior_digastric",
    "anterior_mylohyoid": "anterior_mylohyoid",
    "posterior_mylohyoid": "posterior_mylohyoid",
    "geniohyoid": "geniohyoid",
}
CLOSERS = [
    "anterior_temporalis",
    "middle_temporalis",
    "posterior_temporalis",
    "superficial_masseter",
    "deep_masseter",
    "medial_pterygoid",
]


def read(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def to_project(p) -> np.ndarray:
    return R_DATA @ np.asarray(p, dtype=float)


def fmt(x) -> str:
    if isinstance(x, str):
        return '"' + x.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        v = float(x)
        if v == 0.0:
            return "0.0"
        s = f"{v:.6g}"
        return s if any(c in s for c in ".e") else s + ".0"
    if isinstance(x, (list, tuple, np.ndarray)):
        return "[" + ", ".join(fmt(v) for v in x) + "]"
    raise TypeError(type(x))


def table(name: str, items: dict, array: bool = False) -> str:
    head = f"[[{name}]]" if array else f"[{name}]"
    lines = [head]
    for k, v in items.items():
        if k.startswith("#"):
            lines.append(f"# {v}")
        else:
            lines.append(f"{k} = {fmt(v)}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# Modelling choices shared by both subjects (not in the data; rationale in docs/model.md)
# --------------------------------------------------------------------------------------------


#: the sarcomere length of maximal active force [um]: the middle of the human optimum
#: 2.64-2.81 um from the filament lengths (Walker & Schrodt 1974, Anat Rec 178:63)
OPTIMAL_SARCOMERE_UM, OPTIMAL_SARCOMERE_RANGE_UM = 2.725, (2.64, 2.81)
PASSIVE_NOTE = (
    "Passive force: Peck's parallel element, rising linearly from the optimal length to each "
    "muscle's max_length_mm and capped there at its passive_fraction of F_max "
    "(shared/data/literature/hill_model_constants.csv: artisynth_core PeckAxialMuscle; the cap "
    "0.015 is dynjaw's, artisynth_models JawModel.setPeckMaterial after Peck et al. 2000, and "
    "0.155 that of ArtiSynth's mandibleOpening model of subject CEY: a stated range)")


def muscle_model_table(sarcomeres: bool = False) -> dict:
    """[muscle_model]; with ``sarcomeres`` the optimal sarcomere length the architecture of
    the muscles with fibre and sarcomere data is derived from."""
    extra = {"optimal_sarcomere_length_um": OPTIMAL_SARCOMERE_UM} if sarcomeres else {}
    note = (f" Optimal sarcomere length {OPTIMAL_SARCOMERE_UM:g} um: the middle of the human "
            f"optimum {OPTIMAL_SARCOMERE_RANGE_UM[0]:g}-{OPTIMAL_SARCOMERE_RANGE_UM[1]:g} um "
            "given by the thick and thin filament lengths (Walker & Schrodt 1974, Anat Rec "
            "178:63); with each muscle's closed-jaw sarcomere length it places the fibres on "
            "their force-length curve." if sarcomeres else "")
    return {
        "specific_tension_n_per_cm2": 40.0,
        "active_force_length_half_width": 0.5,
        "max_shortening_velocity_fibre_lengths_per_s": 10.0,
        "force_velocity_curvature": 0.25,
        "eccentric_force_ratio": 1.5,
        "activation_time_constant_s": 0.010,
        "deactivation_time_constant_s": 0.040,
        **extra,
        "source": (
            "specific tension 40 N/cm2, raised-cosine force-length (zero at 0.5 and 1.5 optimal "
            "fibre lengths) and activation/deactivation time constants 10/40 ms: "
            "shared/data/literature/hill_model_constants.csv (Peck et al. 2000 via ArtiSynth "
            "PeckAxialMuscle; exosim ChMuscle.h). Max shortening velocity 10 fibre lengths/s: the "
            "usual default named in the same file (no jaw-specific value published). Hill "
            "curvature 0.25 and eccentric plateau 1.5 Fmax: textbook Hill-type constants "
            "(e.g. Zajac 1989, Crit Rev Biomed Eng 17:359)." + note
            + (" " + PASSIVE_NOTE + "." if sarcomeres else "")
        ),
    }


def joint_profile() -> dict:
    """Sagittal profile of the condyle-centre path (offset surface of fossa and eminence)."""
    t40 = math.tan(math.radians(40.0))
    t10 = math.tan(math.radians(10.0))
    # Fossa behind the rest position: h(u) = -t40 u + b u^2 with its apex 3 mm behind rest,
    # continued down the postglenoid process; eminence ahead: dynjaw's cubic path to (12, -5)
    # with true tangent slopes; crest at 16 mm; anterior slope of the tubercle beyond.
    b = -t40 / 6.0
    knots = [-9.0, -3.0, 0.0, 12.0, 16.0, 20.0]
    h = [-t40 * u + b * u * u for u in knots[:3]] + [-5.0, -5.0 - t10 * 4.0 / 2.0, -5.0]
    s = [-t40 + 2 * b * u for u in knots[:3]] + [-t10, 0.0, t10]
    return {"profile_anterior_mm": knots, "profile_height_mm": h, "profile_slope": s}


#: the orbiting condyle's path medially off the sagittal direction (progressive side shift)
BENNETT_ANGLE_DEG = 7.5
#: how far the condyle centre may retrude behind its intercuspal position [mm]
POSTERIOR_CLEARANCE_MM = 0.5


def joint_table(condyle_left, condyle_right, subject_note: str) -> dict:
    d = {
        "condyle_left_mm": condyle_left,
        "condyle_right_mm": condyle_right,
        **joint_profile(),
        "contact_stiffness_n_per_m": 2.0e6,
        "contact_damping_n_s_per_m": 300.0,
        "medial_clearance_mm": 1.5,
        "lateral_clearance_mm": 1.0,
        "medial_wall_angle_deg": BENNETT_ANGLE_DEG,
        "posterior_clearance_mm": POSTERIOR_CLEARANCE_MM,
        "distraction_limit_mm": 2.0,
        "source": (
            f"condyle centres: {subject_note}. Profile (condyle-centre path relative to rest, "
            "extruded mediolaterally): eminence = dynjaw curvilinear TMJ path, cubic from (0, 0) "
            "to 12 mm anterior, 5 mm down (shared/data/dynjaw/joint.csv curv_*), with the end "
            "slopes as tan(40 deg) and tan(10 deg), the geometric intent, not the radians the "
            "source code passes; fossa apex 3 mm behind rest and postglenoid wall beyond: "
            "modelling choice matching the maxilla mesh (fossa roof highest about 3-5 mm behind "
            "the rest contact, postglenoid process 10-15 mm behind, shared/data/README.md). "
            "Stiffness 2e6 N/m keeps condylar sinking below 0.2 mm (method.md section 7); "
            "damping about 0.3 of critical for a 0.05 kg effective mass. Medial/lateral "
            "clearances: modelling choice, immediate side shift 0-2 mm (Posselt 1952; "
            "Bennett movement); the medial wall recedes medially ahead of the rest position at the "
            f"Bennett angle, {BENNETT_ANGLE_DEG:g} deg (progressive side shift of the orbiting "
            "condyle, Lundeen & Wirth 1973 J Prosthet Dent 30:866; the usual articulator "
            "setting). Posterior wall (postglenoid process, retrodiscal tissue; dynjaw's "
            "posterior wall, shared/data/dynjaw/joint.csv postWall*, stands at the rest position, "
            f"offset 0): {POSTERIOR_CLEARANCE_MM:g} mm behind the rest condyle centre, the "
            "condyles' retrusion from the intercuspal to the retruded contact position (condylar "
            "shift between centric relation and maximal intercuspation about 0.2 +/- 0.3 mm in "
            "asymptomatic subjects, mandibular position indicator studies). Distraction limit: modelling choice, the capsule and the disc's "
            "attachments hold the condyle within 2 mm below its path (about the 2 mm joint "
            "space; without a limit the suprahyoids pulled it up to 9 mm off the eminence, "
            "docs/model.md), enforced like the surface, with its stiffness."
        ),
    }
    return d


#: the dynjaw meshes (shared/data/dynjaw/meshes) the tooth geometry is read from
MESHES = "shared/data/dynjaw/meshes (jaw_smooth.obj, maxilla.obj)"
#: incisal guidance: palatal surface of the upper incisors [deg] and overbite [mm]
INCISAL_GUIDANCE_DEG, OVERBITE_MM = 55.0, 2.5
#: canine guidance: the upper canine's mesio-lingual surface [deg]
CANINE_GUIDANCE_DEG = 50.0
#: crown faces met beyond the incisal edges and cusp tips: the lower crowns' labial faces [deg]
LABIAL_FACE_DEG = 70.0
#: incisal edge and canine cusp tip widths the lower teeth slide over before passing [mm]
EDGE_MM, CUSP_MM = 1.0, 0.5
#: centric slide from the retruded contact position forward and up to the intercuspal
#: position: the cusp incline it runs on [deg]
SLIDE_DEG = 30.0


def mesh_points(path: Path) -> np.ndarray:
    """The vertices of a Wavefront OBJ mesh [mm], in the project frame."""
    rows = [line.split()[1:4] for line in path.read_text().splitlines() if line.startswith("v ")]
    return np.array(rows, dtype=float) @ R_DATA.T


def dentition(data: Path) -> dict:
    """Tooth geometry read off the dynjaw meshes (project frame, mm): the lower canine cusp
    tips (highest jaw vertex near each canine), the upper canine cusp tips (lowest maxilla
    vertex there), and the radius of the upper incisal edge arch (least-squares parabola
    x = x0 - y^2 / 2R through the lowest maxilla vertex of each 1 mm band |y| < 14.5)."""
    jaw = mesh_points(data / "dynjaw/meshes/jaw_smooth.obj")
    maxilla = mesh_points(data / "dynjaw/meshes/maxilla.obj")
    out = {}
    for side, s in (("left", 1.0), ("right", -1.0)):
        near = (jaw[:, 0] > 40) & (jaw[:, 0] < 47) & (s * jaw[:, 1] > 11) & (s * jaw[:, 1] < 16)
        lower = jaw[near][np.argmax(jaw[near][:, 2])]
        near = ((maxilla[:, 0] > 38) & (maxilla[:, 0] < 45) & (s * maxilla[:, 1] > 15)
                & (s * maxilla[:, 1] < 20) & (maxilla[:, 2] < 47))
        upper = maxilla[near][np.argmin(maxilla[near][:, 2])]
        out[side] = (lower, upper)
    edge = []
    for y in np.arange(0.0, 15.0):
        band = (maxilla[:, 0] > 38) & (np.abs(maxilla[:, 1] - y) < 0.5) & (maxilla[:, 2] < 46)
        edge.append(maxilla[band][np.argmin(maxilla[band][:, 2])])
    edge = np.array(edge)
    fit = np.linalg.lstsq(np.column_stack([np.ones(len(edge)), -edge[:, 1] ** 2 / 2]),
                          edge[:, 0], rcond=None)[0]
    out["arch_radius_mm"] = float(1.0 / fit[1])
    return out


def guidance_profile(depth_mm: float, incline_deg: float, plateau_mm: float) -> dict:
    """A tooth point's path down an upper tooth surface: from rest (in contact) down the
    incline to ``depth_mm`` below rest (a Hermite ramp starting at the incline, easing to
    level), level over the edge or cusp tip (``plateau_mm``), then up the face of the lower
    crown as the teeth pass each other (a quadratic rise to the labial face's slope); linear
    beyond the ends (the incline continued behind rest)."""
    t = math.tan(math.radians(incline_deg))
    ramp = 1.5 * depth_mm / t  # mean slope t / 1.5, starting at t
    lab = math.tan(math.radians(LABIAL_FACE_DEG))
    rise = 3.0
    return {"anterior_mm": [-3.0, 0.0, ramp, ramp + plateau_mm, ramp + plateau_mm + rise],
            "height_mm": [3.0 * t, 0.0, -depth_mm, -depth_mm, -depth_mm + rise * lab / 2.0],
            "slope": [-t, -t, 0.0, 0.0, lab]}


def teeth_table(incisor, canines, canine_tips, molar_left, molar_right, arch_radius_mm,
                subject_note: str) -> dict:
    """The [teeth] table: incisor, canine and molar points with the upper surfaces they meet.
    ``canines`` are the lower canine tips (left, right), ``canine_tips`` the upper ones."""
    inc = guidance_profile(OVERBITE_MM, INCISAL_GUIDANCE_DEG, EDGE_MM)
    (cl, cr), (ul, ur) = canines, canine_tips
    directions = [(u - c)[:2] / np.linalg.norm((u - c)[:2]) for c, u in ((cl, ul), (cr, ur))]
    overlap = float(np.mean([c[2] - u[2] for c, u in ((cl, ul), (cr, ur))]))
    can = guidance_profile(overlap, CANINE_GUIDANCE_DEG, CUSP_MM)
    t10, ts = math.tan(math.radians(10.0)), math.tan(math.radians(SLIDE_DEG))
    return {
        "contact_stiffness_n_per_m": 2.0e6,
        "contact_damping_n_s_per_m": 300.0,
        "incisor_mm": incisor,
        **{f"incisor_profile_{k}": v for k, v in inc.items()},
        "incisor_arch_radius_mm": arch_radius_mm,
        "canine_left_mm": cl,
        "canine_right_mm": cr,
        "canine_direction_left": directions[0],
        "canine_direction_right": directions[1],
        **{f"canine_profile_{k}": v for k, v in can.items()},
        "molar_left_mm": molar_left,
        "molar_right_mm": molar_right,
        # the slide behind the intercuspal position, a level cap over it, the bite plane ahead
        "molar_profile_anterior_mm": [-6.0, -1.0, 0.0, 1.0, 20.0],
        "molar_profile_height_mm": [-5.5 * ts, -0.5 * ts, 0.0, -0.5 * t10, -19.5 * t10],
        "molar_profile_slope": [ts, ts, 0.0, -t10, -t10],
        "source": (
            f"bite points: {subject_note}. Incisal guidance: the lower incisor point slides "
            f"forward and down the palatal surface of the upper incisors, inclined "
            f"{INCISAL_GUIDANCE_DEG:g} deg to the occlusal plane, to edge-to-edge at "
            f"{OVERBITE_MM:g} mm overbite, over the {EDGE_MM:g} mm incisal edges, then up the "
            f"labial face of the lower incisor crown ({LABIAL_FACE_DEG:g} deg) as it passes in "
            "front of the upper incisors (textbook norms: overbite 2-3 mm, incisal guidance "
            "50-60 deg, crown faces about 70 deg to the occlusal plane; method.md section 7 "
            "asks for incisal guidance; the dynjaw maxilla mesh's palatal surfaces incline "
            "50-65 deg). The upper incisal edges form an arch: sideways the lower incisor "
            f"meets them sooner, the travel bent by the arch radius {arch_radius_mm:.1f} mm "
            f"(parabola fitted to the lowest maxilla vertices, |y| < 14.5 mm, {MESHES}). "
            "Canine guidance: the lower canine cusp tips (highest jaw-mesh vertices near the "
            "canines) slide toward and down the mesio-lingual surface of the upper canines "
            "(direction from the lower to the upper cusp tip, lowest maxilla-mesh vertices "
            f"there; {MESHES}), inclined {CANINE_GUIDANCE_DEG:g} deg (the mesh's upper canine "
            "descends 50-58 deg laterally; frontal canine path inclinations of about 40-60 deg "
            "are usual in young adults), over the vertical canine overlap read off the meshes "
            f"({overlap:.2f} mm), past the {CUSP_MM:g} mm cusp tip and up the lower canine's "
            "face; in contact at the intercuspal position (canine-protected occlusion). Molars: "
            "10 deg bite planes forward-down (shared/data/dynjaw/joint.csv biteAngle_left/"
            f"right), a level cap over the intercuspal position, and behind it the centric "
            f"slide down the cusp inclines ({SLIDE_DEG:g} deg, the usual cusp angle of natural "
            "teeth) toward the retruded contact position, about 1 mm behind (Posselt 1952: "
            "1.25 +/- 1 mm; Utz et al. 2021: 0.86 +/- 0.52 mm), so that the intercuspal "
            "position is a seat the closers hold. Stiffness as the joints."
        ),
    }


def rest_table() -> dict:
    return {
        "tone_activation": 0.02,
        "tone_muscles": CLOSERS,
        "source": (
            "modelling choice: postural tone of the elevators, 2% of maximum activation (resting "
            "surface EMG of masseter and temporalis is a few percent of maximal voluntary "
            "clenching); enough to hold the 0.2 kg mandible against gravity on its teeth "
            "(tests/test_statics.py)."
        ),
    }


#: the controller's velocity feedback [s] (docs/controller.md)
VELOCITY_FEEDBACK_S = 0.01


def controller_table() -> dict:
    return {
        "objective": "paper",
        "weight_x": 1.0,
        "weight_y": 1.0,
        "weight_z": 1.0,
        "weight_azimuth": 1.0,
        "weight_elevation": 1.0,
        "moment_length_scale_mm": 60.0,
        "lp": "contact_aware",
        "horizon_s": 0.1,
        "control_interval_s": 0.001,
        "velocity_feedback_s": VELOCITY_FEEDBACK_S,
        "roll_moment_limit_n_m": 0.5,
        "keep_tone": True,
        "effort_weight": 1e-3,
        "source": (
            "objective and weights a=b=g=d=e=1, 0.1 s horizon: Koolstra & van Eijden 2001 "
            "(method.md section 3). Moment scale 60 mm (moments in N m weighted about 17 times, "
            "method.md section 7) and control interval 1 ms: the runs in docs/controller.md. "
            "LP form contact_aware (docs/controller.md: the 2001 bounds_only form jams "
            "protrusion and laterotrusion on the teeth); the roll limit is used only by lp = "
            "'roll_limited'. Velocity feedback 10 ms, as the 2001 authors proposed: with it the "
            "feasible goal is reached within 0.3 mm and 97% of the envelope's movements "
            "settle (5 ms: 93%, 0: 72%; docs/controller.md). keep_tone: the elevators' resting "
            "tone ([rest]) stays on whatever the decision, a floor on their activation "
            "(postural tone is not under the goal-directed command; it also damps the jaw "
            "hanging on its passive muscles, docs/controller.md). effort_weight: the "
            "contact_aware LP's tie-break, each muscle's force range costs a thousandth of "
            "the incisor error: of equally good patterns the one with the least force, so "
            "that the optimum is unique and mirror-image goals get mirror-image patterns "
            "(docs/controller.md); small enough to leave the goal term in charge."
        ),
    }


def simulation_table() -> dict:
    return {
        "time_step_s": 1.0e-4,
        "duration_s": 0.5,
        "gravity_m_per_s2": 9.81,
        "settle_time_s": 0.2,
        "reach_tolerance_mm": 0.3,
        "still_speed_mm_per_s": 2.0,
        "still_window_s": 0.1,
        "still_distance_mm": 0.1,
        "settle_spread_mm": 0.5,
        "extension_s": 1.0,
        "divergence_displacement_mm": 150.0,
        "divergence_penetration_mm": 5.0,
        "slow_time_step_s": 5.0e-4,
        "slow_speed_mm_per_s": 50.0,
        "envelope_time_step_s": 2.0e-4,
        "source": (
            "step 0.1 ms: convergence study in tests/test_integrator.py and docs/model.md; "
            "0.5 ms while the incisor and the hyoid move slower than 50 mm/s (resting or "
            "hunting on a border, quasi-static: the step's fixed point is the exact "
            "equilibrium): the accuracy study of docs/validation.md (benchmarks/"
            "step_accuracy.py: stopping points, volume and clinical measures against a 0.05 ms "
            "reference as close as the 0.1 ms step's); 0.2 ms in the fast phases of the "
            "envelope's movements, which are read where they stop (the border movements, read "
            "along their paths for the hinge opening and the condyle's path, keep 0.1 ms): the "
            "same study, stopping points and volume within its bounds; "
            "0.5 s movements: method.md section 4; reached: within 0.3 mm of the goal (the 2001 "
            "model's feasible goal, method.md section 6) and slower than 2 mm/s. Settled: the "
            "mean incisor position over the last 0.1 s moved less than 0.1 mm from the 0.1 s "
            "before, and the incisor strays no more than 0.5 mm from it (at rest, or hunting "
            "about a fixed border point); a movement still moving at duration_s gets up to "
            "extension_s more (docs/controller.md: 97% of the envelope then settles); gravity: "
            "standard value. Divergence guards: an incisor 150 mm from rest (three times the "
            "widest human opening) or a contact 5 mm deep (25 times the stated 0.2 mm sinking) "
            "means the numbers blew up."
        ),
    }


# --------------------------------------------------------------------------------------------
# dynjaw -> default.toml
# --------------------------------------------------------------------------------------------


BODY_DAMPING_NOTE = (
    "Damping: dynjaw's jaw frame damping (shared/data/dynjaw/joint.csv "
    "jaw_damping_translational, jaw_damping_rotational; JawModel myJawDampingT/R) read in the "
    "source's kg-mm-s units: 0.403 kg/s = 0.403 N s/m and 1089 kg mm^2/s = 1.089e-3 N m s/rad, "
    "the soft tissue around the mandible")


def body_damping(data: Path) -> dict:
    """The mandible's translational and rotational damping from dynjaw (SI)."""
    rows = {r["parameter"]: float(r["value"]) for r in read(data / "dynjaw/joint.csv")
            if r["parameter"].startswith("jaw_damping")}
    return {"translational_damping_n_s_per_m": rows["jaw_damping_translational"],
            "rotational_damping_n_m_s_per_rad": rows["jaw_damping_rotational"] * 1e-6}


def midsagittal_symmetric(inertia: np.ndarray) -> np.ndarray:
    """The inertia tensor of a body symmetric about the midsagittal plane (y = 0): products
    I_xy and I_yz zero."""
    out = np.array(inertia, dtype=float)
    out[0, 1] = out[1, 0] = out[1, 2] = out[2, 1] = 0.0
    return out


def landmark(rows, name) -> np.ndarray:
    r = next(r for r in rows if r["name"] == name)
    return to_project([float(r["x_mm"]), float(r["y_mm"]), float(r["z_mm"])])


def inertia_of(body: dict) -> np.ndarray:
    """The inertia tensor of a bodies.csv row [kg mm^2], in the data frame."""
    return np.array([
        [float(body["Ixx"]), float(body["Ixy"]), float(body["Ixz"])],
        [float(body["Ixy"]), float(body["Iyy"]), float(body["Iyz"])],
        [float(body["Ixz"]), float(body["Iyz"]), float(body["Izz"])],
    ])


def fixed_end_first(r: dict, moving: str) -> tuple[np.ndarray, np.ndarray, str]:
    """(origin, insertion, fixed body) of a muscle row with the origin at the end that does not
    move with ``moving`` (the data give the higher end as the origin)."""
    o = to_project([float(r[f"origin_{c}"]) for c in "xyz"])
    i = to_project([float(r[f"insertion_{c}"]) for c in "xyz"])
    if moving in r["origin_body"]:
        return i, o, r["insertion_body"]
    return o, i, r["origin_body"]


def muscle_entry(name: str, origin_body: str, insertion_body: str, o, i, max_force_n: float,
                 optimal_mm: float, max_mm: float, tendon_ratio: float, passive: float,
                 source: str) -> dict:
    """One [[muscles]] table (PCSA from the max force at 40 N/cm2)."""
    return {"name": name, "origin_body": origin_body, "insertion_body": insertion_body,
            "origin_mm": o, "insertion_mm": i, "pcsa_cm2": max_force_n / 40.0,
            "optimal_length_mm": optimal_mm, "max_length_mm": max_mm,
            "tendon_ratio": tendon_ratio, "passive_fraction": passive, "source": source}


ARCHITECTURE = "shared/data/literature/architecture.csv"
#: the deep masseter's fibres against the superficial's (van Eijden & Raadsheer 1992, in
#: architecture.csv: "deep ~5% shorter than superficial")
DEEP_MASSETER_FIBRES = 0.95


def _range_mid(text: str) -> tuple[float, float, float]:
    """(middle, low, high) of a value like '19.0-30.3' (or one number)."""
    low, _, high = text.partition("-")
    low, high = float(low), float(high or low)
    return (low + high) / 2.0, low, high


def fibre_data(data: Path) -> dict[str, dict]:
    """Fibre and closed-jaw sarcomere length of the muscle groups the architecture data
    cover, with the text of their source and the data's range where a value is chosen in one:
    group -> {fibre_mm, sarcomere_um, note, fibre_range, sarcomere_range}."""
    rows = read(data / "literature/architecture.csv")

    def value(muscle, quantity):
        r = next(r for r in rows if r["muscle"] == muscle and r["quantity"] == quantity)
        return float(r["value"]) if "-" not in r["value"] else _range_mid(r["value"])

    ref = "van Eijden, Koolstra & Brugman 1995 J Dent Res 74:1489"
    out = {}
    for group, head in (("inferior_lateral_pterygoid", "lateral pterygoid inferior head"),
                        ("superior_lateral_pterygoid", "lateral pterygoid superior head")):
        f, sl = value(head, "fibre_length_mm"), value(head, "sarcomere_length_um_closed_jaw")
        out[group] = {"fibre_mm": f, "sarcomere_um": sl, "note": (
            f"fibre length {f:g} mm and closed-jaw sarcomere length {sl:g} um of the {head} "
            f"({ARCHITECTURE}: {ref}, 8 cadavers)")}
    heads = ("medial pterygoid anterior head", "medial pterygoid posterior head")
    w = [value(h, "PCSA_cm2") for h in heads]
    f = sum(wi * value(h, "fibre_length_mm") for wi, h in zip(w, heads)) / sum(w)
    sl = sum(wi * value(h, "sarcomere_length_um_closed_jaw") for wi, h in zip(w, heads)) / sum(w)
    out["medial_pterygoid"] = {"fibre_mm": f, "sarcomere_um": sl, "note": (
        f"fibre length {f:.4g} mm and closed-jaw sarcomere length {sl:.4g} um: the means of the "
        f"anterior (13.5 mm, 2.48 um) and posterior head (12.4 mm, 2.54 um) weighted by their "
        f"PCSAs ({w[0]:g}, {w[1]:g} cm2), one portion here ({ARCHITECTURE}: {ref})")}
    fm, flo, fhi = value("masseter (regions)", "fibre_length_mm_closed_jaw")
    sm, slo, shi = value("masseter (regions)", "sarcomere_length_um_closed_jaw")
    masseter = ("van Eijden & Raadsheer 1992 Anat Rec, regional means")
    out["superficial_masseter"] = {"fibre_mm": fm, "sarcomere_um": sm, "note": (
        f"fibre length {fm:g} mm and closed-jaw sarcomere length {sm:g} um: the middle of the "
        f"masseter's regional means {flo:g}-{fhi:g} mm and {slo:g}-{shi:g} um ({ARCHITECTURE}: "
        f"{masseter}; the data give ranges over regions, not portions: stated ranges)"),
        "fibre_range": (flo, fhi), "sarcomere_range": (slo, shi)}
    fd = fm * DEEP_MASSETER_FIBRES
    out["deep_masseter"] = {"fibre_mm": fd, "sarcomere_um": sm, "note": (
        f"fibre length {fd:.4g} mm, {1 - DEEP_MASSETER_FIBRES:.0%} shorter than the superficial "
        f"portion's {fm:g} mm, and closed-jaw sarcomere length {sm:g} um, the middle of "
        f"{slo:g}-{shi:g} um ({ARCHITECTURE}: {masseter}: deep fibres about 5 % shorter than "
        "superficial; ranges over regions: stated ranges)"),
        "fibre_range": (flo, fhi), "sarcomere_range": (slo, shi)}
    return out


def dynjaw_muscles(data: Path, fibres: bool = False) -> list[dict]:
    """dynjaw's 24 portions; with ``fibres`` those the architecture data cover get their
    fibre and closed-jaw sarcomere lengths instead of dynjaw's optimal length and tendon
    ratio (:func:`fibre_data`)."""
    arch = fibre_data(data) if fibres else {}
    out = []
    for r in read(data / "dynjaw/muscles.csv"):
        if r["in_default_muscleList"] != "1":
            continue
        # suprahyoids: dynjaw's origin is the mandible end
        o, i, fixed_body = fixed_end_first(r, "jaw")
        body = "hyoid" if fixed_body == "hyoid" else "skull"
        group = DYNJAW_NAMES[r["name"]]
        common = (f"shared/data/dynjaw/muscles.csv row '{r['name']},{r['side']}' ({r['source']}); "
                  "pcsa = max_force_N / 40 N/cm2; ")
        where = f"origin = the fixed ({body}) end; frame mapped (x,y,z) = (-y,x,z)."
        entry = muscle_entry(
            f"{group}_{r['side']}", body, "mandible", o, i,
            float(r["max_force_N"]), float(r["optLen_effective_mm"]),
            float(r["maxLen_effective_mm"]), float(r["tendon_ratio"]),
            float(r["passive_fraction"]),
            common + "optimal length = rest length as the source resets it"
            + ("; the architecture data are silent on this muscle: dynjaw's optimal length and "
               "tendon ratio kept" if fibres else "") + f"; {where}")
        if group in arch:
            a = arch[group]
            ratio = float(r["maxLen_over_optLen"])
            length = float(np.linalg.norm(o - i))
            optimal, tendon_ratio = architecture(length, a["fibre_mm"], a["sarcomere_um"],
                                                 OPTIMAL_SARCOMERE_UM)
            entry = {k: v for k, v in entry.items() if k not in ("optimal_length_mm",
                                                                 "tendon_ratio", "source")}
            entry.update({
                "fibre_length_mm": a["fibre_mm"], "sarcomere_length_um": a["sarcomere_um"],
                "max_length_mm": optimal * ratio,
                "source": (
                    common + a["note"] + "; the optimal length and tendon ratio follow at load "
                    "(the tendon, rigid, is the muscle-tendon line at the closed jaw less the "
                    "fibres, none where the fibres are longer than the line; at the optimal "
                    "length the sarcomeres are at muscle_model.optimal_sarcomere_length_um): "
                    f"{optimal:.4g} mm, tendon ratio {tendon_ratio:.3f} (dynjaw: "
                    f"{float(r['optLen_effective_mm']):.4g} mm, {float(r['tendon_ratio']):g}); "
                    f"max length = dynjaw's max/optimal ratio {ratio:g} times that optimal "
                    f"length (the end of Peck's passive curve); {where}")})
        out.append(entry)
    return out


#: forward condylar translation at which the posterior attachment becomes taut [mm]
CAPSULE_TRAVEL_MM = 18.0
#: its skull attachment behind the condyle centre [mm]
CAPSULE_BEHIND_MM = 10.0


#: the default's: taut as the condyle reaches the eminence crest (the joint profile's knot)
CAPSULE_TRAVEL_AT_CREST_MM = 16.0
#: maximal condylar translation in wide opening (textbook norms) [mm]: the travel's range
CAPSULE_TRAVEL_RANGE_MM = (15.0, 20.0)


def capsule_slack(travel_mm: float) -> float:
    """The capsule band's slack length [mm]: its length once the condyle has slid
    ``travel_mm`` forward down the joint profile."""
    prof = joint_profile()
    drop = -float(np.interp(travel_mm, prof["profile_anterior_mm"], prof["profile_height_mm"]))
    return math.hypot(CAPSULE_BEHIND_MM + travel_mm, drop)


def capsule_ligaments(condyles: dict[str, np.ndarray],
                      travel_mm: float = CAPSULE_TRAVEL_MM) -> list[dict]:
    """The posterior attachment of the condyle (retrodiscal lamina and capsule): a band from a
    skull point behind the condyle centre, taut once the condyle has slid ``travel_mm`` forward
    down the joint profile (18 mm, just past the eminence crest; 16 mm, at the crest, in the
    default). Without it nothing stops the condyle beyond the eminence."""
    slack = capsule_slack(travel_mm)
    where = ("to the eminence crest, where the condyle lies at maximal opening (textbook "
             "norm; with 18 mm, just past the crest as in koolstra2001.toml, the mobile-hyoid "
             "jaw's condyles hung 2 mm below the eminence on the distraction limit at maximal "
             "opening: docs/validation.md)" if travel_mm == CAPSULE_TRAVEL_AT_CREST_MM else
             "to the eminence crest")
    out = []
    for side, c in condyles.items():
        c = np.asarray(c, dtype=float)
        out.append({
            "name": f"condylar_capsule_posterior_{side}",
            "skull_mm": c - np.array([CAPSULE_BEHIND_MM, 0.0, 0.0]),
            "mandible_mm": c,
            "slack_length_mm": slack,
            "toe_strain": 0.03,
            "stiffness_n_per_strain": 2000.0,
            "damping_n_s_per_m": 50.0,
            "source": (
                "modelling choice (not in the data): the posterior attachment of the disc-"
                "condyle complex (superior retrodiscal lamina, capsule) as one band from a skull "
                f"point {CAPSULE_BEHIND_MM:g} mm behind the condyle centre to the centre; slack "
                f"= its length once the condyle has slid {travel_mm:g} mm forward down "
                f"the joint profile {where} ({slack:.2f} mm), so that the "
                "condyle stops near the crest (maximal condylar translation in wide opening is "
                "about 15-20 mm, textbook norms; without the band the condyles slid 45 mm "
                "forward in wide-opening envelope directions, docs/model.md); toe strain and "
                "stiffness as the TM ligament bands"
            ),
        })
    return out


#: the stylomandibular band's slack length relative to its length at the closed jaw: the
#: 2001 config's calibration (protrusion 10 mm), and the default's, the middle of the stated
#: range (from just taut at the intercuspal position to so long that the capsule stops
#: protrusion first)
STYLOMANDIBULAR_SLACK_RATIO = 1.2
STYLOMANDIBULAR_SLACK_RANGE = (1.0, 1.5)
STYLOMANDIBULAR_SLACK_MIDDLE = sum(STYLOMANDIBULAR_SLACK_RANGE) / 2.0
EXOSIM_BANDS = {
    "temporomandibular_outer_oblique": "temporomandibular_outer_oblique_left",
    "temporomandibular_inner_horizontal": "temporomandibular_inner_horizontal_inferior_left",
    "stylomandibular": "stylomandibular_left",
}


def exosim_ligaments(data: Path, condyle_left: np.ndarray,
                     slack_ratio: float = STYLOMANDIBULAR_SLACK_RATIO) -> list[dict]:
    """exosim's TM ligament bands and stylomandibular ligament, placed relative to the condyle
    point, mirrored right.

    Mapped this way every attachment lies within 1 mm of dynjaw's meshes (the skull ends on
    maxilla.obj, the mandible ends on jaw_smooth.obj). The sphenomandibular ligament is left
    out: its lingula end lies near the axis of opening and it has no significant limiting
    role (functional anatomy texts); with exosim's reference length as slack it stopped
    opening at 14 mm (docs/model.md)."""
    rows = read(data / "exosim/ligaments.csv")
    tmj = next(r for r in read(data / "exosim/tmj.csv")
               if r["item"] == "tmj_constr_pos" and r["side"] == "left")
    c_exo = np.array([float(tmj[k]) for k in ("x_m", "y_m", "z_m")]) * 1000.0
    out = []
    for short, exo_name in EXOSIM_BANDS.items():
        r = next(r for r in rows if r["name"] == exo_name)
        a1 = np.array([float(r[f"a1_{c}_m"]) for c in "xyz"]) * 1000.0
        a2 = np.array([float(r[f"a2_{c}_m"]) for c in "xyz"]) * 1000.0
        skull = condyle_left + R_EXOSIM @ (a1 - c_exo)
        mand = condyle_left + R_EXOSIM @ (a2 - c_exo)
        rest = float(np.linalg.norm(skull - mand))
        if short == "stylomandibular" and slack_ratio == STYLOMANDIBULAR_SLACK_RATIO:
            slack = slack_ratio * rest
            slack_note = (
                f"slack = {slack_ratio:g} x its closed-jaw length ({rest:.2f} "
                f"mm), a calibration: exosim's reference length ({float(r['l_ref_m']) * 1000:.2f}"
                " mm) is shorter than the mapped band and would hold the jaw at 2 mm of "
                "protrusion; the band is slack at the intercuspal position and in opening and "
                "taut in protrusion (functional anatomy: it limits excessive protrusion), and "
                "this ratio makes it tighten in the last millimetres of a 10 mm protrusion "
                "(sensitivity in docs/validation.md)")
        elif short == "stylomandibular":
            slack = slack_ratio * rest
            low, high = STYLOMANDIBULAR_SLACK_RANGE
            slack_note = (
                f"slack = {slack_ratio:g} x its closed-jaw length ({rest:.2f} mm): not in the "
                f"data (exosim's reference length, {float(r['l_ref_m']) * 1000:.2f} mm, is "
                "shorter than the mapped band and would hold the jaw at 2 mm of protrusion); "
                "functional anatomy has the band slack at the intercuspal position and in "
                "opening and taut in protrusion (it limits excessive protrusion), which "
                f"allows {low:g}-{high:g} x (from just taut at the intercuspal position to so "
                "long that the capsule stops protrusion first): the middle of that stated "
                "range, not fitted to a border (koolstra2001.toml keeps the 1.2 x calibrated "
                "to a 10 mm protrusion; docs/parameters.md)")
        else:
            slack = rest
            slack_note = "slack = exosim reference length (e_ref = 0)"
        for side, sgn in (("left", 1.0), ("right", -1.0)):
            m = np.array([1.0, sgn, 1.0])
            out.append({
                "name": f"{short}_{side}",
                "skull_mm": skull * m,
                "mandible_mm": mand * m,
                "slack_length_mm": slack,
                "toe_strain": float(r["e_transition"]) / 2.0,
                "stiffness_n_per_strain": 2000.0,
                "damping_n_s_per_m": 50.0,
                "source": (
                    f"attachments: shared/data/exosim/ligaments.csv '{exo_name}' ({EXOSIM}), "
                    "placed relative to exosim's left TMJ point on dynjaw's condyle point, axes "
                    f"(x,y,z)=(z,x,y)_exosim, right = mirror; {slack_note}; Blankevoort toe region to 2*toe_strain = exosim "
                    "e_transition. Stiffness 2000 N per unit strain: order of Blankevoort & "
                    "Huiskes 1991 (J Biomech Eng 113:263) collateral ligaments; exosim's "
                    "k_e = 100 is too soft to limit a jaw driven by hundreds of newtons "
                    "(docs/model.md)."
                ),
            })
    return out


HYOID_MUSCLE_NAMES = {"thyrohyoid": "thyrohyoid", "sternohyoid": "sternohyoid",
                      "omohyoid": "omohyoid", "posterior digastric": "posterior_digastric",
                      "stylohyoid": "stylohyoid"}
SUPRAHYOIDS = ["anterior_digastric", "geniohyoid", "anterior_mylohyoid", "posterior_mylohyoid"]
HYOID_FOLLOWERS = ["thyrohyoid", "sternohyoid", "omohyoid", "posterior_digastric"]


def hyoid_muscles(data: Path) -> list[dict]:
    """The hyoid's own muscles (dynjaw's larynx variant), origin = the fixed end."""
    dyn = {r["name"]: r for r in read(data / "dynjaw/muscles.csv")}
    out = []
    for r in read(data / "dynjaw/hyoid_muscles.csv"):
        o, i, fixed_body = fixed_end_first(r, "hyoid")  # depressors: the lower end is fixed
        body = "skull" if fixed_body == "maxilla" else fixed_body
        ratio_row = dyn.get(r["name"], dyn["anterior digastric"])
        ratio = float(ratio_row["maxLen_over_optLen"])
        rest = float(r["rest_length_mm"])
        out.append(muscle_entry(
            f"{HYOID_MUSCLE_NAMES[r['name']]}_{r['side']}", body, "hyoid", o, i,
            float(r["max_force_N"]), rest, rest * ratio, float(r["tendon_ratio"]),
            float(ratio_row["passive_fraction"]),
            f"shared/data/dynjaw/hyoid_muscles.csv row '{r['name']},{r['side']}' "
            f"({r['source']}); pcsa = max_force_N / 40 N/cm2; optimal length = rest length; "
            f"max/optimal length ratio {ratio:g} and passive fraction from "
            f"shared/data/dynjaw/muscles.csv row '{ratio_row['name']}' (the source's value "
            "for its hyoid muscles); origin = the fixed end; frame mapped (x,y,z) = (-y,x,z)."))
    return out


def mesh_inertia(path: Path, mass_kg: float) -> np.ndarray:
    """The inertia tensor [kg mm^2] about its centroid of a closed mesh [mm] of uniform density
    and mass ``mass_kg``, in the mesh's frame."""
    mesh = trimesh.load_mesh(path)
    return mesh.moment_inertia / mesh.mass * mass_kg


#: dynjaw's larynx variant (JawModel(fixedLaryngeal = false).addPharynxSprings, DYNJAW
#: JawModel.java, not in shared/data): one pharyngeal constrictor spring per side from the
#: hyoid to the pharyngeal wall (the "sternum" body), points in the data frame [mm], stiffness
#: defaultPharnyxStiffness [mN/mm = N/m, kg-mm-s units] and rest length [mm]
PHARYNX_SPRING = {"hyoid_mm": (16.88, 8.16, 5.29), "wall_mm": (17.92, 32.71, 18.46),
                  "stiffness_n_per_m": 200.0, "rest_mm": 26.0}


def pharynx_stiffness() -> dict[str, float]:
    """The stiffness [N/m] with which dynjaw's two pharyngeal springs hold the hyoid: along
    their line, fore-aft (x), vertically (z) and across (y), with the preload's geometric
    stiffness; and the isotropic tissue stiffness that lumps them (the mean of fore-aft and
    vertical)."""
    k, K = PHARYNX_SPRING["stiffness_n_per_m"], np.zeros((3, 3))
    for side in (1.0, -1.0):
        a = to_project(np.array(PHARYNX_SPRING["hyoid_mm"]) * (side, 1.0, 1.0))
        b = to_project(np.array(PHARYNX_SPRING["wall_mm"]) * (side, 1.0, 1.0))
        length = float(np.linalg.norm(b - a))
        u = (b - a) / length
        tension = k * (length - PHARYNX_SPRING["rest_mm"]) / 1000.0
        K += k * np.outer(u, u) + tension / (length / 1000.0) * (np.eye(3) - np.outer(u, u))
    return {"axial": 2 * k, "x": K[0, 0], "z": K[2, 2], "y": K[1, 1],
            "lumped": (K[0, 0] + K[2, 2]) / 2.0, "angle_deg": math.degrees(math.atan2(
                PHARYNX_SPRING["wall_mm"][2] - PHARYNX_SPRING["hyoid_mm"][2],
                PHARYNX_SPRING["wall_mm"][1] - PHARYNX_SPRING["hyoid_mm"][1]))}


def hyoid_table(data: Path, sourced_tissue: bool = False) -> dict:
    """[hyoid]: dynjaw's body; the tissue that holds it 100 N/m (issue 6's modelling choice)
    or, with ``sourced_tissue``, lumped from dynjaw's pharyngeal springs
    (:func:`pharynx_stiffness`)."""
    body = next(r for r in read(data / "dynjaw/bodies.csv") if r["body"] == "hyoid")
    # the data's tensor has principal moments 1.01, 2.15, 8.03 kg mm2: no body has them (the
    # two smaller add up to less than the largest); the hyoid mesh's, at the data's mass and
    # about its centroid (which is the data's centre of mass to 0.001 mm), is a real body's
    Ia = mesh_inertia(data / "dynjaw/meshes/hyoid.obj", float(body["mass_kg"]))
    ph = pharynx_stiffness()
    tissue_note = (
        "Tissue: dynjaw's larynx variant holds the hyoid by two pharyngeal constrictor springs "
        f"({PHARYNX_SPRING['stiffness_n_per_m']:g} N/m each, rest length "
        f"{PHARYNX_SPRING['rest_mm']:g} mm, running back and {ph['angle_deg']:.0f} deg up to the "
        f"pharyngeal wall: {DYNJAW}/JawModel.java addPharynxSprings, defaultPharnyxStiffness in "
        f"its kg-mm-s units) and the thyrohyoid membrane to its mobile thyroid (left out: the "
        f"thyroid is fixed here, and a membrane to a fixed thyroid would hold the hyoid far "
        f"stiffer than dynjaw's chain does); the pair is {ph['axial']:.0f} N/m along its line, "
        f"{ph['x']:.0f} N/m fore-aft, {ph['z']:.0f} N/m vertically and {ph['y']:.0f} N/m "
        f"across (with the preload's geometric stiffness). Here one isotropic spring-damper to "
        f"the rest pose (dynjaw's hyoid position, bodies.csv) lumps them: "
        f"{round(ph['lumped']):g} N/m, the mean of the fore-aft and vertical stiffness (stated "
        f"range {round(ph['z']):g}-{round(ph['axial']):g} N/m: vertical to axial); its preload "
        "carries the hyoid's 0.1 N weight; 2 N s/m damps its 0.01 kg about critically "
        "(modelling choice); rotational 0.5 N m/rad and 0.005 N m s/rad hold its orientation "
        "against the few-tenths N m moments of asymmetric pulls (modelling choice)."
        if sourced_tissue else
        "Tissue (pharynx, hyoglossus, thyrohyoid membrane; not in the data): modelling choice, a "
        "soft spring-damper to the rest pose whose preload carries the hyoid's 0.1 N "
        "weight; 100 N/m moves the hyoid 10 mm for 1 N, a few per cent of the muscle forces "
        "that act on it, and with 2 N s/m damps its 0.01 kg near critically; rotational "
        "0.5 N m/rad and 0.005 N m s/rad hold its orientation against the few-tenths N m "
        "moments of asymmetric pulls.")
    return {
        "mass_kg": float(body["mass_kg"]),
        "centre_of_mass_mm": to_project([float(body[f"com_{c}_mm"]) for c in "xyz"]),
        "inertia_kg_mm2": [[round(float(x), 4) for x in row]
                           for row in midsagittal_symmetric(R_DATA @ Ia @ R_DATA.T)],
        "tissue_stiffness_n_per_m": float(round(ph["lumped"])) if sourced_tissue else 100.0,
        "tissue_damping_n_s_per_m": 2.0,
        "tissue_rotational_stiffness_n_m_per_rad": 0.5,
        "tissue_rotational_damping_n_m_s_per_rad": 0.005,
        "synergy_leaders": SUPRAHYOIDS,
        "synergy_followers": HYOID_FOLLOWERS,
        "synergy_gain": 1.0,
        "source": (
            "mass and centre of mass: shared/data/dynjaw/bodies.csv row 'hyoid' "
            f"({DYNJAW}/JawModel.java); inertia: the hyoid mesh (shared/data/dynjaw/meshes/"
            "hyoid.obj) of uniform density at that mass, about its centroid (the data's centre "
            "of mass to 0.001 mm), rotated into the skull frame as R I R^T and averaged with its "
            "midsagittal mirror image (the mesh is symmetric to 1e-4 kg mm2); the data's own "
            "tensor (principal moments 1.01, 2.15, 8.03 kg mm2) is no body's. "
            + tissue_note + " Synergy (chosen by the runs in docs/controller.md): "
            "the depressors and the posterior digastric follow the same side's suprahyoid "
            "openers (the digastric's bellies share one tendon); the stylohyoid stays silent "
            "(with it the feasible goal is missed by 0.7 mm); the gain 1 is a modelling "
            "choice (the depressors' activity during opening relative to the suprahyoids' is "
            "not in the data: a stated range)."
        ),
    }


#: the configs built from dynjaw: name -> (hyoid mobile, muscle architecture from the fibre
#: and sarcomere data, the hyoid's tissue from dynjaw's pharyngeal springs, capsule travel
#: [mm], stylomandibular slack ratio)
VARIANTS = {
    "default": (True, True, True, CAPSULE_TRAVEL_AT_CREST_MM, STYLOMANDIBULAR_SLACK_MIDDLE),
    "koolstra2001": (False, False, False, CAPSULE_TRAVEL_MM, STYLOMANDIBULAR_SLACK_RATIO),
    "mobile_hyoid": (True, False, False, CAPSULE_TRAVEL_MM, STYLOMANDIBULAR_SLACK_RATIO),
}
DESCRIPTIONS = {
    "default": ("The most realistic jaw the data support: dynjaw geometry and Peck 2000 "
                "muscles (12 portions and 5 hyoid muscles per side), the hyoid a body of its "
                "own held by tissue lumped from dynjaw's pharyngeal springs, the fibre and "
                "sarcomere lengths of the architecture data, every assumed value with its "
                "stated range."),
    "koolstra2001": ("The 2001 model (Koolstra & van Eijden 2001): dynjaw geometry and Peck 2000 "
                     "muscles, 12 portions per side, fixed hyoid; the default config of earlier "
                     "versions, every number unchanged."),
    "mobile_hyoid": ("The 2001 model's jaw with a mobile hyoid (issue 6): dynjaw geometry and "
                     "Peck 2000 muscles, 12 jaw portions and 5 hyoid muscles per side."),
}


def _deg_slope(angle_deg: float) -> float:
    """A profile's downward slope at an incline (dh/du = -tan(angle))."""
    return -math.tan(math.radians(angle_deg))


def assumed_entries(variant: str, closed_sml_mm: float, data: Path) -> list[dict]:
    """The stated ranges ([[assumed]]) of a dynjaw config: every value of the jaw that is not
    in the data, its range and why (``source``: the publication or data behind value and
    range, or ``assumed``). Controller and simulation settings are method choices
    (docs/controller.md), not values of the jaw, and get none."""
    mobile, fibres, sourced_tissue, travel, sml = VARIANTS[variant]
    out = []

    def add(path, low, high, reason, source="assumed"):
        out.append({"path": path, "low": float(low), "high": float(high), "reason": reason,
                    "source": source})

    add("joint.contact_stiffness_n_per_m", 1.0e6, 4.0e6,
        "penalty stiffness of cartilage and disc, chosen to keep sinking below 0.2 mm "
        "(method.md section 7): half to twice")
    add("joint.contact_damping_n_s_per_m", 150.0, 600.0,
        "about 0.3 of critical for a 0.05 kg effective mass: half to twice")
    add("joint.medial_clearance_mm", 0.5, 2.5,
        "the orbiting condyle's immediate side shift, 0-2 mm and more (Posselt 1952; Bennett "
        "movement)")
    add("joint.lateral_clearance_mm", 0.5, 2.0, "the working condyle's lateral joint space")
    add("joint.medial_wall_angle_deg", 5.0, 15.0,
        "the Bennett angle of the progressive side shift, about 7.5 deg (Lundeen & Wirth 1973); "
        "articulators are set 5-15 deg")
    add("joint.posterior_clearance_mm", 0.2, 1.0,
        "the condyles' retrusion behind the intercuspal position: the centric relation to "
        "intercuspation shift is 0.2 +/- 0.3 mm (docs/model.md), up to 1 mm")
    add("joint.distraction_limit_mm", 1.0, 3.0,
        "the joint space the capsule and the disc's attachments allow below the eminence, "
        "about 2 mm (disc 1-3 mm thick)")
    add("teeth.contact_stiffness_n_per_m", 1.0e6, 4.0e6, "as the joints")
    add("teeth.contact_damping_n_s_per_m", 150.0, 600.0, "as the joints")
    add("teeth.incisor_profile_slope[1]", _deg_slope(65.0), _deg_slope(50.0),
        f"incisal guidance at the intercuspal position, {INCISAL_GUIDANCE_DEG:g} deg: textbook "
        "50-60 deg, the maxilla mesh's palatal surfaces 50-65 deg")
    add("teeth.canine_profile_slope[1]", _deg_slope(60.0), _deg_slope(40.0),
        f"canine guidance at the intercuspal position, {CANINE_GUIDANCE_DEG:g} deg: frontal "
        "canine path inclinations of 40-60 deg are usual in young adults")
    add("muscle_model.max_shortening_velocity_fibre_lengths_per_s", 4.0, 12.0,
        "no jaw-specific value is published (hill_model_constants.csv); 10 fibre lengths/s "
        "is the usual default, slow fibres shorten at a few")
    add("muscle_model.force_velocity_curvature", 0.15, 0.45,
        "Hill's a/F0, 0.1-0.5 in muscles (textbook)")
    add("muscle_model.eccentric_force_ratio", 1.3, 1.8,
        "lengthening force 1.3-1.8 F0 (textbook)")
    if fibres:
        add("muscle_model.optimal_sarcomere_length_um", *OPTIMAL_SARCOMERE_RANGE_UM,
            "the human optimum from the filament lengths", "Walker & Schrodt 1974 Anat Rec 178:63")
        for group, r in fibre_data(data).items():
            if "fibre_range" in r:
                add(f"muscles.{group}.fibre_length_mm", *r["fibre_range"],
                    "the masseter's regional means: the data give no value per portion",
                    "van Eijden & Raadsheer 1992 Anat Rec (architecture.csv)")
                add(f"muscles.{group}.sarcomere_length_um", *r["sarcomere_range"],
                    "the masseter's regional means: the data give no value per portion",
                    "van Eijden & Raadsheer 1992 Anat Rec (architecture.csv)")
    add("muscles.all.passive_fraction", 0.015, 0.155,
        "the cap of Peck's passive curve: dynjaw 0.015, ArtiSynth's mandibleOpening (CEY) 0.155",
        "hill_model_constants.csv: artisynth_models JawModel.setPeckMaterial (Peck et al. 2000) "
        "and mandibleOpening_muscleSpringProperties.txt")
    add("rest.tone_activation", 0.01, 0.05,
        "resting surface EMG of the elevators is a few per cent of maximal clenching")
    if mobile:
        if sourced_tissue:
            ph = pharynx_stiffness()
            add("hyoid.tissue_stiffness_n_per_m", round(ph["z"]), round(ph["axial"]),
                "dynjaw's pharyngeal springs lumped: their vertical to their axial stiffness",
                f"{DYNJAW}/JawModel.java addPharynxSprings")
        else:
            add("hyoid.tissue_stiffness_n_per_m", 10.0, 400.0,
                "not in the data: from nearly free to dynjaw's pharyngeal springs along their "
                "line (400 N/m)")
        add("hyoid.tissue_damping_n_s_per_m", 1.0, 4.0, "about critical for the 0.01 kg hyoid")
        add("hyoid.tissue_rotational_stiffness_n_m_per_rad", 0.25, 1.0, "half to twice")
        add("hyoid.tissue_rotational_damping_n_m_s_per_rad", 0.0025, 0.01, "half to twice")
        add("hyoid.synergy_gain", 0.5, 2.0,
            "the depressors' excitation relative to the suprahyoids' in opening is not in the "
            "data: half to twice")
    add("ligaments.all.stiffness_n_per_strain", 1000.0, 4000.0,
        "order of Blankevoort & Huiskes 1991 collateral ligaments; exosim's 100 is too soft to "
        "hold the jaw: half to twice")
    add("ligaments.all.damping_n_s_per_m", 25.0, 100.0, "half to twice")
    add("ligaments.stylomandibular.slack_length_mm",
        STYLOMANDIBULAR_SLACK_RANGE[0] * closed_sml_mm,
        STYLOMANDIBULAR_SLACK_RANGE[1] * closed_sml_mm,
        f"{STYLOMANDIBULAR_SLACK_RANGE[0]:g}-{STYLOMANDIBULAR_SLACK_RANGE[1]:g} x its "
        f"closed-jaw length ({closed_sml_mm:.2f} mm): from just taut at the intercuspal "
        "position to so long that the capsule stops protrusion first")
    add("ligaments.condylar_capsule_posterior.slack_length_mm",
        capsule_slack(CAPSULE_TRAVEL_RANGE_MM[0]), capsule_slack(CAPSULE_TRAVEL_RANGE_MM[1]),
        f"taut after {CAPSULE_TRAVEL_RANGE_MM[0]:g}-{CAPSULE_TRAVEL_RANGE_MM[1]:g} mm of "
        "condylar travel: maximal condylar translation in wide opening (textbook norms)")
    return out


def build_default(data: Path, variant: str = "default") -> str:
    """A config of the dynjaw jaw: ``default``, ``koolstra2001`` or ``mobile_hyoid``
    (:data:`VARIANTS`)."""
    mobile, fibres, sourced_tissue, travel, sml = VARIANTS[variant]
    lm = read(data / "dynjaw/landmarks.csv")
    body = next(r for r in read(data / "dynjaw/bodies.csv")
                if r["body"] == "jaw" and r["frame"].startswith("Amira"))
    com = to_project([float(body[f"com_{c}_mm"]) for c in "xyz"])
    Ia = inertia_of(body)
    inertia = midsagittal_symmetric(R_DATA @ Ia @ R_DATA.T)
    cl, cr = landmark(lm, "ltmj_condyle_point"), landmark(lm, "rtmj_condyle_point")
    incisor = landmark(lm, "lower_incisor")
    ml, mr = landmark(lm, "lbite"), landmark(lm, "rbite")
    teeth = dentition(data)
    headline = {"default": "the reference jaw, as realistic as the data allow",
                "koolstra2001": "the 2001 model's jaw (fixed hyoid)",
                "mobile_hyoid": "the 2001 model's jaw with a mobile hyoid"}[variant]
    parts = [
        f"# envelope model config: {headline} (ArtiSynth dynjaw, Peck et al. 2000).\n"
        "# Generated by tools/build_configs.py from shared/data; edit values here freely, each\n"
        "# table names the source of its numbers. Frame: skull, x anterior, y left, z superior,\n"
        "# positions in mm at the closed (intercuspal) position.\n",
        table("meta", {
            "name": variant,
            "description": DESCRIPTIONS[variant],
            "frame": "skull",
            "length_unit": "mm",
            "source": f"{DYNJAW} (BSD-2, see configs/LICENSE-artisynth_models)",
        }),
        table("model", {
            "hyoid": "mobile",
            "source": "issue 6: the hyoid a rigid body moved by its muscles (method.md sec. 6: "
                      "the 2001 authors blame the fixed hyoid for the small opening)",
        } if mobile else {
            "hyoid": "fixed",
            "source": "Koolstra & van Eijden 2001: the hyoid bone is fixed (method.md sec. 2)",
        }),
        table("mandible", {
            "mass_kg": float(body["mass_kg"]),
            "centre_of_mass_mm": com,
            "inertia_kg_mm2": [list(row) for row in inertia],
            **body_damping(data),
            "source": (
                "shared/data/dynjaw/bodies.csv, row 'jaw, Amira/ArtiSynth world' "
                f"({DYNJAW}/JawModel.java), rotated into the skull frame as R I R^T, with the "
                "products I_xy and I_yz set to 0: the dynjaw mandible is mirror-symmetric by "
                "construction, and a body symmetric about y = 0 has none; the source's -1.12 "
                "and 1.35 kg mm2 (under 1 % of the principal moments) are residue of its mesh, "
                "and the contact-aware LP, which weighs contacts by the inverse inertia, turned "
                "them into 0.06-0.3 mm of left-right difference (docs/model.md). "
                + BODY_DAMPING_NOTE
            ),
        }),
        table("joint", joint_table(cl, cr, (
            "shared/data/dynjaw/landmarks.csv ltmj/rtmj_condyle_point (condyle top lowered 4 mm)"
        ))),
        table("teeth", teeth_table(
            incisor, (teeth["left"][0], teeth["right"][0]), (teeth["left"][1], teeth["right"][1]),
            ml, mr, teeth["arch_radius_mm"],
            "shared/data/dynjaw/landmarks.csv lower_incisor (the tracked point), lbite, rbite")),
        table("muscle_model", muscle_model_table(sarcomeres=fibres)),
        table("rest", rest_table()),
        table("controller", controller_table()),
        table("simulation", simulation_table()),
    ]
    muscles = dynjaw_muscles(data, fibres)
    if mobile:
        parts.append(table("hyoid", hyoid_table(data, sourced_tissue)))
        muscles += hyoid_muscles(data)
    parts += [table("muscles", m, array=True) for m in muscles]
    ligaments = (exosim_ligaments(data, cl, sml)
                 + capsule_ligaments({"left": cl, "right": cr}, travel))
    parts += [table("ligaments", g, array=True) for g in ligaments]
    sml_closed = next(g for g in ligaments if g["name"] == "stylomandibular_left")
    closed = float(np.linalg.norm(np.subtract(sml_closed["skull_mm"], sml_closed["mandible_mm"])))
    parts += [table("assumed", a, array=True) for a in assumed_entries(variant, closed, data)]
    return "\n".join(parts)


# --------------------------------------------------------------------------------------------
# cey -> cey.toml
# --------------------------------------------------------------------------------------------


def kabsch(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Rigid map dst ~ R src + t (least squares); returns R, t and the RMS residual in mm."""
    cs, cd = src.mean(0), dst.mean(0)
    H = (src - cs).T @ (dst - cd)
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    t = cd - R @ cs
    rms = float(np.sqrt(np.mean(np.sum((src @ R.T + t - dst) ** 2, axis=1))))
    return R, t, rms


def build_cey(data: Path) -> str:
    """cey.toml: cey's muscles, condyles and TM ligament fibres, rigidly registered onto
    dynjaw's skull frame (its CT frame is pitched about 6 degrees against it), with dynjaw's
    body, teeth and joint profiles, which cey lacks."""
    dyn = {m["name"]: m for m in dynjaw_muscles(data)}
    markers = {r["marker"]: to_project([float(r[k]) for k in ("x_mm", "y_mm", "z_mm")])
               for r in read(data / "cey/markers.csv")}
    rows = [r for r in read(data / "cey/muscles.csv") if r["name"][3:] in CEY_NAMES]
    # the stylohyoid is left out: skull to hyoid, no action on the mandible with a fixed hyoid
    ends = [fixed_end_first(r, "mandible") for r in rows]
    names = [f"{CEY_NAMES[r['name'][3:]]}_{r['side']}" for r in rows]
    R, t, rms = kabsch(np.array([dyn[n]["insertion_mm"] for n in names]),
                       np.array([i for _, i, _ in ends]))

    def registered(p):
        """A cey CT position in dynjaw's skull frame (the inverse of the registration)."""
        return R.T @ (np.asarray(p) - t)

    angle = math.degrees(math.acos(min(1.0, (np.trace(R) - 1.0) / 2.0)))
    reg = (f"cey's CT positions rigidly registered onto dynjaw's skull frame by the least-"
           f"squares fit of dynjaw's 24 mandibular muscle attachments to cey's (rotation "
           f"{angle:.1f} deg, RMS residual {rms:.1f} mm)")
    markers = {k: registered(v) for k, v in markers.items()}
    muscles = []
    for r, name, (o, i, fixed) in zip(rows, names, ends):
        o, i = registered(o), registered(i)
        body = "hyoid" if "hyoid" in fixed else "skull"
        ref = dyn[name]
        rest = float(np.linalg.norm(o - i))
        muscles.append(muscle_entry(
            name, body, "mandible", o, i, float(r["max_force_N"]), rest,
            rest * ref["max_length_mm"] / ref["optimal_length_mm"], ref["tendon_ratio"],
            float(r["passive_fraction"]),
            f"shared/data/cey/muscles.csv row '{r['name']}' ({CEY}), {reg}; pcsa = "
            "max_force_N / 40 N/cm2; optimal length = rest origin-insertion distance; tendon "
            "ratio and max/optimal length ratio from the dynjaw muscle of the same name (cey "
            "has none)"))
    teeth = dentition(data)
    lm = read(data / "dynjaw/landmarks.csv")
    body = next(r for r in read(data / "dynjaw/bodies.csv")
                if r["body"] == "jaw" and r["frame"].startswith("Amira"))
    inertia = midsagittal_symmetric(R_DATA @ inertia_of(body) @ R_DATA.T)
    com = to_project([float(body[f"com_{c}_mm"]) for c in "xyz"])
    rows = read(data / "cey/markers.csv")

    def centroid(prefix):
        return np.mean([markers[r["marker"]] for r in rows if r["marker"].startswith(prefix)], 0)

    condyles = {s: centroid(f"capsular_ligament_disc_{s}_lower") - np.array([0.0, 0.0, 4.0])
                for s in ("left", "right")}
    ligaments = []
    for side, pre in (("left", "Lt"), ("right", "Rt")):
        for k in range(1, 6):
            a = markers[f"{pre}_temporomandibular_ligament_skull_{k}"]
            b = markers[f"{pre}_temporomandibular_ligament_condyle_{k}"]
            ligaments.append({
                "name": f"temporomandibular_fibre_{k}_{side}",
                "skull_mm": a,
                "mandible_mm": b,
                "slack_length_mm": float(np.linalg.norm(a - b)),
                "toe_strain": 0.03,
                "stiffness_n_per_strain": 800.0,
                "damping_n_s_per_m": 20.0,
                "source": (
                    f"attachments: shared/data/cey/markers.csv {pre}_temporomandibular_ligament_"
                    f"skull_{k}/condyle_{k} ({CEY}); slack = rest length (no slack data); "
                    "stiffness: the default config's 2000 N per strain per band shared over five "
                    "fibres (x2 for two bands); toe strain 0.03 as the default's exosim value"
                ),
            })
    parts = [
        "# envelope model config: subject CEY (ArtiSynth mandibleOpening, CT-based, 2016).\n"
        "# Generated by tools/build_configs.py from shared/data. Asymmetric: left and right\n"
        "# attachments are the subject's own. Frame: dynjaw's skull frame (x anterior, y left,\n"
        "# z superior, mm), cey's CT positions rigidly registered onto it.\n",
        table("meta", {
            "name": "cey",
            "description": "Second, asymmetric subject CEY: CT-based muscle attachments and "
                           "max forces, 12 portions per side, fixed hyoid.",
            "frame": "skull",
            "length_unit": "mm",
            "source": f"{CEY} (BSD-2, see configs/LICENSE-artisynth_models)",
        }),
        table("model", {
            "hyoid": "fixed",
            "source": "Koolstra & van Eijden 2001: the hyoid bone is fixed (method.md sec. 2)",
        }),
        table("mandible", {
            "mass_kg": float(body["mass_kg"]),
            "centre_of_mass_mm": com,
            "inertia_kg_mm2": [list(row) for row in inertia],
            **body_damping(data),
            "source": (
                "cey has no mass or inertia: dynjaw's (shared/data/dynjaw/bodies.csv, symmetric "
                f"as in default.toml), in the registered frame. {reg}. " + BODY_DAMPING_NOTE
            ),
        }),
        table("joint", joint_table(condyles["left"], condyles["right"], (
            "centroid of cey's lower disc capsule attachments (capsular_ligament_disc_*_lower, "
            "shared/data/cey/markers.csv) lowered 4 mm, the convention of dynjaw's condyle point. "
            "The articular profile is dynjaw's (cey has none)"
        ))),
        table("teeth", teeth_table(
            landmark(lm, "lower_incisor"), [teeth[s][0] for s in ("left", "right")],
            [teeth[s][1] for s in ("left", "right")], landmark(lm, "lbite"),
            landmark(lm, "rbite"), teeth["arch_radius_mm"],
            "cey has no teeth: dynjaw's (shared/data/dynjaw/landmarks.csv lower_incisor, lbite, "
            "rbite; the canine tips and arch radius of its meshes) in the registered frame")),
        table("muscle_model", muscle_model_table()),
        table("rest", rest_table()),
        table("controller", controller_table()),
        table("simulation", simulation_table()),
    ]
    parts += [table("muscles", m, array=True) for m in muscles]
    ligaments += [g for g in exosim_ligaments(data, landmark(lm, "ltmj_condyle_point"))
                  if g["name"].startswith("stylomandibular")]
    ligaments += capsule_ligaments(condyles)
    parts += [table("ligaments", g, array=True) for g in ligaments]
    return "\n".join(parts)


def main(argv: list[str]) -> None:
    from envelope.config.loader import load_config, stated_value_problems

    data = Path(argv[1] if len(argv) > 1 else "../shared/data")
    out = Path("configs")
    written = []
    for variant in VARIANTS:
        written.append(out / f"{variant}.toml")
        written[-1].write_text(build_default(data, variant))
    written.append(out / "cey.toml")
    written[-1].write_text(build_cey(data))
    lic = (data / "dynjaw/LICENSE-artisynth_models").read_text()
    (out / "LICENSE-artisynth_models").write_text(lic)
    for path in written:  # every path valid, every value inside its stated range
        problems = stated_value_problems(load_config(path))
        if problems:
            raise SystemExit("\n".join(problems))
    print("wrote", *written)


if __name__ == "__main__":
    main(sys.argv)
