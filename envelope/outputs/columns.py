"""What every column the tool writes means: one description per column name (by pattern), the
text of each CSV's ``<name>.columns.json`` sidecar. Units are in the names; positions are mm
displacements from the intercuspal position in the skull frame (x anterior, y left, z superior)."""

from __future__ import annotations

import re

from ..analysis.bite import FORCE_MEASURES
from ..analysis.clinical import MEASURE_DESCRIPTIONS
from ..analysis.condylar import CONDYLAR_DESCRIPTIONS, PATH_ANGLE_DESCRIPTIONS
from ..analysis.determinants import LIMIT_DESCRIPTIONS, METRIC_DESCRIPTIONS


_AXES = {"x": "x (anterior)", "y": "y (left)", "z": "z (superior)"}


_POINTS = {"incisor": "lower incisor point", "condyle_left": "left condyle centre",
           "condyle_right": "right condyle centre", "hyoid": "hyoid centre of mass"}


_POINT = "|".join(_POINTS)


#: (regular expression, description) of every column the tool writes; groups fill the text.
COLUMNS: tuple[tuple[str, str], ...] = (
    (r"time_s", "time since the start of the movement, s"),
    (rf"({_POINT})_([xyz])_mm", "displacement of the {0} from the intercuspal position along {1}, mm"),
    (r"goal_([xyz])_mm", "goal: displacement of the lower incisor from the intercuspal position along {0}, mm"),
    (r"direction_([xyz])", "unit direction of the goal, component along {0}"),
    (r"direction_id", "index of the goal direction in the run's direction set"),
    (r"azimuth_deg", "mandible azimuth: rotation about the vertical (z) axis from the "
                     "intercuspal position, positive turns the chin to the left, deg"),
    (r"elevation_deg", "mandible opening rotation (named elevation): rotation about the "
                       "left-right (y) axis from the intercuspal position, positive opens the "
                       "mouth (chin down and back), deg"),
    (r"roll_deg", "mandible roll: rotation about the anterior (x) axis from the intercuspal "
                  "position, positive raises the left side, deg"),
    (r"hyoid_(azimuth|elevation|roll)_deg", "hyoid {0} at the end (the mandible's angles, of "
                                            "the hyoid: 0 when it is fixed), deg"),
    (r"holding_muscle_force_n", "sum of all muscle forces (active + passive) of the least "
                                "effort that holds the end posture statically: the smallest "
                                "sum of squared activations (docs/force.md); empty if the "
                                "movement did not settle, N"),
    (r"holding_activation_(\w+)", "activation of {0} in the least effort that holds the end "
                                   "posture statically (docs/force.md), 0-1"),
    (r"incisor_speed_mm_per_s", "speed of the lower incisor point, mm/s"),
    (r"activation_(\w+)", "activation of {0}, 0-1"),
    (r"excitation_(\w+)", "neural excitation of {0} chosen by the controller, 0-1"),
    (r"force_(\w+)_n", "total (active + passive) force of {0}, N"),
    (r"active_force_(\w+)_n", "active (contractile) force of {0}, N"),
    (r"passive_force_(\w+)_n", "passive (parallel elastic) force of {0}, N"),
    (r"joint_force_(condyle_\w+)_distraction_n", "force holding the {0} within its distraction "
                                                 "limit below the articular profile (capsule, "
                                                 "disc), N"),
    (r"joint_force_(\w+)_n", "normal force on the {0} from its articular surface, N"),
    (r"tooth_force_(\w+)_n", "normal force on the {0} bite point from the upper teeth, N"),
    (r"joint_wall_force_(\w+)_n", "force on the {0} wall of the glenoid fossa, N"),
    (r"ligament_force_(\w+)_n", "tension of ligament {0}, N"),
    (r"max_penetration_mm", "deepest overlap of any contact, mm"),
    (r"tooth_gap_mm", "smallest gap between a lower tooth point (incisor, canines, molars) and the "
                      "upper tooth surface it meets, mm: 0 or below in contact"),
    (r"path_overshoot_mm", "how much farther from the intercuspal position the incisor went along its path than "
                           "where it stopped, mm (0: it never passed its stopping point)"),
    (r"movement", "border movement (goal direction named clinically)"),
    (r"excursion_mm", "clinical excursion: opening = distance from the intercuspal position, protrusion/retrusion"
                      " = x (retrusion and retruded_contact positive backward), "
                      "laterotrusion = |y|, mm"),
    (r"status", "how the movement ended: reached, stopped (still on the border), "
                "not_settled (time over while moving), diverged, lp_failed"),
    (r"message", "what ended the movement, in words"),
    (r"end_time_s", "time at which the movement ended, s"),
    (r"distance_to_goal_mm", "distance of the lower incisor from the goal at the end, mm"),
    (r"time_to_stop_s", "time after which the incisor stayed within 1 mm of its end point, s"),
    (r"end_spread_mm", "largest distance of the incisor from its end point over the last still "
                       "window (0.1 s): 0 when it came to rest, else how far it still hunted "
                       "along the border, mm"),
    (r"total_muscle_force_n", "sum of all muscle forces at the end, N"),
    (r"total_passive_force_n", "sum of all passive muscle forces at the end, N"),
    (r"muscles_at_upper_bound", "muscles the controller drove to their 0.1 s upper activation"
                                " bound at the end (;-separated)"),
    (r"source", "what the metrics row measures: envelope_alpha / envelope_convex (the hull of "
                "the settled stopping points), envelope_path (the dynamic envelope of every "
                "path sample) or border_movements (the border movements alone)"),
    (r"volume_cm3", "volume enclosed by the envelope, cm3"),
    (r"area_cm2", "surface area of the envelope, cm2"),
    (r"max_opening_mm", "hull extreme: lowest incisor position below the intercuspal position (the vertical "
                        "displacement; see interincisal_opening_mm), mm"),
    (r"max_opening_distance_mm", "hull extreme: largest distance of the incisor from the intercuspal position, mm"),
    (r"protrusion_mm", "hull extreme: most anterior incisor position at any opening (see "
                       "protrusion_contact_mm), mm in front of the intercuspal position"),
    (r"retrusion_mm", "hull extreme: most posterior incisor position at any opening (the "
                      "hinge border; see retruded_contact_mm), mm behind the intercuspal position"),
    (r"laterotrusion_left_mm", "hull extreme: farthest incisor position to the left at any "
                               "opening (see laterotrusion_contact_left_mm), mm"),
    (r"laterotrusion_right_mm", "hull extreme: farthest incisor position to the right at any "
                                "opening (see laterotrusion_contact_right_mm), mm"),
    (r"mandible_translation_([xyz])_mm", "translation of the mandible's pose along {0}: a point "
                                         "p of the closed mandible (the config's points and the "
                                         "shipped mesh, skull frame) is at R p + t, R of the "
                                         "azimuth, elevation and roll, mm"),
    (r"hyoid_translation_([xyz])_mm", "the hyoid centre of mass's displacement from its place "
                                      "in the config's closed position (the shipped mesh's) "
                                      "along {0}; 0 for a fixed hyoid, mm"),
    (r"muscle", "muscle (full name, side last)"),
    (r"(origin|insertion)_body", "the body the muscle's {0} is on (skull, mandible or hyoid)"),
    (r"(origin|insertion)_([xyz])_mm", "the muscle's {0} in the closed position along {1} "
                                       "(skull frame, absolute, not a displacement), mm"),
    (r"landmark", "Posselt's landmark (docs/posselt.md)"),
    (r"found_by", "how the landmark was found, and from what (a stopping point, the path of a "
                  "border movement, the config or the model)"),
    (r"round", "refinement round: 0 is the first sphere of directions"),
    (r"directions", "goal directions run so far"),
    (r"hull_points", "stopping points in the hull (settled, unless --include-unsettled)"),
    (r"change_mm", "largest change from the round before: of every extent and clinical measure, "
                   "and of the volume as the mean shift of the surface (volume change / area), "
                   "mm; inf for the first round"),
    *((re.escape(k), v) for k, v in {**LIMIT_DESCRIPTIONS, **METRIC_DESCRIPTIONS,
                                     **MEASURE_DESCRIPTIONS, **FORCE_MEASURES,
                                     **CONDYLAR_DESCRIPTIONS,
                                     **PATH_ANGLE_DESCRIPTIONS}.items()),
    (r"(\w+)_p(05|95)", "{1}th percentile of {0} over the jaws drawn within the config's stated "
                        "ranges (envelope run --uncertainty N; the samples run the same goals "
                        "without refinement), in its unit"),
)


_COMPILED = tuple((re.compile(pat), text) for pat, text in COLUMNS)


def describe(column: str) -> str | None:
    """The description of a column the tool writes, or None for an unknown name."""
    for pat, text in _COMPILED:
        m = pat.fullmatch(column)
        if m:
            groups = [_POINTS.get(g, _AXES.get(g, g)) for g in m.groups()]
            return text.format(*groups)
    return None
