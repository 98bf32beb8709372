"""The goal-directed muscle controller of Koolstra & van Eijden (2001), as a linear program.

At each control instant every muscle ``i`` can, within the horizon ``h`` (0.1 s), reach any
activation between ``a_lo = a e^(-h/tau_d)`` (complete deactivation) and
``a_hi = 1 - (1 - a) e^(-h/tau_a)`` (complete activation); at its present length and velocity
its force is then ``F_i = F_lo,i + A_i (F_hi,i - F_lo,i)`` with ``0 <= A_i <= 1``. The resultant
wrench on the mandible about its centre of mass (skull frame; forces [N], moments [N m]) is

    R = R_0 + sum_i g_i (F_hi,i - F_lo,i) A_i,     g_i = (e_i, r_i x e_i),

with R_0 everything that the decision does not change (gravity, contacts, ligaments, muscles at
F_lo). The controller maximises ``W . R`` over A, where W comes from the incisor error
``d - c`` (goal minus incisor; optionally minus ``T_v`` times the incisor velocity):

* ``paper`` (method.md section 3, signs derived for x anterior, y left, z superior)::

      W = (a dx, b dy, g dz, 0, -e dz / L, d dy / L)

  R_x, R_y, R_z push the incisor along +x, +y, +z: each rewarded by the error along it. The
  azimuth moment M_z > 0 turns the chin (ahead of the centre of mass) to the left (+y): rewarded
  by dy. The elevation moment M_y > 0 (about the left axis) lowers the chin: rewarded by -dz.
  Roll M_x moves the incisor in no single direction: weight 0. L (``moment_length_scale_mm``)
  converts moments into force-like terms; it is a modelling choice (docs/controller.md).
* ``incisor_acceleration`` (unit-free): W . R is the acceleration of the incisor point toward
  the goal, ``(d - c) . (F / m + (I^-1 M) x r)``, i.e. W = (e / m, I^-1 (r x e)).

LP forms (``controller.lp``; docs/controller.md derives and compares them):

* ``bounds_only`` (the 2001 paper): only the activation bounds. Separable: A_i = 1 where its
  objective coefficient is positive, else 0, exactly.
* ``contact_aware`` (the default): the paper's LP plus one row per loaded contact (condyles on
  their articular surface and distraction limit, teeth, fossa walls) and taut ligament, which
  forbids the decision from accelerating that element's point into its surface (or along its
  stretch) more than the decision-free state already does. A contact reacts at once to a push
  into it, so such a push does not accelerate the jaw; without the rows the LP counts it as
  useful and jams the jaw on its teeth and eminences (the forward components of the closers).
* ``roll_limited``: the paper's LP with |roll moment of R| <= ``roll_moment_limit_n_m``.

Every form is solved by compiled code: the closed form, or the bounded-variable simplex of
:mod:`envelope.control.simplex` (checked against HiGHS in the tests). The movement loop builds
and solves the LP in the preallocated arrays of an :class:`LPWork`, each simplex started from
the previous control instant's optimal basis where that is still primal feasible
(:func:`choose_into`): the same optimum, usually without a pivot.
"""

from __future__ import annotations

import math

from typing import NamedTuple

import numpy as np

from ..compiled import jit
from ..config.schema import LPForm, Objective
from ..model.jaw import CONTACT_NAMES, TOOTH_CONTACTS, WALL_NAMES, JawModel
from ..model.muscle import excitation_for
from ..model.rigid import inverse3_into, world_inertia_into
from . import simplex

#: the objectives and LP forms as the compiled code knows them
PAPER, INCISOR_ACCELERATION = 0, 1
BOUNDS_ONLY, CONTACT_AWARE, ROLL_LIMITED = 0, 1, 2
OBJECTIVE_CODES = {Objective.PAPER: PAPER, Objective.INCISOR_ACCELERATION: INCISOR_ACCELERATION}
LP_CODES = {LPForm.BOUNDS_ONLY: BOUNDS_ONLY, LPForm.CONTACT_AWARE: CONTACT_AWARE,
            LPForm.ROLL_LIMITED: ROLL_LIMITED}
