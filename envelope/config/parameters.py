"""The parameter sets a config becomes: frozen dataclasses in SI (m, kg, s, N, rad), positions in
the skull frame (x anterior, y left, z superior) at the closed position."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

from .schema import ASSUMED, HyoidMode, LPForm, Objective


@dataclass(frozen=True)
class Profile:
    """Sagittal Hermite profile of a constrained point's path, relative to its rest position."""

    anterior_m: tuple[float, ...]
    height_m: tuple[float, ...]
    slope: tuple[float, ...]


@dataclass(frozen=True)
class Muscle:
    """A muscle portion from its origin (fixed, or the hyoid) to its insertion (the mandible,
    or the hyoid for the hyoid's own muscles)."""

    name: str
    origin_body: str
    insertion_body: str
    origin_m: tuple[float, float, float]
    insertion_m: tuple[float, float, float]
    max_force_n: float
    optimal_length_m: float
    max_length_m: float
    tendon_ratio: float
    passive_fraction: float

    @property
    def side(self) -> str:
        return self.name.rsplit("_", 1)[1]

    @property
    def group(self) -> str:
        return self.name.rsplit("_", 1)[0]


@dataclass(frozen=True)
class Hyoid:
    """The hyoid bone as a rigid body (used when ``model.hyoid = "mobile"``): mass, inertia,
    the passive tissue that holds it at rest (a spring-damper to its rest pose whose preload
    carries its weight), and the synergy that recruits its muscles (docs/model.md)."""

    mass_kg: float
    centre_of_mass_m: tuple[float, float, float]
    inertia_kg_m2: tuple[tuple[float, float, float], ...]
    tissue: tuple[float, float, float, float]  # N/m, N s/m, N m/rad, N m s/rad
    synergy_leaders: tuple[str, ...]
    synergy_followers: tuple[str, ...]
    synergy_gain: float


@dataclass(frozen=True)
class Ligament:
    name: str
    skull_m: tuple[float, float, float]
    mandible_m: tuple[float, float, float]
    slack_length_m: float
    toe_strain: float
    stiffness_n_per_strain: float
    damping_n_s_per_m: float


@dataclass(frozen=True)
class MuscleModel:
    """The Hill-type curves and the activation dynamics shared by every muscle
    (``[muscle_model]``; :mod:`envelope.model.muscle`)."""

    active_force_length_half_width: float  # fL is zero beyond 1 -/+ this [optimal lengths]
    max_shortening_velocity_fibre_lengths_per_s: float
    force_velocity_curvature: float  # Hill's a / F0
    eccentric_force_ratio: float  # lengthening plateau / F0
    activation_time_constant_s: float
    deactivation_time_constant_s: float


@dataclass(frozen=True)
class Controller:
    objective: Objective
    weights: tuple[float, float, float, float, float]  # x, y, z, azimuth, elevation
    moment_length_scale_m: float
    lp: LPForm
    horizon_s: float
    control_interval_s: float
    velocity_feedback_s: float
    roll_moment_limit_n_m: float  # used by LPForm.ROLL_LIMITED
    keep_tone: bool  # the [rest] tone stays on whatever the decision (an activation floor)
    effort_weight: float  # contact_aware LP: force cost per unit of the incisor error


@dataclass(frozen=True)
class Simulation:
    time_step_s: float
    duration_s: float
    gravity_m_per_s2: float
    settle_time_s: float
    reach_tolerance_m: float
    still_speed_m_per_s: float
    still_window_s: float
    still_distance_m: float
    settle_spread_m: float  # a settled incisor hunts no farther than this about its mean
    extension_s: float  # extra time for a movement still moving at duration_s
    divergence_displacement_m: float  # incisor this far from rest: the movement diverged
    divergence_penetration_m: float  # a contact this deep: the movement diverged
    #: the step while the incisor (and a mobile hyoid) moves slower than ``slow_speed_m_per_s``
    #: (resting or hunting on a border: quasi-static); ``time_step_s`` and 0: one step always
    slow_time_step_s: float
    slow_speed_m_per_s: float
    #: the fast step of the envelope's movements, which are read where they stop (the border
    #: movements and single movements, read along their paths, take ``time_step_s``)
    envelope_time_step_s: float


@dataclass(frozen=True)
class StatedRange:
    """A config value that is not in the data, with its stated range (``[[assumed]]``), in
    the key's unit: the config path (as ``--set`` takes it), its value in the config, the
    range, why, and where value and range come from (``assumed``: a modelling assumption)."""

    path: str
    value: float
    low: float
    high: float
    reason: str
    source: str
    spread: float = 0.0  # largest difference of the values the path addresses (0: one value)

    @property
    def sourced(self) -> bool:
        """Whether a publication or data set backs the value and its range."""
        return self.source.strip().lower() != ASSUMED


@dataclass(frozen=True)
class JawConfig:
    """A validated config: the jaw and how it is driven. ``raw`` is the parsed TOML."""

    path: str
    name: str
    raw: dict
    mass_kg: float
    centre_of_mass_m: tuple[float, float, float]
    inertia_kg_m2: tuple[tuple[float, float, float], ...]
    body_damping: tuple[float, float]  # N s/m, N m s/rad: soft tissue about the mandible
    condyle_m: tuple[tuple[float, float, float], tuple[float, float, float]]  # left, right
    joint_profile: Profile
    joint_stiffness: float
    joint_damping: float
    medial_clearance_m: float
    lateral_clearance_m: float
    medial_wall_angle_rad: float  # the medial wall recedes medially ahead of the rest position
    posterior_clearance_m: float
    distraction_limit_m: float  # how far a condyle centre may drop below its profile
    incisor_m: tuple[float, float, float]
    canine_m: tuple[tuple[float, float, float], tuple[float, float, float]]  # left, right
    molar_m: tuple[tuple[float, float, float], tuple[float, float, float]]  # left, right
    incisor_profile: Profile
    incisor_arch_curvature: float  # 1/m, of the upper incisal edges about the midline
    canine_direction: tuple[tuple[float, float], tuple[float, float]]  # left, right, unit (x, y)
    canine_profile: Profile
    molar_profile: Profile
    teeth_stiffness: float
    teeth_damping: float
    muscle_model: MuscleModel
    muscles: tuple[Muscle, ...]
    ligaments: tuple[Ligament, ...]
    hyoid_mode: HyoidMode
    hyoid: Hyoid | None  # None: no [hyoid] table (allowed with a fixed hyoid)
    tone_activation: float
    tone_muscles: tuple[str, ...]
    controller: Controller
    simulation: Simulation
    assumed: tuple[StatedRange, ...] = ()  # the stated ranges of the values not in the data

    @property
    def muscle_names(self) -> list[str]:
        return [m.name for m in self.muscles]

    @property
    def label(self) -> str:
        """The printable name of figures, legends and tables: ``meta.label``, else
        ``meta.name``."""
        return self.raw["meta"].get("label") or self.name

    @property
    def hash(self) -> str:
        """sha256 of the canonical parsed config (comments and layout do not count)."""
        return config_hash(self.raw)


def config_hash(raw: dict) -> str:
    return hashlib.sha256(json.dumps(raw, sort_keys=True).encode()).hexdigest()

