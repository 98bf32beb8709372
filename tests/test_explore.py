"""The envelope run: directions, determinism across workers and backends, resume, refusal."""

import json

import numpy as np
import pandas as pd
import pytest
from scipy.spatial import SphericalVoronoi, cKDTree

from envelope.explore import run as explore
from envelope.config.loader import load_config
from envelope.explore.directions import directions, first_directions, midline
from envelope.explore.ownership import FolderError
from envelope.explore.record import MOVEMENTS_FILE, is_valid, read_record
from envelope.explore.run import run_directions
from envelope.explore.settings import RunError, RunSettings, run_key

NO_REFINE = dict(refine_tolerance_mm=0.0, midline_directions=0)  # the sphere alone
SMALL = RunSettings(directions=10, goal_distance_mm=60.0, duration_s=0.25,
                    refine_tolerance_mm=0.0, midline_directions=0)


@pytest.fixture(scope="module")
def default_config():
    return load_config("configs/koolstra2001.toml")


def test_directions_are_unit_even_and_mirror_symmetric():
    for n in (10, 11, 400):
        d = directions(n)
        assert d.shape == (n, 3)
        assert np.allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-12)
        assert np.array_equal(d[::-1] * [1, -1, 1], d)  # exact mirror pairs
    d = directions(400)
    # evenly spread: every octant holds 50 +/- 10 directions
    octants = np.unique((d > 0) @ [1, 2, 4], return_counts=True)[1]
    assert octants.min() >= 40 and octants.max() <= 60


def _nearest_deg(u):
    """The angle [deg] from every direction to its nearest other one."""
    chord = cKDTree(u).query(u, 2)[0][:, 1]
    return np.degrees(2 * np.arcsin(chord / 2))


@pytest.mark.parametrize("n", [60, 101, 200, 400, 401, 1600])
def test_directions_are_evenly_spread_at_the_midsagittal_plane_too(n):
    """No two directions crowd each other and no part of the sphere is left out. A lattice
    over the whole hemisphere put the mirror pairs nearest the plane 0.29 deg apart at 400
    directions against a 9.6 deg spacing (ratio 0.03); measured now 0.89-0.92 for even sets
    (0.59 with the lattice's index off by half a cell, 2i/n), 0.74 for the one direction in the
    plane of an odd set; the bounds 0.85 and 0.7. The farthest point of the sphere from any
    direction (a Voronoi vertex): measured 1.00-1.08 median spacings (1.45 when the plane was
    left empty between two quasi-random edges); bound 1.15."""
    u = directions(n)
    nearest = _nearest_deg(u)
    spacing = np.median(nearest)
    assert nearest.min() >= (0.85 if n % 2 == 0 else 0.7) * spacing
    tree = cKDTree(u)
    gaps = np.degrees(2 * np.arcsin(tree.query(SphericalVoronoi(u).vertices)[0] / 2))
    assert gaps.max() <= 1.15 * spacing


@pytest.mark.parametrize("m", [1, 2, 5, 72, 360])
def test_the_midline_circle_is_evenly_spaced_all_the_way_round(m):
    """Consecutive midline goals are 360/m deg apart, the last to the first included (a
    divisor of m - 1 would put the last on top of the first)."""
    u = midline(m)
    assert np.allclose(np.linalg.norm(u, axis=1), 1.0, atol=1e-12) and not u[:, 1].any()
    angles = np.degrees(np.arctan2(-u[:, 2], u[:, 0])) % 360
    assert angles[0] == 0.0  # straight ahead, then down
    steps = np.diff(np.append(angles, 360.0))
    np.testing.assert_allclose(steps, 360.0 / m, atol=1e-9)


def _endpoints(rows):
    return pd.DataFrame(rows).set_index("direction_id").sort_index()


@pytest.fixture(scope="module")
def serial_rows(default_config, tmp_path_factory):
    return run_directions(default_config, SMALL, tmp_path_factory.mktemp("serial"), workers=1)


def test_two_workers_equal_one(default_config, serial_rows, tmp_path, start_method):
    """Forked workers (Linux) and loky's fresh interpreters (the other platforms' start)."""
    rows = run_directions(default_config, SMALL, tmp_path, workers=2)
    pd.testing.assert_frame_equal(_endpoints(rows), _endpoints(serial_rows))


def test_interrupted_run_resumes_without_recomputing(default_config, serial_rows, tmp_path,
                                                     monkeypatch):
    calls = []
    real = explore.run_direction

    def counting(*args):
        calls.append(args[3])
        return real(*args)

    monkeypatch.setattr(explore, "run_direction", counting)

    def interrupt(done, total, failed):
        if done == 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_directions(default_config, SMALL, tmp_path, workers=1, progress=interrupt)
    first = set(calls)
    key = run_key(default_config, SMALL)
    assert len(read_record(tmp_path, key, first_directions(SMALL)).rows) == 4
    calls.clear()
    rows = run_directions(default_config, SMALL, tmp_path, workers=1)
    assert first.isdisjoint(calls) and len(calls) == SMALL.directions - 4
    pd.testing.assert_frame_equal(_endpoints(rows), _endpoints(serial_rows))