#: how the ``contact_aware`` LP treats a loaded element (docs/controller.md)
NO_PUSH, GLIDING = 1, 2


class ControlParams(NamedTuple):
    """The controller's settings as compiled-code values (from the config's ``[controller]``
    and the hyoid synergy)."""

    objective: int  # PAPER or INCISOR_ACCELERATION
    lp_form: int  # BOUNDS_ONLY, CONTACT_AWARE or ROLL_LIMITED
    weights: np.ndarray  # (5,) x, y, z, azimuth, elevation
    moment_scale: float  # m
    velocity_feedback: float  # s
    horizon: float  # s
    roll_limit: float  # N m
    followers: np.ndarray  # (sides, k) int, -1 padded
    leaders: np.ndarray
    synergy_gain: float
    kinds: np.ndarray  # (contacts + walls + ligaments,) NO_PUSH or GLIDING
    floor: np.ndarray  # (n,) activation kept whatever the decision (resting tone)
    effort: float  # the contact_aware LP's force cost per unit of the incisor error


def control_params(jaw: JawModel) -> ControlParams:
    """The compiled controller settings of ``jaw``'s config."""
    ctl = jaw.config.controller
    return ControlParams(
        objective=OBJECTIVE_CODES[ctl.objective], lp_form=LP_CODES[ctl.lp],
        weights=np.array(ctl.weights, dtype=float), moment_scale=ctl.moment_length_scale_m,
        velocity_feedback=ctl.velocity_feedback_s, horizon=ctl.horizon_s,
        roll_limit=ctl.roll_moment_limit_n_m, followers=jaw.synergy_followers,
        leaders=jaw.synergy_leaders, synergy_gain=jaw.synergy_gain,
        kinds=element_kinds(len(jaw.ligament_names)),
        floor=jaw.tone if ctl.keep_tone else np.zeros(jaw.n_muscles),
        effort=ctl.effort_weight)


def element_kinds(n_ligaments: int) -> np.ndarray:
    """The kind of every element (contacts, walls, ligaments in kernel order): the teeth are
    :data:`NO_PUSH`, the joint surfaces, fossa walls and ligaments :data:`GLIDING`."""
    kinds = np.full(len(CONTACT_NAMES) + len(WALL_NAMES) + n_ligaments, GLIDING)
    kinds[TOOTH_CONTACTS] = NO_PUSH
    return kinds


class LPWork(NamedTuple):
    """Preallocated arrays of the control LP, once per movement: the problem (filled by
    :func:`fill_problem`), the ``contact_aware`` rows over at most every element (contacts,
    walls, ligaments: a row and a reaction column each), the simplex's tableau and the last
    optimal basis to start the next solve from (:func:`choose_into`)."""

    cols: np.ndarray  # (6, n) wrench per unit decision [N, N m]
    fixed: np.ndarray  # (6,) decision-free resultant [N, N m]
    W: np.ndarray  # (6,) objective vector
    a_lo: np.ndarray  # (n,) reachable activation bounds
    a_hi: np.ndarray
    A: np.ndarray  # (n,) the decision, muscle factors in [0, 1]
    u: np.ndarray  # (n,) the excitations that realise it
    inv_inertia: np.ndarray  # (3, 3) its inverse inertia in the skull frame [1/(kg m^2)]
    scratch: np.ndarray  # (3, 3)
    mg: np.ndarray  # (6,) M^-1 g of one element
    c: np.ndarray  # (n + E,) objective over x = (A, lambda)
    G: np.ndarray  # (E, n + E) rows G x <= h
    h: np.ndarray  # (E,)
    upper: np.ndarray  # (n + E,) bounds of x
    rows: np.ndarray  # (E,) int64: the element of each row
    reactions: np.ndarray  # (E,) int64: the element of each reaction column
    row_of: np.ndarray  # (E,) int64: each element's row, -1 if none
    reaction_of: np.ndarray  # (E,) int64: each element's reaction column, -1 if none
    tableau: simplex.Tableau
    basis: np.ndarray  # (E,) int64: the last optimal basis, as ids that do not depend on
    #                   which elements are loaded: muscle i is i, the reaction of element e
    #                   n + e, the slack of its row n + E + e
    size: np.ndarray  # (1,) int64: its number of rows, -1 when there is none to start from
    was_row: np.ndarray  # (E,) bool: the elements that had a row then
    was_upper: np.ndarray  # (n,) bool: the muscles at their upper bound then


