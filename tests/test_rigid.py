"""The written-out 3x3 algebra of envelope.model.rigid against numpy's."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from envelope.model.rigid import inverse3_into, world_inertia_into

#: both are a few products and sums of O(1) numbers: double rounding, 1e-15 relative
EXACT = 1e-13


def world_inertia(R, body):
    out = np.empty((3, 3))
    world_inertia_into(R, body, out)
    return out


def inverse3(M):
    out = np.empty((3, 3))
    inverse3_into(M, out)
    return out


def test_world_inertia_is_the_rotated_tensor():
    rng = np.random.default_rng(0)
    for _ in range(100):
        R = Rotation.random(random_state=rng).as_matrix()
        B = rng.normal(size=(3, 3))
        body = B @ B.T + 3 * np.eye(3)  # symmetric positive definite, like an inertia
        got = world_inertia(R, body)
        np.testing.assert_allclose(got, R @ body @ R.T, rtol=0, atol=EXACT * np.abs(body).max())
        np.testing.assert_allclose(got, got.T, rtol=0, atol=EXACT * np.abs(body).max())


def test_inverse3_inverts():
    rng = np.random.default_rng(1)
    for _ in range(100):
        B = rng.normal(size=(3, 3))
        M = B @ B.T + 0.5 * np.eye(3)
        inv = inverse3(M)
        np.testing.assert_allclose(inv @ M, np.eye(3), rtol=0, atol=1e-11)
        np.testing.assert_allclose(inv, np.linalg.inv(M), rtol=1e-10, atol=1e-12)
    # the mandible's own inertia (kg m^2, entries ~1e-4): the scale does not matter
    M = np.diag([3.1e-4, 2.2e-4, 4.0e-4])
    np.testing.assert_allclose(inverse3(M), np.diag(1 / np.diag(M)), rtol=EXACT)
