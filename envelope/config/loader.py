"""TOML configs -> validated, frozen parameter sets.

A config describes one jaw (mandible, joints, teeth, muscles, ligaments) and how it is driven
(controller, simulation). Keys carry their units (``pcsa_cm2``, ``origin_mm``); positions are in
the skull frame (x anterior, y left, z superior) at the closed position. Everything is checked
here, once: unknown keys (with the nearest valid ones), missing keys, wrong types and shapes,
out-of-range values (every number has a range: :data:`BOUNDS`), movements too long to integrate,
duplicate or badly formed names and degenerate muscles fail with :class:`ConfigError`, which
names the file, the key and what was expected. Nothing deeper re-checks.
"""

from __future__ import annotations

import copy
import difflib
import logging
import math
import re
import tomllib
import unicodedata
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from .parameters import (Controller, Hyoid, JawConfig, Ligament, Muscle, MuscleModel, Profile,
                         Simulation, StatedRange)
from .schema import (ASSUMED_SCHEMA, BOUNDS, DEPRESSOR_ORIGINS, HYOID_SCHEMA, INSERTION_BODIES,
                     LIGAMENT_NAME, LIGAMENT_SCHEMA, MANDIBLE_REACH_MM, MAX_LABEL_CHARS,
                     MAX_NAME_BYTES, MAX_SAMPLES, MAX_STEPS, META_VALUES, MIN_INERTIA_KG_MM2, MUSCLE_ARCHITECTURE,
                     MUSCLE_LENGTHS, MUSCLE_NAME, MUSCLE_SCHEMA, OPTIONAL, ORIGIN_BODIES,
                     RESERVED_NAMES, SCHEMA, ConfigError, HyoidMode)

log = logging.getLogger(__name__)


