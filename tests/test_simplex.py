"""The compiled bounded-variable simplex against HiGHS on LPs of the control LP's shape."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from envelope.control import simplex

# HiGHS's own primal feasibility and optimality tolerances are 1e-7
TOL = 1e-7


def highs(c, G, h, u):
    bounds = [(0.0, None if math.isinf(x) else x) for x in u]
    return linprog(-c, A_ub=G if len(G) else None, b_ub=h if len(G) else None, bounds=bounds,
                   method="highs")


def random_lp(rng, kind):
    """An LP like the controller's: 24-34 muscle factors in [0, 1], up to 12 rows, and for
    the contact-aware form unbounded reaction variables; coefficients over six decades."""
    n = int(rng.integers(24, 35))
    k = int(rng.integers(0, 6)) if kind != "bounds" else 0
    m = int(rng.integers(0, 13))
    c = rng.normal(size=n + k) * 10 ** rng.uniform(-3, 3)
    c[n:] = -np.abs(c[n:]) - 1e-3  # reactions cost (controller.unilateral_rows)
    G = rng.normal(size=(m, n + k)) * 10 ** rng.uniform(-3, 3, size=(m, 1))
    h = np.abs(rng.normal(size=m)) * 10 ** rng.uniform(-3, 3, size=m)
    if kind == "degenerate" and m > 1:
        G[1] = 2.0 * G[0]  # parallel rows
        h[: m // 2] = 0.0  # vertices on several rows at once
        c[: n // 3] = 0.0  # ties in the objective
    if kind == "infeasible" and m:
        h -= 2.0 * np.abs(h).max()  # some rows cannot hold at x >= 0 ... most of the time
    u = np.ones(n + k)
    u[n:] = math.inf
    return c, G.reshape(m, n + k), h, u


@pytest.mark.parametrize("kind", ["bounds", "rows", "degenerate", "infeasible"])
def test_simplex_matches_highs(kind):
    rng = np.random.default_rng({"bounds": 1, "rows": 2, "degenerate": 3, "infeasible": 4}[kind])
    outcomes = {}
    for _ in range(300):
        c, G, h, u = random_lp(rng, kind)
        x, status = simplex.solve(c, G, h, u)
        ref = highs(c, G, h, u)
        # scipy: 0 optimal, 2 infeasible, 3 unbounded
        expected = {0: simplex.OPTIMAL, 2: simplex.INFEASIBLE, 3: simplex.UNBOUNDED}[ref.status]
        assert status == expected
        outcomes[status] = outcomes.get(status, 0) + 1
        if status != simplex.OPTIMAL:
            continue
        scale = 1.0 + abs(ref.fun)
        assert c @ x == pytest.approx(-ref.fun, abs=TOL * scale)
        assert np.all(x >= 0.0) and np.all(x <= u)
        if len(G):  # feasible, to the rows' own scale
            assert np.all(G @ x - h <= TOL * (1.0 + np.abs(G).max(axis=1) * np.abs(x).max()))
    # every kind exercised what it is named for
    assert outcomes.get(simplex.OPTIMAL, 0) > 0
    if kind == "infeasible":
        assert outcomes.get(simplex.INFEASIBLE, 0) > 50


def test_unbounded_reaction_is_reported():
    # a reaction variable with a positive cost and no row to hold it
    c = np.array([1.0, 1.0])
    G = np.zeros((1, 2))
    G[0, 0] = 1.0
    x, status = simplex.solve(c, G, np.array([0.5]), np.array([1.0, math.inf]))
    assert status == simplex.UNBOUNDED


def test_bounds_only_is_the_sign_rule():
    rng = np.random.default_rng(11)
    for _ in range(50):
        c = rng.normal(size=24)
        x, status = simplex.solve(c, np.zeros((0, 24)), np.zeros(0), np.ones(24))
        assert status == simplex.OPTIMAL
        np.testing.assert_array_equal(x, (c > 0).astype(float))


def test_in_place_solve_equals_solve():
    """solve_into in a larger reused tableau gives what solve gives, bit for bit."""
    rng = np.random.default_rng(5)
    tab = simplex.tableau(12, 40)
    for kind in ("rows", "degenerate", "infeasible"):
        for _ in range(100):
            c, G, h, u = random_lp(rng, kind)
            x, status = simplex.solve(c, G, h, u)
            assert simplex.solve_into(c, G, h, u, tab, False) == status
            np.testing.assert_array_equal(tab.x[:len(c)], x)
            assert tab.stats[simplex.WARM] == 0


def _perturbed(rng, c, G, h, size):
    """The LP of the next control instant: every coefficient moved by a relative ``size``."""
    def move(a):
        return a * (1.0 + size * rng.normal(size=a.shape))
    return move(c), move(G), np.abs(move(h)) if np.all(h >= 0) else move(h)


@pytest.mark.parametrize("kind", ["rows", "degenerate", "infeasible"])
def test_warm_start_finds_the_cold_optimum(kind):
    """Started from the optimal basis of a nearby LP (the previous control instant), the simplex
    reaches the cold start's optimum and status, checked against HiGHS, in fewer pivots; a
    start that does not fit (a basis of an unrelated LP) falls back to the cold start."""
    rng = np.random.default_rng({"rows": 12, "degenerate": 13, "infeasible": 14}[kind])
    tab = simplex.tableau(12, 40)
    warm_pivots = cold_pivots = warm_starts = solved = 0
    for trial in range(300):
        c, G, h, u = random_lp(rng, kind)
        m, n = G.shape
        if simplex.solve_into(c, G, h, u, tab, False) != simplex.OPTIMAL \
                or np.any(tab.basis[:m] >= n + m):
            continue
        start = tab.basis[:m].copy()
        if trial % 10 == 0:  # a start that need not fit
            start = rng.permutation(n + m)[:m]
        size = 10.0 ** rng.uniform(-6, -2)
        c2, G2, h2 = _perturbed(rng, c, G, h, size)
        x_cold, status_cold = simplex.solve(c2, G2, h2, u)
        cold = simplex.tableau(m, n)
        simplex.solve_into(c2, G2, h2, u, cold, False)
        tab.start[:m] = start
        status = simplex.solve_into(c2, G2, h2, u, tab, True)
        x = tab.x[:n]
        assert status == status_cold
        ref = highs(c2, G2, h2, u)
        assert status == {0: simplex.OPTIMAL, 2: simplex.INFEASIBLE, 3: simplex.UNBOUNDED}[ref.status]
        if status != simplex.OPTIMAL:
            continue
        solved += 1
        scale = 1.0 + abs(ref.fun)
        assert c2 @ x == pytest.approx(-ref.fun, abs=TOL * scale)
        assert c2 @ x == pytest.approx(c2 @ x_cold, abs=TOL * scale)
        assert np.all(x >= 0.0) and np.all(x <= u)
        if m:
            assert np.all(G2 @ x - h2 <= TOL * (1.0 + np.abs(G2).max(axis=1) * np.abs(x).max()))
        if kind == "rows":  # a unique optimum (no ties in the objective): the same point
            np.testing.assert_allclose(x, x_cold, atol=1e-6 * (1.0 + np.abs(x_cold).max()))
        if tab.stats[simplex.WARM]:
            warm_starts += 1
            warm_pivots += tab.stats[simplex.PIVOTS] + tab.stats[simplex.FLIPS]
            cold_pivots += cold.stats[simplex.PIVOTS] + cold.stats[simplex.FLIPS]
    assert solved > 50
    assert warm_starts > 0.5 * solved  # the warm start is what was tested
    assert warm_pivots < 0.5 * cold_pivots


def test_warm_start_leaves_idle_variables_at_zero():
    """A variable with no cost and no column (a muscle with no force on the mandible) is left
    at its lower bound whatever the start says, as a cold start leaves it."""
    c = np.array([1.0, 0.0, 0.5])
    G = np.array([[1.0, 0.0, 1.0]])
    h = np.array([1.5])
    u = np.ones(3)
    tab = simplex.tableau(1, 3)
    tab.start[0] = 2
    tab.at_upper[:3] = (True, True, False)
    assert simplex.solve_into(c, G, h, u, tab, True) == simplex.OPTIMAL
    assert tab.stats[simplex.WARM] == 1
    np.testing.assert_array_equal(tab.x, simplex.solve(c, G, h, u)[0])
    np.testing.assert_array_equal(tab.x, [1.0, 0.0, 0.5])
