"""Time-step convergence of the linearly implicit integrator and quaternion normalisation."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import OPENERS, excitation

CHUNK = 0.005


def _trajectory(jaw, u, dt, duration=0.5):
    s = jaw.rest_state()
    xs, qn = [], []
    for _ in range(int(round(duration / CHUNK))):
        jaw.advance(s, u, CHUNK, dt)
        xs.append(jaw.sample(s).incisor.copy())
        qn.append(np.linalg.norm(s.q))
    return np.array(xs), np.array(qn)


@pytest.fixture(scope="module")
def opening(jaw):
    u = excitation(jaw, OPENERS)
    return {dt: _trajectory(jaw, u, dt) for dt in (2e-4, 1e-4, 5e-5)}


def test_final_position_converges(opening):
    """Openers at 1 for 0.5 s from rest: the jaw opens 42.7 mm within ~60 ms (peak incisor
    speed ~1.1 m/s) and then rests against its limits, so the final positions agree closely.
    Measured final-position differences: 2e-4 vs 1e-4 s: 6.1e-7 mm; 1e-4 vs 5e-5 s: 3.1e-7 mm."""
    x = {dt: tr[0][-1] for dt, tr in opening.items()}
    d1 = np.linalg.norm(x[2e-4] - x[1e-4])
    d2 = np.linalg.norm(x[1e-4] - x[5e-5])
    print(f"final: 2e-4 vs 1e-4 {d1 * 1e3:.3g} mm, 1e-4 vs 5e-5 {d2 * 1e3:.3g} mm")
    # 0.05 mm: a tenth of the 0.5 mm reach tolerance of the controller
    assert d2 < 0.05e-3
    assert d1 < 0.05e-3


def test_trajectory_converges_at_first_order(opening):
    """Worst difference over the trajectory (sampled every 5 ms, during the fast opening at
    45 ms). Measured: 2e-4 vs 1e-4 s: 0.130 mm; 1e-4 vs 5e-5 s: 0.062 mm (ratio 2.08, first
    order as expected of a Rosenbrock-Euler step)."""
    e1 = np.linalg.norm(opening[2e-4][0] - opening[1e-4][0], axis=1).max()
    e2 = np.linalg.norm(opening[1e-4][0] - opening[5e-5][0], axis=1).max()
    print(f"trajectory: 2e-4 vs 1e-4 {e1 * 1e3:.3f} mm, 1e-4 vs 5e-5 {e2 * 1e3:.3f} mm")
    # with the default step the error (~ the 1e-4 vs 5e-5 difference) stays under 0.1 mm,
    # a fifth of the 0.5 mm reach tolerance, on a movement of > 1 m/s
    assert e2 < 0.1e-3
    # halving the step halves the difference (first order): ratio 2 +/- 0.5
    assert 1.5 < e1 / e2 < 2.5


def test_quaternion_stays_unit(opening):
    for dt, (_, qn) in opening.items():
        # renormalised every step: only rounding (a few ulp) remains
        assert np.abs(qn - 1.0).max() < 1e-12
