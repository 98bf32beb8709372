"""Newton-Euler dynamics of the mandible (and a mobile hyoid) and the linearly implicit step.

State (SI, skull frame): centre-of-mass position ``p`` [m], orientation quaternion ``q``, linear
velocity ``v`` [m/s], angular velocity ``w`` [rad/s] and one activation per muscle; with a
mobile hyoid also the hyoid's, packed as ``hyoid = (p, q, v, w)`` (13,). Every force element
(muscle, condyle and tooth contact, joint wall, ligament, gravity, the hyoid's tissue) acts at a
point; its force and moment about the centre of mass add up to each body's six-component wrench

    m dv/dt = F,      I dw/dt = M - w x (I w),      I = R I_body R^T.

A suprahyoid muscle pulls both bodies with one force (equal and opposite at its two ends). The
bodies are stepped one after the other from the same evaluation: each step is implicit in its
own body's stiffness (the other end of a shared muscle held where it is over the step) and
explicit in the coupling, which is weak next to either body's own stiffness.

Contacts make the system stiff (2e6 N/m on a 0.05 kg effective mass), and force-velocity
damping of strong muscles more so. The step is linearly implicit (a Rosenbrock-Euler step on
the velocities): with D = dF/dV and K = dF/dX the damping and stiffness of all elements,
projected on the six velocity coordinates,

    (M - dt D - dt^2 K) dV = dt (F + dt K V),    V += dV,    X += dt V,

which stays stable at steps where explicit schemes diverge; activations are integrated exactly
for the excitation held over the step (:func:`envelope.model.muscle.activation_step`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..compiled import jit
from .contact import blankevoort_force, penalty_force, surface_gap
from .muscle import (
    activation_step,
    active_force_length_and_slope,
    force_velocity,
    force_velocity_slope,
    passive_force_length,
    passive_force_length_slope,
)
from .rigid import quat_integrate_into, quat_to_matrix_into, world_inertia_into


class Kernel(NamedTuple):
    """The model as flat SI arrays for the compiled kernels (built by :mod:`envelope.model.jaw`).

    Body-frame points are relative to the centre of mass at rest with the rest orientation as
    the identity; world points are in the skull frame.
    """

    mass: float
    gravity: float
    body_damping: np.ndarray  # (2,) N s/m, N m s/rad: the mandible's soft-tissue damping
    inertia_body: np.ndarray  # (3, 3) kg m^2 about the centre of mass
    muscle_origin: np.ndarray  # (n, 3) fixed end, world (the rest point if it is on the hyoid)
    muscle_insertion: np.ndarray  # (n, 3) moving end, in its body's frame (mandible or hyoid)
    muscle_on_hyoid: np.ndarray  # (n,) bool: inserts on the hyoid (the hyoid's own muscles)
    muscle_from_hyoid: np.ndarray  # (n,) bool: origin moves with a mobile hyoid (suprahyoids)
    muscle_hyoid_origin: np.ndarray  # (n, 3) that origin in the hyoid frame (zeros otherwise)
    muscle_max_force: np.ndarray  # (n,) N
    muscle_optimal_length: np.ndarray  # (n,) m, muscle-tendon length at optimal fibre length
    muscle_tendon_ratio: np.ndarray  # (n,)
    muscle_max_length: np.ndarray  # (n,) m, passive curve reaches its fraction here
    muscle_passive_fraction: np.ndarray  # (n,)
    active_force_length_half_width: float  # fL is zero beyond 1 -/+ this [optimal lengths]
    max_shortening_velocity: float  # fibre lengths per s
    force_velocity_curvature: float  # Hill's a / F0
    eccentric_force_ratio: float  # lengthening plateau / F0
    activation_time_constant: float  # s
    deactivation_time_constant: float  # s
    profile_point: np.ndarray  # (c, 3) body
    profile_rest: np.ndarray  # (c, 3) world
    profile_sign: np.ndarray  # (c,) +1: stay below the profile (a surface); -1: stay above it
    profile_shift: np.ndarray  # (c,) m, the profile lowered by this much (0 for surfaces)
    profile_direction: np.ndarray  # (c, 2) unit horizontal guidance direction (x, y)
    profile_curvature: np.ndarray  # (c,) 1/m, arch curvature across the guidance direction
    profile_knots: np.ndarray  # (c, K) m, zero-padded beyond profile_count
    profile_heights: np.ndarray  # (c, K) m
    profile_slopes: np.ndarray  # (c, K)
    profile_count: np.ndarray  # (c,) int, knots used
    profile_stiffness: np.ndarray  # (c,) N/m
    profile_damping: np.ndarray  # (c,) N s/m
    wall_point: np.ndarray  # (w, 3) body
    wall_origin: np.ndarray  # (w, 3) world, a point of the wall plane
    wall_normal: np.ndarray  # (w, 3) world, direction of the wall's push
    wall_stiffness: np.ndarray  # (w,)
    wall_damping: np.ndarray  # (w,)
    ligament_skull: np.ndarray  # (l, 3) world
    ligament_mandible: np.ndarray  # (l, 3) body
    ligament_slack: np.ndarray  # (l,) m
    ligament_toe_strain: np.ndarray  # (l,)
    ligament_stiffness: np.ndarray  # (l,) N per unit strain
    ligament_damping: np.ndarray  # (l,) N s/m
    hyoid_mobile: bool
    hyoid_mass: float  # kg
    hyoid_inertia_body: np.ndarray  # (3, 3) kg m^2 about its centre of mass
    hyoid_rest: np.ndarray  # (3,) centre of mass at rest, world
    hyoid_tissue: np.ndarray  # (4,) N/m, N s/m, N m/rad, N m s/rad to the rest pose


class StateArrays(NamedTuple):
    """The arrays of a state for the compiled kernels (SI, skull frame), updated in place:
    the mandible's centre of mass ``p`` [m], orientation quaternion ``q``, velocity ``v``
    [m/s], angular velocity ``w`` [rad/s], the activations ``a`` and the hyoid's packed
    ``(p, q, v, w)`` (13,)."""

    p: np.ndarray
    q: np.ndarray
    v: np.ndarray
    w: np.ndarray
    a: np.ndarray
    hyoid: np.ndarray


class Workspace(NamedTuple):
    """What one evaluation leaves (SI): each body's wrench about its centre of mass with its
    stiffness and damping, the force of every element, each muscle's length, unit wrench on
    the mandible and active force per unit activation, the gaps of the contacts then the
    walls (negative = overlap), the generalised direction (n, r x n) of every element's force
    on the mandible (contacts, walls, ligaments) and each body's rotation matrix; then the
    step's work arrays. Preallocated, filled in place: the hot loop makes no arrays."""

    F6: np.ndarray  # (6,) mandible wrench [N, N m]
    K6: np.ndarray  # (6, 6) its stiffness
    D6: np.ndarray  # (6, 6) its damping
    H6: np.ndarray  # (6,) the hyoid's wrench
    HK6: np.ndarray
    HD6: np.ndarray
    muscle_force: np.ndarray  # (n,) active + passive [N]
    muscle_active: np.ndarray
    muscle_passive: np.ndarray
    muscle_length: np.ndarray  # (n,) [m]
    muscle_wrench: np.ndarray  # (n, 6) unit wrench on the mandible about its centre of mass
    muscle_gain: np.ndarray  # (n,) active force per unit activation [N]
    contact_force: np.ndarray  # (c,) contacts [N]
    wall_force: np.ndarray  # (w,) fossa walls [N]
    ligament_force: np.ndarray  # (l,) [N]
    gap: np.ndarray  # (c + w,) [m]
    element_g: np.ndarray  # (c + w + l, 6)
    rotation: np.ndarray  # (3, 3) the mandible's, mandible frame -> skull frame
    hyoid_rotation: np.ndarray  # (3, 3) the hyoid's
    step_inertia: np.ndarray  # (3, 3) work arrays of the step
    step_matrix: np.ndarray  # (6, 6)
    step_vector: np.ndarray  # (6,)

    @staticmethod
    def empty(n_muscles: int, n_contacts: int, n_walls: int, n_ligaments: int) -> "Workspace":
        z = np.zeros
        return Workspace(z(6), z((6, 6)), z((6, 6)), z(6), z((6, 6)), z((6, 6)),
                         z(n_muscles), z(n_muscles), z(n_muscles), z(n_muscles),
                         z((n_muscles, 6)), z(n_muscles), z(n_contacts),
                         z(n_walls), z(n_ligaments), z(n_contacts + n_walls),
                         z((n_contacts + n_walls + n_ligaments, 6)), np.eye(3), np.eye(3),
                         z((3, 3)), z((6, 6)), z(6))


