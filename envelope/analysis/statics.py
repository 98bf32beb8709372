"""Statics of the jaw at a posture: the mandible (and a mobile hyoid) held still, each muscle's
force linear in its activation, the contacts as unilateral reactions.

At a posture (the mandible's and the hyoid's pose, every velocity zero) the model's own
evaluation (:func:`envelope.model.dynamics.evaluate`) gives each muscle's unit wrench on the
mandible about its centre of mass, its active force per unit activation at that length and at
rest (``F_max fL(l) fV(0)``), its passive force, gravity, the ligaments' tension and the
generalised direction (n, r x n) of every contact's push. The 6 equations of static
equilibrium of the mandible, and with a mobile hyoid the hyoid's 6 (the suprahyoids pull
both bodies; its tissue holds it to its rest pose), are linear:

    M a + G lambda + w0 (+ the bite force's wrench) = 0,   0 <= a <= 1,   lambda >= 0

with M the wrench per unit activation (every muscle), G the unit pushes of the contacts that
can react, w0 gravity, the passive muscle forces, the ligaments and the hyoid's tissue, all at
the posture. Moment rows are divided by :data:`MOMENT_ARM_M`, so that every row is in N.

What reacts (docs/force.md): every joint surface, fossa wall, distraction limit and tooth
whose gap at the posture is at most :data:`TOUCH_M` (the posture is held as it is; a contact
not touching carries nothing), and for a bite the two condyles on their articular surfaces
whatever their gap (a clenching jaw seats its condyles on the eminences). Reactions are normal
to their surfaces: no friction unless a coefficient is given (cartilage on the disc is nearly
frictionless: 0.018 in intact porcine joints, Tanaka et al. 2006, J Oral Maxillofac Surg
64:1221), then the Coulomb cone at the condyles as an inscribed pyramid of
:data:`FRICTION_EDGES` edges.

Two problems: the largest bite force along a direction at a bite point (a linear program,
solved by HiGHS) and the least effort that holds the posture (the smallest sum of squared
activations, a quadratic program: :mod:`envelope.analysis.interior_point`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np
from numba import njit

from ..control.movement import Status, Trajectory
from ..model.dynamics import Kernel, StateArrays, Workspace, evaluate
from ..model.jaw import CONTACT_NAMES, WALL_NAMES, State
from ..model.rigid import quat_to_matrix
from . import interior_point

#: an element whose gap is at most this is in contact [m]: 0.01 mm, far below the 0.2 mm the
#: penalty contacts sink under load and above the rounding of a posture read back from a CSV
TOUCH_M = 1e-5
#: moment rows are divided by this lever [m] (about the mandible's size), so that every row
#: of the equilibrium is in N and a tolerance in N means the same in each
MOMENT_ARM_M = 0.05
#: the Coulomb friction cone at the condyles as an inscribed pyramid of this many edges (its
#: tangential capacity at least cos(pi / 8) = 92 % of the cone's)
FRICTION_EDGES = 8
#: the least effort gives each reaction a cost of this share of its squared magnitude in
#: units of :data:`REACTION_UNIT_N`: it makes the reactions unique where contacts could share
#: a load in more than one way, and moves no activation by more than 1e-5 (docs/force.md)
REACTION_WEIGHT = 1e-8
REACTION_UNIT_N = 100.0
#: convergence of the interior-point solve, relative to the largest of 1 and the loads
SOLVER_TOLERANCE = 1e-9
SOLVER_ITERATIONS = 100
#: a support point counts if the solver's error is at most this (its support value then within
#: about this share of the polytope's size)
SUPPORT_ERROR = 1e-7
#: an optimum counts only if static equilibrium holds within this share of the largest force
#: (the targets of issue 24: below 1e-6 of the largest force)
RESIDUAL_SHARE = 1e-6
ELEMENT_NAMES = (*CONTACT_NAMES, *WALL_NAMES)
_SIDES = ("left", "right")


@dataclass(frozen=True)
class Posture:
    """A pose of the jaw, every velocity zero (SI, skull frame): the mandible's centre of mass
    ``p`` [m] and orientation quaternion ``q``, the hyoid's ``(p, q)`` (7,) (its rest pose
    when fixed)."""

    p: np.ndarray
    q: np.ndarray
    hyoid: np.ndarray

    @staticmethod
    def of(state: State) -> "Posture":
        """The pose of a model state (its velocities and activations dropped)."""
        return Posture(np.array(state.p, float), np.array(state.q, float),
                       np.array(state.hyoid[:7], float))

    def arrays(self, n_muscles: int) -> StateArrays:
        """The posture as kernel arrays: at rest, no activation."""
        return StateArrays(self.p.copy(), self.q.copy(), np.zeros(3), np.zeros(3),
                           np.zeros(n_muscles), np.concatenate([self.hyoid, np.zeros(6)]))


@dataclass(frozen=True)
class Equilibrium:
    """The static equilibrium of the jaw at a posture, linear in the activations ``a`` and the
    reactions ``lambda`` [N]: ``muscles @ a + reactions @ lambda + load = 0`` (rows: the
    mandible's forces [N] and moments about its centre of mass over :data:`MOMENT_ARM_M`, then
    the hyoid's when it is mobile)."""

    muscles: np.ndarray  # (rows, n) wrench per unit activation
    reactions: np.ndarray  # (rows, k) wrench per N of each reaction
    reaction_names: tuple[str, ...]  # the element of each column (repeated for friction edges)
    reaction_force: np.ndarray  # (k, 3) force on the mandible per N of each reaction
    load: np.ndarray  # (rows,) gravity, passive muscle forces, ligaments, hyoid tissue
    gain: np.ndarray  # (n,) active force per unit activation at the posture [N]
    passive: np.ndarray  # (n,) passive force at the posture [N]
    com: np.ndarray  # (3,) the mandible's centre of mass [m]
    rotation: np.ndarray  # (3, 3) its orientation
    gap: np.ndarray  # (contacts + walls,) [m] at the posture

    @property
    def rows(self) -> int:
        return self.muscles.shape[0]

    def without(self, names) -> "Equilibrium":
        """The same equilibrium without the reactions of the named elements (a tooth whose
        contact a bite force replaces)."""
        keep = [j for j, e in enumerate(self.reaction_names) if e not in set(names)]
        return replace(self, reactions=self.reactions[:, keep],
                       reaction_names=tuple(self.reaction_names[j] for j in keep),
                       reaction_force=self.reaction_force[keep])

    def force_wrench(self, points_body: np.ndarray) -> np.ndarray:
        """(rows, 3): the wrench on the mandible per N of a force along each skull axis shared
        equally by the mandible points ``points_body`` (k, 3) [m, mandible frame about the
        centre of mass]: a force f there adds ``force_wrench @ f``."""
        arm = np.mean(np.atleast_2d(points_body), axis=0) @ self.rotation.T
        out = np.zeros((self.rows, 3))
        out[:3] = np.eye(3)
        out[3:6] = np.array([[0.0, -arm[2], arm[1]], [arm[2], 0.0, -arm[0]],
                             [-arm[1], arm[0], 0.0]]) / MOMENT_ARM_M  # arm x f
        return out

    def condyle_loads(self, reaction: np.ndarray) -> np.ndarray:
        """The force on each condyle (left, right) from its joint (articular surface,
        distraction limit, fossa walls) [N], magnitudes of the summed reactions."""
        loads = np.zeros(2)
        for s, side in enumerate(_SIDES):
            at = [j for j, e in enumerate(self.reaction_names) if e.startswith(f"condyle_{side}")]
            loads[s] = float(np.linalg.norm(reaction[at] @ self.reaction_force[at])) if at \
                else 0.0
        return loads

    def residual(self, a: np.ndarray, reaction: np.ndarray,
                 extra: np.ndarray | float = 0.0) -> np.ndarray:
        """The equilibrium's residual [N] at activations ``a`` and reactions [N] (plus any
        ``extra`` wrench rows)."""
        return self.muscles @ a + self.reactions @ reaction + self.load + extra

    def force_scale(self, a: np.ndarray, reaction: np.ndarray) -> float:
        """The largest force in the balance at ``a`` and ``reaction`` [N] (muscle, passive,
        reaction, gravity): what the residual is measured against."""
        muscle = a * self.gain + self.passive
        return float(max(1.0, np.max(muscle, initial=0.0), np.max(reaction, initial=0.0),
                         np.max(np.abs(self.load))))


def equilibrium(kernel: Kernel, posture: Posture, *, seat_condyles: bool,
                friction: float = 0.0) -> Equilibrium:
    """The static equilibrium of the model ``kernel`` at ``posture``: every element in contact
    reacts (gap at most :data:`TOUCH_M`), and with ``seat_condyles`` the condyles on their
    articular surfaces whatever their gap; ``friction`` is the Coulomb coefficient at the
    articular surfaces (0: frictionless)."""
    n = kernel.muscle_max_force.shape[0]
    n_c, n_w = len(CONTACT_NAMES), len(WALL_NAMES)
    ws = Workspace.empty(n, n_c, n_w, kernel.ligament_skull.shape[0])
    x = posture.arrays(n)
    evaluate(kernel, x, ws)
    mobile = bool(kernel.hyoid_mobile)
    rows = 12 if mobile else 6
    load = np.zeros(rows)
    # everything at zero activation but the contacts, whose forces become the reactions
    load[:6] = ws.F6 - ws.contact_force @ ws.element_g[:n_c] - ws.wall_force @ \
        ws.element_g[n_c:n_c + n_w]
    muscles = np.zeros((rows, n))
    muscles[:6] = (ws.muscle_wrench * ws.muscle_gain[:, None]).T
    gain, passive = ws.muscle_gain.copy(), ws.muscle_passive.copy()
    element_g, gap = ws.element_g[:n_c + n_w].copy(), ws.gap.copy()
    if mobile:  # the hyoid's rows: its wrench is affine in the activations, read off the model
        load[6:] = ws.H6
        pulling = np.flatnonzero(kernel.muscle_on_hyoid | kernel.muscle_from_hyoid)
        muscles[6:, pulling] = _hyoid_columns(kernel, x, gain, pulling)
    R = quat_to_matrix(posture.q)
    columns, names, forces = [], [], []
    for e, name in enumerate(ELEMENT_NAMES):
        seated = seat_condyles and name in ("condyle_left", "condyle_right")
        if not (gap[e] <= TOUCH_M or seated) or (seat_condyles and name.endswith("_distraction")):
            continue  # a condyle seated on its surface is not at its distraction limit
        g = element_g[e]
        if friction > 0.0 and name in ("condyle_left", "condyle_right"):
            arm = R @ kernel.profile_point[e]
            for edge in _friction_edges(g[:3], friction):
                columns.append(np.concatenate([edge, np.cross(arm, edge)]))
                names.append(name)
                forces.append(edge)
        else:
            columns.append(g)
            names.append(name)
            forces.append(g[:3])
    reactions = np.zeros((rows, len(columns)))
    if columns:
        reactions[:6] = np.array(columns).T
    scale = _row_scale(rows)
    return Equilibrium(muscles * scale[:, None], reactions * scale[:, None], tuple(names),
                       np.array(forces).reshape(-1, 3), load * scale, gain, passive,
                       posture.p.copy(), R, gap)


@njit(cache=True)
def _hyoid_columns(kernel, x, gain, muscles):
    """The hyoid's wrench about its centre of mass per unit activation of each of
    ``muscles`` (6, m) at the posture ``x``: ``gain`` times the unit pull at the muscle's
    hyoid end (its own muscles toward their fixed origins, the suprahyoids toward their
    mandibular insertions), as :func:`envelope.model.dynamics.evaluate` applies it."""
    R = quat_to_matrix(x.q)
    Rh = quat_to_matrix(x.hyoid[3:7])
    out = np.zeros((6, muscles.shape[0]))
    for j in range(muscles.shape[0]):
        i = muscles[j]
        if kernel.muscle_on_hyoid[i]:
            arm = Rh @ kernel.muscle_insertion[i]
            pull = kernel.muscle_origin[i] - (x.hyoid[:3] + arm)
        else:  # a suprahyoid: from its hyoid origin toward its mandibular insertion
            arm = Rh @ kernel.muscle_hyoid_origin[i]
            pull = (x.p + R @ kernel.muscle_insertion[i]) - (x.hyoid[:3] + arm)
        pull /= np.sqrt(pull @ pull)
        out[:3, j] = gain[i] * pull
        out[3:, j] = gain[i] * np.cross(arm, pull)
    return out


def _row_scale(rows: int) -> np.ndarray:
    """1 for the force rows, 1 / :data:`MOMENT_ARM_M` for the moment rows."""
    return np.tile(np.r_[np.ones(3), np.full(3, 1.0 / MOMENT_ARM_M)], rows // 6)


def _friction_edges(normal: np.ndarray, mu: float) -> np.ndarray:
    """The edges ``n + mu t`` of the inscribed friction pyramid about the unit ``normal``."""
    helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
    t1 = np.cross(normal, helper)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(normal, t1)
    angles = 2.0 * math.pi * np.arange(FRICTION_EDGES) / FRICTION_EDGES
    return normal + mu * (np.cos(angles)[:, None] * t1 + np.sin(angles)[:, None] * t2)


# -- the largest bite force ---------------------------------------------------------------------

@dataclass(frozen=True)
class Bite:
    """The largest bite force along a direction at a posture and how it is made. ``status``
    is ``optimal``, ``infeasible`` (the posture cannot be held: ``force_n`` NaN) or
    ``unbounded`` (the skeleton alone carries forces along it: ``inf``)."""

    status: str
    force_n: float  # the force the teeth exert along the direction [N]
    activation: np.ndarray  # (n,)
    reaction: np.ndarray  # (k,) [N], columns of the equilibrium's reactions
    condyle_load_n: np.ndarray  # (2,) left, right
    residual_n: float  # largest equilibrium residual at the optimum [N]
    scale_n: float  # the largest force in the balance [N]


_LINPROG_STATUS = {0: "optimal", 2: "infeasible", 3: "unbounded"}


def largest_bite(eq: Equilibrium, points_body: np.ndarray, direction: np.ndarray) -> Bite:
    """The largest force ``f >= 0`` that the lower teeth at ``points_body`` (k, 3) [m,
    mandible frame; k points share it equally] exert along the unit ``direction`` (skull frame)
    with activations in [0, 1] and the reactions of ``eq`` (the object pushes back with
    ``-f direction``): a linear program, solved by HiGHS."""
    from scipy.optimize import linprog  # 0.4 s to import: not in the movements' workers

    n, k = eq.muscles.shape[1], eq.reactions.shape[1]
    bite = -eq.force_wrench(points_body) @ np.asarray(direction, float)
    A = np.hstack([eq.muscles, eq.reactions, bite[:, None]])
    c = np.zeros(n + k + 1)
    c[-1] = -1.0
    res = linprog(c, A_eq=A, b_eq=-eq.load, bounds=[(0.0, 1.0)] * n + [(0.0, None)] * (k + 1),
                  method="highs")
    status = _LINPROG_STATUS.get(res.status, "failed")
    if status != "optimal":
        force = math.inf if status == "unbounded" else math.nan
        return Bite(status, force, np.full(n, np.nan), np.full(k, np.nan),
                    np.full(2, np.nan), math.nan, math.nan)
    a, reaction, f = res.x[:n], res.x[n:n + k], float(res.x[-1])
    residual = float(np.max(np.abs(eq.residual(a, reaction, bite * f))))
    scale = max(eq.force_scale(a, reaction), f)
    return Bite(status, f, a, reaction, eq.condyle_loads(reaction), residual, scale)


def support_function(eq: Equilibrium, points_body: np.ndarray
                     ) -> Callable[[np.ndarray], np.ndarray]:
    """The support points of the force polytope at ``points_body``: a function of a unit
    direction ``u`` returning the bite force (3,) [N] that reaches farthest along it, a
    maximiser of ``u . f`` over every force the muscles can produce there in static
    equilibrium. One linear program per direction, hundreds per polytope, by the
    interior-point solver (HiGHS through scipy costs 5 ms a call, this 0.3 ms). It raises
    ValueError if the posture cannot be held, or if the skeleton carries a force along ``u``
    without bound (the force reaches :func:`force_bound`)."""
    n, k = eq.muscles.shape[1], eq.reactions.shape[1]
    bound = force_bound(eq)
    wrench = eq.force_wrench(points_body)
    # f = g - bound with 0 <= g <= 2 bound: the solver's variables are non-negative
    A = np.hstack([eq.muscles, eq.reactions * REACTION_UNIT_N, -wrench])
    b = -eq.load - wrench @ np.full(3, bound)
    upper = np.concatenate([np.ones(n), np.full(k, np.inf), np.full(3, 2.0 * bound)])
    h = np.concatenate([np.zeros(n), np.full(k, REACTION_WEIGHT), np.zeros(3)])

    def support(u: np.ndarray) -> np.ndarray:
        c = np.concatenate([np.zeros(n + k), -np.asarray(u, float) / bound])
        where = np.round(u, 3).tolist()
        try:
            x, _, _, error = interior_point.solve(A, b, h, c, upper, SOLVER_TOLERANCE,
                                                  SOLVER_ITERATIONS)
        except (np.linalg.LinAlgError, ZeroDivisionError):
            x, error = np.zeros(n + k + 3), math.inf
        f = x[-3:] - bound
        residual = eq.residual(x[:n], x[n:n + k] * REACTION_UNIT_N, -wrench @ f)
        if error > SUPPORT_ERROR or np.max(np.abs(residual)) > RESIDUAL_SHARE * bound:
            raise ValueError(f"force polytope: no static equilibrium at this posture (support "
                             f"along {where} not found)")
        if np.max(np.abs(f)) > 0.99 * bound:
            raise ValueError(f"force polytope: unbounded along {where} (the skeleton carries "
                             "the force)")
        return f

    return support


def force_bound(eq: Equilibrium) -> float:
    """A bound on the bite force [N]: twice all the muscles' active and passive forces and
    the load together (the muscles' wrench bounds what they can balance)."""
    return 2.0 * float(np.sum(eq.gain) + np.sum(eq.passive) + np.sum(np.abs(eq.load))) + 1.0


# -- the least effort that holds a posture -------------------------------------------------------

@dataclass(frozen=True)
class Holding:
    """The least muscle effort that holds a posture statically: the activations with the
    smallest sum of squares (``ok`` false, everything NaN, when none holds it)."""

    ok: bool
    activation: np.ndarray  # (n,)
    reaction: np.ndarray  # (k,) [N]
    muscle_force_n: float  # active + passive, all muscles [N]
    residual_n: float
    scale_n: float


def least_effort(eq: Equilibrium) -> Holding:
    """The activations in [0, 1] with the smallest sum of squares that, with the reactions
    (each costing :data:`REACTION_WEIGHT`), hold the posture of ``eq``: a quadratic program
    solved by :func:`envelope.analysis.interior_point.solve`."""
    n, k = eq.muscles.shape[1], eq.reactions.shape[1]
    A = np.hstack([eq.muscles, eq.reactions * REACTION_UNIT_N])
    h = np.concatenate([np.ones(n), np.full(k, REACTION_WEIGHT)])
    upper = np.concatenate([np.ones(n), np.full(k, np.inf)])
    try:
        x, _, status, _ = interior_point.solve(A, -eq.load, h, np.zeros(n + k), upper,
                                               SOLVER_TOLERANCE, SOLVER_ITERATIONS)
    except (np.linalg.LinAlgError, ZeroDivisionError):  # a singular system: nothing holds it
        return Holding(False, np.full(n, np.nan), np.full(k, np.nan), math.nan, math.nan,
                       math.nan)
    a, reaction = np.clip(x[:n], 0.0, 1.0), x[n:] * REACTION_UNIT_N
    residual = float(np.max(np.abs(eq.residual(a, reaction))))
    scale = eq.force_scale(a, reaction)
    if status != interior_point.OPTIMAL or residual > RESIDUAL_SHARE * scale:
        return Holding(False, np.full(n, np.nan), np.full(k, np.nan), math.nan, residual, scale)
    return Holding(True, a, reaction, float(np.sum(a * eq.gain + eq.passive)), residual, scale)


def holding_at(kernel: Kernel, state: State) -> Holding:
    """The least effort that holds the posture of ``state`` as it is (the elements in
    contact react; the condyles are not seated)."""
    return least_effort(equilibrium(kernel, Posture.of(state), seat_condyles=False))


def holding_columns(holding: Holding | None, muscle_names: list[str]) -> dict[str, float]:
    """``holding_muscle_force_n`` and ``holding_activation_<muscle>`` of a border or envelope
    row (NaN for a movement that did not settle, or a posture nothing holds)."""
    if holding is None or not holding.ok:
        return {"holding_muscle_force_n": math.nan,
                **{f"holding_activation_{m}": math.nan for m in muscle_names}}
    return {"holding_muscle_force_n": holding.muscle_force_n,
            **{f"holding_activation_{m}": float(a)
               for m, a in zip(muscle_names, holding.activation)}}


def movement_holding(m: Trajectory, kernel: Kernel) -> dict[str, float]:
    """The holding columns of a movement's row: the least effort that holds its end posture
    once it has settled (reached its goal or stopped on the border), NaN otherwise."""
    settled = m.status in (Status.REACHED, Status.STOPPED)
    return holding_columns(holding_at(kernel, m.end_state) if settled else None,
                           m.muscle_names)
