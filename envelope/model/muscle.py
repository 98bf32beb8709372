"""Lumped-sarcomere Hill-type muscle (Koolstra & van Eijden 1997; Peck et al. 2000 curves).

A muscle portion is a straight line from its fixed origin to its mandibular insertion. The
tendon (a fixed share ``tendon_ratio`` of the optimal length) is rigid, so the fibres take the
whole change of origin-insertion length ``l`` [m] and the sarcomeres scale with them:

    lf = (l - tr * l_opt) / ((1 - tr) * l_opt)           normalised fibre length [-]
    vf = dl/dt / ((1 - tr) * l_opt * v_max)              normalised fibre velocity [-]
    F  = F_max * (a * fL(lf) * fV(vf) + fP(l))            force [N], tension positive

All functions are pure and compiled; they take scalars so that they compose in the dynamics
kernel and can be called (and tested) from Python.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import jit


@jit(inline="always")
def active_force_length_and_slope(lf: float, half_width: float) -> tuple[float, float]:
    """Raised-cosine active force-length fL [-] (1 at lf = 1, 0 beyond 1 -/+ half_width) and
    its slope d fL / d lf [-], from one angle (the compiled code takes sine and cosine in one
    call: an eighth of the model's evaluation)."""
    x = (lf - 1.0) / half_width
    if x <= -1.0 or x >= 1.0:
        return 0.0, 0.0
    return (0.5 * (1.0 + math.cos(math.pi * x)),
            -0.5 * math.pi / half_width * math.sin(math.pi * x))


@jit(inline="always")
def active_force_length(lf: float, half_width: float) -> float:
    """Raised-cosine active force-length fL [-]: 1 at lf = 1, 0 beyond 1 -/+ half_width."""
    return active_force_length_and_slope(lf, half_width)[0]


@jit(inline="always")
def force_velocity(vf: float, curvature: float, eccentric_ratio: float) -> float:
    """Force-velocity fV [-] at normalised fibre velocity vf (lengthening positive).

    Shortening: Hill's hyperbola (1 + vf) / (1 - vf / k), zero at vf = -1. Lengthening: a
    hyperbola rising to the plateau ``eccentric_ratio`` with the slope matched at vf = 0.
    """
    if vf <= -1.0:
        return 0.0
    if vf <= 0.0:
        return (1.0 + vf) / (1.0 - vf / curvature)
    d = (eccentric_ratio - 1.0) / (1.0 + 1.0 / curvature)
    return (eccentric_ratio * vf + d) / (vf + d)


@jit(inline="always")
def force_velocity_slope(vf: float, curvature: float, eccentric_ratio: float) -> float:
    """d fV / d vf [-]."""
    if vf <= -1.0:
        return 0.0
    if vf <= 0.0:
        den = 1.0 - vf / curvature
        return (1.0 + 1.0 / curvature) / (den * den)
    d = (eccentric_ratio - 1.0) / (1.0 + 1.0 / curvature)
    return d * (eccentric_ratio - 1.0) / ((vf + d) * (vf + d))


@jit(inline="always")
def passive_force_length(l: float, l_opt: float, l_max: float, fraction: float) -> float:
    """Parallel elastic force fP [-] (Peck 2000): rises linearly from 0 at the optimal length to
    ``fraction`` at ``l_max`` and stays there."""
    x = (l - l_opt) / (l_max - l_opt)
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return fraction
    return fraction * x


@jit(inline="always")
def passive_force_length_slope(l: float, l_opt: float, l_max: float, fraction: float) -> float:
    """d fP / d l [1/m]."""
    x = (l - l_opt) / (l_max - l_opt)
    if x <= 0.0 or x >= 1.0:
        return 0.0
    return fraction / (l_max - l_opt)


@jit
def activation_step(a: np.ndarray, u: np.ndarray, dt: float, tau_act: float,
                    tau_deact: float) -> None:
    """First-order activation dynamics da/dt = (u - a) / tau of every muscle, integrated
    exactly over ``dt`` [s] for constant excitations ``u``, in place: a = u + (a - u)
    exp(-dt / tau), tau the activation constant where u > a, else the deactivation constant
    (two exponentials for all muscles). Stays within [0, 1] for u, a in [0, 1]."""
    rise, fall = math.exp(-dt / tau_act), math.exp(-dt / tau_deact)
    for i in range(a.shape[0]):
        a[i] = u[i] + (a[i] - u[i]) * (rise if u[i] > a[i] else fall)


@jit
def excitation_for(a_now: float, a_target: float, horizon: float, tau_act: float,
                   tau_deact: float) -> float:
    """Constant excitation that brings activation from ``a_now`` to ``a_target`` in ``horizon``
    seconds (the inverse of :func:`activation_step`), clipped to [0, 1]."""
    tau = tau_act if a_target > a_now else tau_deact
    decay = math.exp(-horizon / tau)
    u = (a_target - a_now * decay) / (1.0 - decay)
    return min(1.0, max(0.0, u))
