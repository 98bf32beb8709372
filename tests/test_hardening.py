"""No traceback on any input: the issue's reproducers for configs (through `check`), command
lines, the damaged record, the folder lock and runs without a hull (issue 12)."""

from __future__ import annotations

import errno
import json
import logging
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import pandas as pd
import pytest

import envelope as ev
from envelope import cli
from envelope.api import checks
from envelope.explore.ownership import FolderError
from envelope.explore import run as explore
from envelope.explore import lock
from envelope.config.loader import load_config, parse_config, read_toml
from envelope.config.schema import (BOUNDS, ConfigError, HYOID_SCHEMA, LIGAMENT_SCHEMA,
                                    MUSCLE_SCHEMA, SCHEMA)
from envelope.explore.directions import first_directions
from envelope.explore.record import MOVEMENTS_FILE, RUN_KEY_FILE, read_record
from envelope.explore.run import run_directions
from envelope.explore.settings import RunSettings, run_key

from conftest import DEFAULT_TOML, KOOLSTRA_TOML, ROOT

MOBILE_TOML = ROOT / "configs" / "mobile_hyoid.toml"
TEXT = KOOLSTRA_TOML.read_text()
#: the 2001 config with soft contacts (movements diverge) and without its stated ranges, which
#: describe the values it changes
SOFT = TEXT.split("\n[[assumed]]", 1)[0].replace("contact_stiffness_n_per_m = 2e+06",
                                                  "contact_stiffness_n_per_m = 1000.0")
NUMERIC = ("pos", "nonneg", "float", "fraction", "vec2", "vec3", "mat3", "floats")
NO_REFINE = dict(refine_tolerance_mm=0.0, midline_directions=0)  # the sphere alone
SMALL = RunSettings(4, 60.0, 0.05, **NO_REFINE)


def _error_line(err: str) -> str:
    """The one error line of a command's stderr (progress bars aside)."""
    assert "Traceback" not in err, err
    lines = [line for line in err.splitlines() if "error:" in line]
    assert len(lines) == 1, err
    return lines[0]


def _check(tmp_path, capsys, data: bytes | str) -> str:
    """`envelope check` of a file holding ``data``: exit 2 and its one line."""
    path = tmp_path / "c.toml"
    path.write_bytes(data.encode() if isinstance(data, str) else data)
    assert cli.main(["check", str(path)]) == 2
    out = capsys.readouterr()
    assert out.out == "" and out.err.count("\n") == 1, out
    line = _error_line(out.err)
    assert line.startswith(f"envelope check: error: {path}: "), line
    return line


# -- configs ------------------------------------------------------------------------------------

@pytest.mark.parametrize("text", ["", "   \n\t\n", "# only a comment\n# and another\n"])
def test_an_empty_file_is_refused_in_one_line(tmp_path, capsys, text):
    assert "no tables" in _check(tmp_path, capsys, text)


@pytest.mark.parametrize("table", list(SCHEMA))
def test_a_missing_table_is_named(tmp_path, capsys, table):
    raw = read_toml(KOOLSTRA_TOML)
    del raw[table]
    with pytest.raises(ConfigError, match=rf"x\.toml: <top level>\.{table}: missing \(expected "
                                          "a table\\)"):
        parse_config(raw, "x.toml")
    start = TEXT.index(f"[{table}]\n")
    end = TEXT.index("\n[", start + 1)
    assert f"{table}: missing" in _check(tmp_path, capsys, TEXT[:start] + TEXT[end:])


@pytest.mark.parametrize("data, words", [
    (b"\xff\xfe", "UTF-16"),
    (TEXT.encode("utf-16"), "UTF-16"),
    (b"[meta]\nname = \"caf\xe9\"\n", "not UTF-8 text (byte 0xe9 at offset 18)"),
    (bytes(range(256)) * 4, "not UTF-8 text"),
    (b"\x00\x01binary\x00", "not valid TOML"),
    (b"\xef\xbb\xbf" + TEXT.encode().replace(b"mass_kg = 0.2", b"mass_kg = 0"), "mass_kg"),
    (TEXT.replace("mass_kg = 0.2", "mass_kg = 1" + "0" * 400), "mandible.mass_kg"),
    (TEXT.replace("mass_kg = 0.2", "mass_kg = 1" + "0" * 5000), "not valid TOML"),
])
def test_unreadable_files_are_refused_in_one_line(tmp_path, capsys, data, words):
    assert words in _check(tmp_path, capsys, data)


