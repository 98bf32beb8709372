"""A small exact LP solver for the controller: the bounded-variable primal simplex, compiled.

It solves

    maximise c . x   subject to   G x <= h,   0 <= x <= u   (u may be +inf)

for the few dozen variables and handful of rows of the control LP, where calling HiGHS (or
any solver through Python) costs more than the whole movement step. Dense tableau, a first phase
with one artificial variable per row whose right-hand side is negative, rows and objective
scaled to unit largest coefficient. The entering variable is the one with the largest
improving reduced cost (Dantzig), so that mirror-image problems pivot alike; after a run of
degenerate pivots Bland's rule (smallest index) takes over, which cannot cycle. The result is
checked against HiGHS on random problems of the control LP's shape, infeasible and degenerate
ones included (tests/test_simplex.py).

:func:`solve_into` works in the preallocated arrays of a :class:`Tableau` and can start warm:
from a given basis and bound states (the previous control instant's optimum, usually still
optimal or a pivot or two away) when they are primal feasible for the new data, else cold.
"""

from __future__ import annotations

import math

from typing import NamedTuple

import numpy as np

from ..compiled import jit

OPTIMAL, INFEASIBLE, UNBOUNDED, ITERATION_LIMIT = 0, 1, 2, 3
STATUS_MESSAGES = ("optimal", "infeasible", "unbounded", "iteration limit reached")
#: reduced-cost and pivot tolerances, relative to the unit-scaled rows and objective
_TOL = 1e-9
#: smallest pivot of a warm start's refactorisation (unit-scaled rows): a basis closer to
#: singular starts cold
_REFACTOR_TOL = 1e-7
#: consecutive degenerate pivots after which the entering rule turns from Dantzig to Bland
_DEGENERATE_LIMIT = 20
#: :attr:`Tableau.stats` entries: pivots, bound flips, whether the solve started warm
PIVOTS, FLIPS, WARM = 0, 1, 2


class Tableau(NamedTuple):
    """Work arrays of :func:`solve_into` for at most ``rows`` rows and ``cols`` variables; a
    column holds a variable, a slack or an artificial (N = cols + 2 rows of them)."""

    T: np.ndarray  # (rows, N) B^-1 [G I A] of the unit-scaled rows
    value: np.ndarray  # (rows,) the basic variables' values
    basis: np.ndarray  # (rows,) int64: the basic variable of each row
    start: np.ndarray  # (rows,) int64: the basis to start warm from (variables and slacks)
    assigned: np.ndarray  # (rows,) bool: rows given a basic variable while refactorising
    upper: np.ndarray  # (N,) bounds
    at_upper: np.ndarray  # (N,) bool: nonbasic at its upper bound (the first cols: input of
    #                       a warm start)
    fixed_zero: np.ndarray  # (N,) bool: may not enter (artificials after the first phase)
    in_basis: np.ndarray  # (N,) bool
    cost: np.ndarray  # (N,) the present phase's objective
    reduced: np.ndarray  # (N,) its reduced costs
    x: np.ndarray  # (cols,) the solution
    stats: np.ndarray  # (3,) int64: PIVOTS, FLIPS and WARM of the last solve


@jit
def tableau(rows, cols):
    """A :class:`Tableau` for LPs of at most ``rows`` rows and ``cols`` variables."""
    N = cols + 2 * rows
    return Tableau(np.zeros((rows, N)), np.zeros(rows), np.zeros(rows, dtype=np.int64),
                   np.zeros(rows, dtype=np.int64), np.zeros(rows, dtype=np.bool_),
                   np.zeros(N), np.zeros(N, dtype=np.bool_), np.zeros(N, dtype=np.bool_),
                   np.zeros(N, dtype=np.bool_), np.zeros(N), np.zeros(N), np.zeros(cols),
                   np.zeros(3, dtype=np.int64))