@jit
def lp_work(n, n_elements):
    """An :class:`LPWork` for ``n`` muscles and ``n_elements`` contacts, walls and
    ligaments, with no basis to start from."""
    E = max(n_elements, 2)  # the roll_limited form has two rows
    return LPWork(np.zeros((6, n)), np.zeros(6), np.zeros(6), np.zeros(n), np.zeros(n),
                  np.zeros(n), np.zeros(n), np.zeros((3, 3)), np.zeros((3, 3)),
                  np.zeros(6), np.zeros(n + E), np.zeros((E, n + E)),
                  np.zeros(E), np.zeros(n + E), np.zeros(E, dtype=np.int64),
                  np.zeros(E, dtype=np.int64), np.zeros(E, dtype=np.int64),
                  np.zeros(E, dtype=np.int64), simplex.tableau(E, n + E),
                  np.zeros(E, dtype=np.int64), np.full(1, -1, dtype=np.int64),
                  np.zeros(E, dtype=np.bool_), np.zeros(n, dtype=np.bool_))


@jit
def _work_for(cols, fixed, W, n_elements):
    """A fresh :class:`LPWork` holding the problem ``(cols, fixed, W)`` (the cold solves of
    :func:`choose` and :func:`unilateral_rows`)."""
    lw = lp_work(cols.shape[1], n_elements)
    lw.cols[:] = cols
    lw.fixed[:] = fixed
    lw.W[:] = W
    return lw


@jit
def control_problem(kernel, x, incisor_body, goal, ctl, ws):
    """Build the control LP at the state ``x`` (:class:`~envelope.model.dynamics.StateArrays`)
    toward the incisor position ``goal`` [m] from what :func:`~envelope.model.dynamics.
    evaluate` left in ``ws`` at it (the wrench, the muscles' unit wrenches and gains), with
    the settings ``ctl`` (:class:`ControlParams`).

    Returns ``(cols, fixed, W, a_lo, a_hi)``: the wrench per unit decision ``cols`` (6, n), the
    decision-free resultant ``fixed`` (6, every muscle at its lower bound), the objective
    vector ``W`` (6) and the reachable activation bounds (fresh arrays; :func:`fill_problem`
    writes them into an :class:`LPWork`).
    """
    lw = lp_work(x.a.shape[0], 0)
    fill_problem(kernel, x, incisor_body, goal, ctl, ws, lw)
    return lw.cols, lw.fixed, lw.W, lw.a_lo, lw.a_hi