def test_a_folder_as_config_is_refused(tmp_path, capsys):
    assert cli.main(["check", str(tmp_path)]) == 2
    assert "is a folder" in _error_line(capsys.readouterr().err)


@pytest.mark.parametrize("edits, words", [
    ({"activation_time_constant_s = 0.01": "activation_time_constant_s = 1e300"},
     "muscle_model.activation_time_constant_s: expected a number > 0 and <= 1, got 1e+300"),
    ({"duration_s = 0.5": "duration_s = 1e300"}, "simulation.duration_s: expected"),
    ({"settle_time_s = 0.2": "settle_time_s = 1e300"}, "simulation.settle_time_s: expected"),
    ({"damping_n_s_per_m = 50.0": "damping_n_s_per_m = 1e300"},
     "ligaments[0].damping_n_s_per_m: expected a number in [0, 1e+06], got 1e+300"),
    ({"time_step_s = 0.0001": "time_step_s = 1e-9"}, "integration steps per movement"),
    ({"time_step_s = 0.0001": "time_step_s = 1e-6",
      "slow_time_step_s = 0.0005": "slow_time_step_s = 1e-6",
      "envelope_time_step_s = 0.0002": "envelope_time_step_s = 1e-6",
      "control_interval_s = 0.001": "control_interval_s = 1e-6"},
     "simulation: (duration + extension_s) / controller.control_interval_s = 1.5e+06 samples "
     "per movement; "
     "expected at most 100000"),
    ({"centre_of_mass_mm = [9.53, 0.0, 36.08]": "centre_of_mass_mm = [9.53, 1e300, 36.08]"},
     "mandible.centre_of_mass_mm[1]: expected a number in [-1000, 1000]"),
    ({'name = "koolstra2001"': 'name = "../elsewhere"'}, "meta.name: expected a plain folder name"),
])
def test_extreme_values_are_refused_through_check(tmp_path, capsys, edits, words):
    text = TEXT
    for old, new in edits.items():
        assert old in text
        text = text.replace(old, new, 1)
    assert words in _check(tmp_path, capsys, text)


def test_every_number_has_a_bound():
    """BOUNDS names exactly the numeric keys of the schema (a new key needs its bound)."""
    tables = {**SCHEMA, "hyoid": HYOID_SCHEMA, "muscles": MUSCLE_SCHEMA,
              "ligaments": LIGAMENT_SCHEMA}
    numeric = {f"{t}.{k}" for t, schema in tables.items() for k, kind in schema.items()
               if kind in NUMERIC}
    assert set(BOUNDS) == numeric
    assert all(low < high for low, high in BOUNDS.values())


@pytest.mark.parametrize("key", sorted(BOUNDS))
def test_1e300_is_refused_everywhere(key):
    table, name = key.split(".")
    raw = read_toml(DEFAULT_TOML)  # it has every key: hyoid, architecture, sarcomere optimum
    target = (next(t for t in raw[table] if name in t) if table in ("muscles", "ligaments")
              else raw[table])
    old = target[name]
    target[name] = ([[1e300] * 3] * 3 if isinstance(old[0], list) else [1e300] * len(old)) \
        if isinstance(old, list) else 1e300
    with pytest.raises(ConfigError, match=f"{name}.*1e\\+300"):
        parse_config(raw, "x.toml")


def _raw_with(edit, path=KOOLSTRA_TOML) -> dict:
    raw = read_toml(path)
    edit(raw)
    return raw


@pytest.mark.parametrize("edit, words", [
    (lambda r: r["ligaments"][1].update(name=r["ligaments"][0]["name"]),
     "ligaments[1].name: duplicate ligament name"),
    (lambda r: r["ligaments"][1].update(name="TM band"), "ligaments[1].name: expected a snake"),
    (lambda r: r["muscles"][0].update(name="_left"), "muscles[0] (_left).name: expected a snake"),
    (lambda r: r["muscles"][0].update(insertion_body="hyoid"),
     "insertion_body: 'hyoid' needs model.hyoid = 'mobile'"),
    (lambda r: r["mandible"].update(inertia_kg_mm2=[[1e-4, 0, 0], [0, 1, 0], [0, 0, 1]]),
     "mandible.inertia_kg_mm2: expected principal moments >= 0.001"),
])
def test_cross_checks(edit, words):
    with pytest.raises(ConfigError, match="x.toml") as exc:
        parse_config(_raw_with(edit), "x.toml")
    assert words in str(exc.value)


