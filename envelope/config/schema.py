"""What a config may hold: its tables and keys with their kinds, the enums of its choices, the
names it accepts and the range of every number (:data:`BOUNDS`, each with its reason)."""

from __future__ import annotations

import re
from enum import Enum
from typing import Any


class ConfigError(ValueError):
    """A config that cannot be used; the message names file, key and expectation."""


class HyoidMode(str, Enum):
    """The hyoid bone: a fixed point (the 2001 model) or a rigid body of its own."""

    FIXED = "fixed"
    MOBILE = "mobile"


class Objective(str, Enum):
    """What the controller maximises (docs/controller.md)."""

    PAPER = "paper"  # Koolstra & van Eijden 2001: weighted resultant force and moments
    INCISOR_ACCELERATION = "incisor_acceleration"  # unit-free: incisor acceleration to goal


class LPForm(str, Enum):
    """Constraints of the control LP beyond the activation bounds."""

    BOUNDS_ONLY = "bounds_only"  # the 2001 paper: separable, bang-bang, closed-form optimum
    CONTACT_AWARE = "contact_aware"  # no push into loaded contacts and taut ligaments
    ROLL_LIMITED = "roll_limited"  # |roll moment| bounded


# ------------------------------------------------------------------------------------------
# Schema: key -> kind. Kinds: "pos" (> 0), "nonneg", "float", "fraction" ([0, 1]), "bool", "vec2"
# (a horizontal direction, normalised on load), "vec3", "mat3", "floats" (list), "str", "strs",
# or an Enum class.
# ------------------------------------------------------------------------------------------