@jit
def fill_problem(kernel, x, incisor_body, goal, ctl, ws, lw):
    """:func:`control_problem` into ``lw.cols``, ``lw.fixed``, ``lw.W``, ``lw.a_lo`` and
    ``lw.a_hi`` (an :class:`LPWork`)."""
    p, v, w, a = x.p, x.v, x.w, x.a
    F6, muscle_wrench, muscle_gain = ws.F6, ws.muscle_wrench, ws.muscle_gain
    horizon, weights, moment_scale, floor = ctl.horizon, ctl.weights, ctl.moment_scale, ctl.floor
    tau_a, tau_d = kernel.activation_time_constant, kernel.deactivation_time_constant
    cols, fixed, W, a_lo, a_hi = lw.cols, lw.fixed, lw.W, lw.a_lo, lw.a_hi
    decay_d, decay_a = math.exp(-horizon / tau_d), math.exp(-horizon / tau_a)
    n = a.shape[0]
    for i in range(n):
        a_lo[i] = floor[i] + max(a[i] - floor[i], 0.0) * decay_d
        a_hi[i] = 1.0 - (1.0 - a[i]) * decay_a
    # muscle force is linear in activation at the present length and velocity
    for k in range(6):
        fixed[k] = F6[k]
    for i in range(n):
        span = muscle_gain[i] * (a_hi[i] - a_lo[i])
        above = muscle_gain[i] * (a[i] - a_lo[i])
        for k in range(6):
            cols[k, i] = muscle_wrench[i, k] * span
            fixed[k] -= muscle_wrench[i, k] * above
    R = ws.rotation  # the evaluation's, at this state
    r0 = R[0, 0] * incisor_body[0] + R[0, 1] * incisor_body[1] + R[0, 2] * incisor_body[2]
    r1 = R[1, 0] * incisor_body[0] + R[1, 1] * incisor_body[1] + R[1, 2] * incisor_body[2]
    r2 = R[2, 0] * incisor_body[0] + R[2, 1] * incisor_body[1] + R[2, 2] * incisor_body[2]
    # the incisor error (goal - incisor - T_v incisor velocity) [m]
    vf = ctl.velocity_feedback
    e0 = goal[0] - (p[0] + r0) - vf * (v[0] + (w[1] * r2 - w[2] * r1))
    e1 = goal[1] - (p[1] + r1) - vf * (v[1] + (w[2] * r0 - w[0] * r2))
    e2 = goal[2] - (p[2] + r2) - vf * (v[2] + (w[0] * r1 - w[1] * r0))
    if ctl.objective == PAPER:
        W[0] = weights[0] * e0
        W[1] = weights[1] * e1
        W[2] = weights[2] * e2
        W[3] = 0.0
        W[4] = -weights[4] * e2 / moment_scale
        W[5] = weights[3] * e1 / moment_scale
    else:
        ew0, ew1, ew2 = weights[0] * e0, weights[1] * e1, weights[2] * e2
        W[0], W[1], W[2] = ew0 / kernel.mass, ew1 / kernel.mass, ew2 / kernel.mass
        Ii = _inverse_world_inertia(R, kernel.inertia_body, lw.scratch, lw.inv_inertia)
        m0, m1, m2 = r1 * ew2 - r2 * ew1, r2 * ew0 - r0 * ew2, r0 * ew1 - r1 * ew0
        for k in range(3):
            W[3 + k] = Ii[k, 0] * m0 + Ii[k, 1] * m1 + Ii[k, 2] * m2


@jit(inline="always")
def _inverse_world_inertia(R, inertia_body, M, out):
    """``(R I_body R^T)^-1`` [1/(kg m^2)] into ``out``, returned, with ``M`` (3, 3) as
    scratch."""
    world_inertia_into(R, inertia_body, M)
    inverse3_into(M, out)
    return out


