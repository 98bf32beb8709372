"""One jaw from Python: its movements, border movements and bite forces, in mm, degrees,
seconds and N."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from ..analysis import bite
from ..config import overrides
from ..config.parameters import JawConfig
from ..config.schema import ConfigError
from ..control.movement import Status, simulate
from ..explore.border import BORDER_DIRECTIONS, border_table, run_border
from ..model.jaw import JawModel
from ..outputs.movement_figures import activations_figure, paths_figure
from ..explore.ownership import FolderError, Owner, check
from ..files import now
from ..outputs.movements import border_owner, simulate_owner, write_border, write_movement
from ..outputs.tables import movement_summary, trajectory_frame
from ..studies.envelope import overbite_and_edge_mm
from ..studies.sweep import Axis, SweepError, derived_configs
from .checks import DISTANCE, InputError, as_config, check_duration, check_goal, writable_folder
from .force import FRICTION, GAPE, BiteForce, bite_at, check_bite, check_direction

if TYPE_CHECKING:  # matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure


class Movement:
    """One goal-directed movement (made by :meth:`Jaw.simulate`).

    Positions are displacements from the intercuspal position in mm, in the skull frame
    (x anterior, y left, z superior); angles in degrees (azimuth > 0 turns the chin left, elevation > 0 opens,
    roll > 0 raises the left side); times in s since the start of the first movement of a
    chain. The SI record, metres and radians, is named as such: :attr:`si`."""

    def __init__(self, si, config: JawConfig):
        #: the SI record of the movement (:class:`envelope.control.movement.Trajectory`:
        #: metres, radians, seconds): the internals' view, for code that builds on them
        self.si = si
        self.config = config

    @property
    def status(self) -> str:
        """How it ended: ``reached`` (within the reach tolerance), ``stopped`` (still on the
        border short of the goal), ``not_settled`` (time over while moving), ``diverged`` or
        ``lp_failed``."""
        return self.si.status.value

    @property
    def message(self) -> str:
        """What ended it, in words."""
        return self.si.message

    @property
    def goal_mm(self) -> np.ndarray:
        """The goal (3,): incisor displacement from the intercuspal position [mm]."""
        return self.si.goal * 1000.0

    @property
    def final_incisor_mm(self) -> np.ndarray:
        """Where the incisor ended (3,): displacement from the intercuspal position [mm]."""
        return self.si.final_displacement * 1000.0

    @property
    def distance_to_goal_mm(self) -> float:
        """Distance of the incisor from the goal at the end [mm]."""
        return self.si.distance_to_goal * 1000.0

    @property
    def time_s(self) -> np.ndarray:
        """Sample times (k,) [s], one per control interval (1 ms in the shipped configs)."""
        return self.si.time

    @property
    def incisor_mm(self) -> np.ndarray:
        """Incisor path (k, 3): displacement from the intercuspal position [mm]."""
        return self.si.displacement * 1000.0

    def to_frame(self) -> pd.DataFrame:
        """The trajectory, one row per sample: the columns of ``trajectory.csv`` (mm, deg, s,
        N; described in the README)."""
        return trajectory_frame(self.si)

    def summary(self) -> dict:
        """The headline numbers of ``summary.json`` (mm, s): goal, final displacement,
        distance to the goal, status, times, peak speed, deepest overlap."""
        return movement_summary(self.si)

    def plot_paths(self) -> Figure:
        """The figure of ``paths.png``: incisor and condyle paths in lateral, frontal and
        superior view [mm]."""
        return paths_figure(self.si)

    def plot_activations(self) -> Figure:
        """The figure of ``activations.png``: activation [0-1] against time [s], one panel per
        muscle group, left solid and right dashed."""
        return activations_figure(self.si)

    def __repr__(self) -> str:
        d = ", ".join(f"{x:.2f}" for x in self.final_incisor_mm)
        return f"<Movement {self.status}: incisor at ({d}) mm, {self.time_s[-1]:.3f} s>"


def change_config(config: str | os.PathLike | JawConfig,
                  set: Mapping[str, object] | None = None,  # noqa: A002 - as --set
                  scale: Mapping[str, float] | None = None) -> JawConfig:
    """``config`` with values changed by config path, exactly as ``--set PATH=V`` and
    ``--scale PATH=F`` change them (the paths: :func:`config_paths`; muscle groups included:
    ``{"muscles.lateral_pterygoid.max_force": 0.5}`` scales both heads on both sides): ``set``
    replaces each value (in the unit of its key), then ``scale`` multiplies. The changed config
    is validated and named as a sweep names it (``default-scale_muscles_..._max_force=0.5``);
    :class:`ConfigError` names a path that addresses nothing or a value that does not fit."""
    cfg = as_config(config)
    for name, given in (("set", set), ("scale", scale)):
        if given is not None and not isinstance(given, Mapping):
            raise InputError(f"{name}: expected a mapping of config path -> value, got "
                             f"{type(given).__name__}")
    axes = [Axis(str(p), (str(v),), False) for p, v in (set or {}).items()]
    axes += [Axis(str(p), (str(v),), True) for p, v in (scale or {}).items()]
    if not axes:
        return cfg
    try:
        return derived_configs(cfg.raw, cfg.path, axes)[0][1]
    except SweepError as exc:  # a config path or value: a config error, named as --set
        raise ConfigError(str(exc)) from None


def config_paths(config: str | os.PathLike | JawConfig) -> list[str]:
    """Every config path ``--set``, ``--scale``, ``--vary`` and :func:`change_config` accept for
    ``config``, sorted: each table's keys (``joint.profile_slope[3]``), muscles and ligaments
    by name, by name without the side (both sides), ``all``, and muscles by group
    (``muscles.closers.pcsa_cm2``, ``muscles.closers_left.pcsa_cm2``), with the derived
    ``muscles.<...>.max_force`` [N] and ``jaw_scale``. The groups' members:
    ``check_config(config)["muscle_groups"]``."""
    return overrides.paths(as_config(config).raw)


class Jaw:
    """A jaw model built from a config (a path to a TOML file, or a config from
    :func:`load_config`): its movements and its border movements. ``set`` and ``scale`` change
    values of the config first, by config path, as :func:`change_config` does
    (``Jaw("configs/default.toml", scale={"muscles.lateral_pterygoid.max_force": 0.5})``).

    ``config`` is the validated parameter set the model runs on (SI inside, metres and
    radians, as the internals take it); the config as written, in mm and degrees, is
    ``config.raw``; pass ``config`` on to any run (``run_envelope(jaw.config, ...)``)."""

    def __init__(self, config: str | os.PathLike | JawConfig, *,
                 set: Mapping[str, object] | None = None,  # noqa: A002 - as --set
                 scale: Mapping[str, float] | None = None):
        self.config = change_config(config, set, scale)
        self._model = JawModel(self.config)
        self._opening = None  # the opening border movement, for bites at a gape

    @property
    def name(self) -> str:
        """The config's ``meta.name``."""
        return self.config.name

    @property
    def muscle_names(self) -> list[str]:
        """Muscle names in config order (``anterior_temporalis_left``, ...), as in the CSV
        columns."""
        return self.config.muscle_names

    def simulate(self, goal_mm: Sequence[float], duration_s: float | None = None, *,
                 start: Movement | None = None, out: str | os.PathLike | None = None
                 ) -> Movement:
        """One goal-directed movement toward ``goal_mm``, the incisor displacement from the
        intercuspal position [mm] (x anterior, y left, z superior; at most 200 mm away), for at most ``duration_s``
        [s] (default: the config's ``simulation.duration_s``) plus the config's extension if
        still moving.

        It starts at the intercuspal position, or where ``start`` (an earlier movement of
        this jaw) ended, its clock running on: ``jaw.simulate(goal_mm=(0, 0, 0), start=opened)`` closes again.
        With ``out``, the outputs of ``envelope simulate`` are written there (trajectory.csv,
        summary.json, paths and activations figures)."""
        goal = check_goal(goal_mm)
        sim = self.config.simulation
        duration = check_duration(self.config, sim.duration_s if duration_s is None
                                  else duration_s)
        state = None
        if start is not None:
            if not isinstance(start, Movement) or start.config.hash != self.config.hash:
                raise InputError("start: expected a Movement of this jaw (same config), got "
                                 f"{start!r}")
            if start.si.status is Status.DIVERGED:
                raise InputError(f"start: {start!r} diverged; its end state cannot be continued")
            state = start.si.end_state
        folder = owner = None
        if out is not None:  # whose folder it is, before anything is computed
            folder = writable_folder(out)
            owner = simulate_owner(self.config, goal, duration, state)
            _check_folder(folder, owner)
        started = now()
        raw = simulate(self._model, goal / 1000.0, duration, start=state)
        if folder is not None:
            write_movement(raw, folder, self.config, owner, started)
        return Movement(raw, self.config)

    def border(self, distance_mm: float = 60.0, *,
               out: str | os.PathLike | None = None) -> pd.DataFrame:
        """The border movements (opening, protrusion, retrusion, laterotrusion left and right,
        toward goals ``distance_mm`` [mm] away, and the retruded contact position): the table
        of ``border.csv``, one row per movement (end position [mm], excursion [mm], angles
        [deg], what limited it, every muscle's activation and forces [N]). With ``out``, the
        outputs of ``envelope border`` are written there too."""
        distance = DISTANCE.check("distance_mm", distance_mm)
        if out is None:
            return border_table(run_border(self._model, distance), self._model.kernel)
        folder = writable_folder(out)
        owner = border_owner(self.config, distance)
        _check_folder(folder, owner)
        return write_border(self._model, folder, distance, owner)

    def bite_force(self, tooth: str = "molar", side: str | None = None, *,
                   gape_mm: float | None = None, start: Movement | None = None,
                   direction: Sequence[float] | None = None, friction: float = 0.0
                   ) -> BiteForce:
        """The largest bite force of ``tooth`` (``incisor``, ``canine``, ``premolar``: the
        second, ``molar``: the first) on ``side`` (``left``, ``right`` or ``both``, one force
        shared by the two; default left, the incisor in the midline) along ``direction`` (a
        vector, skull frame; default the occlusal normal, "vertical" for the teeth), with
        every muscle's activation in [0, 1] and the jaw in static equilibrium (a linear
        program: docs/force.md).

        The posture: on the opening border movement at incisal gape ``gape_mm`` [mm] (the
        distance between the incisal edges), or where ``start`` (a movement of this jaw)
        ended, or the closed position. The condyles sit on their articular surfaces, the
        other contacts touching at the posture react, normal to their surfaces, with the
        Coulomb ``friction`` coefficient at the condyles (default 0: none)."""
        side = check_bite(tooth, side)
        if gape_mm is not None and start is not None:
            raise InputError("gape_mm, start: give one posture, not both")
        d, mu = check_direction(direction), FRICTION.check("friction", friction)
        state, gape = self._posture(gape_mm, start)
        return bite_at(self._model, state, gape, tooth, side, d, mu)

    def _posture(self, gape_mm, start):
        """(state, incisal gape [mm]) of a bite: on the opening border, a movement's end or
        the closed position."""
        overbite = overbite_and_edge_mm(self.config)[1]
        if start is not None:
            if not isinstance(start, Movement) or start.config.hash != self.config.hash:
                raise InputError(f"start: expected a Movement of this jaw (same config), got "
                                 f"{start!r}")
            if start.si.status is Status.DIVERGED:
                raise InputError(f"start: {start!r} diverged; its end state is no posture")
            state = start.si.end_state
            return state, float(bite.gape_of(start.final_incisor_mm[2], overbite))
        if gape_mm is None:
            return self._model.settle_rest(), -overbite
        gape = GAPE.check("gape_mm", gape_mm)
        if self._opening is None:
            goal = np.array(BORDER_DIRECTIONS["opening"]) * 60.0 / 1000.0
            self._opening = simulate(self._model, goal)
        found = bite.opening_postures(self._model, self._opening, [gape], overbite)
        if not found:
            widest = float(np.max(bite.gape_of(self._opening.displacement[:, 2] * 1000.0,
                                               overbite)))
            raise InputError(f"gape_mm {gape:g}: beyond the opening border of this jaw "
                             f"(it opens to {widest:.1f} mm between the incisal edges)")
        gape_at, _, state, _ = found[0][1]
        return state, gape_at

    def __repr__(self) -> str:
        return f"<Jaw {self.name!r}: {len(self.muscle_names)} muscles, {self.config.path}>"


