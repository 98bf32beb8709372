"""One goal-directed movement: controller + dynamics + time stepping -> :class:`Movement`.

The jaw starts at rest (closed, resting tone). At every control instant the controller builds
and solves its LP, the excitations are held over the control interval while the integrator
advances, and one output sample is recorded. The movement ends when the incisor has reached the
goal (within ``reach_tolerance_mm`` and slower than ``still_speed_mm_per_s``), when it has been
still (within ``still_distance_mm`` over the last ``still_window_s``: stopped on the workspace
border), when ``duration_s`` is over, or when something fails (status and message say what).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from . import control
from .model.jaw import CONTACT_NAMES, WALL_NAMES, JawModel, Outputs, State
from .model.rigid import orientation_angles, quat_to_matrix
from .model.dynamics import advance, evaluate

class Status(str, Enum):
    REACHED = "reached"
    STOPPED = "stopped"  # still on the workspace border short of the goal
    NOT_SETTLED = "not_settled"  # time over while still moving
    DIVERGED = "diverged"
    LP_FAILED = "lp_failed"


@dataclass
class Movement:
    """Time series of one movement (SI, skull frame) and how it ended."""

    muscle_names: list[str]
    ligament_names: list[str]
    goal: np.ndarray  # goal displacement from the rest incisor [m]
    rest_incisor: np.ndarray
    rest_condyles: np.ndarray  # (2, 3) left, right
    time: np.ndarray  # (k,)
    incisor: np.ndarray  # (k, 3) absolute [m]
    condyles: np.ndarray  # (k, 2, 3)
    rest_hyoid: np.ndarray  # (3,) hyoid centre of mass at rest
    hyoid: np.ndarray  # (k, 3) absolute [m] (constant when the hyoid is fixed)
    angles: np.ndarray  # (k, 3) azimuth, elevation, roll [rad]
    activation: np.ndarray  # (k, n)
    excitation: np.ndarray  # (k, n)
    upper_bound: np.ndarray  # (k, n) bool: muscle asked for its 0.1 s upper bound
    helps: np.ndarray  # (k, n) bool: its pull has a positive LP coefficient (helps the goal)
    muscle_force: np.ndarray  # (k, n) [N]
    muscle_active: np.ndarray
    muscle_passive: np.ndarray
    muscle_length: np.ndarray  # (k, n) [m]
    contact_force: np.ndarray  # (k, c) CONTACT_NAMES
    wall_force: np.ndarray  # (k, 4) WALL_NAMES
    ligament_force: np.ndarray  # (k, l)
    penetration: np.ndarray  # (k,) deepest contact overlap [m]
    status: Status
    message: str

    @property
    def displacement(self) -> np.ndarray:
        """Incisor displacement from rest (k, 3) [m]."""
        return self.incisor - self.rest_incisor

    @property
    def final_displacement(self) -> np.ndarray:
        return self.displacement[-1]

    @property
    def distance_to_goal(self) -> float:
        return float(np.linalg.norm(self.final_displacement - self.goal))

    @property
    def speed(self) -> np.ndarray:
        """Incisor speed per sample [m/s] (backward differences, 0 first)."""
        s = np.zeros(len(self.time))
        if len(self.time) > 1:
            s[1:] = np.linalg.norm(np.diff(self.incisor, axis=0), axis=1) / np.diff(self.time)
        return s

    def end_spread(self, window_s: float) -> float:
        """Largest distance [m] of the incisor from its end point over the last ``window_s``:
        zero for a jaw that came to rest, the amplitude of its hunting for one still moving."""
        last = self.incisor[self.time >= self.time[-1] - window_s - 1e-12]
        return float(np.max(np.linalg.norm(last - self.incisor[-1], axis=1)))

    def time_within(self, distance_m: float) -> float:
        """First time after which the incisor stays within ``distance_m`` of its final position."""
        d = np.linalg.norm(self.incisor - self.incisor[-1], axis=1)
        outside = np.nonzero(d > distance_m)[0]
        return float(self.time[0] if outside.size == 0 else self.time[min(outside[-1] + 1,
                                                                            len(self.time) - 1)])


def simulate(jaw: JawModel, goal_m: np.ndarray, duration_s: float | None = None,
             stop_early: bool = True) -> Movement:
    """Run one movement toward ``goal_m``, a displacement [m] of the incisor from rest."""
    cfg = jaw.config
    ctl, sim = cfg.controller, cfg.simulation
    duration = sim.duration_s if duration_s is None else duration_s
    goal_m = np.asarray(goal_m, dtype=float)
    state = jaw.rest_state()
    rest = jaw.sample(state)
    goal_abs = rest.incisor + goal_m
    k = jaw.kernel
    n = jaw.n_muscles
    nsub = max(1, int(round(ctl.control_interval_s / sim.time_step_s)))
    dt = ctl.control_interval_s / nsub
    n_ctrl = int(math.ceil(duration / ctl.control_interval_s - 1e-9))
    window = int(round(sim.still_window_s / ctl.control_interval_s))
    out = Outputs(n, len(jaw.ligament_names))
    weights = np.array(ctl.weights)
    code = control.OBJECTIVE_CODES[ctl.objective]
    tau_a, tau_d = k.muscle_constants[4], k.muscle_constants[5]
    rec = _Recorder(n_ctrl + 1, n, len(jaw.ligament_names))
    status, message = Status.NOT_SETTLED, f"still moving after {duration:g} s"
    for i in range(n_ctrl + 1):
        # one evaluation per control instant serves the LP, the record and the first step
        evaluate(k, state.p, quat_to_matrix(state.q), state.v, state.w, state.a, state.hyoid,
                 *out.args())
        cols, fixed, W, a_lo, a_hi = control.control_problem(
            k, state.p, state.q, state.v, state.w, state.a, jaw.incisor_body, goal_abs,
            ctl.horizon_s, code, weights, ctl.moment_length_scale_m, ctl.velocity_feedback_s,
            out.F6, out.muscle_wrench, out.muscle_gain)
        try:
            A = control.choose(ctl, cols, fixed, W)
        except control.LPFailure as exc:
            rec.record(jaw, state, out, np.zeros(n), np.zeros(n, bool), np.zeros(n, bool))
            status, message = Status.LP_FAILED, f"t = {state.t:.4f} s: {exc}"
            break
        u = control.excitations(state.a, a_lo, a_hi, A, ctl.horizon_s, tau_a, tau_d)
        control.apply_synergy(u, jaw.synergy, jaw.synergy_gain)
        # asked for the upper bound; would pull toward the goal if it could
        rec.record(jaw, state, out, u, A >= 1.0 - 1e-9, out.muscle_wrench @ W > 0.0)
        c = rec.incisor[rec.k - 1]
        if not (np.all(np.isfinite(c))
                and np.linalg.norm(c - rest.incisor) < sim.divergence_displacement_m
                and rec.penetration[rec.k - 1] < sim.divergence_penetration_m):
            status, message = Status.DIVERGED, (
                f"t = {state.t:.4f} s: state not finite, incisor beyond "
                f"{sim.divergence_displacement_m * 1000:g} mm or a contact deeper than "
                f"{sim.divergence_penetration_m * 1000:g} mm")
            break
        if stop_early and i > 0:
            speed = np.linalg.norm(c - rec.incisor[rec.k - 2]) / ctl.control_interval_s
            if (np.linalg.norm(c - goal_abs) <= sim.reach_tolerance_m
                    and speed <= sim.still_speed_m_per_s):
                status, message = Status.REACHED, "within the reach tolerance and at rest"
                break
            if rec.still(window, sim.still_distance_m):
                status, message = Status.STOPPED, (
                    f"still (within {sim.still_distance_m * 1000:g} mm over "
                    f"{sim.still_window_s:g} s) short of the goal")
                break
        if i == n_ctrl:
            break
        advance(k, state.p, state.q, state.v, state.w, state.a, state.hyoid, u, dt, nsub, True,
                *out.args())
        state.t += ctl.control_interval_s
    if status is Status.NOT_SETTLED:
        if np.linalg.norm(rec.incisor[rec.k - 1] - goal_abs) <= sim.reach_tolerance_m:
            status, message = Status.REACHED, "within the reach tolerance at the end"
        elif rec.still(window, sim.still_distance_m):
            status, message = Status.STOPPED, "still at the end, short of the goal"
    return rec.movement(jaw, goal_m, rest, status, message)


class _Recorder:
    """Preallocated per-sample arrays of a movement."""

    def __init__(self, size: int, n: int, n_lig: int):
        self.k = 0
        self.time = np.zeros(size)
        self.incisor = np.zeros((size, 3))
        self.condyles = np.zeros((size, 2, 3))
        self.hyoid = np.zeros((size, 3))
        self.angles = np.zeros((size, 3))
        self.activation = np.zeros((size, n))
        self.excitation = np.zeros((size, n))
        self.upper = np.zeros((size, n), bool)
        self.helps = np.zeros((size, n), bool)
        self.force = np.zeros((size, n))
        self.active = np.zeros((size, n))
        self.passive = np.zeros((size, n))
        self.length = np.zeros((size, n))
        self.contact = np.zeros((size, len(CONTACT_NAMES)))
        self.wall = np.zeros((size, len(WALL_NAMES)))
        self.ligament = np.zeros((size, n_lig))
        self.penetration = np.zeros(size)

    def record(self, jaw: JawModel, state: State, out: Outputs, u, upper, helps) -> None:
        i = self.k
        R = quat_to_matrix(state.q)
        self.time[i] = state.t
        self.incisor[i] = state.p + R @ jaw.incisor_body
        self.condyles[i, 0] = state.p + R @ jaw.condyle_body[0]
        self.condyles[i, 1] = state.p + R @ jaw.condyle_body[1]
        self.hyoid[i] = state.hyoid[:3]
        self.angles[i] = orientation_angles(R)
        self.activation[i] = state.a
        self.excitation[i] = u
        self.upper[i] = upper
        self.helps[i] = helps
        self.force[i] = out.muscle_force
        self.active[i] = out.muscle_active
        self.passive[i] = out.muscle_passive
        self.length[i] = out.muscle_length
        self.contact[i] = out.contact_force
        self.wall[i] = out.wall_force
        self.ligament[i] = out.ligament_force
        self.penetration[i] = max(0.0, -float(np.min(out.gap)))
        self.k += 1

    def still(self, window: int, distance_m: float) -> bool:
        """Whether the incisor stayed within ``distance_m`` of its latest position over the
        last ``window`` samples."""
        if self.k <= window:
            return False
        last = self.incisor[self.k - 1 - window:self.k]
        return bool(np.max(np.linalg.norm(last - last[-1], axis=1)) <= distance_m)

    def movement(self, jaw: JawModel, goal, rest, status: Status, message: str) -> Movement:
        s = slice(0, self.k)
        return Movement(
            muscle_names=list(jaw.muscle_names), ligament_names=list(jaw.ligament_names),
            goal=np.asarray(goal, float), rest_incisor=rest.incisor,
            rest_condyles=np.array([rest.condyle_left, rest.condyle_right]),
            time=self.time[s].copy(), incisor=self.incisor[s].copy(),
            condyles=self.condyles[s].copy(), rest_hyoid=rest.hyoid,
            hyoid=self.hyoid[s].copy(), angles=self.angles[s].copy(),
            activation=self.activation[s].copy(), excitation=self.excitation[s].copy(),
            upper_bound=self.upper[s].copy(), helps=self.helps[s].copy(), muscle_force=self.force[s].copy(),
            muscle_active=self.active[s].copy(), muscle_passive=self.passive[s].copy(),
            muscle_length=self.length[s].copy(), contact_force=self.contact[s].copy(),
            wall_force=self.wall[s].copy(), ligament_force=self.ligament[s].copy(),
            penetration=self.penetration[s].copy(), status=status, message=message)