@jit(inline="always")
def body_point(R, p, v, w, x0, x1, x2):
    """The body-frame point (x0, x1, x2) [m] on a body at ``R``, ``p`` moving with ``v``,
    ``w``: its offset r from the centre of mass, its velocity u and its world position (skull
    frame), as nine scalars (no arrays made in the hot loop)."""
    r0 = R[0, 0] * x0 + R[0, 1] * x1 + R[0, 2] * x2
    r1 = R[1, 0] * x0 + R[1, 1] * x1 + R[1, 2] * x2
    r2 = R[2, 0] * x0 + R[2, 1] * x1 + R[2, 2] * x2
    u0 = v[0] + w[1] * r2 - w[2] * r1
    u1 = v[1] + w[2] * r0 - w[0] * r2
    u2 = v[2] + w[0] * r1 - w[1] * r0
    return r0, r1, r2, u0, u1, u2, p[0] + r0, p[1] + r1, p[2] + r2


@jit(inline="always")
def _point_at(R, p, v, w, X, i):
    """:func:`body_point` of row ``i`` of the body-frame points ``X`` (k, 3) [m]."""
    return body_point(R, p, v, w, X[i, 0], X[i, 1], X[i, 2])


@jit(inline="always")
def _unit(e0, e1, e2):
    """The unit vector along (e0, e1, e2) and its length."""
    length = math.sqrt(e0 ** 2 + e1 ** 2 + e2 ** 2)
    return e0 / length, e1 / length, e2 / length, length


