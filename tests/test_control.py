"""The goal-directed controller: the LP forms, signs of the objective, reference movements."""

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from envelope.control import lp as control
from envelope.control import simplex
from envelope.config.loader import parse_config, read_toml
from envelope.config.schema import LPForm
from envelope.model.dynamics import evaluate
from envelope.model.jaw import CONTACT_NAMES, TOOTH_CONTACTS, WALL_NAMES, JawModel
from envelope.model.rigid import quat_to_matrix
from envelope.control.movement import Status, simulate

from conftest import CLOSERS, KOOLSTRA_TOML, OPENERS


def _problem(jaw, state, goal_mm, velocity_feedback_s=0.0):
    """The control LP at ``state`` for a goal [mm from the rest incisor]."""
    out = jaw.workspace()
    evaluate(jaw.kernel, state.arrays(), out)
    rest = jaw.snapshot(jaw.settle_rest()).incisor
    ctl = control.control_params(jaw)._replace(objective=control.PAPER,
                                               velocity_feedback=velocity_feedback_s)
    cols, fixed, W, a_lo, a_hi = control.control_problem(
        jaw.kernel, state.arrays(), jaw.incisor_body, rest + np.asarray(goal_mm) / 1000, ctl,
        out)
    return out, cols, fixed, W


def _choose(jaw, out, cols, fixed, W, lp_form):
    ctl = control.control_params(jaw)._replace(lp_form=lp_form)
    return control.choose(ctl, jaw.kernel, cols, fixed, W, out)


def _point_accelerations(jaw, state, out, wrench):
    """Acceleration [m/s^2] of every element's point along its force direction under the
    resultant ``wrench``, from the mass matrix (independently of control.unilateral_rows)."""
    R = quat_to_matrix(state.q)
    inertia = R @ jaw.kernel.inertia_body @ R.T
    acc = np.concatenate([wrench[:3] / jaw.kernel.mass, np.linalg.solve(inertia, wrench[3:])])
    return out.element_g @ acc


def test_bounds_only_is_the_optimum_of_its_lp():
    rng = np.random.default_rng(7)
    for _ in range(50):
        cols = rng.normal(size=(6, 24)) * rng.uniform(1, 200, size=24)
        W = rng.normal(size=6)
        c = cols.T @ W
        best = linprog(-c, bounds=[(0.0, 1.0)] * 24, method="highs")
        # HiGHS's optimality tolerance, relative to the objective
        assert c @ control.solve_bounds_only(c) == pytest.approx(-best.fun, rel=1e-9, abs=1e-9)


def test_roll_limited_lp_is_optimal_within_its_limit(jaw):
    rng = np.random.default_rng(3)
    for _ in range(20):
        cols = rng.normal(size=(6, 24)) * 50
        fixed = rng.normal(size=6)
        W = rng.normal(size=6)
        ctl = control.control_params(jaw)._replace(lp_form=control.ROLL_LIMITED,
                                                   roll_limit=0.5)
        A, status = control.choose(ctl, jaw.kernel, cols, fixed, W, jaw.workspace())
        roll = cols[3]
        ref = linprog(-(cols.T @ W), A_ub=np.vstack([roll, -roll]),
                      b_ub=[0.5 - fixed[3], 0.5 + fixed[3]], bounds=[(0, 1)] * 24,
                      method="highs")
        if ref.status == 2:  # the decision-free roll moment alone exceeds the limit
            assert status == simplex.INFEASIBLE
            continue
        assert status == simplex.OPTIMAL
        assert abs(fixed[3] + roll @ A) <= 0.5 + 1e-7  # HiGHS's feasibility tolerance
        assert (cols.T @ W) @ A == pytest.approx(-ref.fun, rel=1e-7, abs=1e-7)


def test_contact_aware_lp_pushes_no_loaded_tooth_harder(jaw):
    """With the teeth together and a goal straight up into them, the paper's LP drives every
    closer to its bound; the contact-aware one may not accelerate a loaded tooth point into
    its upper tooth more than the decision-free state does."""
    state = jaw.settle_rest()
    out, cols, fixed, W = _problem(jaw, state, (0.0, 0.0, 60.0))
    loaded_teeth = np.nonzero(out.contact_force[TOOTH_CONTACTS] > 0)[0] + TOOTH_CONTACTS.start
    assert len(loaded_teeth) >= 2  # the rest position sits on its teeth
    A_paper, _ = _choose(jaw, out, cols, fixed, W, control.BOUNDS_ONLY)
    assert A_paper[jaw.indices(*CLOSERS)].min() == 1.0
    A, status = _choose(jaw, out, cols, fixed, W, control.CONTACT_AWARE)
    assert status == simplex.OPTIMAL
    base = _point_accelerations(jaw, state, out, fixed)
    now = _point_accelerations(jaw, state, out, fixed + cols @ A)
    paper = _point_accelerations(jaw, state, out, fixed + cols @ A_paper)
    for k in loaded_teeth:
        # the simplex's tolerance on unit-scaled rows, in m/s^2 of accelerations ~1e3
        assert now[k] >= min(0.0, base[k]) - 1e-6 * abs(paper[k])
        assert paper[k] < min(0.0, base[k])  # which the paper's LP does


