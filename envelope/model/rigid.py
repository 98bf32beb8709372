"""Rigid-body kinematics of the mandible: unit quaternions, rotations and orientation angles.

Quaternions are ``(w, x, y, z)`` and rotate mandible-frame vectors into the skull frame. The
orientation angles decompose ``R = Rz(azimuth) Ry(elevation) Rx(roll)`` about the skull axes
(x anterior, y left, z superior): azimuth > 0 turns the chin to the left, elevation > 0 lowers
the chin (opening), roll > 0 raises the left side.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import jit


@jit(inline="always")
def quat_to_matrix_into(q: np.ndarray, R: np.ndarray) -> None:
    """Fill the 3x3 ``R`` with the rotation matrix of the unit quaternion ``q``."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    R[0, 0] = 1 - 2 * (y * y + z * z)
    R[0, 1] = 2 * (x * y - w * z)
    R[0, 2] = 2 * (x * z + w * y)
    R[1, 0] = 2 * (x * y + w * z)
    R[1, 1] = 1 - 2 * (x * x + z * z)
    R[1, 2] = 2 * (y * z - w * x)
    R[2, 0] = 2 * (x * z - w * y)
    R[2, 1] = 2 * (y * z + w * x)
    R[2, 2] = 1 - 2 * (x * x + y * y)


@jit(inline="always")
def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion."""
    R = np.empty((3, 3))
    quat_to_matrix_into(q, R)
    return R


@jit(inline="always")
def world_inertia_into(R: np.ndarray, inertia_body: np.ndarray, out: np.ndarray) -> None:
    """Fill the 3x3 ``out`` with the inertia tensor in the skull frame, ``R I_body R^T``,
    written out (for 3x3 matrices a call into BLAS costs more than the arithmetic)."""
    for i in range(3):
        ri0 = R[i, 0] * inertia_body[0, 0] + R[i, 1] * inertia_body[1, 0] \
            + R[i, 2] * inertia_body[2, 0]
        ri1 = R[i, 0] * inertia_body[0, 1] + R[i, 1] * inertia_body[1, 1] \
            + R[i, 2] * inertia_body[2, 1]
        ri2 = R[i, 0] * inertia_body[0, 2] + R[i, 1] * inertia_body[1, 2] \
            + R[i, 2] * inertia_body[2, 2]
        for j in range(3):
            out[i, j] = ri0 * R[j, 0] + ri1 * R[j, 1] + ri2 * R[j, 2]


@jit(inline="always")
def inverse3_into(M: np.ndarray, out: np.ndarray) -> None:
    """Fill the 3x3 ``out`` with the inverse of the invertible 3x3 ``M`` by its adjugate."""
    out[0, 0] = M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1]
    out[0, 1] = M[0, 2] * M[2, 1] - M[0, 1] * M[2, 2]
    out[0, 2] = M[0, 1] * M[1, 2] - M[0, 2] * M[1, 1]
    out[1, 0] = M[1, 2] * M[2, 0] - M[1, 0] * M[2, 2]
    out[1, 1] = M[0, 0] * M[2, 2] - M[0, 2] * M[2, 0]
    out[1, 2] = M[0, 2] * M[1, 0] - M[0, 0] * M[1, 2]
    out[2, 0] = M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0]
    out[2, 1] = M[0, 1] * M[2, 0] - M[0, 0] * M[2, 1]
    out[2, 2] = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    det = M[0, 0] * out[0, 0] + M[0, 1] * out[1, 0] + M[0, 2] * out[2, 0]
    for i in range(3):
        for k in range(3):
            out[i, k] /= det


@jit
def quat_integrate_into(q: np.ndarray, omega: np.ndarray, dt: float) -> None:
    """Advance ``q`` in place by the skull-frame angular velocity ``omega`` [rad/s] held for
    ``dt`` [s] (exact exponential map), renormalised."""
    th = math.sqrt(omega[0] ** 2 + omega[1] ** 2 + omega[2] ** 2) * dt
    if th < 1e-14:
        return
    s = math.sin(0.5 * th) / (th / dt)
    dw, dx, dy, dz = math.cos(0.5 * th), s * omega[0], s * omega[1], s * omega[2]
    w, x, y, z = q[0], q[1], q[2], q[3]
    q[0] = dw * w - dx * x - dy * y - dz * z
    q[1] = dw * x + dx * w + dy * z - dz * y
    q[2] = dw * y - dx * z + dy * w + dz * x
    q[3] = dw * z + dx * y - dy * x + dz * w
    norm = math.sqrt(0.0 + q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    for k in range(4):
        q[k] /= norm


@jit
def orientation_angles(R: np.ndarray) -> tuple[float, float, float]:
    """(azimuth, elevation, roll) [rad] of ``R = Rz(az) Ry(el) Rx(roll)``."""
    el = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    az = math.atan2(R[1, 0], R[0, 0])
    roll = math.atan2(R[2, 1], R[2, 2])
    return az, el, roll