@jit(inline="always")
def _direction(r0, r1, r2, n0, n1, n2):
    """The generalised direction g = (n, r x n) of a unit force n at r, as a tuple."""
    return (n0, n1, n2, r1 * n2 - r2 * n1, r2 * n0 - r0 * n2, r0 * n1 - r1 * n0)


@jit(inline="always")
def _set_direction(G, row, r0, r1, r2, n0, n1, n2):
    """Row ``row`` of ``G`` := :func:`_direction`; returns it."""
    g = _direction(r0, r1, r2, n0, n1, n2)
    for k in range(6):
        G[row, k] = g[k]
    return g


@jit(inline="always")
def _add_force(g, magnitude, dmag_dpos, dmag_dvel, F6, K6, D6):
    """Add a force ``magnitude`` along the generalised direction ``g`` (n, r x n; a tuple) to
    the wrench ``F6``, and its rank-one stiffness/damping g g^T to ``K6``/``D6`` (dmag_* are
    the magnitude's derivatives with respect to the point's displacement/velocity along n;
    only the upper triangles are updated)."""
    for i in range(6):
        F6[i] += magnitude * g[i]
    if dmag_dpos != 0.0 or dmag_dvel != 0.0:
        for i in range(6):  # upper triangle; :func:`_symmetrise` fills the rest
            for j in range(i, 6):
                gg = g[i] * g[j]
                K6[i, j] += dmag_dpos * gg
                D6[i, j] += dmag_dvel * gg


@jit(inline="always")
def _symmetrise(M):
    """Copy the upper triangle of the 6x6 ``M`` into its lower triangle."""
    for i in range(6):
        for j in range(i):
            M[i, j] = M[j, i]