@jit
def unilateral_rows(kernel, ws, cols, fixed, W, kinds, effort):
    """The ``contact_aware`` LP: objective ``c`` and rows ``G x <= h`` over x = (A, lambda).

    An element with generalised direction g = (n, r x n) (``ws.element_g``: its push or pull on
    the mandible, n unit, r its point about the centre of mass) gives its point the
    acceleration ``s = g^T M^-1 R`` along n, M = diag(m, m, m, I) at the present orientation
    (velocity terms left out; the orientation is the evaluation's, ``ws.rotation``). Each
    loaded element (``kinds``: :data:`NO_PUSH` or
    :data:`GLIDING`) has the row ``s(A, lambda) >= min(0, s(0, 0))``: the decision may
    accelerate the point away from the surface freely, but into it no more than the
    decision-free state already does (so x = 0 is always feasible and h >= 0). A gliding
    element also reacts: its extra force lambda >= 0 along n enters R, so that a push into it
    is taken up and what it does along the surface remains; lambda costs the objective what it
    would add toward the goal at least, so the LP never buys a reaction it does not need. A
    small effort cost (``effort`` times the incisor error times each muscle's force range;
    ``controller.effort_weight``) picks, of equally good patterns, the one with the least
    force: the optimum is then unique in every muscle that pulls on the mandible, and
    mirror-image problems get mirror-image patterns. A muscle with no force on it (the hyoid's
    own, or one without active force at its length) has a zero column: any value is optimal,
    and the solvers leave it at 0.

    Returns fresh ``(c, G, h, upper)``; :func:`fill_rows` writes them into an :class:`LPWork`.
    """
    n = cols.shape[1]
    lw = _work_for(cols, fixed, W, ws.element_g.shape[0])
    m, k = fill_rows(kernel, ws, kinds, effort, lw)
    return (lw.c[:n + k].copy(), lw.G[:m, :n + k].copy(), lw.h[:m].copy(),
            lw.upper[:n + k].copy())


@jit
def fill_rows(kernel, ws, kinds, effort, lw):
    """:func:`unilateral_rows` from the problem in ``lw`` (:func:`fill_problem`) into
    ``lw.c[:n + k]``, ``lw.G[:m, :n + k]``, ``lw.h[:m]`` and ``lw.upper[:n + k]``, the
    elements of the rows and reaction columns into ``lw.rows[:m]`` and ``lw.reactions[:k]``.
    Returns ``(m, k)``."""
    cols, fixed, W = lw.cols, lw.fixed, lw.W
    n = cols.shape[1]
    element_g, profile_force = ws.element_g, ws.contact_force
    wall_force, ligament_force = ws.wall_force, ws.ligament_force
    n_p, n_w = profile_force.shape[0], wall_force.shape[0]
    rows, reactions, row_of, reaction_of = lw.rows, lw.reactions, lw.row_of, lw.reaction_of
    m = k = 0
    for e in range(element_g.shape[0]):
        load = (profile_force[e] if e < n_p else wall_force[e - n_p] if e < n_p + n_w
                else ligament_force[e - n_p - n_w])
        row_of[e] = reaction_of[e] = -1
        if load > 0.0:
            rows[m] = e
            row_of[e] = m
            m += 1
    for r in range(m):
        if kinds[rows[r]] == GLIDING:
            reactions[k] = rows[r]
            reaction_of[rows[r]] = k
            k += 1
    inv_inertia = _inverse_world_inertia(ws.rotation, kernel.inertia_body, lw.scratch,
                                         lw.inv_inertia)
    c, G, h, upper, mg = lw.c, lw.G, lw.h, lw.upper, lw.mg
    eps = effort * math.sqrt(W[0] ** 2 + W[1] ** 2 + W[2] ** 2)
    for i in range(n):  # effort: of equally good patterns the one with the least force
        c[i] = _dot_column(W, cols, i) - eps * math.sqrt(cols[0, i] ** 2 + cols[1, i] ** 2
                                                        + cols[2, i] ** 2)
        upper[i] = 1.0
    for j in range(k):
        c[n + j] = min(0.0, _dot6(W, element_g[reactions[j]])) - eps
        upper[n + j] = math.inf
    for r in range(m):
        g = element_g[rows[r]]
        for i in range(3):  # M^-1 g
            mg[i] = g[i] / kernel.mass
            mg[3 + i] = (inv_inertia[i, 0] * g[3] + inv_inertia[i, 1] * g[4]
                         + inv_inertia[i, 2] * g[5])
        for i in range(n):
            G[r, i] = -_dot_column(mg, cols, i)
        for j in range(k):
            G[r, n + j] = -_dot6(mg, element_g[reactions[j]])
        h[r] = max(0.0, _dot6(mg, fixed))
    return m, k


