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
from .model.dynamics import evaluate
from .model.muscle import active_force_length, excitation_for, force_velocity
from .model.rigid import quat_to_matrix


class LPFailure(RuntimeError):
    """HiGHS reported the control LP infeasible or failed."""


@njit(cache=True)
def control_problem(kernel, p, q, v, w, a, incisor_body, goal, horizon, objective_code,
                    weights, moment_scale, velocity_feedback, F6, K6, D6, muscle_force,
                    muscle_active, muscle_passive, muscle_length, profile_force, wall_force,
                    ligament_force, gap):
    """Build the control LP at the present state.

    Returns ``(cols, fixed, W, a_lo, a_hi)``: the wrench per unit decision ``cols`` (6, n), the
    decision-free resultant ``fixed`` (6), the objective vector ``W`` (6) and the reachable
    activation bounds. ``objective_code`` 0 = paper, 1 = incisor_acceleration.
    """
    n = a.shape[0]
    tau_a, tau_d = kernel.muscle_constants[4], kernel.muscle_constants[5]
    a_lo = a * math.exp(-horizon / tau_d)
    a_hi = 1.0 - (1.0 - a) * math.exp(-horizon / tau_a)
    R = quat_to_matrix(q)
    evaluate(kernel, p, R, v, w, a_lo, F6, K6, D6, muscle_force, muscle_active, muscle_passive,
             muscle_length, profile_force, wall_force, ligament_force, gap)
    fixed = F6.copy()
    hw, vmax, curv, fecc = (kernel.muscle_constants[0], kernel.muscle_constants[1],
                            kernel.muscle_constants[2], kernel.muscle_constants[3])
    cols = np.zeros((6, n))
    for i in range(n):
        r = R @ kernel.muscle_insertion[i]
        x = p + r
        d = kernel.muscle_origin[i] - x
        length = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
        e = d / length
        u = v + np.cross(w, r)
        ldot = -np.dot(e, u)
        lopt = kernel.muscle_optimal_length[i]
        tr = kernel.muscle_tendon_ratio[i]
        fibre = (1.0 - tr) * lopt
        gain = (kernel.muscle_max_force[i] * active_force_length((length - tr * lopt) / fibre, hw)
                * force_velocity(ldot / (fibre * vmax), curv, fecc) * (a_hi[i] - a_lo[i]))
        m = np.cross(r, e)
        cols[0, i], cols[1, i], cols[2, i] = gain * e[0], gain * e[1], gain * e[2]
        cols[3, i], cols[4, i], cols[5, i] = gain * m[0], gain * m[1], gain * m[2]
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


@njit(cache=True)
def excitations(a, a_lo, a_hi, A, horizon, tau_act, tau_deact):
    """Excitations that drive each activation to ``a_lo + A (a_hi - a_lo)`` over the horizon
    (inverse activation dynamics; A = 1 gives 1, A = 0 gives 0)."""
    u = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        u[i] = excitation_for(a[i], a_lo[i] + A[i] * (a_hi[i] - a_lo[i]), horizon, tau_act,
                              tau_deact)
    return u