@jit
def _iterate(tab, m, N, max_iter):
    """Maximise ``tab.cost . z`` from the basic feasible solution held by the tableau
    (B^-1 [G I A], m x N), the values of the basic variables and the bound states of the
    nonbasic ones. Returns the status; the state arrays are updated in place."""
    T, value, basis, at_upper = tab.T, tab.value, tab.basis, tab.at_upper
    upper, fixed_zero, in_basis = tab.upper, tab.fixed_zero, tab.in_basis
    reduced = tab.reduced
    for j in range(N):
        in_basis[j] = False
    for i in range(m):
        in_basis[basis[i]] = True
    _reduced_costs(tab, m, N)  # kept up to date by each pivot
    fresh = True  # the reduced costs were computed, not updated, since the last pivot
    degenerate = 0  # pivots in a row that did not move: Bland's rule takes over after many
    for _ in range(max_iter):
        # entering: the largest improving reduced cost (Dantzig; mirror-symmetric problems
        # then pivot alike), or the smallest improving index once degenerate pivots pile up
        # (Bland: no cycling)
        bland = degenerate > _DEGENERATE_LIMIT
        enter, sigma = _entering(reduced, in_basis, at_upper, fixed_zero, bland, N)
        if enter < 0:  # optimal by the updated costs: confirm with fresh ones
            if fresh:
                return OPTIMAL
            _reduced_costs(tab, m, N)
            fresh = True
            enter, sigma = _entering(reduced, in_basis, at_upper, fixed_zero, bland, N)
            if enter < 0:
                return OPTIMAL
        # ratio test: the entering variable moves by t >= 0 in direction sigma
        t = upper[enter]
        leave = -1
        to_upper = False
        for i in range(m):
            alpha = sigma * T[i, enter]
            if alpha > _TOL:
                limit = value[i] / alpha
                bound_upper = False
            elif alpha < -_TOL and upper[basis[i]] < math.inf:
                limit = (upper[basis[i]] - value[i]) / -alpha
                bound_upper = True
            else:
                continue
            limit = max(limit, 0.0)
            if limit < t - _TOL or (leave >= 0 and abs(limit - t) <= _TOL
                                    and basis[i] < basis[leave]):
                t, leave, to_upper = limit, i, bound_upper
        if t == math.inf:
            return UNBOUNDED
        degenerate = degenerate + 1 if t <= _TOL else 0
        for i in range(m):
            value[i] -= sigma * t * T[i, enter]
        if leave < 0:  # the entering variable reaches its other bound: no pivot
            at_upper[enter] = not at_upper[enter]
            tab.stats[FLIPS] += 1
            continue
        tab.stats[PIVOTS] += 1
        old = basis[leave]
        value[leave] = (upper[enter] - t) if at_upper[enter] else t
        at_upper[old] = to_upper
        at_upper[enter] = False
        in_basis[old] = False
        in_basis[enter] = True
        basis[leave] = enter
        _pivot(T, leave, enter, m, N)
        fresh = False
        f = reduced[enter]
        for j in range(N):
            reduced[j] -= f * T[leave, j]
    return ITERATION_LIMIT


@jit(inline="always")
def _max_iterations(N, m):
    """The pivots a phase may take on ``m`` rows and ``N`` columns before it gives up."""
    return 50 * (N + m) + 100


@jit(inline="always")
def _pivot(T, row, col, m, N):
    """Gauss-Jordan step on ``T[row, col]`` over the first ``m`` rows and ``N`` columns."""
    p = T[row, col]
    for j in range(N):
        T[row, j] /= p
    for i in range(m):
        if i != row:
            f = T[i, col]
            if f != 0.0:
                for j in range(N):
                    T[i, j] -= f * T[row, j]


@jit
def _reduced_costs(tab, m, N):
    """``cost - cost_B B^-1 [G I A]`` for every column of the tableau, into ``tab.reduced``."""
    T, basis, cost, reduced = tab.T, tab.basis, tab.cost, tab.reduced
    for j in range(N):
        reduced[j] = cost[j]
    for i in range(m):
        cb = cost[basis[i]]
        if cb != 0.0:
            for j in range(N):
                reduced[j] -= cb * T[i, j]


