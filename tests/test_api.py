"""The Python API: mm at the boundary gives the SI internals' movement bit for bit and the
CLI's files byte for byte, implausible input is refused naming the argument before anything is
written, a result folder read back is the object a run returns; and the CLI around it
(--version, check --config, defaults in --help, the compile notice)."""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import logging
import os
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

import envelope as ev
from envelope import cli
from envelope.outputs import tables
from envelope.outputs.stl import STL_HEADER
from envelope.explore import manifest
from envelope.explore.record import MOVEMENTS_FILE
from envelope.control import movement
from envelope.control.movement import simulate

from conftest import CEY_TOML, KOOLSTRA_TOML

GOAL_MM = (-4.0, 7.0, -16.0)  # the feasible goal of the 2001 paper
SHORT_S = 0.1  # long enough to move the incisor ~10 mm, short enough to be quick


@pytest.fixture(scope="module")
def api_jaw() -> ev.Jaw:
    return ev.Jaw(KOOLSTRA_TOML)


@pytest.fixture(scope="module")
def first(api_jaw) -> ev.Movement:
    return api_jaw.simulate(goal_mm=GOAL_MM, duration_s=SHORT_S)


def test_a_movement_in_mm_is_the_internal_movement_in_metres_bit_for_bit(jaw, first):
    raw = simulate(jaw, np.array(GOAL_MM) / 1000.0, SHORT_S)
    pd.testing.assert_frame_equal(first.to_frame(), tables.trajectory_frame(raw),
                                  check_exact=True)
    assert first.status == raw.status.value and first.message == raw.message
    assert np.array_equal(first.final_incisor_mm, raw.final_displacement * 1000.0)
    assert np.array_equal(first.goal_mm, np.array(GOAL_MM))
    assert first.distance_to_goal_mm == raw.distance_to_goal * 1000.0
    assert first.summary() == tables.movement_summary(raw)


def test_a_chained_movement_continues_where_the_first_ended(jaw, api_jaw, first):
    back = api_jaw.simulate(goal_mm=(0, 0, 0), duration_s=SHORT_S, start=first)
    raw = simulate(jaw, np.zeros(3), SHORT_S, start=first.si.end_state)
    pd.testing.assert_frame_equal(back.to_frame(), tables.trajectory_frame(raw),
                                  check_exact=True)
    assert back.time_s[0] == first.time_s[-1]  # the clock runs on
    assert np.allclose(back.incisor_mm[0], first.final_incisor_mm, rtol=0, atol=1e-9)


