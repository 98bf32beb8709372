"""The step of the integration while the jaw is slow (``simulation.slow_time_step_s`` below
``slow_speed_mm_per_s``): taken only where the jaw is slow, the same equilibria and border
points as the fine step, and its config keys checked; the envelope's movements take
``envelope_time_step_s`` in their fast phases, the border movements ``time_step_s``."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import KOOLSTRA_TOML
from envelope.config.loader import parse_config, read_toml
from envelope.config.schema import ConfigError
from envelope.control.movement import simulate
from envelope.explore.border import BORDER_DIRECTIONS
from envelope.explore.run import run_direction
from envelope.explore.settings import RunSettings
from envelope.model.jaw import JawModel


def _stepped(**simulation) -> JawModel:
    raw = read_toml(KOOLSTRA_TOML)
    raw["simulation"].update(simulation)
    return JawModel(parse_config(raw, str(KOOLSTRA_TOML)))


@pytest.fixture(scope="module")
def fine() -> JawModel:
    """The 2001 jaw with the 0.1 ms step throughout."""
    return _stepped(slow_time_step_s=1e-4, slow_speed_mm_per_s=50.0, envelope_time_step_s=1e-4)


@pytest.fixture(scope="module")
def coarse(jaw) -> JawModel:
    """The 2001 jaw as configured: 0.1 ms, and 0.5 ms while slower than 50 mm/s."""
    assert jaw.config.simulation.slow_time_step_s == pytest.approx(5e-4)
    return jaw


def test_the_config_slows_to_half_a_millisecond_below_50_mm_per_s(jaw):
    sim = jaw.config.simulation
    assert (sim.time_step_s, sim.slow_time_step_s, sim.slow_speed_m_per_s) == \
        pytest.approx((1e-4, 5e-4, 0.05))


def test_a_fast_movement_is_stepped_finely_until_it_slows(fine, coarse):
    """Opening from rest: the paths are the same to rounding while the incisor moves fast
    (the first control intervals are slow: the jaw starts at rest) and part by less than
    the step's first-order error after (measured: 0.03 mm largest over the path)."""
    goal = np.array([0.0, 0.0, -0.06])
    a, b = simulate(fine, goal), simulate(coarse, goal)
    n = min(len(a.time), len(b.time))
    gap = np.linalg.norm(a.incisor[:n] - b.incisor[:n], axis=1)
    assert gap.max() < 0.1e-3  # 0.1 mm: three times the measured largest difference
    assert np.linalg.norm(a.displacement[-1] - b.displacement[-1]) < 0.02e-3  # measured 2e-6 m


def test_rest_is_kept_with_either_step(fine, coarse):
    """A goal at rest: the jaw stays (the linearly implicit step's fixed point is the exact
    equilibrium whatever the step): within 1 um of where the fine step keeps it."""
    a, b = simulate(fine, np.zeros(3)), simulate(coarse, np.zeros(3))
    assert np.abs(b.displacement).max() < 1e-5
    assert np.linalg.norm(a.displacement[-1] - b.displacement[-1]) < 1e-6


def test_the_border_movements_end_where_the_fine_step_ends_them(fine, coarse):
    """Each border movement's stopping point, against a 0.05 ms reference: the slow step
    lands no farther from it than the 0.1 ms step does, give or take the settle rule's
    0.1 mm (a movement ends once its mean moved less than that in 0.1 s; measured: the 0.1 ms
    step 0-0.12 mm from the reference, the slow step 0-0.17 mm, at most 0.12 mm farther)."""
    reference = _stepped(time_step_s=5e-5, slow_time_step_s=5e-5, slow_speed_mm_per_s=50.0,
                         envelope_time_step_s=5e-5)
    for name, u in BORDER_DIRECTIONS.items():
        goal = np.asarray(u, float) * 0.06
        ends = [simulate(j, goal) for j in (reference, fine, coarse)]
        assert len({m.status for m in ends}) == 1, name
        off = [np.linalg.norm(m.displacement[-1] - ends[0].displacement[-1]) for m in ends[1:]]
        assert off[1] <= off[0] + 0.15e-3, name


@pytest.mark.parametrize("simulation, words", [
    ({"slow_time_step_s": 5e-4}, "give both slow_time_step_s and slow_speed_mm_per_s"),
    ({"slow_time_step_s": 5e-5, "slow_speed_mm_per_s": 50.0}, "expected between"),
    ({"slow_time_step_s": 2e-3, "slow_speed_mm_per_s": 50.0}, "expected between"),
    ({"slow_time_step_s": 5e-4, "slow_speed_mm_per_s": -1.0}, "slow_speed_mm_per_s"),
])
def test_bad_slow_stepping_is_refused_naming_the_key(simulation, words):
    raw = read_toml(KOOLSTRA_TOML)
    raw["simulation"].update(simulation)
    for key in ("slow_time_step_s", "slow_speed_mm_per_s"):
        if key not in simulation:
            raw["simulation"].pop(key, None)
    with pytest.raises(ConfigError, match=words):
        parse_config(raw, "c.toml")


def test_the_envelope_movements_take_the_envelope_step_and_the_border_movements_the_step(jaw):
    """An envelope movement (a row of endpoints.csv) is the movement at
    ``envelope_time_step_s``, to the digit; a single movement (``simulate``, as the border
    movements run) steps at ``time_step_s`` and ends elsewhere by more than rounding."""
    sim = jaw.config.simulation
    assert sim.envelope_time_step_s > sim.time_step_s
    direction = (0.6, 0.0, -0.8)
    goal = np.array(direction) * RunSettings().goal_distance_mm / 1000
    row = run_direction(jaw.config.raw, "koolstra2001.toml", RunSettings(), 0, direction)
    envelope = simulate(jaw, goal, time_step_s=sim.envelope_time_step_s).displacement[-1]
    single = simulate(jaw, goal).displacement[-1]
    end = np.array([row[f"incisor_{c}_mm"] for c in "xyz"]) / 1000
    assert np.abs(end - envelope).max() < 1e-9
    assert np.abs(end - single).max() > 1e-7


@pytest.mark.parametrize("step", [5e-5, 1e-3])
def test_an_envelope_step_outside_the_step_and_the_slow_step_is_refused(step):
    raw = read_toml(KOOLSTRA_TOML)
    raw["simulation"]["envelope_time_step_s"] = step
    with pytest.raises(ConfigError, match="envelope_time_step_s.*expected between"):
        parse_config(raw, "c.toml")