class _Checker:
    def __init__(self, path: str):
        self.path = path

    def fail(self, key: str, message: str) -> None:
        raise ConfigError(f"{self.path}: {key}: {message}")

    def keys(self, where: str, table: Any, schema: dict[str, Any], optional=()) -> None:
        if not isinstance(table, dict):
            self.fail(where, f"expected a table, got {type(table).__name__}")
        for k in table:
            if k not in schema:
                near = difflib.get_close_matches(k, list(schema), n=3, cutoff=0.5)
                hint = f"; did you mean {' or '.join(repr(n) for n in near)}?" if near else (
                    f"; valid keys: {', '.join(schema)}")
                self.fail(f"{where}.{k}", f"unknown key{hint}")
        for k in schema:
            if k not in table and k not in optional:
                self.fail(f"{where}.{k}", f"missing (expected {self.describe(schema[k])})")

    @staticmethod
    def describe(kind: Any) -> str:
        if isinstance(kind, type) and issubclass(kind, Enum):
            return "one of " + ", ".join(repr(e.value) for e in kind)
        if isinstance(kind, dict):
            return "a table"
        return {
            "pos": "a number > 0", "nonneg": "a number >= 0", "float": "a number",
            "fraction": "a number in [0, 1]", "vec3": "a list of 3 numbers",
            "vec2": "a list of 2 numbers, not both 0 (a horizontal direction x, y)",
            "mat3": "a 3x3 list of lists of numbers", "floats": "a list of numbers",
            "str": "a string", "strs": "a list of strings", "bool": "true or false",
            "table": "a table", "tables": "an array of tables ([[muscles]] / [[ligaments]])",
        }[kind]

    def value(self, key: str, v: Any, kind: Any, bound: tuple[float, float] | None) -> Any:
        """``v`` checked against its kind and, for numbers, ``bound`` (from :data:`BOUNDS`)."""
        def number(x, where=key):
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                self.fail(key, f"expected {self.describe(kind)}, got {x!r}")
            try:
                x = float(x)
            except OverflowError:  # an integer beyond the float range
                self.fail(where, f"expected {_range(kind, bound)}, got a larger integer")
            if not math.isfinite(x):
                self.fail(where, f"expected a finite number, got {x!r}")
            return x

        def bounded(x, where=key):
            if bound is None:  # a numeric key without a bound is a bug (test_hardening.py)
                raise KeyError(f"config.BOUNDS has no bound for {key}")
            if not bound[0] <= x <= bound[1]:
                self.fail(where, f"expected {_range(kind, bound)}, got {x:g}")
            return x

        if isinstance(kind, type) and issubclass(kind, Enum):
            try:
                return kind(v)
            except ValueError:
                self.fail(key, f"expected {self.describe(kind)}, got {v!r}")
        if kind == "bool":
            if not isinstance(v, bool):
                self.fail(key, f"expected true or false, got {v!r}")
            return v
        if kind == "str":
            if not isinstance(v, str):
                self.fail(key, f"expected a string, got {v!r}")
            return v
        if kind == "strs":
            if not isinstance(v, list) or not all(isinstance(s, str) for s in v):
                self.fail(key, f"expected a list of strings, got {v!r}")
            return tuple(v)
        if kind in ("vec2", "vec3", "floats"):
            size = {"vec2": 2, "vec3": 3}.get(kind)
            if not isinstance(v, list) or (size is not None and len(v) != size):
                self.fail(key, f"expected {self.describe(kind)}, got {v!r}")
            x = tuple(bounded(number(e, f"{key}[{i}]"), f"{key}[{i}]") for i, e in enumerate(v))
            if kind == "vec2":
                norm = math.hypot(*x)
                if norm == 0.0:
                    self.fail(key, f"expected {self.describe(kind)}, got {v!r}")
                x = (x[0] / norm, x[1] / norm)
            return x
        if kind == "mat3":
            if not isinstance(v, list) or len(v) != 3 or not all(
                    isinstance(r, list) and len(r) == 3 for r in v):
                self.fail(key, f"expected {self.describe(kind)}, got {v!r}")
            return tuple(tuple(bounded(number(x, w := f"{key}[{i}][{j}]"), w)
                               for j, x in enumerate(r)) for i, r in enumerate(v))
        x = number(v)
        if kind == "pos" and not x > 0:
            self.fail(key, f"expected a number > 0, got {x:g}")
        if kind == "nonneg" and x < 0:
            self.fail(key, f"expected a number >= 0, got {x:g}")
        if kind == "fraction" and not 0 <= x <= 1:
            self.fail(key, f"expected a number in [0, 1], got {x:g}")
        return bounded(x)

    def table(self, where: str, table: Any, schema: dict[str, Any], optional=(),
              group: str | None = None) -> dict:
        """The checked values of ``table``; ``group`` names its bounds (default ``where``)."""
        self.keys(where, table, schema, optional)
        return {k: self.value(f"{where}.{k}", table[k], schema[k],
                              BOUNDS.get(f"{group or where}.{k}")) for k in table}

    def groups(self, key: str, names: list[str], known: set[str]) -> None:
        """Every name in ``names`` is a muscle group of the config (else the nearest ones)."""
        for g in names:
            if g not in known:
                near = difflib.get_close_matches(g, sorted(known), n=2)
                self.fail(key, f"unknown muscle group {g!r}"
                          + (f"; did you mean {' or '.join(near)}?" if near else ""))

    def inertia(self, key: str, value: list) -> tuple[tuple[float, ...], ...]:
        """A symmetric positive definite inertia tensor [kg mm^2] -> kg m^2."""
        inertia = np.array(value)
        moments = np.linalg.eigvalsh(inertia) if np.allclose(inertia, inertia.T) else None
        if moments is None or moments[0] <= 0:
            self.fail(key, "expected a symmetric positive definite tensor")
        if moments[0] < MIN_INERTIA_KG_MM2:
            self.fail(key, f"expected principal moments >= {MIN_INERTIA_KG_MM2:g} kg mm2, got "
                      f"{moments[0]:.3g}")
        if moments[0] + moments[1] < moments[2] * (1 - 1e-9):  # rounding of the eigenvalues
            self.fail(key, f"principal moments {', '.join(f'{m:.4g}' for m in moments)} kg mm2: "
                      "no body has them (the two smaller must add up to at least the largest)")
        return tuple(tuple(x * 1e-6 for x in r) for r in inertia.tolist())

    def profile(self, where: str, t: dict, prefix: str) -> Profile:
        u, h, s = (t[f"{prefix}anterior_mm"], t[f"{prefix}height_mm"], t[f"{prefix}slope"])
        if not (len(u) == len(h) == len(s)) or len(u) < 2:
            self.fail(f"{where}.{prefix}anterior_mm", "the profile lists must have one equal "
                      f"length >= 2, got {len(u)}, {len(h)}, {len(s)}")
        if any(b <= a for a, b in zip(u, u[1:])):
            self.fail(f"{where}.{prefix}anterior_mm", f"expected increasing knots, got {list(u)}")
        return Profile(anterior_m=tuple(x / 1000 for x in u),
                       height_m=tuple(x / 1000 for x in h), slope=tuple(s))


