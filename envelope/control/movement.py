"""One goal-directed movement: controller + dynamics + time stepping -> :class:`Trajectory`.

The jaw starts at rest (closed, resting tone). At every control instant the controller builds
and solves its LP, the excitations are held over the control interval while the integrator
advances, and one output sample is recorded. The movement ends when the incisor has reached the
goal (within ``reach_tolerance_mm`` and slower than ``still_speed_mm_per_s``), when it has been
still (within ``still_distance_mm`` over the last ``still_window_s``: stopped on the workspace
border), when ``duration_s`` is over, or when something fails (status and message say what).
"""

from __future__ import annotations

import logging
import math
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from enum import Enum
from typing import Iterator, NamedTuple

import numpy as np

from ..compiled import jit
from ..model.dynamics import advance, body_point, evaluate
from ..model.jaw import CONTACT_NAMES, TOOTH_CONTACTS, WALL_NAMES, JawModel, State
from ..model.rigid import orientation_angles
from . import lp, simplex


log = logging.getLogger(__name__)
#: logged (INFO, logger ``envelope``) when a movement is still being prepared after
#: :data:`COMPILE_NOTICE_S` in a process that has not run one yet: numba compiling the model
COMPILING = "compiling the model (first run only, a minute or two)"
#: loading the compiled model from numba's cache takes about a second, compiling it a minute
COMPILE_NOTICE_S = 3.0


class Status(str, Enum):
    REACHED = "reached"
    STOPPED = "stopped"  # still on the workspace border short of the goal
    NOT_SETTLED = "not_settled"  # time over while still moving
    DIVERGED = "diverged"
    LP_FAILED = "lp_failed"


_TOOTH_FIRST, _TOOTH_END = TOOTH_CONTACTS.start, TOOTH_CONTACTS.stop
#: how the compiled loop ends, the index of its :class:`Status` in :data:`STATUSES`
REACHED, STOPPED, NOT_SETTLED, DIVERGED, LP_FAILED = range(5)
STATUSES = (Status.REACHED, Status.STOPPED, Status.NOT_SETTLED, Status.DIVERGED,
            Status.LP_FAILED)


@dataclass
class Trajectory:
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
    tooth_gap: np.ndarray  # (k,) smallest gap of a lower tooth point to its upper surface [m]
    status: Status
    message: str
    end_state: State  # the jaw where the movement ended (to continue from)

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

    @property
    def path_overshoot(self) -> float:
        """How much farther from rest the incisor went along its path than where it stopped
        [m]: 0 for a movement that never passed its end point."""
        reach = np.linalg.norm(self.displacement, axis=1)
        return float(reach.max() - reach[-1])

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


class StopRules(NamedTuple):
    """When a movement ends (SI; from the config's ``[simulation]``)."""

    reach_tolerance: float  # m
    still_speed: float  # m/s
    still_distance: float  # m
    window: int  # control instants in the settle window
    settle_spread: float  # m: largest hunting about the settled point
    max_displacement: float  # m: beyond this the movement diverged
    max_penetration: float  # m


class Task(NamedTuple):
    """What a movement is asked (SI, skull frame): the incisor's goal and rest positions [m]
    (the divergence guard is measured from rest) and the incisor and condyle points in the
    mandible frame [m]."""

    goal: np.ndarray  # (3,)
    rest: np.ndarray  # (3,)
    incisor_body: np.ndarray  # (3,)
    condyle_body: np.ndarray  # (2, 3)


class Clock(NamedTuple):
    """The time grid of a movement: at most ``n_ctrl`` control intervals of ``nsub``
    integration steps of ``dt`` [s] from ``t0`` [s], or of ``slow_nsub`` steps where the
    incisor and the hyoid moved slower than ``slow_speed`` [m/s] over the last interval and
    move so now; with ``stop_early`` it ends when it settles or reaches the goal."""

    n_ctrl: int
    nsub: int
    dt: float
    stop_early: bool
    t0: float
    slow_nsub: int
    slow_speed: float