SCHEMA: dict[str, dict[str, Any]] = {
    "meta": {"name": "str", "label": "str", "description": "str", "frame": "str",
             "length_unit": "str", "source": "str"},
    "model": {"hyoid": HyoidMode, "source": "str"},
    "mandible": {"mass_kg": "pos", "centre_of_mass_mm": "vec3", "inertia_kg_mm2": "mat3",
                 "translational_damping_n_s_per_m": "nonneg",
                 "rotational_damping_n_m_s_per_rad": "nonneg", "source": "str"},
    "joint": {"condyle_left_mm": "vec3", "condyle_right_mm": "vec3",
              "profile_anterior_mm": "floats", "profile_height_mm": "floats",
              "profile_slope": "floats", "contact_stiffness_n_per_m": "pos",
              "contact_damping_n_s_per_m": "nonneg", "medial_clearance_mm": "nonneg",
              "lateral_clearance_mm": "nonneg", "medial_wall_angle_deg": "nonneg",
              "posterior_clearance_mm": "nonneg",
              "distraction_limit_mm": "pos", "source": "str"},
    "teeth": {"contact_stiffness_n_per_m": "pos", "contact_damping_n_s_per_m": "nonneg",
              "incisor_mm": "vec3", "incisor_profile_anterior_mm": "floats",
              "incisor_profile_height_mm": "floats", "incisor_profile_slope": "floats",
              "incisor_arch_radius_mm": "pos",
              "canine_left_mm": "vec3", "canine_right_mm": "vec3",
              "canine_direction_left": "vec2", "canine_direction_right": "vec2",
              "canine_profile_anterior_mm": "floats", "canine_profile_height_mm": "floats",
              "canine_profile_slope": "floats",
              "molar_left_mm": "vec3", "molar_right_mm": "vec3",
              "molar_profile_anterior_mm": "floats", "molar_profile_height_mm": "floats",
              "molar_profile_slope": "floats", "source": "str"},
    "muscle_model": {"specific_tension_n_per_cm2": "pos", "active_force_length_half_width": "pos",
                     "max_shortening_velocity_fibre_lengths_per_s": "pos",
                     "force_velocity_curvature": "pos", "eccentric_force_ratio": "pos",
                     "activation_time_constant_s": "pos", "deactivation_time_constant_s": "pos",
                     "optimal_sarcomere_length_um": "pos", "source": "str"},
    "rest": {"tone_activation": "fraction", "tone_muscles": "strs", "source": "str"},
    "controller": {"objective": Objective, "weight_x": "nonneg", "weight_y": "nonneg",
                   "weight_z": "nonneg", "weight_azimuth": "nonneg", "weight_elevation": "nonneg",
                   "moment_length_scale_mm": "pos", "lp": LPForm, "horizon_s": "pos",
                   "control_interval_s": "pos", "velocity_feedback_s": "nonneg",
                   "roll_moment_limit_n_m": "pos", "keep_tone": "bool",
                   "effort_weight": "nonneg", "source": "str"},
    "simulation": {"time_step_s": "pos", "duration_s": "pos", "gravity_m_per_s2": "nonneg",
                   "settle_time_s": "nonneg", "reach_tolerance_mm": "pos",
                   "still_speed_mm_per_s": "pos", "still_window_s": "pos",
                   "still_distance_mm": "pos", "settle_spread_mm": "pos", "extension_s": "nonneg",
                   "divergence_displacement_mm": "pos",
                   "divergence_penetration_mm": "pos", "slow_time_step_s": "pos",
                   "slow_speed_mm_per_s": "pos", "envelope_time_step_s": "pos",
                   "source": "str"},
}
HYOID_SCHEMA: dict[str, Any] = {
    "mass_kg": "pos", "centre_of_mass_mm": "vec3", "inertia_kg_mm2": "mat3",
    "tissue_stiffness_n_per_m": "nonneg", "tissue_damping_n_s_per_m": "nonneg",
    "tissue_rotational_stiffness_n_m_per_rad": "nonneg",
    "tissue_rotational_damping_n_m_s_per_rad": "nonneg",
    "synergy_leaders": "strs", "synergy_followers": "strs", "synergy_gain": "nonneg",
    "source": "str",
}
MUSCLE_SCHEMA: dict[str, Any] = {
    "name": "str", "origin_body": "str", "insertion_body": "str", "origin_mm": "vec3",
    "insertion_mm": "vec3",
    "pcsa_cm2": "pos", "optimal_length_mm": "pos", "max_length_mm": "pos",
    "tendon_ratio": "fraction", "fibre_length_mm": "pos", "sarcomere_length_um": "pos",
    "passive_fraction": "fraction", "source": "str",
}
#: a muscle's architecture: its optimal length and tendon share as numbers, or its fibre and
#: sarcomere lengths at the closed jaw (the optimal length and tendon share derived from them
#: and ``muscle_model.optimal_sarcomere_length_um``: :func:`envelope.config.loader.architecture`)
MUSCLE_LENGTHS = ("optimal_length_mm", "tendon_ratio")
MUSCLE_ARCHITECTURE = ("fibre_length_mm", "sarcomere_length_um")
#: a stated range of a config value that is not in the data (``[[assumed]]``): the config path
#: it ranges (as ``--set`` takes it), the range in the key's unit, why, and where the value and
#: range come from ("assumed" for a modelling assumption)
ASSUMED_SCHEMA: dict[str, Any] = {"path": "str", "low": "float", "high": "float",
                                  "reason": "str", "source": "str"}
#: the source of a stated range that no publication backs
ASSUMED = "assumed"
LIGAMENT_SCHEMA: dict[str, Any] = {
    "name": "str", "skull_mm": "vec3", "mandible_mm": "vec3", "slack_length_mm": "pos",
    "toe_strain": "pos", "stiffness_n_per_strain": "nonneg", "damping_n_s_per_m": "nonneg",
    "source": "str",
}
OPTIONAL = {"meta": {"label", "description", "frame", "length_unit"},
            "muscle_model": {"optimal_sarcomere_length_um"},
            "muscles": {*MUSCLE_LENGTHS, *MUSCLE_ARCHITECTURE},
            "simulation": {"slow_time_step_s", "slow_speed_mm_per_s", "envelope_time_step_s"}}