def test_the_shipped_configs_are_within_their_bounds():
    for path in sorted((ROOT / "configs").glob("*.toml")):
        load_config(path)


# -- command lines --------------------------------------------------------------------------------

CONFIG = ["--config", str(KOOLSTRA_TOML)]


@pytest.mark.parametrize("argv, words", [
    (["run", *CONFIG, "--alpha", "-1"], "argument --alpha: expected a number > 0"),
    (["run", *CONFIG, "--alpha", "0"], "argument --alpha"),
    (["run", *CONFIG, "--alpha", "nan"], "argument --alpha"),
    (["run", *CONFIG, "--directions", "1000000000000"],
     "argument --directions: expected an integer >= 4 and <= 100000"),
    (["run", *CONFIG, "--directions", "3"], "argument --directions"),
    (["run", *CONFIG, "--workers", "0"], "argument --workers"),
    (["simulate", *CONFIG, "--goal", "0", "0", "-5", "--duration", "1e12", "--out", "x"],
     "argument --duration: expected a number > 0 and <= 10 s"),
    (["simulate", *CONFIG, "--goal", "0", "1e300", "-5", "--out", "x"], "argument --goal"),
    (["run", *CONFIG, "--backend", "dask", "--scheduler", "notanaddress"],
     "argument --scheduler: 'notanaddress': expected tcp://HOST:PORT"),
    (["run", *CONFIG, "--backend", "dask", "--scheduler", "tcp://host:99999"],
     "argument --scheduler"),
    (["run", *CONFIG, "--backend", "spark"], "argument --backend: invalid choice"),
    (["border", *CONFIG, "--out", "x", "--distance", "-5"], "argument --distance"),
    (["border", *CONFIG, "--out", "x", "--distance", "0"], "argument --distance"),
    (["border", *CONFIG, "--out", "x", "--distance", "nan"], "argument --distance"),
    (["border", *CONFIG, "--out", "x", "--distance", "1e300"], "argument --distance"),
    (["sweep", *CONFIG, "--set", "controller.weight_x=1", "--duration", "-1", "--out", "x"],
     "argument --duration"),
    (["run", *CONFIG, "--frob"], "unrecognized arguments: --frob"),
    ([], "the following arguments are required: command"),
])
def test_bad_arguments_are_refused_at_parse_time(argv, words, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing may be written, not even results/
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in _error_line(err), err
    assert list(tmp_path.iterdir()) == []


def test_a_duration_too_long_for_the_config_is_refused_before_computing(tmp_path, capsys):
    config = tmp_path / "fine.toml"
    config.write_text(TEXT.replace("time_step_s = 0.0001", "time_step_s = 0.000001"))
    argv = ["simulate", "--config", str(config), "--goal", "0", "0", "-5", "--duration", "10",
            "--out", str(tmp_path / "out")]
    assert cli.main(argv) == 2
    assert ("--duration 10: (settle_time_s + duration + extension_s) / time_step_s = 1.12e+07"
            in _error_line(
        capsys.readouterr().err))
    assert not (tmp_path / "out").exists()


def test_a_sweep_whose_duration_is_too_long_for_one_of_its_configs_computes_nothing(tmp_path,
                                                                                   capsys):
    out = tmp_path / "sweep"
    assert cli.main(["sweep", *CONFIG, "--set", "simulation.time_step_s=0.0001,0.000001",
                     "--duration", "10", "--out", str(out)]) == 2
    line = _error_line(capsys.readouterr().err)
    assert "--duration 10 with koolstra2001-set_simulation_time_step_s=1e-06: (settle_time_s" in line
    assert not out.exists()


def _read_only(*args, **kwargs):
    raise OSError(errno.EROFS, "Read-only file system")


@pytest.mark.parametrize("command", ["simulate", "border", "run", "compare", "sweep", "report"])
@pytest.mark.parametrize("where", ["file", "proc", "read_only"])
def test_an_output_folder_that_cannot_be_written_is_refused_up_front(tmp_path, capsys,
                                                                     monkeypatch, command,
                                                                     where):
    out = {"file": tmp_path / "a_file", "proc": Path("/proc/envelope-test/out"),
           "read_only": tmp_path / "out"}[where]
    (tmp_path / "a_file").write_text("keep me")
    if where == "read_only":
        monkeypatch.setattr(checks.tempfile, "mkdtemp", _read_only)
        if command == "report":
            out.mkdir()
    if command == "report" and where == "proc":
        out = Path("/proc/self")  # an existing folder where nothing can be created
    argv = {"simulate": ["simulate", *CONFIG, "--goal", "0", "0", "-5", "--out", str(out)],
            "border": ["border", *CONFIG, "--out", str(out)],
            "run": ["run", *CONFIG, "--out", str(out)],
            "compare": ["compare", str(tmp_path), str(tmp_path), "--out", str(out)],
            "sweep": ["sweep", *CONFIG, "--set", "controller.weight_x=1", "--out", str(out)],
            "report": ["report", str(out)]}[command]
    assert cli.main(argv) == 2
    line = _error_line(capsys.readouterr().err)
    assert str(out) in line and ("exists and is not a folder" in line if where == "file" else
                                 "cannot create or write a folder there" in line), line
    assert (tmp_path / "a_file").read_text() == "keep me"


def test_an_unexpected_error_is_one_line_asking_for_a_report(monkeypatch, capsys):
    def boom(path):
        raise RuntimeError("a bug\nover two lines")

    monkeypatch.setattr(cli, "load_config", boom)
    assert cli.main(["check", "x.toml"]) == 1
    err = capsys.readouterr().err
    assert err == ("envelope check: unexpected error: RuntimeError: a bug over two lines. This "
                   "is probably a bug: please report it with the command line (envelope --debug "
                   "check ... shows the traceback)\n")
    assert cli.main(["--debug", "check", "x.toml"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and "RuntimeError: a bug" in err


def test_ctrl_c_stays_exit_130(monkeypatch, capsys):
    def interrupt(path):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "load_config", interrupt)
    assert cli.main(["check", "x.toml"]) == 130
    assert "interrupted; finished movements are kept" in capsys.readouterr().err


# -- the record -----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def default_config():
    return load_config(KOOLSTRA_TOML)


@pytest.fixture
def computed(monkeypatch):
    """The direction ids run_direction computes from here on."""
    calls = []
    real = explore.run_direction
    monkeypatch.setattr(explore, "run_direction", lambda *a: calls.append(a[3]) or real(*a))
    return calls


def _frame(rows):
    return pd.DataFrame(rows).set_index("direction_id").sort_index()


def test_every_line_carries_the_run_key_and_is_written_whole(default_config, tmp_path):
    rows = run_directions(default_config, SMALL, tmp_path, workers=1)
    data = (tmp_path / MOVEMENTS_FILE).read_bytes()
    lines = [json.loads(line) for line in data.splitlines()]
    assert data.endswith(b"\n") and len(lines) == SMALL.directions
    assert {line["run_key"] for line in lines} == {run_key(default_config, SMALL)}
    assert all("run_key" not in r for r in rows)


def test_a_torn_line_is_recomputed_and_every_finished_movement_kept(default_config, tmp_path,
                                                                    computed):
    good = run_directions(default_config, SMALL, tmp_path, workers=1)
    path = tmp_path / MOVEMENTS_FILE
    lines = path.read_bytes().splitlines(keepends=True)
    path.write_bytes(b"".join(lines[:-1]) + lines[-1][:40])  # a crash while writing the last
    computed.clear()
    again = run_directions(default_config, SMALL, tmp_path, workers=1)
    assert computed == [json.loads(lines[-1])["direction_id"]]
    pd.testing.assert_frame_equal(_frame(again), _frame(good))
    record = read_record(tmp_path, run_key(default_config, SMALL), first_directions(SMALL))
    assert len(record.rows) == SMALL.directions and record.skipped == 1  # no line glued on
    computed.clear()
    run_directions(default_config, SMALL, tmp_path, workers=1)
    assert computed == []


def test_unreadable_lines_are_skipped_and_duplicates_ignored_each_with_one_warning(
        default_config, tmp_path, computed, caplog):
    """Lines that are no movement of this run are skipped (their movements computed again);
    a later line for a finished direction, here its stopping point moved 5 mm, is ignored:
    the first line is kept, and each kind is counted in one warning."""
    good = run_directions(default_config, SMALL, tmp_path, workers=1)
    path = tmp_path / MOVEMENTS_FILE
    lines = [json.loads(line) for line in path.read_bytes().splitlines()]
    damaged = [b"{}", b"null", b"\xff\xfe not UTF-8",
               json.dumps({**lines[0], "direction_id": str(lines[0]["direction_id"])}).encode(),
               json.dumps({**lines[2], "direction_id": 99}).encode(),  # out of range
               json.dumps({**lines[3], "status": "fine"}).encode(),
               json.dumps({**lines[3], "incisor_x_mm": None}).encode(),
               *(json.dumps(line).encode() for line in lines[2:]),
               json.dumps({**lines[2], "incisor_x_mm": lines[2]["incisor_x_mm"] + 5}).encode()]
    path.write_bytes(b"\n".join(damaged) + b"\n")
    computed.clear()
    with caplog.at_level(logging.WARNING, logger="envelope"):
        again = run_directions(default_config, SMALL, tmp_path, workers=1)
    assert sorted(computed) == [lines[0]["direction_id"], lines[1]["direction_id"]]
    pd.testing.assert_frame_equal(_frame(again), _frame(good))  # the moved point is not used
    warnings = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    assert len(warnings) == 2, warnings
    assert "skipped 7 line(s)" in warnings[0] and "ignored 1 later line(s)" in warnings[1]


def test_the_cli_shows_the_skipped_lines_in_one_warning_line(tmp_path, capsys):
    """Through `envelope run` (a config without a hull: it stops after the movements)."""
    config = tmp_path / "soft.toml"
    config.write_text(SOFT)
    out = tmp_path / "run"
    argv = ["run", "--config", str(config), "--directions", "4", "--workers", "1",
            "--out", str(out)]
    assert cli.main(argv) == 2
    with (out / MOVEMENTS_FILE).open("ab") as f:
        f.write(b"{}\nnull\n")
    capsys.readouterr()
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    warnings = [line for line in err.splitlines() if "warning:" in line]
    assert len(warnings) == 1 and warnings[0].startswith(
        f"envelope run: warning: {out / MOVEMENTS_FILE}: skipped 2 line(s)"), err


def test_a_damaged_run_key_is_rebuilt_when_the_record_agrees(default_config, tmp_path,
                                                             computed, caplog):
    run_directions(default_config, SMALL, tmp_path, workers=1)
    stamp = tmp_path / RUN_KEY_FILE
    stamp.write_text(stamp.read_text()[:20])
    computed.clear()
    with caplog.at_level(logging.WARNING, logger="envelope"):
        run_directions(default_config, SMALL, tmp_path, workers=1)
    assert computed == []
    assert json.loads(stamp.read_text())["key"] == run_key(default_config, SMALL)
    assert any("damaged; rebuilt from the arguments (the 4 movements" in r.getMessage()
               for r in caplog.records)


@pytest.mark.parametrize("stamp_text", [None, '{"key": ', "[]"])
def test_a_damaged_run_key_over_another_runs_record_is_refused(default_config, tmp_path,
                                                               stamp_text):
    other = RunSettings(4, 50.0, 0.05, **NO_REFINE)
    run_directions(default_config, other, tmp_path, workers=1)
    stamp = tmp_path / RUN_KEY_FILE
    if stamp_text is None:
        stamp.unlink()
    else:
        stamp.write_text(stamp_text)
    before = (tmp_path / MOVEMENTS_FILE).read_bytes()
    with pytest.raises(FolderError, match="holds movements of another envelope run"):
        run_directions(default_config, SMALL, tmp_path, workers=1)
    assert (tmp_path / MOVEMENTS_FILE).read_bytes() == before


def test_a_run_without_enough_movements_for_a_hull_keeps_them_and_exits_2(tmp_path, capsys):
    config = tmp_path / "soft.toml"
    config.write_text(SOFT)
    out = tmp_path / "run"
    assert cli.main(["run", "--config", str(config), "--directions", "8", "--workers", "1",
                     "--midline-directions", "0", "--out", str(out)]) == 2
    line = _error_line(capsys.readouterr().err)
    assert line.startswith(f"envelope run: error: {out}: no envelope: 0 of 8 movements are "
                           "usable for a hull (8 diverged): need at least 4 distinct"), line
    assert "movements are kept" in line
    assert len((out / MOVEMENTS_FILE).read_bytes().splitlines()) == 8
    assert len(pd.read_csv(out / "endpoints.csv")) == 8
    assert not (out / "manifest.json").exists()


# -- the lock -------------------------------------------------------------------------------------

@contextmanager
def _held_by_another_process(folder: Path):
    """``folder``'s writer lock held by a child process; yields its PID."""
    code = ("import sys; from pathlib import Path; from envelope.explore import lock\n"
            "with lock.writing(Path(sys.argv[1])):\n"
            "    print('locked', flush=True); sys.stdin.read()\n")
    child = subprocess.Popen([sys.executable, "-c", code, str(folder)], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "locked"
        yield child.pid
    finally:
        child.stdin.close()
        child.wait(timeout=60)


@pytest.mark.parametrize("argv", [
    lambda f, tmp: ["run", *CONFIG, "--directions", "8", "--out", str(f)],
    lambda f, tmp: ["sweep", *CONFIG, "--set", "controller.weight_x=1", "--out", str(f)],
    lambda f, tmp: ["compare", str(f), str(f), "--out", str(tmp / "cmp")],
    lambda f, tmp: ["report", str(f)],
])
def test_a_folder_being_written_is_refused_naming_it_and_the_writer(tmp_path, capsys, argv):
    folder = tmp_path / "busy"
    with _held_by_another_process(folder) as pid:
        assert cli.main(argv(folder, tmp_path)) == 2
    line = _error_line(capsys.readouterr().err)
    assert f"{folder}: being written by" in line and f"PID {pid}" in line, line
    assert sorted(p.name for p in folder.iterdir()) == [lock.LOCK_FILE]


def test_a_writer_refuses_a_folder_being_read(tmp_path):
    with lock.writing(tmp_path):
        pass
    with lock.reading(tmp_path):
        with pytest.raises(lock.FolderBusy, match="being read by another envelope process"):
            with lock.writing(tmp_path):
                pass
    with lock.writing(tmp_path), lock.writing(tmp_path):  # nested in one process: free
        assert (tmp_path / lock.LOCK_FILE).read_text().strip().isdigit()
    assert (tmp_path / lock.LOCK_FILE).read_text() == ""


# -- input valid in type but impossible in fact (issue "a result folder is sacred") --------------

def _set(path: str, value):
    """An edit of the raw config setting ``path`` (dotted, lists by index) to ``value``."""
    def edit(raw):
        node, keys = raw, path.split(".")
        for k in keys[:-1]:
            node = node[int(k)] if k.isdigit() else node[k]
        node[keys[-1]] = value
    return edit


@pytest.mark.parametrize("edit, words", [
    (_set("meta.length_unit", "m"), "meta.length_unit: expected 'mm'"),
    (_set("meta.length_unit", "inch"), "meta.length_unit: expected 'mm'"),
    (_set("meta.frame", "world"), "meta.frame: expected 'skull'"),
    (_set("teeth.incisor_mm", [900.0, 0.0, 30.0]),
     "teeth.incisor_mm: 890 mm from the mandible's centre of mass"),
    (_set("simulation.reach_tolerance_mm", 100.0),
     "simulation.reach_tolerance_mm: expected a number > 0 and <= 2"),
    (_set("simulation.still_window_s", 1e-300),
     "simulation.still_window_s: expected a number in [0.01, 0.5]"),
    (lambda r: r["controller"].update({f"weight_{k}": 0.0 for k in
                                       ("x", "y", "z", "azimuth", "elevation")}),
     "controller.weight_x: every objective weight is 0"),
    (_set("mandible.inertia_kg_mm2", [[10.0, 0, 0], [0, 10.0, 0], [0, 0, 100.0]]),
     "mandible.inertia_kg_mm2: principal moments 10, 10, 100 kg mm2: no body has them"),
    (lambda r: r["ligaments"][0].update(mandible_mm=r["ligaments"][0]["skull_mm"]),
     "ligaments[0].mandible_mm: the attachments coincide"),
    (_set("meta.name", "jaw\nnext"), "meta.name: holds the control or direction character "
                                      "U+000A"),
    (_set("meta.name", "jaw\x1b[31m"), "U+001B"),
    (_set("meta.name", "jaw\u202eevil"), "U+202E RIGHT-TO-LEFT OVERRIDE"),
    (_set("meta.name", "j" * 300), "meta.name: 300 bytes long; expected at most 200"),
    (_set("meta.name", "j" * 10_000), "meta.name: 10000 bytes long"),
    (lambda r: r["muscles"][0].update(name="all_left"), "'all' is reserved"),
    (lambda r: r["ligaments"][0].update(name="all"), "'all' is reserved"),
])
def test_input_valid_in_type_but_impossible_is_refused_naming_the_key(edit, words):
    """Each was accepted and read as something else (metres as mm), or ran to ordinary
    numbers (a 59 mm 'stopped' opening of an incisor 900 mm away, every border 'reached' or
    'stopped', every border at 0 mm, a 23 mm protrusion on a ligament of zero length)."""
    with pytest.raises(ConfigError, match="x.toml") as exc:
        parse_config(_raw_with(edit), "x.toml")
    assert words in str(exc.value)


def test_a_name_with_figure_markup_is_drawn_as_written(tmp_path):
    """`jaw $^$` passed check, then every figure title failed to draw (math markup)."""
    from matplotlib.figure import Figure

    from envelope.outputs.style import save

    raw = read_toml(DEFAULT_TOML)
    raw["meta"]["name"] = "jaw $^$"
    assert parse_config(raw, "x.toml").name == "jaw $^$"
    fig = Figure()
    fig.subplots().set_title("jaw $^$: 8 stopping points")
    png, svg = save(fig, tmp_path / "t")
    assert "jaw $^$" in svg.read_text() and png.stat().st_size > 0


@pytest.mark.parametrize("vary, words", [
    ("controller.lp=normal:1", "controller.lp is 'contact_aware', not a number"),
    ("muscles.all.max_force=lognormal:1e300", "the spread is too large"),
    ("muscles.all.max_force=normal:1e300rel", "which the config refuses"),
])
def test_a_vary_that_cannot_draw_numbers_is_refused_before_anything_runs(tmp_path, capsys,
                                                                         vary, words):
    out = tmp_path / "p"
    assert cli.main(["population", "--config", str(DEFAULT_TOML), "--samples", "4", "--vary",
                     vary, "--out", str(out)]) == 2
    line = _error_line(capsys.readouterr().err)
    assert words in line, line
    assert not out.exists()


def test_overlapping_vary_paths_are_refused_naming_both(tmp_path, capsys):
    """muscles.all.max_force with muscles.superficial_masseter.max_force compounded."""
    out = tmp_path / "p"
    assert cli.main(["population", "--config", str(DEFAULT_TOML), "--samples", "4",
                     "--vary", "muscles.all.max_force=lognormal:0.2",
                     "--vary", "muscles.superficial_masseter.max_force=lognormal:0.2",
                     "--out", str(out)]) == 2
    line = _error_line(capsys.readouterr().err)
    assert ("--vary muscles.superficial_masseter.max_force: changes a value "
            "muscles.all.max_force changes too") in line, line
    assert not out.exists()


@pytest.mark.parametrize("call, words", [
    (lambda: ev.Jaw(DEFAULT_TOML).simulate((0, 0, -5), 0.05, out=123),
     "out: expected a folder path, got 123"),
    (lambda: ev.run_sweep(DEFAULT_TOML, None, out="x"), "axes: expected a mapping"),
    (lambda: ev.write_report(42), "folder: expected a file or folder path, got 42"),
    (lambda: ev.compare_envelopes("dir"), "results: expected a list of envelopes"),
    (lambda: ev.load_result(None), "folder: expected a file or folder path"),
    (lambda: ev.run_envelope(DEFAULT_TOML, progress="bar"), "progress: expected a function"),
    (lambda: ev.run_envelope(DEFAULT_TOML, include_unsettled="yes"),
     "include_unsettled: expected true or false"),
    (lambda: ev.run_envelope(DEFAULT_TOML, figures="no"), "figures: expected true or false"),
    (lambda: ev.run_sweep(DEFAULT_TOML, {"set:controller.weight_x": [1]}, out="x", figures=1),
     "figures: expected true or false"),
    (lambda: ev.run_envelope(DEFAULT_TOML, backend=["loky"]), "backend: expected one of"),
    (lambda: ev.run_envelope(DEFAULT_TOML, backend="dask", scheduler=8786),
     "scheduler: expected an address"),
])
def test_the_api_raises_input_errors_for_wrong_argument_types(call, words, tmp_path,
                                                              monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ev.InputError, match=None) as exc:
        call()
    assert words in str(exc.value), exc.value
    assert list(tmp_path.iterdir()) == []