class Samples(NamedTuple):
    """Preallocated per-control-instant arrays of a movement (SI, skull frame)."""

    time: np.ndarray  # (K,)
    incisor: np.ndarray  # (K, 3)
    condyles: np.ndarray  # (K, 2, 3)
    hyoid: np.ndarray  # (K, 3)
    angles: np.ndarray  # (K, 3)
    activation: np.ndarray  # (K, n)
    excitation: np.ndarray
    upper: np.ndarray  # (K, n) bool
    helps: np.ndarray  # (K, n) bool
    force: np.ndarray  # (K, n)
    active: np.ndarray
    passive: np.ndarray
    length: np.ndarray
    contact: np.ndarray  # (K, c)
    wall: np.ndarray  # (K, w)
    ligament: np.ndarray  # (K, l)
    penetration: np.ndarray  # (K,)
    tooth_gap: np.ndarray  # (K,) smallest tooth gap (<= 0 in contact)

    @staticmethod
    def empty(size: int, n: int, n_lig: int) -> "Samples":
        f = np.zeros
        return Samples(f(size), f((size, 3)), f((size, 2, 3)), f((size, 3)), f((size, 3)),
                      f((size, n)), f((size, n)), f((size, n), np.bool_),
                      f((size, n), np.bool_), f((size, n)), f((size, n)), f((size, n)),
                      f((size, n)), f((size, len(CONTACT_NAMES))), f((size, len(WALL_NAMES))),
                      f((size, n_lig)), f(size), f(size))


@jit
def _record(rec, i, t, x, task, u, A, W, ws):
    """Store sample ``i`` at time ``t``: the state ``x`` and the evaluation ``ws`` at it, the
    excitations ``u``, the LP's decision ``A`` and objective ``W``."""
    p, a, hyoid = x.p, x.a, x.hyoid
    incisor_body, condyle_body = task.incisor_body, task.condyle_body
    R = ws.rotation
    rec.time[i] = t
    for k in range(3):
        rec.incisor[i, k] = p[k] + R[k, 0] * incisor_body[0] + R[k, 1] * incisor_body[1] \
            + R[k, 2] * incisor_body[2]
        for s in range(2):
            rec.condyles[i, s, k] = p[k] + R[k, 0] * condyle_body[s, 0] \
                + R[k, 1] * condyle_body[s, 1] + R[k, 2] * condyle_body[s, 2]
    rec.hyoid[i] = hyoid[:3]
    az, el, roll = orientation_angles(R)
    rec.angles[i, 0], rec.angles[i, 1], rec.angles[i, 2] = az, el, roll
    rec.activation[i] = a
    rec.excitation[i] = u
    rec.upper[i] = A >= 1.0 - 1e-9  # asked for the upper bound
    wrench = ws.muscle_wrench
    for m in range(a.shape[0]):  # would pull toward the goal if it could
        rec.helps[i, m] = (wrench[m, 0] * W[0] + wrench[m, 1] * W[1] + wrench[m, 2] * W[2]
                           + wrench[m, 3] * W[3] + wrench[m, 4] * W[4]
                           + wrench[m, 5] * W[5]) > 0.0
    rec.force[i] = ws.muscle_force
    rec.active[i] = ws.muscle_active
    rec.passive[i] = ws.muscle_passive
    rec.length[i] = ws.muscle_length
    rec.contact[i] = ws.contact_force
    rec.wall[i] = ws.wall_force
    rec.ligament[i] = ws.ligament_force
    rec.penetration[i] = max(0.0, -np.min(ws.gap))
    rec.tooth_gap[i] = np.min(ws.gap[_TOOTH_FIRST:_TOOTH_END])


