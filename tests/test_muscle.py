"""Hill-type muscle curves and activation dynamics (envelope.model.muscle), checked by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from envelope.model import muscle
from envelope.model.muscle import (
    active_force_length,
    active_force_length_and_slope,
    excitation_for,
    force_velocity,
    force_velocity_slope,
    passive_force_length,
    passive_force_length_slope,
)

def activation_step(a: float, u: float, dt: float, tau_act: float, tau_deact: float) -> float:
    """One muscle through the in-place activation step of every muscle."""
    a1 = np.array([a])
    muscle.activation_step(a1, np.array([u]), dt, tau_act, tau_deact)
    return float(a1[0])


HW = 0.5  # default raised-cosine half width
K = 0.25  # Hill curvature
ECC = 1.5  # eccentric plateau
TAU_A, TAU_D = 0.01, 0.04
# closed-form values: only double rounding (1e-16 on O(1) values) separates code and hand
# value; every use passes at 1e-15, 1e-14 leaves a margin of ten
EXACT = 1e-14


@pytest.mark.parametrize("hw", [0.5, 0.3, 0.8])
def test_active_force_length_values(hw):
    assert active_force_length(1.0, hw) == pytest.approx(1.0, abs=EXACT)
    # cos(pi/2) = 0 -> 0.5 at a quarter of the full width on either side
    assert active_force_length(1.0 - hw / 2, hw) == pytest.approx(0.5, abs=EXACT)
    assert active_force_length(1.0 + hw / 2, hw) == pytest.approx(0.5, abs=EXACT)
    for lf in (1.0 - hw, 1.0 + hw, 1.0 - 1.5 * hw, 1.0 + 2 * hw, 0.0, 5.0):
        assert active_force_length(lf, hw) == 0.0
    # the curve never exceeds 1 and is never negative
    for lf in np.linspace(0.0, 2.5, 251):
        assert 0.0 <= active_force_length(lf, hw) <= 1.0


@pytest.mark.parametrize("lf", [0.55, 0.7, 0.9, 1.0, 1.1, 1.3, 1.45, 0.3, 1.7])
def test_active_force_length_slope_matches_finite_difference(lf):
    h = 1e-6
    fd = (active_force_length(lf + h, HW) - active_force_length(lf - h, HW)) / (2 * h)
    # central difference error ~ h^2 f''' / 6 <= 1e-12 * pi^3/hw^3; rounding ~ 1e-16/h = 1e-10
    assert active_force_length_and_slope(lf, HW)[1] == pytest.approx(fd, abs=1e-8)


def test_force_velocity_values():
    assert force_velocity(0.0, K, ECC) == pytest.approx(1.0, abs=EXACT)
    assert force_velocity(-1.0, K, ECC) == 0.0
    assert force_velocity(-3.0, K, ECC) == 0.0
    # Hill hyperbola by hand at vf = -0.5: (0.5) / (1 + 2) = 1/6
    assert force_velocity(-0.5, K, ECC) == pytest.approx(0.5 / (1 + 0.5 / K), abs=EXACT)
    # eccentric plateau: fV -> ECC as vf -> inf, error ~ d (ECC - 1) / vf with d = 0.1
    assert force_velocity(1e6, K, ECC) == pytest.approx(ECC, abs=1e-6)
    vs = np.linspace(-1.0, 50.0, 2001)
    fv = np.array([force_velocity(v, K, ECC) for v in vs])
    assert np.all(np.diff(fv) >= 0.0)  # monotone in velocity
    assert np.all(fv < ECC)  # the plateau is approached from below


@pytest.mark.parametrize("k,ecc", [(0.25, 1.5), (0.4, 1.8), (0.1, 1.2)])
def test_force_velocity_slope_continuous_at_zero(k, ecc):
    h = 1e-7
    left = (force_velocity(0.0, k, ecc) - force_velocity(-h, k, ecc)) / h
    right = (force_velocity(h, k, ecc) - force_velocity(0.0, k, ecc)) / h
    # one-sided differences: error ~ h |f''| ~ 1e-7 * 2 (1 + 1/k)^2 / (ecc - 1) (< 2e-3 here;
    # measured 1.1e-5 and 4.9e-5 at k = 0.1, the worst case)
    assert left == pytest.approx(1.0 + 1.0 / k, rel=1e-4, abs=2e-3)
    assert right == pytest.approx(left, rel=1e-4, abs=2e-3)
    assert force_velocity_slope(0.0, k, ecc) == pytest.approx(1.0 + 1.0 / k, rel=EXACT)
    assert force_velocity_slope(1e-12, k, ecc) == pytest.approx(1.0 + 1.0 / k, rel=1e-9)


@pytest.mark.parametrize("vf", [-0.9, -0.5, -0.1, 0.05, 0.3, 2.0, 10.0])
def test_force_velocity_slope_matches_finite_difference(vf):
    h = 1e-6
    fd = (force_velocity(vf + h, K, ECC) - force_velocity(vf - h, K, ECC)) / (2 * h)
    # central difference: error ~ h^2 |f'''| plus rounding 1e-16 / h = 1e-10 (measured
    # 1.7e-10) -> 1e-8
    assert force_velocity_slope(vf, K, ECC) == pytest.approx(fd, rel=0, abs=1e-8)


def test_passive_force_length():
    l_opt, l_max, frac = 0.05, 0.07, 0.015
    assert passive_force_length(0.03, l_opt, l_max, frac) == 0.0
    assert passive_force_length(l_opt, l_opt, l_max, frac) == 0.0
    assert passive_force_length(0.06, l_opt, l_max, frac) == pytest.approx(frac / 2, abs=EXACT)
    assert passive_force_length(l_max, l_opt, l_max, frac) == pytest.approx(frac, abs=EXACT)
    assert passive_force_length(0.2, l_opt, l_max, frac) == pytest.approx(frac, abs=EXACT)
    assert passive_force_length_slope(0.06, l_opt, l_max, frac) == pytest.approx(
        frac / (l_max - l_opt), rel=EXACT)
    assert passive_force_length_slope(0.04, l_opt, l_max, frac) == 0.0
    assert passive_force_length_slope(0.08, l_opt, l_max, frac) == 0.0


@pytest.mark.parametrize("a0,u", [(0.0, 1.0), (0.2, 0.9), (1.0, 0.0), (0.8, 0.1), (0.3, 0.3)])
def test_activation_step_is_the_exact_exponential(a0, u):
    tau = TAU_A if u > a0 else TAU_D
    for dt in (1e-4, 1e-3, 0.05):
        analytic = u + (a0 - u) * math.exp(-dt / tau)
        assert activation_step(a0, u, dt, TAU_A, TAU_D) == pytest.approx(analytic, abs=EXACT)
    # exactness: 1000 steps of 0.1 ms equal the solution at 0.1 s (the error of a non-exact
    # scheme would be ~dt/tau ~ 1e-2 relative; rounding accumulates: measured 3.4e-15)
    a = a0
    for _ in range(1000):
        a = activation_step(a, u, 1e-4, TAU_A, TAU_D)
    assert a == pytest.approx(u + (a0 - u) * math.exp(-0.1 / tau), abs=1e-13)


def test_activation_step_uses_the_right_time_constant():
    dt = 0.01
    rise = activation_step(0.0, 1.0, dt, TAU_A, TAU_D)
    fall = activation_step(1.0, 0.0, dt, TAU_A, TAU_D)
    assert rise == pytest.approx(1.0 - math.exp(-dt / TAU_A), abs=EXACT)
    assert fall == pytest.approx(math.exp(-dt / TAU_D), abs=EXACT)
    # with the constants swapped the results would differ by ~0.4: clearly distinguishable
    assert abs(rise - (1.0 - math.exp(-dt / TAU_D))) > 0.1


def test_activation_step_takes_each_muscles_own_time_constant():
    """Rising and falling muscles in one call: each as if stepped alone."""
    a = np.array([0.0, 1.0, 0.4, 0.4])
    u = np.array([1.0, 0.0, 0.4, 0.9])
    alone = [activation_step(x, y, 0.01, TAU_A, TAU_D) for x, y in zip(a, u)]
    muscle.activation_step(a, u, 0.01, TAU_A, TAU_D)
    np.testing.assert_array_equal(a, alone)
    assert a[2] == 0.4  # u = a: no change


def test_activation_step_stays_in_unit_interval():
    rng = np.random.default_rng(0)
    for _ in range(2000):
        a, u = rng.uniform(0, 1, 2)
        dt = 10 ** rng.uniform(-6, 0)
        a1 = activation_step(a, u, dt, TAU_A, TAU_D)
        assert 0.0 <= a1 <= 1.0
        assert min(a, u) - 1e-15 <= a1 <= max(a, u) + 1e-15  # moves monotonically towards u


def test_excitation_for_inverts_activation_step():
    rng = np.random.default_rng(1)
    for _ in range(500):
        a_now, u = rng.uniform(0, 1, 2)
        horizon = rng.uniform(0.002, 0.1)
        a_target = activation_step(a_now, u, horizon, TAU_A, TAU_D)
        u_back = excitation_for(a_now, a_target, horizon, TAU_A, TAU_D)
        # inversion amplifies rounding by 1/(1 - exp(-h/tau)) <= ~25 for h >= 2 ms (measured
        # 1.1e-15 and 1.1e-16)
        assert u_back == pytest.approx(u, abs=1e-13)
        assert activation_step(a_now, u_back, horizon, TAU_A, TAU_D) == pytest.approx(
            a_target, abs=1e-14)


def test_excitation_for_clips_unreachable_targets():
    # 1 ms is far too short to go from 0 to 0.9 (max reachable 1 - e^-0.1 = 0.095)
    assert excitation_for(0.0, 0.9, 0.001, TAU_A, TAU_D) == 1.0
    assert excitation_for(1.0, 0.0, 0.001, TAU_A, TAU_D) == 0.0
    assert excitation_for(0.4, 0.4, 0.05, TAU_A, TAU_D) == pytest.approx(0.4, abs=EXACT)


def test_the_jaws_muscles_rise_and_fall_with_the_configs_own_time_constants():
    """From the TOML file to the kernel: every muscle of the default jaw activated from 0 with
    full excitation reaches 1 - 1/e after the file's activation time constant, and falls from
    1 to 1/e after its deactivation time constant (the exact exponentials: rounding only)."""
    from envelope.config.loader import load_config, read_toml
    from envelope.model.jaw import JawModel

    from conftest import KOOLSTRA_TOML

    table = read_toml(KOOLSTRA_TOML)["muscle_model"]
    tau_a, tau_d = table["activation_time_constant_s"], table["deactivation_time_constant_s"]
    assert tau_a != tau_d  # the test tells them apart (10 and 40 ms)
    jaw = JawModel(load_config(KOOLSTRA_TOML))
    n, dt = jaw.n_muscles, 1e-4
    rising = jaw.closed_state(np.zeros(n))
    jaw.advance(rising, np.ones(n), tau_a, dt)
    np.testing.assert_allclose(rising.a, 1.0 - math.exp(-1.0), rtol=0, atol=1e-12)
    falling = jaw.closed_state(np.ones(n))
    jaw.advance(falling, np.zeros(n), tau_d, dt)
    np.testing.assert_allclose(falling.a, math.exp(-1.0), rtol=0, atol=1e-12)
