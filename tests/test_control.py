"""The goal-directed controller: LP optimum, signs of the objective, reference movements."""

import math

import numpy as np
import pytest

from envelope import control
from envelope.border import run_border, border_table
from envelope.simulate import Status, simulate

OPENERS = ("anterior_digastric", "geniohyoid", "anterior_mylohyoid", "posterior_mylohyoid",
           "inferior_lateral_pterygoid")


def test_closed_form_matches_highs_on_random_lps():
    rng = np.random.default_rng(7)
    for _ in range(50):
        cols = rng.normal(size=(6, 24)) * rng.uniform(1, 200, size=24)
        W = rng.normal(size=6)
        fixed = rng.normal(size=6)
        a_closed = control.solve_bounds_only(cols, W)
        a_highs = control.solve_highs(cols, fixed, W)
        # same optimum value (solutions can differ only on zero coefficients)
        assert W @ cols @ a_closed == pytest.approx(W @ cols @ a_highs, rel=1e-9, abs=1e-9)
        assert np.all((a_closed == 0) | (a_closed == 1))


def test_roll_limit_is_respected_by_highs():
    rng = np.random.default_rng(3)
    cols = rng.normal(size=(6, 24)) * 50
    W = rng.normal(size=6)
    A = control.solve_highs(cols, np.zeros(6), W, roll_limit=0.5)
    assert abs(cols[3] @ A) <= 0.5 + 1e-7  # HiGHS primal feasibility tolerance


def test_goal_down_recruits_openers_and_opens(jaw):
    m = simulate(jaw, np.array([0.0, 0.0, -0.06]), 0.15, stop_early=False)
    openers = jaw.indices(*OPENERS)
    closers = jaw.indices("superficial_masseter", "anterior_temporalis")
    early = slice(1, 31)  # the first 30 ms, while the jaw leaves the teeth
    assert m.upper_bound[early, openers].mean() > 0.7  # openers asked for full activation
    assert not m.upper_bound[:, closers].any()  # the big closers never
    assert m.final_displacement[2] < -0.010  # opened by more than 10 mm in 0.15 s


def test_goal_left_moves_incisor_left(jaw):
    m = simulate(jaw, np.array([0.0, 0.06, 0.0]), 0.2)
    assert m.final_displacement[1] > 0.003  # more than 3 mm to the left (+y)
    mirror = simulate(jaw, np.array([0.0, -0.06, 0.0]), 0.2)
    assert mirror.final_displacement[1] < -0.003


def test_feasible_reference_movement_reaches_goal(jaw):
    """method.md section 6: 4 mm back, 7 mm left, 16 mm down. Targets from issue 3."""
    goal = np.array([-4.0, 7.0, -16.0]) / 1000
    m = simulate(jaw, goal)
    assert m.status is Status.REACHED
    assert m.distance_to_goal <= 0.5e-3
    i = np.searchsorted(m.time, 0.1 - 1e-9)
    assert np.linalg.norm(m.displacement[i] - goal) <= 1.5e-3
    # no detour: the path stays within 5 mm of the straight line to the goal
    d = m.displacement
    u = goal / np.linalg.norm(goal)
    off_line = np.linalg.norm(d - np.outer(d @ u, u), axis=1)
    assert off_line.max() < 5e-3


def test_unreachable_goal_stops_without_blow_up(jaw):
    m = simulate(jaw, np.array([0.06, 0.0, 0.0]))
    assert m.status in (Status.STOPPED, Status.NOT_SETTLED)
    assert np.all(np.isfinite(m.incisor))
    assert m.penetration.max() < 0.5e-3  # stiff contacts: well under half a millimetre


def test_activations_stay_within_their_bounds(jaw):
    cfg = jaw.config
    tau_a, tau_d = cfg.muscle_constants[4], cfg.muscle_constants[5]
    m = simulate(jaw, np.array([-0.004, 0.007, -0.016]), 0.2, stop_early=False)
    dt = np.diff(m.time)[:, None]
    a0, a1 = m.activation[:-1], m.activation[1:]
    lo = a0 * np.exp(-dt / tau_d)
    hi = 1 - (1 - a0) * np.exp(-dt / tau_a)
    assert np.all(a1 >= lo - 1e-12) and np.all(a1 <= hi + 1e-12)
    assert m.activation.min() >= 0 and m.activation.max() <= 1


def test_border_movements_mirror_and_stay_physical(jaw):
    table = border_table(run_border(jaw), jaw.kernel)
    t = table.set_index("movement")
    left, right = t.loc["laterodeviation_left"], t.loc["laterodeviation_right"]
    assert left["incisor_y_mm"] == pytest.approx(-right["incisor_y_mm"], abs=0.1)
    assert left["incisor_x_mm"] == pytest.approx(right["incisor_x_mm"], abs=0.1)
    # plausible human ranges (Posselt): opening 20-60 mm, laterotrusion 3-15 mm
    assert 20 <= t.loc["opening", "excursion_mm"] <= 60
    assert 3 <= left["excursion_mm"] <= 15
    assert all(math.isfinite(v) for v in table["excursion_mm"])
