"""Compressive-only contacts (condyle on the articular surface, teeth) and tension-only ligaments.

Surfaces are sagittal profiles extruded mediolaterally: the constrained point (a condyle centre or
a bite point) must stay below ``z = h(x)`` in coordinates relative to its rest position, where
``h`` is a cubic Hermite spline through tabulated knots (anterior travel [m], height [m], slope
[-]) and continues linearly beyond its ends. The profile is the path of the point itself (for a
condyle: the articular surface offset by condyle radius and disc), so the rest position lies on
it. Contact is a stiff, damped, frictionless penalty along the profile normal.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def profile_height(u: float, knots: np.ndarray, heights: np.ndarray,
                   slopes: np.ndarray) -> tuple[float, float]:
    """Height h(u) [m] and slope h'(u) [-] of a Hermite profile at anterior travel ``u`` [m]."""
    n = knots.shape[0]
    if u <= knots[0]:
        return heights[0] + slopes[0] * (u - knots[0]), slopes[0]
    if u >= knots[n - 1]:
        return heights[n - 1] + slopes[n - 1] * (u - knots[n - 1]), slopes[n - 1]
    k = 0
    while u > knots[k + 1]:
        k += 1
    w = knots[k + 1] - knots[k]
    t = (u - knots[k]) / w
    t2 = t * t
    t3 = t2 * t
    h00 = 2 * t3 - 3 * t2 + 1
    h10 = t3 - 2 * t2 + t
    h01 = -2 * t3 + 3 * t2
    h11 = t3 - t2
    h = h00 * heights[k] + h10 * w * slopes[k] + h01 * heights[k + 1] + h11 * w * slopes[k + 1]
    d00 = (6 * t2 - 6 * t) / w
    d10 = 3 * t2 - 4 * t + 1
    d01 = (-6 * t2 + 6 * t) / w
    d11 = 3 * t2 - 2 * t
    dh = d00 * heights[k] + d10 * slopes[k] + d01 * heights[k + 1] + d11 * slopes[k + 1]
    return h, dh


@njit(cache=True)
def penalty_force(gap: float, gap_rate: float, stiffness: float, damping: float) -> float:
    """Compressive-only penalty force magnitude [N] for a signed gap [m] (negative = overlap)
    and its rate [m/s]; zero when apart, never negative (no adhesion)."""
    if gap >= 0.0:
        return 0.0
    return max(0.0, -stiffness * gap - damping * gap_rate)


@njit(cache=True)
def profile_gap(dx: float, dz: float, knots: np.ndarray, heights: np.ndarray,
                slopes: np.ndarray) -> tuple[float, float, float]:
    """Signed gap [m] of a point at (dx, dz) [m] from its rest position below the profile, and
    the x and z components of the unit normal along which the surface pushes it."""
    h, dh = profile_height(dx, knots, heights, slopes)
    norm = math.sqrt(1.0 + dh * dh)
    return (h - dz) / norm, dh / norm, -1.0 / norm


@njit(cache=True)
def blankevoort_force(length: float, slack: float, toe_strain: float,
                      stiffness_per_strain: float) -> tuple[float, float]:
    """Ligament tension [N] and its length derivative [N/m] (Blankevoort & Huiskes 1991):
    zero when slack, quadratic toe region up to twice ``toe_strain``, linear beyond."""
    e = length / slack - 1.0
    if e <= 0.0:
        return 0.0, 0.0
    if e <= 2.0 * toe_strain:
        return (stiffness_per_strain * e * e / (4.0 * toe_strain),
                stiffness_per_strain * e / (2.0 * toe_strain) / slack)
    return stiffness_per_strain * (e - toe_strain), stiffness_per_strain / slack