@jit(inline="always")
def _dot6(x, y):
    return x[0] * y[0] + x[1] * y[1] + x[2] * y[2] + x[3] * y[3] + x[4] * y[4] + x[5] * y[5]


@jit(inline="always")
def _dot_column(x, M, j):
    """``x . M[:, j]`` for the 6-row ``M`` (small: no BLAS call)."""
    return (x[0] * M[0, j] + x[1] * M[1, j] + x[2] * M[2, j] + x[3] * M[3, j]
            + x[4] * M[4, j] + x[5] * M[5, j])


@jit
def _fill_roll_problem(limit, lw):
    """The ``roll_limited`` LP from the problem in ``lw`` into its arrays: the paper's
    objective, the bounds and the rows ``|fixed[3] + cols[3] A| <= limit`` [N m], as the
    elements 0 and 1. Returns ``(m, k)``: (2, 0)."""
    cols, W, fixed, G = lw.cols, lw.W, lw.fixed, lw.G
    for i in range(cols.shape[1]):
        lw.c[i] = _dot_column(W, cols, i)
        lw.upper[i] = 1.0
        G[0, i] = cols[3, i]
        G[1, i] = -cols[3, i]
    lw.h[0] = limit - fixed[3]
    lw.h[1] = limit + fixed[3]
    lw.row_of[:] = -1
    lw.reaction_of[:] = -1
    for r in range(2):
        lw.rows[r] = r
        lw.row_of[r] = r
    return 2, 0


@jit
def solve_bounds_only(c):
    """Exact optimum of max c.A over 0 <= A <= 1: A_i = 1 where c_i > 0."""
    A = np.empty(c.shape[0])
    _sign_rule(c, A)
    return A


@jit(inline="always")
def _sign_rule(c, A):
    """:func:`solve_bounds_only` into ``A``."""
    for i in range(A.shape[0]):
        A[i] = 1.0 if c[i] > 0.0 else 0.0


@jit
def choose(ctl, kernel, cols, fixed, W, ws):
    """The muscle factors A of the LP form ``ctl.lp_form`` (:class:`ControlParams`) at the
    evaluation ``ws`` and the solver status (:data:`envelope.control.simplex.OPTIMAL` or a
    failure code); a cold solve in fresh arrays (:func:`choose_into` in an :class:`LPWork`)."""
    lw = _work_for(cols, fixed, W, ws.element_g.shape[0])
    status = choose_into(ctl, kernel, ws, lw)
    return lw.A.copy(), status


@jit
def choose_into(ctl, kernel, ws, lw):
    """The muscle factors A into ``lw.A`` from the problem in ``lw`` (:func:`fill_problem`),
    and the solver status. The ``contact_aware`` and ``roll_limited`` forms start the simplex
    from ``lw``'s last optimal basis where it fits the present rows (:func:`_restore`), and
    keep the new one for the next call."""
    cols, W, A = lw.cols, lw.W, lw.A
    n = cols.shape[1]
    if ctl.lp_form == BOUNDS_ONLY:
        for i in range(n):
            lw.c[i] = _dot_column(W, cols, i)
        _sign_rule(lw.c, A)
        return simplex.OPTIMAL
    if ctl.lp_form == CONTACT_AWARE:
        m, k = fill_rows(kernel, ws, ctl.kinds, ctl.effort, lw)
        if m == 0:  # the next solve starts from this optimum, its new rows' slacks basic
            _sign_rule(lw.c, A)
            for i in range(n):
                lw.was_upper[i] = A[i] == 1.0
            lw.was_row[:] = False
            lw.size[0] = 0
            return simplex.OPTIMAL
    else:
        m, k = _fill_roll_problem(ctl.roll_limit, lw)
    tab = lw.tableau
    warm = _restore(lw, n, m, k)
    status = simplex.solve_into(lw.c[:n + k], lw.G[:m, :n + k], lw.h[:m], lw.upper[:n + k],
                                tab, warm)
    _keep(lw, status, n, m, k)
    for i in range(n):
        A[i] = tab.x[i]
    return status


