"""The command line's successful paths in-process (`check`, `simulate`, `border`, `run` of the
mobile hyoid): the files they write, what the files hold, the status rules of a movement, and
the refusals of tests/test_hardening.py's list that it does not cover."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pandas as pd
import pytest
import trimesh

from envelope import cli
from envelope.explore.border import BORDER_DIRECTIONS, excursion_mm
from envelope.config.loader import load_config, read_toml
from envelope.explore.record import MOVEMENTS_FILE
from envelope.explore.run import run_directions
from envelope.explore.settings import RunSettings
from envelope.model.jaw import JawModel
from envelope.control.movement import simulate

from conftest import CEY_TOML, KOOLSTRA_TOML, ROOT

MOBILE_TOML = ROOT / "configs" / "mobile_hyoid.toml"
CONFIG = ["--config", str(KOOLSTRA_TOML)]
CSV_REL = 1e-5  # CSVs hold 6 significant digits (float_format %.6g)


def _ok(argv, capsys) -> str:
    """Run the command in-process; it must succeed: its stdout."""
    status = cli.main([str(a) for a in argv])
    out = capsys.readouterr()
    assert status == 0, out.err[-2000:]
    assert "Traceback" not in out.err and "error" not in out.err, out.err[-2000:]
    return out.out


def _described(csv) -> pd.DataFrame:
    """The CSV, checked against its column sidecar (every column, in order, described)."""
    frame = pd.read_csv(csv)
    sidecar = json.loads(csv.with_suffix(".columns.json").read_text())
    assert list(sidecar["columns"]) == list(frame.columns)
    assert all(isinstance(d, str) and d for d in sidecar["columns"].values())
    return frame


def _figures(folder, *stems) -> None:
    for stem in stems:
        for ext in ("png", "svg"):
            assert (folder / f"{stem}.{ext}").stat().st_size > 1000, f"{stem}.{ext}"


# -- check ------------------------------------------------------------------------------------

@pytest.mark.parametrize("path", [KOOLSTRA_TOML, MOBILE_TOML, CEY_TOML])
def test_check_summarises_the_config(path, capsys):
    """The summary's numbers from the raw TOML: F_max = specific tension x PCSA summed per
    side (printed to 0.1 N), the mass, the ligaments, the controller and the hyoid."""
    raw = read_toml(path)
    cfg = load_config(path)
    out = _ok(["check", path], capsys)
    assert out.splitlines()[0] == f"{path}: valid config '{raw['meta']['name']}' (sha256 " \
                                  f"{cfg.hash[:12]})"
    n = len(raw["muscles"])
    found = re.search(rf"muscles: {n} \({n // 2} per side\), total max force left "
                      r"([\d.]+) N, right ([\d.]+) N", out)
    assert found, out
    tension = raw["muscle_model"]["specific_tension_n_per_cm2"]
    for side, printed in zip(("left", "right"), found.groups()):
        expected = sum(tension * m["pcsa_cm2"] for m in raw["muscles"]
                       if m["name"].endswith("_" + side))
        assert float(printed) == pytest.approx(expected, abs=0.05)  # printed with 0.1 N
    if path != CEY_TOML:  # dynjaw's portions are mirror pairs
        assert found.group(1) == found.group(2)
    assert (f"mandible mass: {raw['mandible']['mass_kg']:g} kg; ligaments: "
            f"{len(raw['ligaments'])}; controller: {raw['controller']['objective']}, "
            f"{raw['controller']['lp']}") in out
    hyoid = raw["model"]["hyoid"]
    assert f"hyoid: {hyoid}" in out
    if hyoid == "mobile":
        own = sum(m["insertion_body"] == "hyoid" for m in raw["muscles"])
        assert (f"hyoid: mobile, {raw['hyoid']['mass_kg']:g} kg, {own} muscles of its own, "
                f"synergy gain {raw['hyoid']['synergy_gain']:g}") in out
        assert own == 10  # thyrohyoid, sternohyoid, omohyoid, posterior digastric, stylohyoid


# -- simulate ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def feasible(tmp_path_factory):
    """The folder `envelope simulate` writes for the 2001 paper's feasible goal (4 mm back,
    7 mm left, 16 mm down)."""
    out = tmp_path_factory.mktemp("simulate") / "feasible"
    assert cli.main(["simulate", *CONFIG, "--goal", "-4", "7", "-16", "--out", str(out)]) == 0
    return out


def test_simulate_writes_the_trajectory_with_its_columns(jaw, feasible):
    frame = _described(feasible / "trajectory.csv")
    cols = list(frame.columns)
    muscles, ligaments = jaw.muscle_names, jaw.ligament_names
    assert cols[:17] == ["time_s", *(f"{p}_{c}_mm" for p in ("incisor", "condyle_left",
                                                               "condyle_right", "hyoid")
                                     for c in "xyz"),
                         "azimuth_deg", "elevation_deg", "roll_deg", "incisor_speed_mm_per_s"]
    for kind in ("activation_{}", "excitation_{}", "force_{}_n", "passive_force_{}_n"):
        named = [kind.format(m) for m in muscles]
        assert [c for c in cols if c in named] == named  # every muscle, in config order
    assert {f"ligament_force_{g}_n" for g in ligaments} <= set(cols)
    for c in ("joint_force_condyle_left_n", "joint_force_condyle_right_distraction_n",
              "tooth_force_incisor_n", "tooth_force_molar_left_n",
              "joint_wall_force_condyle_left_posterior_n", "max_penetration_mm"):
        assert c in cols
    # one row per 1 ms control instant from 0
    np.testing.assert_allclose(frame["time_s"], np.arange(len(frame)) * 1e-3, atol=1e-9)
    # the incisor speed is the backward difference of its positions (0 first), in mm/s; the
    # positions' 6 significant digits (1e-4 mm at 16 mm) differenced over 1 ms: measured
    # 0.085 mm/s off at most, 1 mm/s bound (peak speed 464 mm/s)
    xyz = frame[["incisor_x_mm", "incisor_y_mm", "incisor_z_mm"]].to_numpy()
    speed = np.linalg.norm(np.diff(xyz, axis=0), axis=1) / 1e-3
    assert frame["incisor_speed_mm_per_s"].iloc[0] == 0.0
    np.testing.assert_allclose(frame["incisor_speed_mm_per_s"].iloc[1:], speed, rtol=0,
                               atol=1.0)
    # a fixed hyoid does not move; forces are compressive / tensile, never negative
    assert (frame[["hyoid_x_mm", "hyoid_y_mm", "hyoid_z_mm"]] == 0).all().all()
    forces = frame[[c for c in cols if c.endswith("_n")]]
    assert (forces >= 0).all().all()
    assert frame["max_penetration_mm"].max() < 0.5  # conftest.MAX_PENETRATION_M
    _figures(feasible, "paths", "activations")


def test_simulate_summary_is_the_movement(jaw, feasible):
    summary = json.loads((feasible / "summary.json").read_text())
    frame = pd.read_csv(feasible / "trajectory.csv")
    m = simulate(jaw, np.array([-4.0, 7.0, -16.0]) / 1000)  # the same movement in-process
    assert summary["goal_mm"] == [-4.0, 7.0, -16.0]
    # JSON holds the floats exactly: the CLI adds nothing to the movement
    assert summary["final_displacement_mm"] == [float(x) for x in m.final_displacement * 1000]
    assert summary["status"] == "reached" == m.status.value
    assert summary["message"] == "within the reach tolerance and at rest"
    final = np.array(summary["final_displacement_mm"])
    assert summary["distance_to_goal_mm"] == pytest.approx(
        np.linalg.norm(final - summary["goal_mm"]), rel=1e-12)
    assert summary["distance_to_goal_mm"] <= 0.3  # reach_tolerance_mm of default.toml
    last = frame.iloc[-1]
    np.testing.assert_allclose(
        final, last[["incisor_x_mm", "incisor_y_mm", "incisor_z_mm"]].to_numpy(float),
        rtol=CSV_REL)
    assert summary["end_time_s"] == pytest.approx(last["time_s"], rel=CSV_REL)
    assert summary["peak_speed_mm_per_s"] == pytest.approx(
        frame["incisor_speed_mm_per_s"].max(), rel=CSV_REL)
    assert summary["max_penetration_mm"] == pytest.approx(frame["max_penetration_mm"].max(),
                                                          rel=CSV_REL)
    assert 0 < summary["time_within_1mm_of_final_s"] <= summary["end_time_s"]
    cfg = load_config(KOOLSTRA_TOML)
    assert summary["config_hash"] == cfg.hash and summary["config"] == str(KOOLSTRA_TOML)
    assert {"python", "envelope", "numpy", "numba"} <= set(summary["versions"])
    assert isinstance(summary["muscles_at_upper_bound_at_end"], list)


def test_an_unreachable_goal_is_stopped_short_of_it(tmp_path, capsys):
    """10 mm up, into the upper teeth: the jaw settles where it is (measured 0.01 mm from
    rest, at 0.2 s)."""
    out = tmp_path / "up"
    stdout = _ok(["simulate", *CONFIG, "--goal", "0", "0", "10", "--out", out], capsys)
    summary = json.loads((out / "summary.json").read_text())
    assert stdout.startswith("stopped: incisor at (") and "from the goal" in stdout
    assert summary["status"] == "stopped"
    assert summary["message"].startswith("settled short of the goal")
    # it stays on the teeth: within the 0.5 mm settle spread of rest, ~10 mm from the goal
    assert np.linalg.norm(summary["final_displacement_mm"]) < 0.5
    assert summary["distance_to_goal_mm"] > 9.5
    assert summary["end_time_s"] < 0.5  # stopped early, before the nominal duration


def test_a_short_duration_on_a_far_goal_is_not_settled(tmp_path, capsys, jaw):
    """30 mm down in 20 ms cannot be done: the movement is cut while the jaw still moves. The
    config's 1 s extension would let it go on (it then stops on the border, measured at 0.33
    s), so the config copy sets ``extension_s = 0``."""
    config = tmp_path / "no_extension.toml"
    text = KOOLSTRA_TOML.read_text()
    assert text.count("extension_s = 1.0") == 1
    config.write_text(text.replace("extension_s = 1.0", "extension_s = 0.0"))
    out = tmp_path / "short"
    stdout = _ok(["simulate", "--config", config, "--goal", "0", "0", "-30", "--duration",
                  "0.02", "--out", out], capsys)
    summary = json.loads((out / "summary.json").read_text())
    frame = pd.read_csv(out / "trajectory.csv")
    assert stdout.startswith("not_settled: ")
    assert summary["status"] == "not_settled" and summary["message"] == (
        "still moving after 0.02 s")
    assert summary["end_time_s"] == pytest.approx(0.02, abs=1e-9)
    # still fast at the end: far above the 2 mm/s still speed (measured 554 mm/s)
    assert frame["incisor_speed_mm_per_s"].iloc[-1] > 100.0
    # with the extension the same goal and duration do settle
    m = simulate(jaw, np.array([0.0, 0.0, -0.03]), 0.02)
    assert m.status.value == "stopped" and m.time[-1] > 0.1


def test_cey_is_simulated(tmp_path, capsys):
    """The asymmetric CT subject: a small feasible goal is reached (measured 0.27 mm off), and
    a symmetric opening goal makes its chin deviate sideways, where the symmetric default jaw
    stays in the midline. (Its right TM ligament fibres, slack at the rest length, go taut
    within 5 mm of opening: (-2, 2, -6) mm, which the default jaw reaches, it misses by 1.7 mm;
    docs/validation.md.)"""
    out = tmp_path / "cey"
    _ok(["simulate", "--config", CEY_TOML, "--goal", "-1", "0", "-3", "--out", out], capsys)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "reached" and summary["distance_to_goal_mm"] <= 0.3
    assert summary["config_hash"] == load_config(CEY_TOML).hash
    assert summary["max_penetration_mm"] < 0.5
    assert len(pd.read_csv(out / "trajectory.csv")) == round(summary["end_time_s"] / 1e-3) + 1
    cey = JawModel(load_config(CEY_TOML))
    m = simulate(cey, np.array([0.0, 0.0, -0.008]))
    assert abs(m.final_displacement[1]) > 0.5e-3
    assert m.penetration.max() < 0.5e-3


# -- border -----------------------------------------------------------------------------------

@pytest.mark.slow
def test_border_writes_the_table_and_every_movement(tmp_path, capsys, border_movements):
    out = tmp_path / "border"
    stdout = _ok(["border", *CONFIG, "--out", out], capsys)
    table = _described(out / "border.csv").set_index("movement")
    names = [*BORDER_DIRECTIONS, "retruded_contact"]
    assert list(table.index) == names
    for name in names:
        m = border_movements[name]  # the same movements in-process (conftest)
        row = table.loc[name]
        d = m.final_displacement * 1000
        xyz = row[["incisor_x_mm", "incisor_y_mm", "incisor_z_mm"]].to_numpy(float)
        np.testing.assert_allclose(xyz, d, rtol=CSV_REL, atol=1e-9)
        assert row["excursion_mm"] == pytest.approx(excursion_mm(name, d), rel=CSV_REL,
                                                    abs=1e-9)
        assert row["status"] == m.status.value and isinstance(row["limited_by"], str)
        assert f"{name:<22} {row['excursion_mm']:6.1f} mm  ({m.status.value})" in stdout
        summary = json.loads((out / name / "summary.json").read_text())
        assert summary["final_displacement_mm"] == [float(x) for x in d]
        _described(out / name / "trajectory.csv")
        _figures(out / name, "paths", "activations")
        _figures(out, f"bars_{name}")
    # the clinical definitions: opening is the distance from rest, retrusion backward
    opening = table.loc["opening", ["incisor_x_mm", "incisor_y_mm", "incisor_z_mm"]]
    assert table.loc["opening", "excursion_mm"] == pytest.approx(
        math.dist((0, 0, 0), opening.to_numpy(float)), rel=CSV_REL)
    assert table.loc["retrusion", "excursion_mm"] == pytest.approx(
        -table.loc["retrusion", "incisor_x_mm"], rel=CSV_REL)
    assert stdout.rstrip().endswith(f"border movements in {out}/border.csv")


# -- run of the mobile hyoid ------------------------------------------------------------------

@pytest.mark.slow
def test_run_of_the_mobile_hyoid(tmp_path, capsys):
    out = tmp_path / "mobile"
    # no figures: the hyoid's movement is in the tables (a mobile hyoid's run is drawn by
    # docs/examples, whose default jaw has one)
    stdout = _ok(["run", "--config", MOBILE_TOML, "--directions", "8", "--duration", "0.2",
                  "--workers", "1", "--midline-directions", "0", "--refine-tolerance-mm", "0",
                  "--no-figures", "--out", out], capsys)
    cfg = load_config(MOBILE_TOML)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["config_hash"] == cfg.hash and manifest["config_name"] == "mobile_hyoid"
    assert manifest["directions"] == 8 and manifest["done"] + manifest["failed"] == 8
    assert manifest["done"] >= 4  # enough stopping points for a hull
    assert f"8 movements (8 directions + 0 midline + 0 refinement): {manifest['settled']} settled, {manifest['not_settled']} not settled" \
        f" (left out of the hull), {manifest['failed']} failed" in stdout
    assert "envelope of mobile_hyoid: volume" in stdout
    endpoints = _described(out / "endpoints.csv")
    # the hyoid is a body of its own here: it moves (measured up to 14 mm)
    hyoid = endpoints[["hyoid_x_mm", "hyoid_y_mm", "hyoid_z_mm"]].to_numpy()
    assert np.linalg.norm(hyoid, axis=1).max() > 1.0
    mesh = trimesh.load(out / "envelope.stl")
    assert mesh.is_watertight and mesh.volume > 0
    metrics = _described(out / "metrics.csv").set_index("source")
    assert metrics.loc["envelope_alpha", "volume_cm3"] == pytest.approx(mesh.volume / 1000,
                                                                        rel=1e-5)
    border = pd.read_csv(out / "border" / "border.csv").set_index("movement")
    assert border.loc["opening", "hyoid_x_mm"] < -2.0  # down and back, as in life
    assert json.loads((out / "config.json").read_text()) == cfg.raw


# -- refusals not covered by tests/test_hardening.py ------------------------------------------

def _refused(argv, capsys) -> str:
    assert cli.main([str(a) for a in argv]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if "error:" in line]
    assert len(lines) == 1, err
    return lines[0]


@pytest.mark.parametrize("argv, words", [
    (["run", *CONFIG, "--hull", "concave"],
     "argument --hull: invalid choice: 'concave' (choose from 'alpha', 'convex', 'both', "
     "'path')"),
    (["run", *CONFIG, "--hull", ""], "argument --hull: invalid choice"),
    (["run", *CONFIG, "--alpha", "1001"],
     "argument --alpha: expected a number > 0.2 and <= 1000 mm, got '1001'"),
    (["run", *CONFIG, "--alpha", "inf"], "argument --alpha"),
    (["run", *CONFIG, "--alpha", "eight"], "argument --alpha"),
])
def test_bad_hull_and_alpha_are_refused_at_parse_time(argv, words, capsys, tmp_path,
                                                      monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert words in _refused(argv, capsys)
    assert list(tmp_path.iterdir()) == []


def test_dask_without_a_scheduler_is_refused(capsys, tmp_path):
    line = _refused(["run", *CONFIG, "--backend", "dask", "--out", tmp_path / "run"], capsys)
    assert line == ("envelope run: error: --backend dask needs --scheduler ADDRESS (e.g. "
                    "tcp://10.0.0.5:8786)")
    assert not (tmp_path / "run" / MOVEMENTS_FILE).exists()  # nothing computed


def test_dask_without_a_scheduler_leaves_nothing_behind(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _refused(["run", *CONFIG, "--backend", "dask"], capsys)
    assert list(tmp_path.iterdir()) == []


def test_a_results_folder_of_another_run_is_refused(tmp_path, capsys):
    """A folder holding movements of 4 directions at 0.05 s; the command asks for 0.1 s."""
    out = tmp_path / "run"
    run_directions(load_config(KOOLSTRA_TOML), RunSettings(4, 60.0, 0.05), out, workers=1)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    line = _refused(["run", *CONFIG, "--directions", "4", "--duration", "0.1", "--workers", "1",
                     "--out", out], capsys)
    assert line.startswith(f"envelope run: error: {out}: holds the result of another "
                           "envelope run (key "), line
    assert "use another folder (nothing was changed)" in line
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert after == before  # the record and its key are untouched