@jit
def _settled(incisor, k, window, drift, spread):
    """Whether the incisor has settled at sample ``k``: the mean of its last ``window``
    samples lies within ``drift`` of the mean of the ``window`` before, and no sample of the
    last window strays more than ``spread`` from that mean (at rest, or hunting about a
    fixed point by less than ``spread``)."""
    if k + 1 < 2 * window:
        return False
    now0 = now1 = now2 = 0.0  # the means of the last window and of the one before
    before0 = before1 = before2 = 0.0
    for j in range(k + 1 - window, k + 1):
        now0, now1, now2 = now0 + incisor[j, 0], now1 + incisor[j, 1], now2 + incisor[j, 2]
        b = j - window
        before0, before1, before2 = (before0 + incisor[b, 0], before1 + incisor[b, 1],
                                     before2 + incisor[b, 2])
    now0, now1, now2 = now0 / window, now1 / window, now2 / window
    d0, d1, d2 = now0 - before0 / window, now1 - before1 / window, now2 - before2 / window
    if d0 * d0 + d1 * d1 + d2 * d2 > drift * drift:
        return False
    for j in range(k + 1 - window, k + 1):
        d0, d1, d2 = incisor[j, 0] - now0, incisor[j, 1] - now1, incisor[j, 2] - now2
        if d0 * d0 + d1 * d1 + d2 * d2 > spread * spread:
            return False
    return True


@jit(inline="always")
def _distance(a, b):
    """The distance between the points ``a`` and ``b`` (3,) [m]."""
    d0, d1, d2 = a[0] - b[0], a[1] - b[1], a[2] - b[2]
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


@jit
def _slow(rec, i, x, R, incisor_body, distance, interval):
    """Whether the jaw is slow at control instant ``i`` (the state ``x``, its rotation ``R``):
    the incisor and the hyoid moved less than ``distance`` [m] over the last control interval
    [s], and the incisor's velocity now would carry it less far over the next."""
    if distance <= 0.0:
        return False
    for track in (rec.incisor, rec.hyoid):
        d0, d1, d2 = track[i, 0] - track[i - 1, 0], track[i, 1] - track[i - 1, 1], \
            track[i, 2] - track[i - 1, 2]
        if d0 * d0 + d1 * d1 + d2 * d2 >= distance * distance:
            return False
    _, _, _, u0, u1, u2, _, _, _ = body_point(R, x.p, x.v, x.w, incisor_body[0],
                                              incisor_body[1], incisor_body[2])
    return (u0 * u0 + u1 * u1 + u2 * u2) * interval * interval < distance * distance