@jit(inline="always")
def _first_slack_id(lw, n):
    """The id of the first element's slack, n + E (:class:`LPWork`'s ``basis``)."""
    return n + lw.row_of.shape[0]


@jit
def _restore(lw, n, m, k):
    """Translate the last optimal basis (element ids) into the present LP's columns in
    ``lw.tableau.start`` (a row new since then gets its slack) and its muscles' bound states
    into ``lw.tableau.at_upper``; returns whether that gives one basic variable per row (a
    start for :func:`~envelope.control.simplex.solve_into`)."""
    if lw.size[0] < 0:
        return False
    tab, start = lw.tableau, lw.tableau.start
    first_slack = _first_slack_id(lw, n)
    count = 0
    for b in range(lw.size[0]):
        var = lw.basis[b]
        if var < n:
            col = var
        elif var < first_slack:
            col = n + lw.reaction_of[var - n] if lw.reaction_of[var - n] >= 0 else -1
        else:
            col = n + k + lw.row_of[var - first_slack] if lw.row_of[var - first_slack] >= 0 \
                else -1
        if col >= 0:
            if count == m:
                return False
            start[count] = col
            count += 1
    for r in range(m):
        if not lw.was_row[lw.rows[r]]:
            if count == m:
                return False
            start[count] = n + k + r
            count += 1
    for i in range(n):
        tab.at_upper[i] = lw.was_upper[i]
    for j in range(n, n + k):
        tab.at_upper[j] = False
    return count == m


@jit
def _keep(lw, status, n, m, k):
    """Keep the optimal basis of the solve just done (in element ids) to start the next one
    from, or none where it did not end optimal or kept an artificial variable."""
    lw.size[0] = -1
    if status != simplex.OPTIMAL:
        return
    tab = lw.tableau
    first_slack = _first_slack_id(lw, n)
    for i in range(m):
        col = tab.basis[i]
        if col < n:
            lw.basis[i] = col
        elif col < n + k:
            lw.basis[i] = n + lw.reactions[col - n]
        elif col < n + k + m:
            lw.basis[i] = first_slack + lw.rows[col - n - k]
        else:
            return
    for i in range(n):
        lw.was_upper[i] = tab.at_upper[i]
    lw.was_row[:] = False
    for r in range(m):
        lw.was_row[lw.rows[r]] = True
    lw.size[0] = m


@jit
def apply_synergy(u, followers, leaders, gain):
    """Set, in place, the excitation of the hyoid muscles that follow the suprahyoid openers:
    for each side ``s`` the muscles ``followers[s]`` get ``gain`` times the mean excitation of
    ``leaders[s]``, at most 1 (docs/controller.md, recruiting the hyoid muscles). Index rows
    are padded with -1."""
    for s in range(followers.shape[0]):
        total, count = 0.0, 0
        for i in leaders[s]:
            if i >= 0:
                total += u[i]
                count += 1
        value = min(1.0, gain * total / max(count, 1))
        for i in followers[s]:
            if i >= 0:
                u[i] = value


@jit
def excitations(a, a_lo, a_hi, A, horizon, tau_act, tau_deact, u):
    """Excitations into ``u`` that drive each activation to ``a_lo + A (a_hi - a_lo)`` over
    the horizon [s] (inverse activation dynamics; A = 1 gives 1, A = 0 gives 0)."""
    for i in range(a.shape[0]):
        u[i] = excitation_for(a[i], a_lo[i] + A[i] * (a_hi[i] - a_lo[i]), horizon, tau_act,
                              tau_deact)