def mm(v: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(x / 1000.0 for x in v)


def _range(kind: Any, bound: tuple[float, float]) -> str:
    """The expected range in words: 'a number > 0 and <= 10', 'a number in [-1000, 1000]'."""
    low, high = bound
    if kind == "pos" and low == 0:
        return f"a number > 0 and <= {high:g}"
    return f"a number in [{low:g}, {high:g}]"


def parse_config(raw: dict, path: str = "<config>") -> JawConfig:
    """Validate a parsed config dict and build the parameter set."""
    c = _Checker(path)
    if raw == {}:
        c.fail("<top level>", "no tables (an empty, whitespace-only or comment-only file); "
               f"expected [{'], ['.join(SCHEMA)}] and [[muscles]]")
    c.keys("<top level>", raw, {**SCHEMA, "hyoid": "table", "muscles": "tables",
                                "ligaments": "tables", "assumed": "tables"},
           optional=("ligaments", "hyoid", "assumed"))
    t = {name: c.table(name, raw[name], schema, OPTIONAL.get(name, ()))
         for name, schema in SCHEMA.items()}
    if not isinstance(raw["muscles"], list) or not raw["muscles"]:
        c.fail("muscles", "expected a non-empty array of tables [[muscles]]")
    muscles, seen = [], set()
    for k, m in enumerate(raw["muscles"]):
        where = f"muscles[{k}]" + (f" ({m['name']})" if isinstance(m, dict) and
                                    isinstance(m.get("name"), str) else "")
        d = c.table(where, m, MUSCLE_SCHEMA, OPTIONAL["muscles"], group="muscles")
        _lengths(c, where, d, t["muscle_model"])
        name = d["name"]
        if name in seen:
            c.fail(f"{where}.name", "duplicate muscle name")
        seen.add(name)
        if not MUSCLE_NAME.fullmatch(name):
            c.fail(f"{where}.name", "expected a snake_case anatomical name ending in _left or "
                   f"_right, got {name!r}")
        if name.rsplit("_", 1)[0] in RESERVED_NAMES:
            c.fail(f"{where}.name", f"{name!r}: {name.rsplit('_', 1)[0]!r} is reserved (config "
                   f"paths use it for every muscle or a muscle group: muscles.all.pcsa_cm2, "
                   f"muscles.closers.pcsa_cm2); expected another name")
        if d["origin_body"] not in ORIGIN_BODIES:
            c.fail(f"{where}.origin_body", f"expected one of {ORIGIN_BODIES}, got "
                   f"{d['origin_body']!r}")
        if d["insertion_body"] not in INSERTION_BODIES:
            c.fail(f"{where}.insertion_body", f"expected one of {INSERTION_BODIES}, got "
                   f"{d['insertion_body']!r}")
        if d["origin_body"] == d["insertion_body"]:
            c.fail(f"{where}.insertion_body", "expected a body other than the origin's")
        if d["insertion_body"] == "hyoid" and t["model"]["hyoid"] is HyoidMode.FIXED:
            c.fail(f"{where}.insertion_body", "'hyoid' needs model.hyoid = 'mobile' (a muscle "
                   "on a fixed hyoid pulls between two fixed points and does nothing)")
        length = float(np.linalg.norm(np.subtract(d["origin_mm"], d["insertion_mm"])))
        if length < 1.0:
            c.fail(f"{where}.insertion_mm", f"origin and insertion coincide ({length:.3g} mm "
                   "apart); expected a muscle at least 1 mm long")
        if d["max_length_mm"] <= d["optimal_length_mm"]:
            c.fail(f"{where}.max_length_mm", f"expected more than optimal_length_mm "
                   f"({d['optimal_length_mm']:g}), got {d['max_length_mm']:g}")
        fmax = d["pcsa_cm2"] * t["muscle_model"]["specific_tension_n_per_cm2"]
        muscles.append(Muscle(
            name=name, origin_body=d["origin_body"], insertion_body=d["insertion_body"],
            origin_m=mm(d["origin_mm"]), insertion_m=mm(d["insertion_mm"]), max_force_n=fmax,
            optimal_length_m=d["optimal_length_mm"] / 1000,
            max_length_m=d["max_length_mm"] / 1000, tendon_ratio=d["tendon_ratio"],
            passive_fraction=d["passive_fraction"]))
    ligs = []
    if not isinstance(raw.get("ligaments", []), list):
        c.fail("ligaments", "expected an array of tables [[ligaments]]")
    for k, g in enumerate(raw.get("ligaments", [])):
        where = f"ligaments[{k}]"
        d = c.table(where, g, LIGAMENT_SCHEMA, group="ligaments")
        if not LIGAMENT_NAME.fullmatch(d["name"]):
            c.fail(f"{where}.name", f"expected a snake_case name, got {d['name']!r}")
        if d["name"] in RESERVED_NAMES or d["name"].rpartition("_")[0] in RESERVED_NAMES:
            c.fail(f"{where}.name", f"{d['name']!r} is reserved (config paths use it for every "
                   "ligament or a muscle group); expected another name")
        gap = float(np.linalg.norm(np.subtract(d["skull_mm"], d["mandible_mm"])))
        if gap < 1.0:
            c.fail(f"{where}.mandible_mm", f"the attachments coincide ({gap:.3g} mm apart); "
                   "expected a ligament at least 1 mm long")
        if any(other.name == d["name"] for other in ligs):
            c.fail(f"{where}.name", f"duplicate ligament name {d['name']!r}")
        ligs.append(Ligament(
            name=d["name"], skull_m=mm(d["skull_mm"]), mandible_m=mm(d["mandible_mm"]),
            slack_length_m=d["slack_length_mm"] / 1000, toe_strain=d["toe_strain"],
            stiffness_n_per_strain=d["stiffness_n_per_strain"],
            damping_n_s_per_m=d["damping_n_s_per_m"]))
    groups = {m.group for m in muscles}
    c.groups("rest.tone_muscles", t["rest"]["tone_muscles"], groups)
    inertia = c.inertia("mandible.inertia_kg_mm2", t["mandible"]["inertia_kg_mm2"])
    mode = t["model"]["hyoid"]
    hyoid = _hyoid(c, raw, muscles, groups, mode)
    mmod, ctl, sim, j, th = (t["muscle_model"], t["controller"], t["simulation"], t["joint"],
                             t["teeth"])
    if sim["time_step_s"] > ctl["control_interval_s"]:
        c.fail("simulation.time_step_s", "expected at most controller.control_interval_s")
    slow_step = sim.get("slow_time_step_s", sim["time_step_s"])
    if not sim["time_step_s"] <= slow_step <= ctl["control_interval_s"]:
        c.fail("simulation.slow_time_step_s", f"expected between simulation.time_step_s "
               f"({sim['time_step_s']:g}) and controller.control_interval_s "
               f"({ctl['control_interval_s']:g}), got {slow_step:g}")
    envelope_step = sim.get("envelope_time_step_s", sim["time_step_s"])
    if not sim["time_step_s"] <= envelope_step <= slow_step:
        c.fail("simulation.envelope_time_step_s", f"expected between simulation.time_step_s "
               f"({sim['time_step_s']:g}) and simulation.slow_time_step_s ({slow_step:g}), "
               f"got {envelope_step:g}")
    if ("slow_time_step_s" in sim) != ("slow_speed_mm_per_s" in sim):
        c.fail("simulation.slow_time_step_s", "give both slow_time_step_s and "
               "slow_speed_mm_per_s (the step while the jaw moves slower than that speed), "
               "or neither")
    _meta(c, t["meta"])
    _mandible_points(c, t, muscles, ligs)
    if not any(ctl[f"weight_{k}"] > 0 for k in ("x", "y", "z", "azimuth", "elevation")):
        c.fail("controller.weight_x", "every objective weight is 0: the controller would want "
               "nothing; expected at least one weight > 0")
    window = sim["still_window_s"] / ctl["control_interval_s"]
    if window < 3:
        c.fail("simulation.still_window_s", f"{window:.3g} control intervals; the settle rule "
               "compares the means of two windows and expected at least 3 instants each")
    problem = movement_size(sim["time_step_s"], ctl["control_interval_s"], sim["settle_time_s"],
                            sim["duration_s"] + sim["extension_s"])
    if problem:
        c.fail("simulation", problem)
    return JawConfig(
        path=path,
        name=t["meta"]["name"],
        raw=copy.deepcopy(raw),
        mass_kg=t["mandible"]["mass_kg"],
        centre_of_mass_m=mm(t["mandible"]["centre_of_mass_mm"]),
        inertia_kg_m2=inertia,
        body_damping=(t["mandible"]["translational_damping_n_s_per_m"],
                      t["mandible"]["rotational_damping_n_m_s_per_rad"]),
        condyle_m=(mm(j["condyle_left_mm"]), mm(j["condyle_right_mm"])),
        joint_profile=c.profile("joint", j, "profile_"),
        joint_stiffness=j["contact_stiffness_n_per_m"],
        joint_damping=j["contact_damping_n_s_per_m"],
        medial_clearance_m=j["medial_clearance_mm"] / 1000,
        lateral_clearance_m=j["lateral_clearance_mm"] / 1000,
        medial_wall_angle_rad=math.radians(j["medial_wall_angle_deg"]),
        posterior_clearance_m=j["posterior_clearance_mm"] / 1000,
        distraction_limit_m=j["distraction_limit_mm"] / 1000,
        incisor_m=mm(th["incisor_mm"]),
        canine_m=(mm(th["canine_left_mm"]), mm(th["canine_right_mm"])),
        molar_m=(mm(th["molar_left_mm"]), mm(th["molar_right_mm"])),
        incisor_profile=c.profile("teeth", th, "incisor_profile_"),
        incisor_arch_curvature=1000.0 / th["incisor_arch_radius_mm"],
        canine_direction=(th["canine_direction_left"], th["canine_direction_right"]),
        canine_profile=c.profile("teeth", th, "canine_profile_"),
        molar_profile=c.profile("teeth", th, "molar_profile_"),
        teeth_stiffness=th["contact_stiffness_n_per_m"],
        teeth_damping=th["contact_damping_n_s_per_m"],
        muscle_model=MuscleModel(
            active_force_length_half_width=mmod["active_force_length_half_width"],
            max_shortening_velocity_fibre_lengths_per_s=mmod[
                "max_shortening_velocity_fibre_lengths_per_s"],
            force_velocity_curvature=mmod["force_velocity_curvature"],
            eccentric_force_ratio=mmod["eccentric_force_ratio"],
            activation_time_constant_s=mmod["activation_time_constant_s"],
            deactivation_time_constant_s=mmod["deactivation_time_constant_s"]),
        muscles=tuple(muscles),
        ligaments=tuple(ligs),
        hyoid_mode=mode,
        hyoid=hyoid,
        tone_activation=t["rest"]["tone_activation"],
        tone_muscles=t["rest"]["tone_muscles"],
        controller=Controller(
            objective=ctl["objective"],
            weights=(ctl["weight_x"], ctl["weight_y"], ctl["weight_z"], ctl["weight_azimuth"],
                     ctl["weight_elevation"]),
            moment_length_scale_m=ctl["moment_length_scale_mm"] / 1000, lp=ctl["lp"],
            horizon_s=ctl["horizon_s"], control_interval_s=ctl["control_interval_s"],
            velocity_feedback_s=ctl["velocity_feedback_s"],
            roll_moment_limit_n_m=ctl["roll_moment_limit_n_m"], keep_tone=ctl["keep_tone"],
            effort_weight=ctl["effort_weight"]),
        simulation=Simulation(
            time_step_s=sim["time_step_s"], duration_s=sim["duration_s"],
            gravity_m_per_s2=sim["gravity_m_per_s2"], settle_time_s=sim["settle_time_s"],
            reach_tolerance_m=sim["reach_tolerance_mm"] / 1000,
            still_speed_m_per_s=sim["still_speed_mm_per_s"] / 1000,
            still_window_s=sim["still_window_s"],
            still_distance_m=sim["still_distance_mm"] / 1000,
            settle_spread_m=sim["settle_spread_mm"] / 1000, extension_s=sim["extension_s"],
            divergence_displacement_m=sim["divergence_displacement_mm"] / 1000,
            divergence_penetration_m=sim["divergence_penetration_mm"] / 1000,
            slow_time_step_s=slow_step,
            slow_speed_m_per_s=sim.get("slow_speed_mm_per_s", 0.0) / 1000,
            envelope_time_step_s=envelope_step),
        assumed=_assumed(c, raw),
    )


def _meta(c: _Checker, meta: dict) -> None:
    """The name a results folder and every figure carries, and the fixed frame and unit."""
    for key, valid in META_VALUES.items():
        if key in meta and meta[key] != valid:
            c.fail(f"meta.{key}", f"expected {valid!r} (every position of a config is in mm in "
                   f"the skull frame: x anterior, y left, z superior), got {meta[key]!r}")
    name = meta["name"]
    if not name.strip() or name in (".", "..") or any(ch in name for ch in "/\\\0"):
        c.fail("meta.name", f"expected a plain folder name (results/<name>), got {name!r}")
    if len(name.encode("utf-8")) > MAX_NAME_BYTES:
        c.fail("meta.name", f"{len(name.encode('utf-8'))} bytes long; expected at most "
               f"{MAX_NAME_BYTES} (it names the results folder: results/<name>)")
    label = meta.get("label")
    if label is not None and not label.strip():
        c.fail("meta.label", "empty; expected printable text (figure titles, legends, tables) "
               "or no meta.label (then meta.name is printed)")
    if label is not None and len(label) > MAX_LABEL_CHARS:
        c.fail("meta.label", f"{len(label)} characters long; expected at most "
               f"{MAX_LABEL_CHARS} (it titles figures and names legend entries)")
    for key in ("name", "label", "description"):
        if key in meta and (bad := _invisible(meta[key])):
            c.fail(f"meta.{key}", f"holds the control or direction character {bad}; expected "
                   "printable text")


def _invisible(text: str) -> str | None:
    """The first control, format or direction character of ``text`` (U+... and its name),
    or None: they reorder or hide what a folder name, a title or a log line shows."""
    for ch in text:
        if unicodedata.category(ch) in ("Cc", "Cf", "Zl", "Zp"):
            return f"U+{ord(ch):04X} {unicodedata.name(ch, 'control')}"
    return None


def _mandible_points(c: _Checker, t: dict, muscles: list[Muscle], ligs: list[Ligament]) -> None:
    """Every point on the mandible within :data:`MANDIBLE_REACH_MM` of its centre of mass."""
    com = np.array(t["mandible"]["centre_of_mass_mm"])
    points = {f"teeth.{k}": t["teeth"][k] for k in ("incisor_mm", "canine_left_mm",
                                                   "canine_right_mm", "molar_left_mm",
                                                   "molar_right_mm")}
    points.update({f"joint.{k}": t["joint"][k] for k in ("condyle_left_mm", "condyle_right_mm")})
    points.update({f"muscles ({m.name}).insertion_mm": np.array(m.insertion_m) * 1000
                   for m in muscles if m.insertion_body == "mandible"})
    points.update({f"ligaments ({g.name}).mandible_mm": np.array(g.mandible_m) * 1000
                   for g in ligs})
    for key, point in points.items():
        reach = float(np.linalg.norm(np.subtract(point, com)))
        if reach > MANDIBLE_REACH_MM:
            c.fail(key, f"{reach:.0f} mm from the mandible's centre of mass "
                   f"(mandible.centre_of_mass_mm); expected at most {MANDIBLE_REACH_MM:g} mm "
                   "(points in mm, skull frame: a unit or frame mistake?)")


def architecture(length_mm: float, fibre_mm: float, sarcomere_um: float,
                 optimal_sarcomere_um: float) -> tuple[float, float]:
    """(optimal length [mm], tendon ratio) of a muscle whose muscle-tendon line is
    ``length_mm`` long at the closed jaw, with fibres ``fibre_mm`` long there and sarcomeres of
    ``sarcomere_um``: the tendon (rigid) is the line less the fibres (none where the measured
    fibres are longer than the model's line: then the fibres are the whole line), and at the
    optimal length the sarcomeres are at ``optimal_sarcomere_um``."""
    fibre = min(fibre_mm, length_mm)
    tendon = length_mm - fibre
    optimal = tendon + fibre * optimal_sarcomere_um / sarcomere_um
    return optimal, tendon / optimal


def _lengths(c: _Checker, where: str, d: dict, muscle_model: dict) -> None:
    """Complete ``d`` (a checked [[muscles]] table) with ``optimal_length_mm`` and
    ``tendon_ratio``: given as numbers, or derived from ``fibre_length_mm`` and
    ``sarcomere_length_um`` (:func:`architecture`); exactly one of the two pairs."""
    lengths = [k for k in MUSCLE_LENGTHS if k in d]
    arch = [k for k in MUSCLE_ARCHITECTURE if k in d]
    if lengths and arch:
        c.fail(f"{where}.{arch[0]}", f"give either {' and '.join(MUSCLE_LENGTHS)} or "
               f"{' and '.join(MUSCLE_ARCHITECTURE)} (the architecture they are derived "
               f"from), not both")
    pair = MUSCLE_ARCHITECTURE if arch else MUSCLE_LENGTHS
    for k in pair:
        if k not in d:
            c.fail(f"{where}.{k}", f"missing (expected {c.describe(MUSCLE_SCHEMA[k])}; a muscle "
                   f"gives {' and '.join(MUSCLE_LENGTHS)}, or {' and '.join(MUSCLE_ARCHITECTURE)})")
    if not arch:
        return
    optimal_sarcomere = muscle_model.get("optimal_sarcomere_length_um")
    if optimal_sarcomere is None:
        c.fail(f"{where}.fibre_length_mm", "needs muscle_model.optimal_sarcomere_length_um (the "
               "sarcomere length at which the fibres develop their maximal force)")
    length = float(np.linalg.norm(np.subtract(d["origin_mm"], d["insertion_mm"])))
    d["optimal_length_mm"], d["tendon_ratio"] = architecture(
        length, d["fibre_length_mm"], d["sarcomere_length_um"], optimal_sarcomere)
    low, high = BOUNDS["muscles.tendon_ratio"]
    if d["tendon_ratio"] > high:
        c.fail(f"{where}.fibre_length_mm", f"fibres of {d['fibre_length_mm']:g} mm are less than "
               f"{1 - high:.0%} of the muscle-tendon line ({length:.3g} mm); expected longer "
               "fibres")


def _schema_kind(path: str) -> tuple[Any, tuple[float, float] | None]:
    """The kind and bound of the key a config path addresses (None where it has no bound:
    a derived key)."""
    top, _, rest = path.partition(".")
    key = re.sub(r"\[\d+\]", "", rest.rsplit(".", 1)[-1])
    schema = {"hyoid": HYOID_SCHEMA, "muscles": MUSCLE_SCHEMA,
              "ligaments": LIGAMENT_SCHEMA}.get(top) or SCHEMA.get(top, {})
    return schema.get(key, "pos"), BOUNDS.get(f"{top}.{key}")


def _assumed(c: _Checker, raw: dict) -> tuple[StatedRange, ...]:
    """The ``[[assumed]]`` stated ranges: each names a numeric config path and a range
    ``low <= high`` inside that key's bounds. That the path holds one value (the same for
    every element it addresses) inside its range is a warning for a file
    (:func:`load_config`) and not checked for a derived config (a sweep or a sample may leave
    the range, a sample may draw left and right apart)."""
    from .overrides import values_at  # overrides builds on parse_config

    entries = raw.get("assumed", [])
    if not isinstance(entries, list):
        c.fail("assumed", "expected an array of tables [[assumed]]")
    out, seen = [], set()
    for k, e in enumerate(entries):
        where = f"assumed[{k}]"
        c.keys(where, e, ASSUMED_SCHEMA)
        for key in ("path", "reason", "source"):
            if not isinstance(e[key], str) or not e[key].strip():
                c.fail(f"{where}.{key}", f"expected a non-empty string, got {e[key]!r}")
        path = e["path"]
        where = f"{where} ({path})"
        low, high = (c.value(f"{where}.{k2}", e[k2], "float", (-math.inf, math.inf))
                     for k2 in ("low", "high"))
        if path in seen:
            c.fail(f"{where}.path", "a second stated range for the same path")
        seen.add(path)
        try:
            values = values_at(raw, path)
        except ConfigError as exc:
            c.fail(f"{where}.path", str(exc))
        if not values or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                 for v in values):
            c.fail(f"{where}.path", f"expected a path to a number, got {values!r}")
        if not low <= high:
            c.fail(f"{where}.low", f"expected low <= high, got {low:g} > {high:g}")
        kind, bound = _schema_kind(path)
        for key, x in (("low", low), ("high", high)):
            if kind == "pos" and not x > 0 or kind in ("nonneg", "fraction") and x < 0 or (
                    kind == "fraction" and x > 1):
                c.fail(f"{where}.{key}", f"expected {c.describe(kind)} as {path} is, got {x:g}")
            if bound and not bound[0] <= x <= bound[1]:
                c.fail(f"{where}.{key}", f"expected {_range(kind, bound)} (the bounds of "
                       f"{path}), got {x:g}")
        out.append(StatedRange(path=path, value=float(values[0]), low=low, high=high,
                               reason=e["reason"], source=e["source"],
                               spread=float(max(values) - min(values))))
    return tuple(out)