@jit(inline="always")
def _muscle(kernel, i, length, ldot, a):
    """Hill-type force of muscle ``i`` at ``length`` [m], lengthening speed ``ldot`` [m/s] and
    activation ``a``: (active, passive, active force per unit activation, d force/d length,
    d force/d ldot) [N, N, N, N/m, N s/m]."""
    hw, vmax = kernel.active_force_length_half_width, kernel.max_shortening_velocity
    curv, fecc = kernel.force_velocity_curvature, kernel.eccentric_force_ratio
    lopt = kernel.muscle_optimal_length[i]
    lmax = kernel.muscle_max_length[i]
    frac = kernel.muscle_passive_fraction[i]
    tr = kernel.muscle_tendon_ratio[i]
    fibre = (1.0 - tr) * lopt
    lf = (length - tr * lopt) / fibre
    vf = ldot / (fibre * vmax)
    fmax = kernel.muscle_max_force[i]
    fl, fl_slope = active_force_length_and_slope(lf, hw)
    fv = force_velocity(vf, curv, fecc)
    gain = fmax * fl * fv
    passive = fmax * passive_force_length(length, lopt, lmax, frac)
    df_dl = fmax * (a * fl_slope * fv / fibre
                    + passive_force_length_slope(length, lopt, lmax, frac))
    df_dldot = fmax * a * fl * force_velocity_slope(vf, curv, fecc) / (fibre * vmax)
    return a * gain, passive, gain, df_dl, df_dldot


@jit(inline="always")
def _hyoid_tissue(kernel, hyoid, H6, HK6, HD6):
    """The passive tissue holding a mobile hyoid: a spring-damper to its rest pose (position
    and rotation vector), whose preload carries the hyoid's weight (gravity and preload
    cancel and are both left out)."""
    kt, ct, kr, cr = (kernel.hyoid_tissue[0], kernel.hyoid_tissue[1], kernel.hyoid_tissue[2],
                      kernel.hyoid_tissue[3])
    qw, qx, qy, qz = hyoid[3], hyoid[4], hyoid[5], hyoid[6]
    sn = math.sqrt(qx * qx + qy * qy + qz * qz)
    scale = 2.0 if sn < 1e-12 else 2.0 * math.atan2(sn, qw) / sn
    theta = (scale * qx, scale * qy, scale * qz)
    for k in range(3):
        H6[k] -= kt * (hyoid[k] - kernel.hyoid_rest[k]) + ct * hyoid[7 + k]
        H6[3 + k] -= kr * theta[k] + cr * hyoid[10 + k]
        HK6[k, k] -= kt
        HD6[k, k] -= ct
        HK6[3 + k, 3 + k] -= kr
        HD6[3 + k, 3 + k] -= cr