@jit
def _run(kernel, x, task, ctl, stop, clock, rec, ws, lw):
    """The whole movement in compiled code from the state ``x`` (at time ``clock.t0``): at each
    control instant evaluate the model, build and solve the LP (in ``lw``, an
    :class:`~envelope.control.lp.LPWork`), record, test the stop rules, then hold the
    excitations over the control interval, for at most ``clock.n_ctrl`` intervals. Returns
    (samples recorded, how it ended (:data:`STATUSES`), LP status)."""
    tau_a, tau_d = kernel.activation_time_constant, kernel.deactivation_time_constant
    interval = clock.nsub * clock.dt
    t = clock.t0
    A, W, u = lw.A, lw.W, lw.u
    for i in range(clock.n_ctrl + 1):
        evaluate(kernel, x, ws)
        lp.fill_problem(kernel, x, task.incisor_body, task.goal, ctl, ws, lw)
        lp_status = lp.choose_into(ctl, kernel, ws, lw)
        if lp_status != simplex.OPTIMAL:
            A[:] = 0.0
            _record(rec, i, t, x, task, np.zeros(x.a.shape[0]), A, W, ws)
            return i + 1, LP_FAILED, lp_status
        lp.excitations(x.a, lw.a_lo, lw.a_hi, A, ctl.horizon, tau_a, tau_d, u)
        lp.apply_synergy(u, ctl.followers, ctl.leaders, ctl.synergy_gain)
        _record(rec, i, t, x, task, u, A, W, ws)
        c = rec.incisor[i]
        if not (math.isfinite(c[0]) and math.isfinite(c[1]) and math.isfinite(c[2])
                and _distance(c, task.rest) < stop.max_displacement
                and rec.penetration[i] < stop.max_penetration):
            return i + 1, DIVERGED, lp_status
        reached = _distance(c, task.goal) <= stop.reach_tolerance
        settled = _settled(rec.incisor, i, stop.window, stop.still_distance, stop.settle_spread)
        if clock.stop_early and i > 0:
            if reached and _distance(c, rec.incisor[i - 1]) / interval <= stop.still_speed:
                return i + 1, REACHED, lp_status
            if settled:
                return i + 1, REACHED if reached else STOPPED, lp_status
        if i == clock.n_ctrl:
            return i + 1, REACHED if reached else (STOPPED if settled else NOT_SETTLED), \
                lp_status
        if i > 0 and _slow(rec, i, x, ws.rotation, task.incisor_body,
                           clock.slow_speed * interval, interval):
            advance(kernel, x, u, interval / clock.slow_nsub, clock.slow_nsub, True, ws)
        else:
            advance(kernel, x, u, clock.dt, clock.nsub, True, ws)
        t += interval
    return clock.n_ctrl + 1, NOT_SETTLED, simplex.OPTIMAL  # not reached: the last returns


def stop_rules(jaw: JawModel) -> StopRules:
    """The compiled stop rules of ``jaw``'s config."""
    sim, ctl = jaw.config.simulation, jaw.config.controller
    return StopRules(reach_tolerance=sim.reach_tolerance_m, still_speed=sim.still_speed_m_per_s,
                     still_distance=sim.still_distance_m,
                     window=int(round(sim.still_window_s / ctl.control_interval_s)),
                     settle_spread=sim.settle_spread_m,
                     max_displacement=sim.divergence_displacement_m,
                     max_penetration=sim.divergence_penetration_m)


def compiled() -> bool:
    """Whether the movement loop is compiled (or loaded from numba's cache) in this process."""
    return bool(_run.signatures)


@contextmanager
def compile_notice() -> Iterator[None]:
    """Log :data:`COMPILING` if what runs inside is not done after :data:`COMPILE_NOTICE_S`
    while the movement loop is not compiled in this process yet (numba compiles it on first
    use, or loads it from its cache on disk)."""
    if compiled():  # nothing to wait for
        yield
        return
    timer = threading.Timer(COMPILE_NOTICE_S, log.info, (COMPILING,))
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


def prepare(jaw: JawModel) -> None:
    """Compile the movement loop in this process (or load it from numba's cache), with the
    compile notice: one control instant from rest. The driver of a run calls it before fanning
    out, so that its workers find the compiled model in the cache."""
    simulate(jaw, np.zeros(3), jaw.config.controller.control_interval_s, stop_early=False)


def simulate(jaw: JawModel, goal_m: np.ndarray, duration_s: float | None = None,
             stop_early: bool = True, start: State | None = None,
             time_step_s: float | None = None) -> Trajectory:
    """Run one movement toward ``goal_m``, a displacement [m] of the incisor from rest.

    It starts at rest, or from ``start`` (the ``end_state`` of an earlier movement: a second
    goal for the same jaw, its clock running on); displacements are from rest either way.
    ``time_step_s`` is the step of its fast phases (default: the config's
    ``simulation.time_step_s``; the envelope's movements take ``envelope_time_step_s``).
    The first movement of a process compiles the model (:func:`compile_notice`).
    """
    with compile_notice():
        return _simulate(jaw, goal_m, duration_s, stop_early, start, time_step_s)