def stated_value_problems(cfg: JawConfig) -> list[str]:
    """The stated ranges whose path holds values that differ, or a value outside the range:
    one sentence each naming the entry."""
    out = []
    for k, r in enumerate(cfg.assumed):
        where = f"{cfg.path}: assumed[{k}] ({r.path})"
        if r.spread:
            out.append(f"{where}: addresses values that differ by {r.spread:g}; a stated range "
                       "holds one value: name the elements one by one")
        elif not r.low <= r.value <= r.high:
            out.append(f"{where}: the config value {r.value:g} lies outside its stated range "
                       f"[{r.low:g}, {r.high:g}]; the stated ranges describe this config's "
                       "values: update the range with the value")
    return out


def movement_size(time_step_s: float, control_interval_s: float, settle_time_s: float,
                  duration_s: float) -> str | None:
    """Why a movement of ``duration_s`` (with its extension) has too many steps or samples to
    compute, or None."""
    steps = (settle_time_s + duration_s) / time_step_s
    if steps > MAX_STEPS:
        return (f"(settle_time_s + duration + extension_s) / time_step_s = {steps:.3g} "
                f"integration steps per movement; expected at most {MAX_STEPS:g}")
    samples = duration_s / control_interval_s
    if samples > MAX_SAMPLES:
        return (f"(duration + extension_s) / controller.control_interval_s = {samples:.3g} "
                f"samples per movement; expected at most {MAX_SAMPLES:g}")
    return None