def test_contact_aware_reactions_are_taken_only_where_needed(jaw):
    """A loaded joint surface reacts to a push into it (its lambda) only as much as the
    push requires: a reaction is nonzero only where its row holds with equality."""
    m = simulate(jaw, np.array([0.06, 0.0, 0.0]), 0.15, stop_early=False)
    state = m.end_state  # protruding: condyles on their eminences, molars and ligaments loaded
    out, cols, fixed, W = _problem(jaw, state, (60.0, 0.0, 0.0), 0.01)
    kinds = control.element_kinds(len(jaw.ligament_names))
    c, G, h, upper = control.unilateral_rows(jaw.kernel, out, cols, fixed, W, kinds,
                                             jaw.config.controller.effort_weight)
    n = cols.shape[1]
    assert G.shape[1] > n  # gliding elements are loaded
    x, status = simplex.solve(c, G, h, upper)
    assert status == simplex.OPTIMAL
    loads = np.concatenate([out.contact_force, out.wall_force, out.ligament_force])
    gliding = np.nonzero((loads > 0) & (kinds == control.GLIDING))[0]
    loaded = np.nonzero(loads > 0)[0]
    slack = h - G @ x
    for j, element in enumerate(gliding):
        if x[n + j] > 1e-9 * max(1.0, x[n:].max()):
            row = list(loaded).index(element)
            assert slack[row] <= 1e-7 * (1.0 + abs(h[row]))


@pytest.mark.parametrize("lp_form", [control.CONTACT_AWARE, control.ROLL_LIMITED])
def test_warm_started_lp_gives_the_cold_decision(jaw, lp_form):
    """The movement loop's LP in its LPWork, started from the previous control instant's
    basis, gives at each instant what a cold solve in fresh arrays gives (control.choose),
    and does start warm; control_problem's arrays are fill_problem's."""
    params = control.control_params(jaw)._replace(lp_form=lp_form, roll_limit=0.5)
    goal_m = np.array([0.04, 0.02, -0.03])
    rest = jaw.snapshot(jaw.settle_rest()).incisor
    out = jaw.workspace()
    lw = control.lp_work(jaw.n_muscles, out.element_g.shape[0])
    state = jaw.settle_rest()
    warm = 0
    for i in range(40):
        if i:
            jaw.advance(state, lw.u, 1e-3)
        x = state.arrays()
        evaluate(jaw.kernel, x, out)
        control.fill_problem(jaw.kernel, x, jaw.incisor_body, rest + goal_m, params, out, lw)
        for fresh, kept in zip(control.control_problem(jaw.kernel, x, jaw.incisor_body,
                                                       rest + goal_m, params, out),
                               (lw.cols, lw.fixed, lw.W, lw.a_lo, lw.a_hi)):
            np.testing.assert_array_equal(fresh, kept)
        status = control.choose_into(params, jaw.kernel, out, lw)
        A, status_cold = control.choose(params, jaw.kernel, lw.cols, lw.fixed, lw.W, out)
        assert status == status_cold == simplex.OPTIMAL
        np.testing.assert_allclose(lw.A, A, rtol=0, atol=1e-7)  # the simplex's tolerance
        warm += int(lw.tableau.stats[simplex.WARM])
        control.excitations(state.a, lw.a_lo, lw.a_hi, lw.A, params.horizon,
                            jaw.kernel.activation_time_constant,
                            jaw.kernel.deactivation_time_constant, lw.u)
        control.apply_synergy(lw.u, params.followers, params.leaders, params.synergy_gain)
    assert warm > 20


def test_goal_down_recruits_openers_and_opens(jaw):
    m = simulate(jaw, np.array([0.0, 0.0, -0.06]), 0.15, stop_early=False)
    openers = jaw.indices(*OPENERS)
    closers = jaw.indices("superficial_masseter", "anterior_temporalis")
    early = slice(1, 31)  # the first 30 ms, while the jaw leaves the teeth
    assert m.upper_bound[early, openers].mean() > 0.7  # openers asked for full activation
    # the big closers not while the jaw opens (later they brake its overshoot backward)
    assert not m.upper_bound[:51, closers].any()
    assert m.final_displacement[2] < -0.010  # opened by more than 10 mm in 0.15 s


def test_goal_left_moves_incisor_left(jaw):
    m = simulate(jaw, np.array([0.0, 0.06, 0.0]), 0.2)
    assert m.final_displacement[1] > 0.003  # more than 3 mm to the left (+y)
    mirror = simulate(jaw, np.array([0.0, -0.06, 0.0]), 0.2)
    assert mirror.final_displacement[1] < -0.003