def _check_folder(folder, owner: Owner) -> None:
    """:func:`envelope.explore.ownership.check` as an :class:`InputError` naming ``out``."""
    try:
        check(folder, owner)
    except FolderError as exc:
        raise InputError(str(exc)) from None


def check_config(config: str | os.PathLike | JawConfig) -> dict:
    """Validate a config (:class:`ConfigError` names the key and what was expected) and
    summarise it: name, sha256, muscle count, total maximum force per side [N], mandible mass
    [kg], ligament count, controller, hyoid model (and with a mobile hyoid its mass [kg],
    muscles of its own and synergy gain) and its muscle groups (group -> the muscles that
    ``muscles.<group>.<key>`` addresses)."""
    cfg = as_config(config)
    hy = cfg.hyoid
    return {
        "config": cfg.path, "name": cfg.name, "hash": cfg.hash, "muscles": len(cfg.muscles),
        "max_force_n": {s: sum(m.max_force_n for m in cfg.muscles if m.side == s)
                        for s in ("left", "right")},
        "mass_kg": cfg.mass_kg, "ligaments": len(cfg.ligaments),
        "objective": cfg.controller.objective.value, "lp": cfg.controller.lp.value,
        "hyoid": cfg.hyoid_mode.value,
        "hyoid_mass_kg": hy.mass_kg if hy else None,
        "hyoid_muscles": sum(m.insertion_body == "hyoid" for m in cfg.muscles),
        "synergy_gain": hy.synergy_gain if hy else None,
        "muscle_groups": overrides.muscle_groups(cfg.raw),
    }