@jit
def _entering(reduced, in_basis, at_upper, fixed_zero, bland, N):
    """The entering column and its direction (+1 up from its lower bound, -1 down from its
    upper one), or (-1, 0) when no reduced cost improves by more than the tolerance."""
    enter = -1
    sigma = 0.0
    best = _TOL
    for j in range(N):
        if in_basis[j] or fixed_zero[j]:
            continue
        gain = reduced[j] if not at_upper[j] else -reduced[j]
        if gain > best:
            enter, sigma = j, (1.0 if not at_upper[j] else -1.0)
            if bland:
                break
            best = gain
    return enter, sigma


@jit
def solve(c, G, h, u):
    """Maximise ``c . x`` subject to ``G x <= h`` and ``0 <= x <= u``.

    ``c`` (n,), ``G`` (m, n), ``h`` (m,), ``u`` (n,) with ``math.inf`` for no upper bound.
    Returns ``(x, status)`` with status :data:`OPTIMAL`, :data:`INFEASIBLE`,
    :data:`UNBOUNDED` or :data:`ITERATION_LIMIT` (``x`` is the last iterate, feasible unless
    the problem is infeasible).
    """
    m, n = G.shape
    tab = tableau(m, n)
    status = solve_into(c, G, h, u, tab, False)
    return tab.x.copy(), status


@jit
def solve_into(c, G, h, u, tab, warm):
    """:func:`solve` in the arrays of ``tab`` (a :class:`Tableau` at least (m, n) large):
    returns the status, leaves the solution in ``tab.x[:n]``, the final basis in
    ``tab.basis[:m]`` and the bound states in ``tab.at_upper``.

    With ``warm`` it starts the second phase from the basis ``tab.start[:m]`` (column indices:
    variables below n, the slack of row i at n + i) with the nonbasic variables at the bounds
    ``tab.at_upper[:n]``, if that basic solution is primal feasible; otherwise, and without
    ``warm``, from the slack basis, after a first phase where some h_i < 0. The optimum is the
    same either way (to the tolerances) where it is unique."""
    m, n = G.shape
    for s in range(3):
        tab.stats[s] = 0
    if warm and _warm_start(c, G, h, u, tab):
        N = n + m
        tab.stats[WARM] = 1
    else:
        N, status = _cold_start(G, h, u, tab)
        if status != OPTIMAL:
            _primal(tab, n, m)
            return status
    scale_c = 0.0  # the objective scaled to unit largest coefficient
    for j in range(n):
        scale_c = max(scale_c, abs(c[j]))
    scale_c = 1.0 if scale_c == 0.0 else scale_c
    for j in range(N):
        tab.cost[j] = c[j] / scale_c if j < n else 0.0
    status = _iterate(tab, m, N, _max_iterations(N, m))
    _primal(tab, n, m)
    return status


@jit
def _load(G, h, u, tab, signed):
    """Write the unit-scaled rows ``[G I]`` into ``tab`` with the slack basis, and with
    ``signed`` every row whose h_i < 0 negated with an artificial basic variable of its own
    (columns n + m on). Returns the number of columns and of artificials."""
    m, n = G.shape
    n_art = 0
    if signed:
        for i in range(m):
            if h[i] < 0.0:
                n_art += 1
    N = n + m + n_art
    T = tab.T
    k = 0
    for i in range(m):
        s = 0.0
        for j in range(n):
            s = max(s, abs(G[i, j]))
        s = 1.0 if s == 0.0 else s
        sign = -1.0 if signed and h[i] < 0.0 else 1.0
        for j in range(n):
            T[i, j] = sign * G[i, j] / s
        for j in range(n, N):
            T[i, j] = 0.0
        T[i, n + i] = sign
        tab.value[i] = sign * h[i] / s
        if sign > 0.0:
            tab.basis[i] = n + i
        else:
            T[i, n + m + k] = 1.0
            tab.basis[i] = n + m + k
            k += 1
    for j in range(N):
        tab.upper[j] = u[j] if j < n else math.inf
        tab.fixed_zero[j] = False
    return N, n_art