def _simulate(jaw: JawModel, goal_m: np.ndarray, duration_s: float | None, stop_early: bool,
              start: State | None, time_step_s: float | None) -> Trajectory:
    cfg = jaw.config
    ctl, sim = cfg.controller, cfg.simulation
    duration = sim.duration_s if duration_s is None else duration_s
    goal_m = np.asarray(goal_m, dtype=float)
    rest = jaw.snapshot(jaw.settle_rest())
    state = jaw.settle_rest() if start is None else start.copy()
    step = sim.time_step_s if time_step_s is None else time_step_s
    nsub = max(1, int(round(ctl.control_interval_s / step)))
    dt = ctl.control_interval_s / nsub
    # a movement still moving at the nominal duration gets the extension (when stopping early)
    total = duration + (sim.extension_s if stop_early else 0.0)
    n_ctrl = int(math.ceil(total / ctl.control_interval_s - 1e-9))
    rec = Samples.empty(n_ctrl + 1, jaw.n_muscles, len(jaw.ligament_names))
    task = Task(goal=rest.incisor + goal_m, rest=rest.incisor, incisor_body=jaw.incisor_body,
                condyle_body=jaw.condyle_body)
    slow_nsub = max(1, int(round(ctl.control_interval_s / sim.slow_time_step_s)))
    clock = Clock(n_ctrl=n_ctrl, nsub=nsub, dt=dt, stop_early=stop_early, t0=state.t,
                  slow_nsub=min(slow_nsub, nsub), slow_speed=sim.slow_speed_m_per_s)
    ws = jaw.workspace()
    k, code, lp_status = _run(jaw.kernel, state.arrays(), task, lp.control_params(jaw),
                              stop_rules(jaw), clock, rec, ws,
                              lp.lp_work(jaw.n_muscles, ws.element_g.shape[0]))
    state.t = float(rec.time[k - 1])
    status = STATUSES[code]
    t_end = rec.time[k - 1]
    message = {
        Status.REACHED: "within the reach tolerance and at rest" if k <= n_ctrl
        else "within the reach tolerance at the end",
        Status.STOPPED: f"settled short of the goal (mean moved less than "
                        f"{sim.still_distance_m * 1000:g} mm between two {sim.still_window_s:g} s "
                        f"windows, within {sim.settle_spread_m * 1000:g} mm of it)",
        Status.NOT_SETTLED: f"still moving after {total:g} s",
        Status.DIVERGED: f"t = {t_end:.4f} s: state not finite, incisor beyond "
                         f"{sim.divergence_displacement_m * 1000:g} mm or a contact deeper "
                         f"than {sim.divergence_penetration_m * 1000:g} mm",
        Status.LP_FAILED: f"t = {t_end:.4f} s: control LP "
                          f"{simplex.STATUS_MESSAGES[lp_status]}",
    }[status]
    s = slice(0, k)
    return Trajectory(
        muscle_names=list(jaw.muscle_names), ligament_names=list(jaw.ligament_names),
        goal=goal_m, rest_incisor=rest.incisor,
        rest_condyles=np.array([rest.condyle_left, rest.condyle_right]),
        time=rec.time[s].copy(), incisor=rec.incisor[s].copy(),
        condyles=rec.condyles[s].copy(), rest_hyoid=rest.hyoid, hyoid=rec.hyoid[s].copy(),
        angles=rec.angles[s].copy(), activation=rec.activation[s].copy(),
        excitation=rec.excitation[s].copy(), upper_bound=rec.upper[s].copy(),
        helps=rec.helps[s].copy(), muscle_force=rec.force[s].copy(),
        muscle_active=rec.active[s].copy(), muscle_passive=rec.passive[s].copy(),
        muscle_length=rec.length[s].copy(), contact_force=rec.contact[s].copy(),
        wall_force=rec.wall[s].copy(), ligament_force=rec.ligament[s].copy(),
        penetration=rec.penetration[s].copy(), tooth_gap=rec.tooth_gap[s].copy(),
        status=status, message=message,
        end_state=state)