@jit
def evaluate(kernel, x, ws):
    """Evaluate every force element at the state ``x`` (:class:`StateArrays`) into ``ws``
    (:class:`Workspace`): the mandible's wrench about its centre of mass ``F6`` [N, N m]
    (gravity included, gyroscopic term excluded), its stiffness ``K6`` and damping ``D6``, the
    same for the hyoid (``H6``, ``HK6``, ``HD6``: its own muscles, the suprahyoids' pull and,
    when mobile, its tissue), the force of every element [N], each muscle's unit wrench on the
    mandible ``muscle_wrench`` (n, 6; zero for the hyoid's own muscles) and active force per
    unit activation ``muscle_gain`` [N] at its present length and velocity, the gaps of the
    contacts then the walls [m] (negative = overlap), the generalised direction ``(n, r x n)``
    of every element's force on the mandible, loaded or not (``element_g``: contacts, walls,
    ligaments; n the unit direction of its push or pull, r its point relative to the centre
    of mass), and both bodies' rotation matrices (which :func:`integrate` steps from)."""
    p, v, w, a, hyoid = x.p, x.v, x.w, x.a, x.hyoid
    R = ws.rotation
    quat_to_matrix_into(x.q, R)
    F6, K6, D6, H6, HK6, HD6 = ws.F6, ws.K6, ws.D6, ws.H6, ws.HK6, ws.HD6
    muscle_force, muscle_active, muscle_passive = ws.muscle_force, ws.muscle_active, \
        ws.muscle_passive
    muscle_length, muscle_wrench, muscle_gain = ws.muscle_length, ws.muscle_wrench, \
        ws.muscle_gain
    profile_force, wall_force, ligament_force = ws.contact_force, ws.wall_force, \
        ws.ligament_force
    gap_out, element_g = ws.gap, ws.element_g
    F6[:] = 0.0
    K6[:, :] = 0.0
    D6[:, :] = 0.0
    H6[:] = 0.0
    HK6[:, :] = 0.0
    HD6[:, :] = 0.0
    F6[2] -= kernel.mass * kernel.gravity
    for k in range(3):  # soft tissue around the mandible: viscous in its velocities
        F6[k] -= kernel.body_damping[0] * v[k]
        F6[3 + k] -= kernel.body_damping[1] * w[k]
        D6[k, k] -= kernel.body_damping[0]
        D6[3 + k, 3 + k] -= kernel.body_damping[1]
    if kernel.hyoid_mobile:
        _hyoid_tissue(kernel, hyoid, H6, HK6, HD6)
    ph, vh, wh = hyoid[0:3], hyoid[7:10], hyoid[10:13]
    Rh = ws.hyoid_rotation
    quat_to_matrix_into(hyoid[3:7], Rh)
    origin, insertion = kernel.muscle_origin, kernel.muscle_insertion
    for i in range(origin.shape[0]):
        if kernel.muscle_on_hyoid[i]:
            # the hyoid's own muscles: a fixed origin pulling a hyoid point
            r0, r1, r2, u0, u1, u2, x0, x1, x2 = _point_at(Rh, ph, vh, wh, insertion, i)
            e0, e1, e2, length = _unit(origin[i, 0] - x0, origin[i, 1] - x1,
                                       origin[i, 2] - x2)
            ldot = -(e0 * u0 + e1 * u1 + e2 * u2)
            active, passive, gain, df_dl, df_dldot = _muscle(kernel, i, length, ldot, a[i])
            _add_force(_direction(r0, r1, r2, e0, e1, e2), active + passive,
                       -max(df_dl, 0.0), -df_dldot, H6, HK6, HD6)
            muscle_wrench[i, :] = 0.0
        else:
            moving = kernel.muscle_from_hyoid[i]  # only ever set for a mobile hyoid
            if moving:  # a suprahyoid pulling from the moving hyoid
                h0, h1, h2, hu0, hu1, hu2, o0, o1, o2 = _point_at(
                    Rh, ph, vh, wh, kernel.muscle_hyoid_origin, i)
            else:
                h0 = h1 = h2 = hu0 = hu1 = hu2 = 0.0
                o0, o1, o2 = origin[i, 0], origin[i, 1], origin[i, 2]
            r0, r1, r2, u0, u1, u2, x0, x1, x2 = _point_at(R, p, v, w, insertion, i)
            e0, e1, e2, length = _unit(o0 - x0, o1 - x1, o2 - x2)
            ldot = -(e0 * u0 + e1 * u1 + e2 * u2)
            if moving:
                ldot += e0 * hu0 + e1 * hu1 + e2 * hu2
            active, passive, gain, df_dl, df_dldot = _muscle(kernel, i, length, ldot, a[i])
            # moving the insertion along e shortens the muscle: d(length) = -d(x . e)
            g = _set_direction(muscle_wrench, i, r0, r1, r2, e0, e1, e2)
            _add_force(g, active + passive, -max(df_dl, 0.0), -df_dldot,
                       F6, K6, D6)
            if moving:  # the same force pulls the hyoid toward the mandible
                _add_force(_direction(h0, h1, h2, -e0, -e1, -e2), active + passive,
                           -max(df_dl, 0.0), -df_dldot, H6, HK6, HD6)
        muscle_gain[i] = gain
        muscle_force[i] = active + passive
        muscle_active[i] = active
        muscle_passive[i] = passive
        muscle_length[i] = length
    n_profiles = kernel.profile_point.shape[0]
    n_walls = kernel.wall_point.shape[0]
    for c in range(n_profiles):
        r0, r1, r2, u0, u1, u2, x0, x1, x2 = _point_at(R, p, v, w, kernel.profile_point, c)
        k = kernel.profile_count[c]
        gap, e0, e1, e2 = surface_gap(
            x0 - kernel.profile_rest[c, 0], x1 - kernel.profile_rest[c, 1],
            x2 - kernel.profile_rest[c, 2] + kernel.profile_shift[c],
            kernel.profile_direction[c], kernel.profile_curvature[c],
            kernel.profile_knots[c, :k], kernel.profile_heights[c, :k],
            kernel.profile_slopes[c, :k])
        sign = kernel.profile_sign[c]  # a distraction limit holds the point above the profile
        gap *= sign
        e0, e1, e2 = e0 * sign, e1 * sign, e2 * sign
        f = penalty_force(gap, e0 * u0 + e1 * u1 + e2 * u2,
                          kernel.profile_stiffness[c], kernel.profile_damping[c])
        profile_force[c] = f
        gap_out[c] = gap
        g = _set_direction(element_g, c, r0, r1, r2, e0, e1, e2)
        if f > 0.0:
            _add_force(g, f, -kernel.profile_stiffness[c],
                       -kernel.profile_damping[c], F6, K6, D6)
    normal, wall_origin = kernel.wall_normal, kernel.wall_origin
    for c in range(n_walls):
        r0, r1, r2, u0, u1, u2, x0, x1, x2 = _point_at(R, p, v, w, kernel.wall_point, c)
        n0, n1, n2 = normal[c, 0], normal[c, 1], normal[c, 2]
        gap = (n0 * (x0 - wall_origin[c, 0]) + n1 * (x1 - wall_origin[c, 1])
               + n2 * (x2 - wall_origin[c, 2]))
        f = penalty_force(gap, n0 * u0 + n1 * u1 + n2 * u2, kernel.wall_stiffness[c],
                          kernel.wall_damping[c])
        wall_force[c] = f
        gap_out[n_profiles + c] = gap
        row = n_profiles + c
        g = _set_direction(element_g, row, r0, r1, r2, n0, n1, n2)
        if f > 0.0:
            _add_force(g, f, -kernel.wall_stiffness[c], -kernel.wall_damping[c],
                       F6, K6, D6)
    skull = kernel.ligament_skull
    for i in range(skull.shape[0]):
        r0, r1, r2, u0, u1, u2, x0, x1, x2 = _point_at(R, p, v, w, kernel.ligament_mandible, i)
        e0, e1, e2, length = _unit(skull[i, 0] - x0, skull[i, 1] - x1, skull[i, 2] - x2)
        f, df = blankevoort_force(length, kernel.ligament_slack[i],
                                  kernel.ligament_toe_strain[i], kernel.ligament_stiffness[i])
        damping = 0.0
        if f > 0.0:
            damping = kernel.ligament_damping[i]
            f = max(0.0, f - damping * (e0 * u0 + e1 * u1 + e2 * u2))
        ligament_force[i] = f
        row = n_profiles + n_walls + i
        g = _set_direction(element_g, row, r0, r1, r2, e0, e1, e2)
        if f > 0.0:
            _add_force(g, f, -df, -damping, F6, K6, D6)
    _symmetrise(K6)
    _symmetrise(D6)
    _symmetrise(HK6)
    _symmetrise(HD6)