def test_failed_movements_are_tried_again_on_resume(default_config, tmp_path, monkeypatch):
    """A movement that failed (here: a recorded exception) is recomputed by the next run; the
    finished ones are not."""
    settings = RunSettings(4, 60.0, 0.05, **NO_REFINE)
    good = run_directions(default_config, settings, tmp_path, workers=1)
    path = tmp_path / MOVEMENTS_FILE
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    rows[2] = {**rows[2], "status": "diverged", "message": "TypeError: a bug since fixed"}
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    calls = []
    real = explore.run_direction
    monkeypatch.setattr(explore, "run_direction", lambda *a: calls.append(a[3]) or real(*a))
    again = run_directions(default_config, settings, tmp_path, workers=1)
    assert calls == [rows[2]["direction_id"]]
    pd.testing.assert_frame_equal(_endpoints(again), _endpoints(good))


def test_torn_last_line_is_ignored(default_config, tmp_path):
    settings = RunSettings(4, 60.0, 0.05, **NO_REFINE)
    run_directions(default_config, settings, tmp_path, workers=1)
    with (tmp_path / MOVEMENTS_FILE).open("a") as f:
        f.write('{"direction_id": 9, "sta')
    record = read_record(tmp_path, run_key(default_config, settings), first_directions(settings))
    assert len(record.rows) == 4 and record.skipped == 1


def test_the_most_directions_of_a_run_are_its_first_set_and_its_budget():
    """The default run: 400 directions, 72 midline, and refinement within 1.5 x 400 (the
    600 movements of `make envelope`); without refinement the first set alone."""
    assert RunSettings().most_directions == 600
    assert RunSettings(refine_tolerance_mm=0.0).most_directions == 472
    assert RunSettings(16, midline_directions=8, refine_budget=8).most_directions == 32


def test_lines_toward_later_rounds_wait_for_them(default_config, tmp_path):
    """Read for the first two of four directions, the other two lines are a later round's
    when the run can have four directions, and not of this run's directions when it cannot."""
    settings = RunSettings(4, 60.0, 0.05, **NO_REFINE)
    run_directions(default_config, settings, tmp_path, workers=1)
    key, dirs = run_key(default_config, settings), first_directions(settings)
    kept = read_record(tmp_path, key, dirs[:2], most=4)
    assert len(kept.rows) == 2 and kept.later == 2 and kept.skipped == 0
    assert {r["direction_id"] for r in kept.rows} == {0, 1}
    alone = read_record(tmp_path, key, dirs[:2])
    assert len(alone.rows) == 2 and alone.later == 0 and alone.skipped == 2


def test_folder_with_another_run_is_refused(default_config, tmp_path):
    run_directions(default_config, RunSettings(4, 60.0, 0.05, **NO_REFINE), tmp_path, workers=1)
    before = (tmp_path / MOVEMENTS_FILE).read_text()
    with pytest.raises(FolderError, match="holds the result of another envelope run"):
        run_directions(default_config, RunSettings(4, 50.0, 0.05, **NO_REFINE), tmp_path, workers=1)
    assert (tmp_path / MOVEMENTS_FILE).read_text() == before


@pytest.mark.parametrize("settings, message", [
    (RunSettings(0), "--directions"), (RunSettings(10, -1.0), "goal distance"),
    (RunSettings(10, 60.0, 0.0, **NO_REFINE), "--duration")])
def test_bad_settings(default_config, tmp_path, settings, message):
    with pytest.raises(RunError, match=message):
        run_directions(default_config, settings, tmp_path)


def test_unknown_backend(default_config, tmp_path):
    with pytest.raises(RunError, match="--backend"):
        run_directions(default_config, SMALL, tmp_path, backend="spark")


def test_failed_movement_is_recorded_and_run_goes_on(default_config, tmp_path, monkeypatch):
    real = explore.simulate

    def flaky(jaw, goal, duration, time_step_s=None):
        if goal[2] > 0.03:  # the upward directions fail
            raise FloatingPointError("injected NaN")
        return real(jaw, goal, duration, time_step_s=time_step_s)

    monkeypatch.setattr(explore, "simulate", flaky)
    rows = run_directions(default_config, RunSettings(4, 60.0, 0.05, **NO_REFINE), tmp_path, workers=1)
    bad = [r for r in rows if not is_valid(r)]
    assert len(rows) == 4 and len(bad) >= 1
    assert "injected NaN" in bad[0]["message"]


def test_dask_backend_equals_local(default_config, serial_rows, dask_cluster, tmp_path):
    rows = run_directions(default_config, SMALL, tmp_path, backend="dask", scheduler=dask_cluster)
    pd.testing.assert_frame_equal(_endpoints(rows), _endpoints(serial_rows))
    assert json.loads((tmp_path / "run_key.json").read_text())["key"]