def duration_problem(cfg: JawConfig, duration_s: float) -> str | None:
    """:func:`movement_size` of a movement of ``cfg`` lasting ``duration_s`` (--duration) and
    its extension."""
    return movement_size(cfg.simulation.time_step_s, cfg.controller.control_interval_s,
                         cfg.simulation.settle_time_s, duration_s + cfg.simulation.extension_s)


def _hyoid(c: _Checker, raw: dict, muscles: list[Muscle], groups: set[str],
           mode: HyoidMode) -> Hyoid | None:
    """The [hyoid] table, and what a mobile hyoid needs: the table, infrahyoid depressors
    (origin on the thyroid or sternum) and suspending muscles from the skull."""
    if "hyoid" not in raw:
        if mode is HyoidMode.MOBILE:
            c.fail("hyoid", "model.hyoid = 'mobile' needs a [hyoid] table with "
                   + ", ".join(k for k in HYOID_SCHEMA if k != "source"))
        return None
    h = c.table("hyoid", raw["hyoid"], HYOID_SCHEMA)
    if mode is HyoidMode.MOBILE:
        on_hyoid = [m for m in muscles if m.insertion_body == "hyoid"]
        for what, bodies, examples in (
                ("infrahyoid depressors (origin_body 'thyroid' or 'sternum')", DEPRESSOR_ORIGINS,
                 "thyrohyoid, sternohyoid, omohyoid"),
                ("suspending muscles from the skull (origin_body 'skull')", ("skull",),
                 "posterior_digastric, stylohyoid")):
            if not any(m.origin_body in bodies for m in on_hyoid):
                c.fail("muscles", f"model.hyoid = 'mobile' needs {what} inserting on the hyoid "
                       f"(insertion_body = 'hyoid'), e.g. {examples} from "
                       "shared/data/dynjaw/hyoid_muscles.csv; the config has none")
    for key in ("synergy_leaders", "synergy_followers"):
        c.groups(f"hyoid.{key}", h[key], groups)
    return Hyoid(mass_kg=h["mass_kg"], centre_of_mass_m=mm(h["centre_of_mass_mm"]),
                 inertia_kg_m2=c.inertia("hyoid.inertia_kg_mm2", h["inertia_kg_mm2"]),
                 tissue=(h["tissue_stiffness_n_per_m"], h["tissue_damping_n_s_per_m"],
                         h["tissue_rotational_stiffness_n_m_per_rad"],
                         h["tissue_rotational_damping_n_m_s_per_rad"]),
                 synergy_leaders=tuple(h["synergy_leaders"]),
                 synergy_followers=tuple(h["synergy_followers"]), synergy_gain=h["synergy_gain"])


def read_toml(path: str | Path) -> dict:
    """The parsed TOML of a UTF-8 file (a UTF-8 byte-order mark is allowed)."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"{p}: is a folder; expected a TOML config file")
    if not p.is_file():
        raise ConfigError(f"{p}: config file not found")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{p}: cannot be read ({exc.strerror})") from None
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise ConfigError(f"{p}: UTF-16 text (byte-order mark); expected UTF-8: save the "
                          "config as UTF-8")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                          f"{exc.start}); expected a TOML file in UTF-8") from None
    try:
        return tomllib.loads(text)
    except (ValueError, RecursionError) as exc:  # TOMLDecodeError, or an over-long integer
        raise ConfigError(f"{p}: not valid TOML: {exc}") from None


def load_config(path: str | Path) -> JawConfig:
    """Read and validate a config file; a value outside its stated range is a warning (logger
    ``envelope``), since an edited value is what an experiment does."""
    cfg = parse_config(read_toml(path), str(path))
    for problem in stated_value_problems(cfg):
        log.warning(problem)
    return cfg