@jit(inline="always")
def _solve_spd6(A, b):
    """Solve the symmetric positive definite 6x6 system A x = b by Cholesky, in place: the
    lower triangle of ``A`` becomes the factor, ``b`` the solution."""
    for i in range(6):
        for j in range(i + 1):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = math.sqrt(s) if i == j else s / A[j, j]
    for i in range(6):
        s = b[i]
        for k in range(i):
            s -= A[i, k] * b[k]
        b[i] = s / A[i, i]
    for i in range(5, -1, -1):
        s = b[i]
        for k in range(i + 1, 6):
            s -= A[k, i] * b[k]
        b[i] = s / A[i, i]


@jit(inline="always")
def _step_body(mass, inertia_body, p, q, v, w, dt, F6, K6, D6, R, inertia, A, rhs):
    """One linearly implicit step of one rigid body, in place, at its rotation ``R`` (what
    :func:`evaluate` left; ``F6`` is modified; ``inertia`` (3, 3), ``A`` (6, 6) and ``rhs``
    (6,) are work arrays)."""
    world_inertia_into(R, inertia_body, inertia)
    Iw0 = inertia[0, 0] * w[0] + inertia[0, 1] * w[1] + inertia[0, 2] * w[2]
    Iw1 = inertia[1, 0] * w[0] + inertia[1, 1] * w[1] + inertia[1, 2] * w[2]
    Iw2 = inertia[2, 0] * w[0] + inertia[2, 1] * w[1] + inertia[2, 2] * w[2]
    F6[3] -= w[1] * Iw2 - w[2] * Iw1  # the gyroscopic moment, w x (I w)
    F6[4] -= w[2] * Iw0 - w[0] * Iw2
    F6[5] -= w[0] * Iw1 - w[1] * Iw0
    for i in range(6):
        kv = 0.0
        for j in range(6):
            A[i, j] = -dt * D6[i, j] - dt * dt * K6[i, j]
            kv += K6[i, j] * (v[j] if j < 3 else w[j - 3])
        rhs[i] = dt * (F6[i] + dt * kv)
    for i in range(3):
        A[i, i] += mass
        for j in range(3):
            A[3 + i, 3 + j] += inertia[i, j]
    _solve_spd6(A, rhs)  # rhs := dV
    for k in range(3):
        v[k] += rhs[k]
        w[k] += rhs[3 + k]
        p[k] += dt * v[k]
    quat_integrate_into(q, w, dt)


