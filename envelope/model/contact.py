"""Compressive-only contacts (condyle on the articular surface, teeth) and tension-only ligaments.

Each surface is a height field over the horizontal displacement of the point it constrains (a
condyle centre or a lower tooth point): the point must stay below ``z = h(u)`` in coordinates
relative to its rest position, where ``h`` is a cubic Hermite spline through tabulated knots
(travel [m], height [m], slope [-]), continued linearly beyond its ends, and the travel ``u``
measures the displacement along the surface's guidance direction, optionally bent into an arch
(:func:`surface_gap`). The profile is the path of the point itself (for a condyle: the
articular surface offset by condyle radius and disc; for a tooth point: the upper tooth surface
it slides on), so the rest position lies on it. Contact is a stiff, damped, frictionless
penalty along the surface normal.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import jit


@jit(inline="always")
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


@jit(inline="always")
def penalty_force(gap: float, gap_rate: float, stiffness: float, damping: float) -> float:
    """Compressive-only penalty force magnitude [N] for a signed gap [m] (negative = overlap)
    and its rate [m/s]; zero when apart, never negative (no adhesion)."""
    if gap >= 0.0:
        return 0.0
    return max(0.0, -stiffness * gap - damping * gap_rate)


@jit(inline="always")
def surface_gap(dx: float, dy: float, dz: float, direction: np.ndarray, curvature: float,
                knots: np.ndarray, heights: np.ndarray,
                slopes: np.ndarray) -> tuple[float, float, float, float]:
    """Signed gap [m] of a point displaced (dx, dy, dz) [m] from its rest position below the
    surface ``z = h(u)``, and the unit normal (x, y, z) along which the surface pushes it.

    The travel ``u = n . d + curvature / 2 (t . d)^2`` [m] measures the horizontal displacement
    ``d = (dx, dy)`` along the unit direction ``n`` (``direction``), bent by ``curvature``
    [1/m] along its perpendicular ``t`` (an arch whose edge curves back on both sides: the
    upper incisal edges). With ``n = (1, 0)`` and no curvature this is a sagittal profile
    extruded mediolaterally (the articular eminence).
    """
    nx, ny = direction[0], direction[1]
    across = -ny * dx + nx * dy
    u = nx * dx + ny * dy + 0.5 * curvature * across * across
    h, dh = profile_height(u, knots, heights, slopes)
    hx = dh * (nx - curvature * across * ny)
    hy = dh * (ny + curvature * across * nx)
    norm = math.sqrt(1.0 + hx * hx + hy * hy)
    return (h - dz) / norm, hx / norm, hy / norm, -1.0 / norm


@jit(inline="always")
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