def test_activations_stay_within_their_bounds(jaw):
    cfg = jaw.config
    tau_a = cfg.muscle_model.activation_time_constant_s
    tau_d = cfg.muscle_model.deactivation_time_constant_s
    m = simulate(jaw, np.array([-0.004, 0.007, -0.016]), 0.2, stop_early=False)
    dt = np.diff(m.time)[:, None]
    a0, a1 = m.activation[:-1], m.activation[1:]
    lo = a0 * np.exp(-dt / tau_d)
    hi = 1 - (1 - a0) * np.exp(-dt / tau_a)
    # exact exponentials: rounding only
    assert np.all(a1 >= lo - 1e-12) and np.all(a1 <= hi + 1e-12)
    assert m.activation.min() >= 0 and m.activation.max() <= 1
    # keep_tone: the elevators never drop below their resting tone
    assert np.all(m.activation[:, jaw.tone > 0] >= jaw.tone[jaw.tone > 0] - 1e-12)


def test_a_failing_lp_ends_the_movement_as_lp_failed(jaw, monkeypatch):
    """A roll limit below zero makes the roll_limited LP infeasible at the first instant (a
    config cannot ask for it: the limit must be > 0); the movement ends as lp_failed."""
    params = control.control_params(jaw)
    monkeypatch.setattr(control, "control_params",
                        lambda _: params._replace(lp_form=control.LP_CODES[LPForm.ROLL_LIMITED],
                                                  roll_limit=-1.0))
    m = simulate(jaw, np.array([0.0, 0.06, -0.02]), 0.3)
    assert m.status is Status.LP_FAILED
    assert "infeasible" in m.message and len(m.time) == 1


def test_unreachable_goal_stops_without_blow_up(jaw):
    m = simulate(jaw, np.array([0.06, 0.0, 0.0]))
    assert m.status is Status.STOPPED
    assert np.all(np.isfinite(m.incisor))
    assert m.penetration.max() < 0.5e-3  # stiff contacts: well under half a millimetre


def test_velocity_feedback_brakes_the_feasible_movement():
    """method.md section 3: without velocity feedback the jaw overshoots and hunts about the
    feasible goal past the nominal 0.5 s; with the default 10 ms it comes to rest on it in
    less than half the time, and slower."""
    raw = read_toml(KOOLSTRA_TOML)
    goal = np.array([-4.0, 7.0, -16.0]) / 1000
    ends = {}
    for feedback in (0.0, 0.01):
        raw["controller"]["velocity_feedback_s"] = feedback
        ends[feedback] = simulate(JawModel(parse_config(raw, str(KOOLSTRA_TOML))), goal)
    assert ends[0.01].status is Status.REACHED
    assert ends[0.0].time[-1] > 0.5 > 2 * ends[0.01].time[-1]
    assert ends[0.01].speed.max() < ends[0.0].speed.max()


def test_element_kinds_name_every_element(jaw):
    kinds = control.element_kinds(len(jaw.ligament_names))
    assert len(kinds) == len(CONTACT_NAMES) + len(WALL_NAMES) + len(jaw.ligament_names)
    teeth = set(CONTACT_NAMES[TOOTH_CONTACTS])
    assert teeth == {"incisor", "canine_left", "canine_right", "molar_left", "molar_right"}
    for name, kind in zip(CONTACT_NAMES, kinds):
        assert kind == (control.NO_PUSH if name in teeth else control.GLIDING)
    assert math.isclose(sum(kinds == control.NO_PUSH), len(teeth))


def _first_settled(m, sim, ctl):
    """The first sample at which the settle rule holds, recomputed from the path: the mean of
    the last window within still_distance of the window before, no sample of it farther than
    settle_spread from that mean."""
    w = int(round(sim.still_window_s / ctl.control_interval_s))
    x = m.incisor
    for k in range(2 * w - 1, len(x)):
        now, before = x[k + 1 - w:k + 1].mean(axis=0), x[k + 1 - 2 * w:k + 1 - w].mean(axis=0)
        if (np.linalg.norm(now - before) <= sim.still_distance_m and
                np.linalg.norm(x[k + 1 - w:k + 1] - now, axis=1).max() <= sim.settle_spread_m):
            return k
    return None


def test_a_movement_on_the_border_ends_the_first_instant_it_has_settled(jaw):
    """Stopped on the protrusive border: the movement ends at the first control instant at
    which the settle rule holds, well before its 0.5 s (measured: 0.25 s), not at the end."""
    m = simulate(jaw, np.array([0.06, 0.0, 0.0]))
    sim, ctl = jaw.config.simulation, jaw.config.controller
    assert m.status is Status.STOPPED
    k = _first_settled(m, sim, ctl)
    assert k is not None and k == len(m.time) - 1
    assert m.time[-1] < sim.duration_s - sim.still_window_s
