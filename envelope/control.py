"""The goal-directed muscle controller of Koolstra & van Eijden (2001), as a linear program.

At each control instant every muscle ``i`` can, within the horizon ``h`` (0.1 s), reach any
activation between ``a_lo = a e^(-h/tau_d)`` (complete deactivation) and
``a_hi = 1 - (1 - a) e^(-h/tau_a)`` (complete activation); at its present length and velocity
its force is then ``F_i = F_lo,i + A_i (F_hi,i - F_lo,i)`` with ``0 <= A_i <= 1``. The resultant
wrench on the mandible about its centre of mass (skull frame; forces [N], moments [N m]) is

    R = R_0 + sum_i g_i (F_hi,i - F_lo,i) A_i,     g_i = (e_i, r_i x e_i),

with R_0 everything that the decision does not change (gravity, contacts, ligaments, muscles at
F_lo). The controller maximises ``W . R`` over A, where W comes from the incisor error
``d - c`` (goal minus incisor; optionally minus ``T_v`` times the incisor velocity):

* ``paper`` (method.md section 3, signs derived for x anterior, y left, z superior)::

      W = (a dx, b dy, g dz, 0, -e dz / L, d dy / L)

  R_x, R_y, R_z push the incisor along +x, +y, +z: each rewarded by the error along it. The
  azimuth moment M_z > 0 turns the chin (ahead of the centre of mass) to the left (+y): rewarded
  by dy. The elevation moment M_y > 0 (about the left axis) lowers the chin: rewarded by -dz.
  Roll M_x moves the incisor in no single direction: weight 0. L (``moment_length_scale_mm``)
  converts moments into force-like terms; it is a modelling choice (docs/controller.md).
* ``incisor_acceleration`` (unit-free): W . R is the acceleration of the incisor point toward
  the goal, ``(d - c) . (F / m + (I^-1 M) x r)``, i.e. W = (e / m, I^-1 (r x e)).

With bounds only the LP is separable: A_i = 1 where its objective coefficient is positive, else
0 (:func:`solve_bounds_only`; exact, tested against HiGHS). The ``roll_limited`` form adds
|R_roll| <= limit and is solved by HiGHS (:func:`solve_highs`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.optimize import linprog

from .config import Controller, LPForm, Objective
from .model.muscle import excitation_for
from .model.rigid import quat_to_matrix


class LPFailure(RuntimeError):
    """HiGHS reported the control LP infeasible or failed."""


@njit(cache=True)
def control_problem(kernel, p, q, v, w, a, incisor_body, goal, horizon, objective_code,
                    weights, moment_scale, velocity_feedback, F6, muscle_wrench, muscle_gain):
    """Build the control LP at the present state from what :func:`evaluate` left at it
    (``F6``, ``muscle_wrench``, ``muscle_gain``).

    Returns ``(cols, fixed, W, a_lo, a_hi)``: the wrench per unit decision ``cols`` (6, n), the
    decision-free resultant ``fixed`` (6, every muscle at its lower bound), the objective
    vector ``W`` (6) and the reachable activation bounds. ``objective_code`` 0 = paper,
    1 = incisor_acceleration.
    """
    tau_a, tau_d = kernel.muscle_constants[4], kernel.muscle_constants[5]
    a_lo = a * math.exp(-horizon / tau_d)
    a_hi = 1.0 - (1.0 - a) * math.exp(-horizon / tau_a)
    # muscle force is linear in activation at the present length and velocity
    cols = (muscle_wrench * (muscle_gain * (a_hi - a_lo))[:, None]).T.copy()
    fixed = F6 - muscle_wrench.T @ (muscle_gain * (a - a_lo))
    R = quat_to_matrix(q)
    r_inc = R @ incisor_body
    c = p + r_inc
    cdot = v + np.cross(w, r_inc)
    err = goal - c - velocity_feedback * cdot
    W = np.zeros(6)
    if objective_code == 0:
        W[0] = weights[0] * err[0]
        W[1] = weights[1] * err[1]
        W[2] = weights[2] * err[2]
        W[4] = -weights[4] * err[2] / moment_scale
        W[5] = weights[3] * err[1] / moment_scale
    else:
        ew = np.empty(3)
        ew[0], ew[1], ew[2] = weights[0] * err[0], weights[1] * err[1], weights[2] * err[2]
        W[:3] = ew / kernel.mass
        inertia = R @ kernel.inertia_body @ R.T
        W[3:] = np.linalg.solve(inertia, np.cross(r_inc, ew))
    return cols, fixed, W, a_lo, a_hi


def solve_bounds_only(cols: np.ndarray, W: np.ndarray) -> np.ndarray:
    """Exact optimum of max W.(cols A) over 0 <= A <= 1: A_i = 1 where (cols^T W)_i > 0."""
    return (cols.T @ W > 0.0).astype(float)


def solve_highs(cols: np.ndarray, fixed: np.ndarray, W: np.ndarray,
                roll_limit: float | None = None) -> np.ndarray:
    """The same LP solved by HiGHS, optionally with |roll moment of R| <= ``roll_limit`` [N m].

    Raises :class:`LPFailure` when HiGHS reports anything but an optimum.
    """
    n = cols.shape[1]
    A_ub = b_ub = None
    if roll_limit is not None:
        A_ub = np.vstack([cols[3], -cols[3]])
        b_ub = np.array([roll_limit - fixed[3], roll_limit + fixed[3]])
    res = linprog(-(cols.T @ W), A_ub=A_ub, b_ub=b_ub, bounds=[(0.0, 1.0)] * n, method="highs")
    if res.status != 0:
        raise LPFailure(f"HiGHS: {res.message}")
    return np.clip(res.x, 0.0, 1.0)


OBJECTIVE_CODES = {Objective.PAPER: 0, Objective.INCISOR_ACCELERATION: 1}


def choose(ctl: Controller, cols: np.ndarray, fixed: np.ndarray, W: np.ndarray) -> np.ndarray:
    """The muscle factors A for the controller's LP form."""
    if ctl.lp is LPForm.BOUNDS_ONLY:
        return solve_bounds_only(cols, W)
    return solve_highs(cols, fixed, W, ctl.roll_moment_limit_n_m)


def apply_synergy(u: np.ndarray, pairs, gain: float) -> None:
    """Set, in place, the excitation of the hyoid muscles that follow the suprahyoid openers:
    for each ``(followers, leaders)`` index pair (one per side), ``gain`` times the leaders'
    mean excitation, at most 1 (docs/controller.md, recruiting the hyoid muscles)."""
    for followers, leaders in pairs:
        u[followers] = min(1.0, gain * float(u[leaders].mean()))


@njit(cache=True)
def excitations(a, a_lo, a_hi, A, horizon, tau_act, tau_deact):
    """Excitations that drive each activation to ``a_lo + A (a_hi - a_lo)`` over the horizon
    (inverse activation dynamics; A = 1 gives 1, A = 0 gives 0)."""
    u = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        u[i] = excitation_for(a[i], a_lo[i] + A[i] * (a_hi[i] - a_lo[i]), horizon, tau_act,
                              tau_deact)
    return u