def test_the_api_writes_the_files_of_the_cli_byte_for_byte(api_jaw, tmp_path, capsys):
    api_jaw.simulate(goal_mm=GOAL_MM, duration_s=SHORT_S, out=tmp_path / "api")
    assert cli.main(["simulate", "--config", str(KOOLSTRA_TOML), "--goal", "-4", "7", "-16",
                     "--duration", str(SHORT_S), "--out", str(tmp_path / "cli")]) == 0
    assert capsys.readouterr().out.startswith("reached: incisor at (")
    for name in ("trajectory.csv", "trajectory.columns.json"):
        assert (tmp_path / "api" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    summaries = [json.loads((tmp_path / s / "summary.json").read_text()) for s in ("api", "cli")]
    assert summaries[0] == summaries[1]


def test_the_border_table_is_border_csv(jaw, api_jaw, border_movements):
    from envelope.explore.border import border_table

    expected = border_table(border_movements, jaw.kernel)
    pd.testing.assert_frame_equal(api_jaw.border(), expected, check_exact=True)


def _other_jaws_movement(first) -> ev.Movement:
    return ev.Movement(first.si, ev.load_config(CEY_TOML))


@pytest.mark.parametrize("call, words", [
    (lambda jaw, first, out: jaw.simulate(goal_mm=(0.004, 0.007, -0.016), out=out),
     ["goal_mm (0.004, 0.007, -0.016)", "looks like metres"]),
    (lambda jaw, first, out: jaw.simulate(goal_mm=(0, 0, -250), out=out),
     ["goal_mm (0, 0, -250)", "at most 200 mm"]),
    (lambda jaw, first, out: jaw.simulate(goal_mm=(-4000, 7000, -16000), out=out),
     ["goal_mm", "at most 200 mm"]),
    (lambda jaw, first, out: jaw.simulate(goal_mm=(1, 2), out=out),
     ["goal_mm", "three finite numbers"]),
    (lambda jaw, first, out: jaw.simulate(goal_mm=(np.nan, 0, 0), out=out),
     ["goal_mm", "three finite numbers"]),
    (lambda jaw, first, out: jaw.simulate(goal_mm=GOAL_MM, duration_s=-0.5, out=out),
     ["duration_s", "> 0"]),
    (lambda jaw, first, out: jaw.simulate(goal_mm=GOAL_MM, duration_s=0, out=out),
     ["duration_s"]),
    (lambda jaw, first, out: jaw.simulate(goal_mm=GOAL_MM, start=_other_jaws_movement(first),
                                          out=out), ["start", "of this jaw"]),
    (lambda jaw, first, out: jaw.border(distance_mm=0.06, out=out),
     ["distance_mm", "metres given as mm"]),
    (lambda jaw, first, out: ev.run_envelope(KOOLSTRA_TOML, directions=2, out=out),
     ["directions", "an integer >= 4"]),
    (lambda jaw, first, out: ev.run_envelope(KOOLSTRA_TOML, directions=40.0, out=out),
     ["directions", "an integer"]),
    (lambda jaw, first, out: ev.run_envelope(KOOLSTRA_TOML, workers=0, out=out), ["workers"]),
    (lambda jaw, first, out: ev.run_envelope(KOOLSTRA_TOML, duration_s=-1, out=out),
     ["duration_s"]),
    (lambda jaw, first, out: ev.run_envelope(KOOLSTRA_TOML, distance_mm=0.06, out=out),
     ["distance_mm", "metres given as mm"]),
    (lambda jaw, first, out: ev.run_envelope(KOOLSTRA_TOML, alpha_mm=0.008, out=out),
     ["alpha_mm", "metres given as mm"]),
    (lambda jaw, first, out: ev.run_envelope(KOOLSTRA_TOML, hull="concave", out=out),
     ["hull", "alpha, convex, both"]),
    (lambda jaw, first, out: ev.run_envelope(42, out=out), ["config", "int"]),
    (lambda jaw, first, out: ev.run_envelope(KOOLSTRA_TOML, refine_tolerance_mm=-0.5, out=out),
     ["refine_tolerance_mm", ">= 0"]),
    (lambda jaw, first, out: ev.run_envelope(KOOLSTRA_TOML, midline_directions=2.5, out=out),
     ["midline_directions", "an integer"]),
    (lambda jaw, first, out: ev.run_envelope(KOOLSTRA_TOML, directions=99_990,
                                             midline_directions=0, refine_budget=100, out=out),
     ["refine-budget", "directions in all at most"]),
    (lambda jaw, first, out: ev.run_sweep(KOOLSTRA_TOML, {"muscles.all.max_force": [0.5]},
                                          out=out), ["axes", "'set:PATH' or 'scale:PATH'"]),
    (lambda jaw, first, out: ev.run_sweep(KOOLSTRA_TOML, {"scale:muscles.all.max_force": 0.5},
                                          out=out), ["axes", "a list of one or more values"]),
    (lambda jaw, first, out: ev.compare_envelopes([out], out=out),
     ["results", "at least two"]),
    (lambda jaw, first, out: ev.load_result(out), ["folder", "result folder not found"]),
])
def test_implausible_input_is_refused_naming_the_argument_before_anything_is_written(
        api_jaw, first, tmp_path, call, words):
    out = tmp_path / "out"
    with pytest.raises(ev.InputError) as refused:
        call(api_jaw, first, out)
    assert isinstance(refused.value, ValueError)
    assert all(w in str(refused.value) for w in words), str(refused.value)
    assert not out.exists()


def test_an_output_folder_that_is_a_file_is_refused(api_jaw, tmp_path):
    (tmp_path / "a_file").write_text("keep me")
    with pytest.raises(ev.InputError, match="out .*a_file: exists and is not a folder"):
        api_jaw.simulate(goal_mm=GOAL_MM, out=tmp_path / "a_file")
    assert (tmp_path / "a_file").read_text() == "keep me"


# -- envelopes ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def small_envelope(tmp_path_factory) -> ev.Envelope:
    folder = tmp_path_factory.mktemp("api") / "env"
    return ev.run_envelope(KOOLSTRA_TOML, directions=12, duration_s=0.2, workers=1, out=folder,
                           midline_directions=0, refine_tolerance_mm=0)


def test_a_loaded_result_is_the_object_a_run_returns(small_envelope):
    env = small_envelope
    loaded = ev.load_result(env.folder)
    assert type(loaded) is type(env) is ev.Envelope
    assert loaded.manifest == env.manifest == manifest.read(env.folder)
    for table, csv in (("metrics", "metrics.csv"), ("endpoints", "endpoints.csv"),
                       ("border", "border/border.csv"), ("landmarks", "landmarks.csv"),
                       ("convergence", "convergence.csv")):
        pd.testing.assert_frame_equal(getattr(loaded, table), getattr(env, table))
        pd.testing.assert_frame_equal(getattr(loaded, table), pd.read_csv(env.folder / csv))
    assert len(env.endpoints) == 12 and loaded.name == loaded.label == "koolstra2001"
    assert loaded.landmarks["landmark"].iloc[0] == "intercuspal_position"
    assert loaded.convergence["directions"].tolist() == [12]  # no refinement: one round
    primary = env.metrics.set_index("source").loc["envelope_alpha"]
    assert loaded.mesh.is_watertight
    # the STL stores float32 vertices: its volume agrees with metrics.csv to ~1e-6 relative
    assert loaded.mesh.volume / 1000 == pytest.approx(primary["volume_cm3"], rel=1e-5)


def test_envelopes_compare_as_objects_or_folders(small_envelope, tmp_path):
    loaded = ev.load_result(small_envelope.folder)
    table = ev.compare_envelopes([small_envelope, loaded])
    pair = table[table["kind"] == "pair"].iloc[0]
    assert pair["jaccard"] == 1.0 and pair["hausdorff_mm"] == 0.0  # identical meshes: exact
    written = ev.compare_envelopes([small_envelope.folder, str(loaded.folder)],
                                   out=tmp_path / "cmp")
    pd.testing.assert_frame_equal(table, written)
    with pytest.raises(ev.InputError, match="cmp: no envelope: missing envelope.stl"):
        ev.load_result(tmp_path / "cmp")


def test_the_report_of_an_envelope(small_envelope):
    page = ev.write_report(small_envelope)
    assert page == small_envelope.folder / "report.html" and page.stat().st_size > 0


def test_binary_stl_headers_name_units_and_frame(small_envelope):
    assert STL_HEADER.startswith(b"envelope: mm, skull frame x anterior y left z superior")
    assert len(STL_HEADER) == 80
    for name in ("envelope.stl", "envelope_alpha.stl", "envelope_convex.stl"):
        assert (small_envelope.folder / name).read_bytes()[:80] == STL_HEADER


def _figure(name: str) -> bool:
    return name.endswith((".png", ".svg"))


def test_a_run_with_no_figures_writes_every_other_file_byte_for_byte(small_envelope, tmp_path,
                                                                      capsys):
    bare = tmp_path / "bare"
    assert cli.main(["run", "--config", str(KOOLSTRA_TOML), "--directions", "12", "--duration",
                     "0.2", "--workers", "1", "--midline-directions", "0",
                     "--refine-tolerance-mm", "0", "--no-figures", "--out", str(bare)]) == 0
    assert "volume" in capsys.readouterr().out
    drawn, info = small_envelope.manifest, manifest.read(bare)
    assert drawn["figures"] is True and info["figures"] is False
    assert not [p for p in bare.rglob("*") if _figure(p.name)]
    # PNG and SVG of Posselt's, the gothic arch's and the border's seven (condylar, six bars)
    assert sum(map(_figure, drawn["files"])) == 2 * 9
    # the movements, tables and meshes do not depend on the figures: the same bytes
    assert info["files"] == {name: f for name, f in drawn["files"].items() if not _figure(name)}
    # asked for, the figures are drawn from the recorded movements, none computed again, here
    # on two workers: the pool draws the figures one process drew, byte for byte (PNG and SVG)
    again = ev.run_envelope(KOOLSTRA_TOML, directions=12, duration_s=0.2, workers=2, out=bare,
                            midline_directions=0, refine_tolerance_mm=0)
    assert again.manifest["reused"]["movements"] == 12
    assert again.manifest["files"] == drawn["files"]


def test_a_result_on_two_workers_writes_the_files_of_one_process(small_envelope, tmp_path,
                                                                  start_method):
    """On a pool the border movements, border.csv and the force measures are a job on a
    worker (forked, or a fresh loky interpreter that builds the model from the config), ahead
    of the envelope's movements: every file but the figures is the one process's, byte for
    byte (the record is in the order the movements finished: compared as its set of lines)."""
    pooled = ev.run_envelope(KOOLSTRA_TOML, directions=12, duration_s=0.2, workers=2,
                             out=tmp_path / "pooled", midline_directions=0,
                             refine_tolerance_mm=0, figures=False)
    files = {name: f for name, f in pooled.manifest["files"].items() if name != MOVEMENTS_FILE}
    assert files == {name: f for name, f in small_envelope.manifest["files"].items()
                     if not _figure(name) and name != MOVEMENTS_FILE}
    lines = [sorted((folder / MOVEMENTS_FILE).read_text().splitlines())
             for folder in (pooled.folder, small_envelope.folder)]
    assert lines[0] == lines[1]


def test_a_rerun_that_reuses_every_movement_keeps_the_times_of_the_computation(tmp_path):
    folder = tmp_path / "env"
    run = dict(directions=8, duration_s=0.2, workers=1, out=folder, midline_directions=0,
               refine_tolerance_mm=0, figures=False)
    computed = ev.run_envelope(KOOLSTRA_TOML, **run).manifest
    assert "reused" not in computed
    reused = ev.run_envelope(KOOLSTRA_TOML, **run).manifest
    assert (reused["started"], reused["finished"]) == (computed["started"],
                                                       computed["finished"])
    assert reused["reused"]["movements"] == 8
    assert reused["reused"]["started"] >= computed["finished"]  # ISO 8601 UTC: sorts as time
    lines = (folder / MOVEMENTS_FILE).read_bytes().splitlines(keepends=True)
    (folder / MOVEMENTS_FILE).write_bytes(b"".join(lines[1:]))  # one movement to compute again
    resumed = ev.run_envelope(KOOLSTRA_TOML, **run).manifest
    assert "reused" not in resumed and resumed["started"] >= reused["reused"]["started"]


# -- the command line around the API -----------------------------------------------------------

def test_version(capsys):
    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out == f"envelope {ev.__version__}\n"
    assert ev.__version__ == importlib.metadata.version("envelope")


def test_check_takes_its_config_as_an_option_too(capsys):
    assert cli.main(["check", str(KOOLSTRA_TOML)]) == 0
    positional = capsys.readouterr().out
    assert cli.main(["check", "--config", str(KOOLSTRA_TOML)]) == 0
    assert capsys.readouterr().out == positional
    assert positional.startswith(f"{KOOLSTRA_TOML}: valid config 'koolstra2001'")
    assert ev.check_config(KOOLSTRA_TOML)["muscles"] == len(ev.load_config(KOOLSTRA_TOML).muscles)


def test_check_lists_the_muscle_groups_and_every_config_path(capsys):
    assert cli.main(["check", str(KOOLSTRA_TOML), "--paths"]) == 0
    out = capsys.readouterr().out.splitlines()
    listed = [line.strip() for line in out[out.index(next(x for x in out if x.startswith(
        "config paths"))) + 1:]]
    assert listed == ev.config_paths(KOOLSTRA_TOML)
    assert "muscles.lateral_pterygoid.max_force" in listed
    groups = ev.check_config(KOOLSTRA_TOML)["muscle_groups"]
    assert f"  lateral_pterygoid: {', '.join(groups['lateral_pterygoid'])}" in out
    assert "infrahyoids" not in groups  # the 2001 jaw's hyoid is fixed: no muscles below it


def test_one_jaw_with_changed_values_is_the_sweep_s_derived_config():
    """Jaw(set=, scale=) changes the config as --set/--scale do: a group scaled as a whole,
    the result named and hashed as the sweep's run of the same changes."""
    from envelope.config.loader import read_toml
    from envelope.studies.sweep import derived_configs, parse_axis

    jaw = ev.Jaw(KOOLSTRA_TOML, scale={"muscles.lateral_pterygoid.max_force": 0.5})
    base = ev.load_config(KOOLSTRA_TOML)
    ratio = {m.name: m.max_force_n / b.max_force_n
             for m, b in zip(jaw.config.muscles, base.muscles)}
    assert {n for n, r in ratio.items() if r != 1.0} == {
        f"{h}_lateral_pterygoid_{s}" for h in ("inferior", "superior") for s in ("left", "right")}
    assert max(abs(r - 0.5) for r in ratio.values() if r != 1.0) < 1e-12  # one product
    swept = derived_configs(read_toml(KOOLSTRA_TOML), str(KOOLSTRA_TOML), [parse_axis(
        "muscles.lateral_pterygoid.max_force=0.5", scale=True)])[0][1]
    assert jaw.config.hash == swept.hash and jaw.name == swept.name
    assert ev.change_config(KOOLSTRA_TOML).hash == base.hash  # no change: the config itself
    with pytest.raises(ev.ConfigError, match="did you mean muscles.lateral_pterygoid"):
        ev.Jaw(KOOLSTRA_TOML, scale={"muscles.lateral_pterygoid.max_forse": 0.5})
    with pytest.raises(ev.InputError, match="set: expected a mapping"):
        ev.change_config(KOOLSTRA_TOML, set=[("controller.weight_x", 2)])


@pytest.mark.parametrize("argv, words", [
    (["check"], "a config is required"),
    (["check", str(KOOLSTRA_TOML), "--config", str(CEY_TOML)], "two configs given"),
])
def test_check_wants_one_config(argv, words, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err


def test_help_shows_every_default():
    p = cli.parser()
    commands = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    shown = 0
    for name, sub in commands.choices.items():
        text = " ".join(sub.format_help().split())
        for action in sub._actions:
            if action.option_strings and not action.required and action.default not in (
                    None, False, argparse.SUPPRESS):
                assert f"(default: {action.default})" in text, (name, action.dest)
                shown += 1
    # run: 9, sweep: 6, population: 6, force: 6, check (--parameters): 2, simulate and border: 1
    # each
    assert shown == 31


def _compiling(monkeypatch, pending: bool = True) -> None:
    """The movement loop counted as compiled or not (``pending``), and every movement taking
    0.3 s, against a notice delay of 0.01 s: the notice's timer thread has long fired when the
    movement ends, however slowly the machine starts the thread."""
    real = movement._simulate

    def slow(*args):
        time.sleep(0.3)
        return real(*args)

    monkeypatch.setattr(movement, "COMPILE_NOTICE_S", 0.01)
    monkeypatch.setattr(movement, "compiled", lambda: not pending)
    monkeypatch.setattr(movement, "_simulate", slow)


@pytest.mark.parametrize("pending", [True, False])
def test_the_cli_says_once_that_the_model_compiles(pending, monkeypatch, tmp_path, capsys):
    """A process whose movement loop is not compiled yet, and whose first movement is not done
    after the notice delay, says so once on stderr; a compiled one says nothing."""
    _compiling(monkeypatch, pending)
    assert cli.main(["simulate", "--config", str(KOOLSTRA_TOML), "--goal", "0", "0", "-5",
                     "--duration", "0.05", "--out", str(tmp_path)]) == 0
    notice = f"envelope simulate: {movement.COMPILING}\n"
    assert capsys.readouterr().err.count(notice) == (1 if pending else 0)


def test_the_library_logs_the_compile_notice_and_prints_nothing(api_jaw, monkeypatch, caplog,
                                                                 capsys):
    _compiling(monkeypatch)
    with caplog.at_level(logging.INFO, logger="envelope"):
        api_jaw.simulate(goal_mm=(0, 0, -5), duration_s=0.05)
    assert [r.getMessage() for r in caplog.records] == [movement.COMPILING]
    assert capsys.readouterr() == ("", "")


def test_a_process_knows_when_its_movement_loop_is_compiled(first):
    assert movement.compiled()  # this process has run a movement
    code = ("from envelope.control import movement; assert not movement.compiled(); "
            "print('fresh')")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout == "fresh\n"


def test_a_cold_cache_prints_the_compile_notice_before_the_first_movement(tmp_path):
    """On a fresh clone numba's cache is empty: the first command compiles the model for about
    a minute, and says so within the notice delay (the cold command is stopped once it has:
    its compilation would only duplicate the suite's); with the cache filled (the suite's
    own, filled by its first movement or here) a command loads it and says nothing."""
    command = [sys.executable, "-m", "envelope.cli", "simulate", "--config", str(KOOLSTRA_TOML),
               "--goal", "0", "0", "-5", "--duration", "0.05"]
    # the command's imports, timed alike just before (3 s idle; far more while the other test
    # process and its runs load both cores): the notice is due that long plus its delay
    started = time.monotonic()
    subprocess.run([sys.executable, "-c", "import envelope.cli"], check=True)
    imported = time.monotonic() - started
    cold = subprocess.Popen([*command, "--out", str(tmp_path / "cold")],
                            env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")},
                            stderr=subprocess.PIPE, text=True)
    started = time.monotonic()
    try:
        first_line = cold.stderr.readline()
        waited = time.monotonic() - started
    finally:
        cold.kill()
        cold.communicate()
    assert first_line == f"envelope simulate: {movement.COMPILING}\n"
    assert waited < imported + movement.COMPILE_NOTICE_S + 7.0  # import, the notice delay
    for name in ("filled", "warm"):  # the first may compile the suite's cache
        warm = subprocess.run([*command, "--out", str(tmp_path / name)], capture_output=True,
                              text=True)
        assert warm.returncode == 0
    assert movement.COMPILING not in warm.stderr