ORIGIN_BODIES = ("skull", "hyoid", "thyroid", "sternum")  # all fixed but a mobile hyoid
INSERTION_BODIES = ("mandible", "hyoid")
DEPRESSOR_ORIGINS = ("thyroid", "sternum")
SIDES = ("left", "right")
#: a muscle name: snake_case, a group and its side (``inferior_lateral_pterygoid_left``)
MUSCLE_NAME = re.compile(r"[a-z][a-z0-9]*(?:_[a-z0-9]+)*_(?:left|right)")
#: a ligament name: snake_case (it names CSV columns and sweep paths)
LIGAMENT_NAME = re.compile(r"[a-z][a-z0-9]*(?:_[a-z0-9]+)*")
#: muscle groups as config paths (``muscles.lateral_pterygoid.pcsa_cm2``: both heads, both
#: sides; ``muscles.lateral_pterygoid_left.pcsa_cm2``: both heads of the left side), the
#: activation figure's panels and the README's table, defined once: group -> the muscles in
#: it, each by its name without a side. The anatomy of every textbook (e.g. Okeson, Management
#: of Temporomandibular Disorders and Occlusion, ch. 1): the elevators (closers) are the
#: temporalis, masseter and medial pterygoid; the jaw is opened by the inferior head of the
#: lateral pterygoid and the suprahyoids in front of the hyoid (anterior digastric, geniohyoid,
#: mylohyoid); the suprahyoids are the muscles from the hyoid up (digastric, stylohyoid,
#: mylohyoid, geniohyoid), the infrahyoids those below it. A config holds the members it has.
MUSCLE_GROUPS: dict[str, tuple[str, ...]] = {
    "temporalis": ("anterior_temporalis", "middle_temporalis", "posterior_temporalis"),
    "masseter": ("superficial_masseter", "deep_masseter"),
    "lateral_pterygoid": ("inferior_lateral_pterygoid", "superior_lateral_pterygoid"),
    "digastric": ("anterior_digastric", "posterior_digastric"),
    "mylohyoid": ("anterior_mylohyoid", "posterior_mylohyoid"),
    "closers": ("anterior_temporalis", "middle_temporalis", "posterior_temporalis",
                "superficial_masseter", "deep_masseter", "medial_pterygoid"),
    "openers": ("inferior_lateral_pterygoid", "anterior_digastric", "geniohyoid",
                "anterior_mylohyoid", "posterior_mylohyoid"),
    "suprahyoids": ("anterior_digastric", "posterior_digastric", "stylohyoid",
                    "anterior_mylohyoid", "posterior_mylohyoid", "geniohyoid"),
    "infrahyoids": ("thyrohyoid", "sternohyoid", "omohyoid"),
}
#: names a config path gives a meaning of its own (``muscles.all.pcsa_cm2``, the muscle
#: groups): no muscle (without its side) and no ligament may be called so
RESERVED_NAMES = ("all", *MUSCLE_GROUPS)
#: the one value each of these meta keys may take: everything in a config is in mm in the
#: skull frame (x anterior, y left, z superior); another value would be read as that anyway
META_VALUES = {"frame": "skull", "length_unit": "mm"}
#: longest meta.name [bytes of UTF-8]: it names the results folder, and file systems take
#: names of at most 255 bytes (a sweep's derived configs add their changes to the name)
MAX_NAME_BYTES = 200
#: longest meta.label [characters]: the printable name of figure titles, legends and tables
#: (a sweep's labels add their changes in words); 300 is four lines of a figure's legend
MAX_LABEL_CHARS = 300
#: farthest point of the mandible (teeth, condyles, muscle and ligament attachments) from its
#: centre of mass [mm]: ~80 mm in the adult jaws of the data (dynjaw 79, cey 86); 150 mm is
#: beyond any jaw, and a point farther off is a unit or frame mistake (an incisor 900 mm away)
MANDIBLE_REACH_MM = 150.0


# ------------------------------------------------------------------------------------------
# Bounds: the range every number of a config must lie in, per "table.key" ("muscles.key",
# "ligaments.key" and "hyoid.key" for those tables). The kind still gives the sign ("pos":
# > 0); vec3, floats and mat3 bound each element. Values outside cannot be a jaw, and each
# bound keeps the model's arithmetic finite (1e300 overflowed or divided by zero in the
# kernels). A new numeric key needs its bound here (tests/test_hardening.py checks).
# ------------------------------------------------------------------------------------------

