"""Time-step convergence of the linearly implicit integrator on a moving jaw, and the exact
quaternion exponential of the orientation update."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from envelope.model.rigid import quat_integrate_into

from conftest import OPENERS, excitation

CHUNK = 0.005
STEPS = (2e-4, 1e-4, 5e-5, 2.5e-5)  # halving from twice the default 0.1 ms


def _trajectory(jaw, u, dt, duration=0.3):
    s = jaw.settle_rest()
    xs = []
    for _ in range(int(round(duration / CHUNK))):
        jaw.advance(s, u, CHUNK, dt)
        xs.append(jaw.snapshot(s).incisor.copy())
    return np.array(xs)


@pytest.fixture(scope="module")
def opening(jaw):
    """Openers at full excitation from rest, 0.3 s, sampled every 5 ms, per step size: the
    incisor drops 40 mm, fastest (1.2 m/s) at 35-40 ms, on the teeth and the eminences the
    first ~10 ms, then against the stretched closers and the capsule."""
    u = excitation(jaw, OPENERS)
    return {dt: _trajectory(jaw, u, dt) for dt in STEPS}


def _differences(opening, index=None):
    """Incisor differences between consecutive step sizes [m], at one sample or the largest
    along the path."""
    out = []
    for a, b in zip(STEPS, STEPS[1:]):
        d = np.linalg.norm(opening[a] - opening[b], axis=1)
        out.append(d.max() if index is None else d[index])
    return np.array(out)


def test_the_moving_jaw_converges_at_first_order(opening):
    """At 40 ms, while the incisor moves at 1.2 m/s (not where it rests: there any step size
    agrees), the position differences between successive step sizes halve with the step.
    Measured 0.104, 0.051, 0.025 mm (ratios 2.02, 2.03): first order, as a linearly implicit
    Euler step must be (second order would give 4)."""
    i = round(0.040 / CHUNK) - 1
    speed = np.linalg.norm(opening[1e-4][i + 1] - opening[1e-4][i - 1]) / (2 * CHUNK)
    assert speed > 1.0  # m/s: the jaw is moving fast there
    d = _differences(opening, i)
    print("at 40 ms:", d * 1e3, "mm; ratios", d[:-1] / d[1:])
    assert np.all((1.8 < d[:-1] / d[1:]) & (d[:-1] / d[1:] < 2.2))
    # the default step's error (about the 0.1 vs 0.05 ms difference, measured 0.051 mm) is a
    # sixth of the 0.3 mm reach tolerance; 0.1 mm bound
    assert d[1] < 0.1e-3


def test_the_whole_path_converges_at_first_order(opening):
    """The largest difference over the path (at 45 ms, the fastest part). Measured 0.126,
    0.062, 0.031 mm (ratios 2.03, 2.03); at the end, where the jaw rests on its limits, the
    step sizes agree to 1e-7 mm whatever their order, which is why the end is not the test."""
    e = _differences(opening)
    print("largest along the path:", e * 1e3, "mm; ratios", e[:-1] / e[1:])
    assert np.all((1.8 < e[:-1] / e[1:]) & (e[:-1] / e[1:] < 2.2))
    assert e[1] < 0.12e-3  # measured 0.062 mm at the default step (0.1 vs 0.05 ms)


@pytest.mark.parametrize("omega", [(0.0, 0.0, 3.0), (1.0, -2.0, 0.5), (40.0, 25.0, -60.0)])
def test_quaternion_update_is_the_exact_exponential(omega):
    """One step turns by the rotation vector omega dt about the skull axes (applied on the
    left), and a constant omega over 10^4 steps adds up to one turn by omega T: the exact
    exponential map. A linearised update (q + dt/2 omega q, renormalised) turns by
    2 atan(|omega| dt / 2) instead, 2e-8 rad short after 10^4 steps at 3 rad/s (3.7e-4 rad at
    75 rad/s). Measured 3e-17 after one step, 3.6e-14 after 10^4 (rounding)."""
    omega = np.array(omega)
    q0 = Rotation.from_rotvec([0.2, -0.5, 0.3])
    q = np.roll(q0.as_quat(), 1)  # scipy is (x, y, z, w), ours (w, x, y, z)
    dt = 1e-4
    one = q.copy()
    quat_integrate_into(one, omega, dt)
    one = np.roll(one, -1)
    expected = (Rotation.from_rotvec(omega * dt) * q0).as_quat()
    # the same rotation (q and -q are one): compare up to sign
    assert min(np.abs(one - expected).max(), np.abs(one + expected).max()) < 1e-15
    for _ in range(10_000):
        quat_integrate_into(q, omega, dt)
    turned = (Rotation.from_rotvec(omega * 10_000 * dt) * q0).as_matrix()
    got = Rotation.from_quat(np.roll(q, -1)).as_matrix()
    np.testing.assert_allclose(got, turned, rtol=0, atol=1e-12)  # 28x the measured 3.6e-14