@jit
def _cold_start(G, h, u, tab):
    """The slack basis, every variable at its lower bound, made feasible by a first phase
    where some h_i < 0. Returns the number of columns and :data:`OPTIMAL` or
    :data:`INFEASIBLE`."""
    m, n = G.shape
    N, n_art = _load(G, h, u, tab, True)
    for j in range(N):
        tab.at_upper[j] = False
    if n_art == 0:
        return N, OPTIMAL
    for j in range(N):
        tab.cost[j] = -1.0 if j >= n + m else 0.0
    status = _iterate(tab, m, N, _max_iterations(N, m))
    infeasibility = 0.0
    h_max = 0.0
    for i in range(m):
        if tab.basis[i] >= n + m:
            infeasibility += tab.value[i]
        h_max = max(h_max, abs(h[i]))
    if status != OPTIMAL or infeasibility > 1e-7 * (1.0 + h_max):
        return N, INFEASIBLE
    for j in range(n + m, N):
        tab.upper[j] = 0.0
        tab.fixed_zero[j] = True
    return N, OPTIMAL


@jit
def _warm_start(c, G, h, u, tab):
    """Set the tableau up at the basis ``tab.start[:m]`` with the nonbasic variables at the
    bounds ``tab.at_upper[:n]`` (basic ones and unbounded ones taken off, and those that
    change nothing, zero in ``c`` and ``G``, left at their lower bound as a cold start leaves
    them: the optimum does not fix them, the start would): refactorise
    ``[G I]`` by Gauss-Jordan steps on the basic columns (slacks first, whose rows keep their
    unit column, then each variable on the largest remaining pivot). Returns whether that
    basis is valid, well-conditioned and primal feasible (to the tolerance); the tableau is
    to be reloaded otherwise."""
    m, n = G.shape
    N, _ = _load(G, h, u, tab, False)
    T, value, basis, start = tab.T, tab.value, tab.basis, tab.start
    at_upper, upper, in_basis, assigned = tab.at_upper, tab.upper, tab.in_basis, tab.assigned
    for j in range(N):
        in_basis[j] = False
    for i in range(m):
        j = start[i]
        if j < 0 or j >= N or in_basis[j]:
            return False
        in_basis[j] = True
        assigned[i] = False
    for j in range(N):
        at_upper[j] = (j < n and at_upper[j] and not in_basis[j] and upper[j] < math.inf
                       and not _idle(c, T, j, m))
    for i in range(m):
        if start[i] >= n:  # a slack: basic in its own row
            assigned[start[i] - n] = True
            basis[start[i] - n] = start[i]
    for i in range(m):
        j = start[i]
        if j >= n:
            continue
        row, best = -1, _REFACTOR_TOL
        for r in range(m):
            if not assigned[r] and abs(T[r, j]) > best:
                row, best = r, abs(T[r, j])
        if row < 0:
            return False
        value[row] /= T[row, j]
        for r in range(m):
            if r != row:
                value[r] -= T[r, j] * value[row]
        _pivot(T, row, j, m, N)
        assigned[row] = True
        basis[row] = j
    for j in range(n):
        if at_upper[j]:
            for i in range(m):
                value[i] -= T[i, j] * upper[j]
    for i in range(m):
        if value[i] < -_TOL or value[i] > upper[basis[i]] + _TOL:
            return False
    return True


@jit(inline="always")
def _idle(c, T, j, m):
    """Whether variable ``j`` has a zero objective coefficient and a zero column."""
    if c[j] != 0.0:
        return False
    for i in range(m):
        if T[i, j] != 0.0:
            return False
    return True


@jit
def _primal(tab, n, m):
    """The first ``n`` variables of the present basic solution, clipped to their bounds, into
    ``tab.x``."""
    x = tab.x
    for j in range(n):
        x[j] = tab.upper[j] if tab.at_upper[j] else 0.0
    for i in range(m):
        if tab.basis[i] < n:
            x[tab.basis[i]] = tab.value[i]
    for j in range(n):
        x[j] = min(max(x[j], 0.0), tab.upper[j])