POSITION_MM = 1000.0  # |coordinate|: a skull is 0.25 m; CT frames put it up to ~0.3 m off
PROFILE_MM = 100.0  # guidance profiles span 10-30 mm around rest; 100 mm is past any joint
SLOPE = 100.0  # |dh/du| of a profile: 89.4 deg, a wall (eminences are 0.2-1.7)
MASS_KG = (1e-4, 10.0)  # the hyoid is ~10 g, the mandible 0.2 kg; 0.1 g to 10 kg
INERTIA_KG_MM2 = 1e5  # 10 kg at 100 mm; the mandible is ~100-200 kg mm2
MIN_INERTIA_KG_MM2 = 1e-3  # smallest principal moment (0.1 g at 3 mm): rotations stay finite
STIFFNESS_N_PER_M = 1e9  # contacts 2e6 N/m (cartilage); 500 times that
DAMPING_N_S_PER_M = 1e6  # critical damping of 1e9 N/m on 10 kg is 2e5 N s/m
TIME_CONSTANT_S = 1.0  # muscle time constants are 10-80 ms; 1 s is slower than any muscle
MAX_DURATION_S = 10.0  # a border movement takes 0.3-0.5 s; 20 times the 0.5 s default
MAX_STEPS = 10_000_000  # integration steps per movement: at ~6 us a step, a minute
MAX_SAMPLES = 100_000  # control instants per movement: the record of 40 muscles stays < 0.3 GB