@jit(inline="always")
def integrate(kernel, x, excitation, dt, ws):
    """Advance the state ``x`` in place by one linearly implicit step of ``dt`` [s] from the
    wrenches, stiffnesses and dampings that :func:`evaluate` left in ``ws`` at this state
    (its ``F6``, ``H6`` are modified), with the given excitations held. The hyoid moves only
    when mobile."""
    _step_body(kernel.mass, kernel.inertia_body, x.p, x.q, x.v, x.w, dt, ws.F6, ws.K6, ws.D6,
               ws.rotation, ws.step_inertia, ws.step_matrix, ws.step_vector)
    if kernel.hyoid_mobile:
        h = x.hyoid
        _step_body(kernel.hyoid_mass, kernel.hyoid_inertia_body, h[0:3], h[3:7], h[7:10],
                   h[10:13], dt, ws.H6, ws.HK6, ws.HD6, ws.hyoid_rotation, ws.step_inertia,
                   ws.step_matrix, ws.step_vector)
    activation_step(x.a, excitation, dt, kernel.activation_time_constant,
                    kernel.deactivation_time_constant)


@jit
def advance(kernel, x, excitation, dt, n_steps, evaluated, ws):
    """``n_steps`` steps of ``dt`` [s] (:func:`evaluate` then :func:`integrate` each) of the
    state ``x``, the excitations held. With ``evaluated`` the workspace ``ws`` already holds the
    evaluation at the present state and the first evaluation is skipped. Afterwards it holds
    the values at the start of the last step. One compiled loop: calling the kernels from
    Python costs more than evaluating them."""
    for k in range(n_steps):
        if k > 0 or not evaluated:
            evaluate(kernel, x, ws)
        integrate(kernel, x, excitation, dt, ws)