BOUNDS: dict[str, tuple[float, float]] = {
    "mandible.mass_kg": MASS_KG,
    "mandible.centre_of_mass_mm": (-POSITION_MM, POSITION_MM),
    "mandible.inertia_kg_mm2": (-INERTIA_KG_MM2, INERTIA_KG_MM2),
    # soft tissue: dynjaw 0.4 N s/m and 1e-3 N m s/rad; the bounds are the contact damping's
    # and that damping at a 30 mm lever
    "mandible.translational_damping_n_s_per_m": (0.0, DAMPING_N_S_PER_M),
    "mandible.rotational_damping_n_m_s_per_rad": (0.0, 1e3),
    "joint.condyle_left_mm": (-POSITION_MM, POSITION_MM),
    "joint.condyle_right_mm": (-POSITION_MM, POSITION_MM),
    "joint.profile_anterior_mm": (-PROFILE_MM, PROFILE_MM),
    "joint.profile_height_mm": (-PROFILE_MM, PROFILE_MM),
    "joint.profile_slope": (-SLOPE, SLOPE),
    "joint.contact_stiffness_n_per_m": (0.0, STIFFNESS_N_PER_M),
    "joint.contact_damping_n_s_per_m": (0.0, DAMPING_N_S_PER_M),
    "joint.medial_clearance_mm": (0.0, 20.0),  # the condyle is ~20 mm wide mediolaterally
    "joint.lateral_clearance_mm": (0.0, 20.0),  # as medial
    "joint.posterior_clearance_mm": (0.0, 20.0),  # retrusion is < 2 mm; 20 mm: no wall at all
    # the Bennett angle is 0-20 deg; at 90 the medial wall would face forward
    "joint.medial_wall_angle_deg": (0.0, 60.0),
    "joint.distraction_limit_mm": (0.0, 20.0),  # joint space 2 mm; 20 mm is the condylar neck
    "teeth.contact_stiffness_n_per_m": (0.0, STIFFNESS_N_PER_M),
    "teeth.contact_damping_n_s_per_m": (0.0, DAMPING_N_S_PER_M),
    "teeth.incisor_mm": (-POSITION_MM, POSITION_MM),
    "teeth.incisor_profile_anterior_mm": (-PROFILE_MM, PROFILE_MM),
    "teeth.incisor_profile_height_mm": (-PROFILE_MM, PROFILE_MM),
    "teeth.incisor_profile_slope": (-SLOPE, SLOPE),
    # the upper incisal arch has a radius of 30-40 mm; 1 mm would be a cusp, 10 m is straight
    "teeth.incisor_arch_radius_mm": (1.0, 10_000.0),
    "teeth.canine_left_mm": (-POSITION_MM, POSITION_MM),
    "teeth.canine_right_mm": (-POSITION_MM, POSITION_MM),
    "teeth.canine_direction_left": (-1e6, 1e6),  # a direction: only its angle counts
    "teeth.canine_direction_right": (-1e6, 1e6),
    "teeth.canine_profile_anterior_mm": (-PROFILE_MM, PROFILE_MM),
    "teeth.canine_profile_height_mm": (-PROFILE_MM, PROFILE_MM),
    "teeth.canine_profile_slope": (-SLOPE, SLOPE),
    "teeth.molar_left_mm": (-POSITION_MM, POSITION_MM),
    "teeth.molar_right_mm": (-POSITION_MM, POSITION_MM),
    "teeth.molar_profile_anterior_mm": (-PROFILE_MM, PROFILE_MM),
    "teeth.molar_profile_height_mm": (-PROFILE_MM, PROFILE_MM),
    "teeth.molar_profile_slope": (-SLOPE, SLOPE),
    "muscle_model.specific_tension_n_per_cm2": (0.0, 200.0),  # published 20-100 N/cm2
    # zero force at 1 -/+ w optimal lengths: w > 1 puts it below zero length; w < 0.05 makes
    # the force flicker between steps (sarcomeres: w ~ 0.5)
    "muscle_model.active_force_length_half_width": (0.05, 1.0),
    # fibres shorten at 2-20 lengths/s; below 0.1 the velocity normalisation overflows
    "muscle_model.max_shortening_velocity_fibre_lengths_per_s": (0.1, 100.0),
    # Hill's a/F0 is 0.1-0.5; the limits keep 1/curvature finite
    "muscle_model.force_velocity_curvature": (0.01, 10.0),
    # lengthening force is 1.3-1.8 F0; below 1 the hyperbola has a pole at a lengthening speed
    "muscle_model.eccentric_force_ratio": (1.0, 3.0),
    "muscle_model.activation_time_constant_s": (0.0, TIME_CONSTANT_S),
    "muscle_model.deactivation_time_constant_s": (0.0, TIME_CONSTANT_S),
    # sarcomeres develop force between about 1.3 and 4.2 um (human filament lengths); the
    # optimum is 2.6-2.8 um
    "muscle_model.optimal_sarcomere_length_um": (1.5, 4.0),
    "rest.tone_activation": (0.0, 1.0),  # a fraction
    # relative weights: 1e6 : 1 already ignores a term; keeps the LP's numbers finite
    "controller.weight_x": (0.0, 1e6),
    "controller.weight_y": (0.0, 1e6),
    "controller.weight_z": (0.0, 1e6),
    "controller.weight_azimuth": (0.0, 1e6),
    "controller.weight_elevation": (0.0, 1e6),
    # a lever arm between the shortest muscle moment arm (~10 mm) and the position bound
    "controller.moment_length_scale_mm": (1.0, POSITION_MM),
    # 0.1 s in the 2001 model; at least 1 ms so that 1 - exp(-horizon / time constant) stays
    # >= 1e-3 (it divides the excitation), at most a 1 s movement
    "controller.horizon_s": (1e-3, 1.0),
    "controller.control_interval_s": (0.0, 0.1),  # coarser than the horizon cannot steer
    "controller.velocity_feedback_s": (0.0, 1.0),  # longer than a movement means nothing
    "controller.roll_moment_limit_n_m": (0.0, 100.0),  # all muscles: ~1000 N at 50 mm = 50 N m
    # a tie-break: at a tenth of the goal term the effort starts to choose the pattern
    "controller.effort_weight": (0.0, 0.1),
    "simulation.time_step_s": (0.0, 0.01),  # coarser than the 10 ms activation: not integrated
    "simulation.duration_s": (0.0, MAX_DURATION_S),
    "simulation.gravity_m_per_s2": (0.0, 100.0),  # 10 g
    "simulation.settle_time_s": (0.0, MAX_DURATION_S),  # the rest position settles in 0.2 s
    # reached: within this of the goal; the borders are read to 0.1 mm and the feasible goal
    # lies 17 mm from rest: at 2 mm (ten times the 0.3 mm default) "reached" still means near
    # it, at 100 mm every border movement would be "reached"
    "simulation.reach_tolerance_mm": (0.0, 2.0),
    # still: slower than this; peak incisor speeds are 200-500 mm/s, so 50 mm/s is a tenth of
    # moving (the default 2 mm/s)
    "simulation.still_speed_mm_per_s": (0.0, 50.0),
    "simulation.slow_time_step_s": (0.0, 0.01),  # as the step
    "simulation.slow_speed_mm_per_s": (0.0, 1000.0),  # a fast opening: about 1 m/s
    "simulation.envelope_time_step_s": (0.0, 0.01),  # as the step
    # the settle rule compares the mean positions of two windows: at least 10 ms (10 control
    # instants at 1 ms; 1e-300 s would call every movement settled at once), at most the 0.5 s
    # of a movement (the default 0.1 s)
    "simulation.still_window_s": (0.01, 0.5),
    # settled: the window means within this; the default 0.1 mm, 2 mm is the reach bound
    "simulation.still_distance_mm": (0.0, 2.0),
    # hunting about a settled point by less than this; default 0.5 mm, at 5 mm (a tenth of the
    # envelope) a jaw still sliding along its border would count as settled
    "simulation.settle_spread_mm": (0.0, 5.0),
    "simulation.extension_s": (0.0, MAX_DURATION_S),  # as the duration
    # diverged beyond this: more than the widest human opening (60 mm), else a real border
    # movement would count as diverged; the default 150 mm
    "simulation.divergence_displacement_mm": (60.0, POSITION_MM),
    # diverged when a contact is this deep: the stiff contacts sink ~0.2 mm under load, so a
    # guard below 0.5 mm would end ordinary movements; the default 5 mm
    "simulation.divergence_penetration_mm": (0.5, PROFILE_MM),
    "hyoid.mass_kg": MASS_KG,
    "hyoid.centre_of_mass_mm": (-POSITION_MM, POSITION_MM),
    "hyoid.inertia_kg_mm2": (-INERTIA_KG_MM2, INERTIA_KG_MM2),
    "hyoid.tissue_stiffness_n_per_m": (0.0, STIFFNESS_N_PER_M),
    "hyoid.tissue_damping_n_s_per_m": (0.0, DAMPING_N_S_PER_M),
    # the linear bounds acting at a 30 mm lever: 1e9 N/m * (0.03 m)^2, 1e6 N s/m * (0.03 m)^2
    "hyoid.tissue_rotational_stiffness_n_m_per_rad": (0.0, 1e6),
    "hyoid.tissue_rotational_damping_n_m_s_per_rad": (0.0, 1e3),
    # followers get gain x the leaders' excitation, capped at 1: at 10 they are fully on at 10 %
    "hyoid.synergy_gain": (0.0, 10.0),
    "muscles.origin_mm": (-POSITION_MM, POSITION_MM),
    "muscles.insertion_mm": (-POSITION_MM, POSITION_MM),
    "muscles.pcsa_cm2": (0.0, 100.0),  # the masseter has ~5 cm2, the quadriceps ~100 cm2
    "muscles.optimal_length_mm": (1.0, POSITION_MM),  # as the 1 mm shortest muscle
    "muscles.max_length_mm": (1.0, POSITION_MM),
    "muscles.tendon_ratio": (0.0, 0.95),  # jaw tendons are <= 0.65; fibres stay >= 5 % long
    "muscles.fibre_length_mm": (1.0, POSITION_MM),  # as the optimal length
    # at the closed jaw: the range over which sarcomeres develop force, 1.3-4.2 um, and beyond
    "muscles.sarcomere_length_um": (1.0, 5.0),
    "muscles.passive_fraction": (0.0, 1.0),  # a fraction
    "ligaments.skull_mm": (-POSITION_MM, POSITION_MM),
    "ligaments.mandible_mm": (-POSITION_MM, POSITION_MM),
    "ligaments.slack_length_mm": (1.0, POSITION_MM),  # shorter than 1 mm is a contact
    # the toe region ends at 2-6 % strain; below 0.01 % the quadratic toe is a kink
    "ligaments.toe_strain": (1e-4, 1.0),
    # 1e3-1e4 N per strain; 1e7 at a 10 mm slack length is the 1e9 N/m stiffness bound
    "ligaments.stiffness_n_per_strain": (0.0, 1e7),
    "ligaments.damping_n_s_per_m": (0.0, DAMPING_N_S_PER_M),
}

