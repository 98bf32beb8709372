"""Property-based fuzzing (Hypothesis) of the inputs: mutated configs through `envelope check`,
and mutated command lines up to the point where computing would start. Every outcome is exit 0,
or exit 2 with one line naming the file, key or argument; never a traceback, never exit 1.
Derandomized (a fixed sequence of examples), so CI runs are reproducible."""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from envelope import cli
from envelope.api import checks, jaw, runs
from envelope.config.loader import read_toml
from envelope.config.schema import MAX_DURATION_S
from envelope.control.movement import Status
from envelope.explore.run import BACKENDS, scheduler_problem
from envelope.explore.settings import MAX_GOAL_DISTANCE_MM, RunSettings
from envelope.outputs import report as html_report

from conftest import KOOLSTRA_TOML, ROOT

FUZZ = settings(max_examples=500, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])
BASES = {"default": read_toml(KOOLSTRA_TOML), "mobile": read_toml(ROOT / "configs" /
                                                                 "mobile_hyoid.toml")}
TEXT = KOOLSTRA_TOML.read_bytes()
NAMED = ("muscles", "ligaments")  # arrays of tables
EXTREMES = [0, -1, 1e300, -1e300, 1e-300, math.nan, math.inf, 10 ** 400, 2.5, True, "nan",
            "1e300", "-1", "", "abc", "_left", "hyoid", [], [1, 2], [1e300, 0, 0], {}, {"x": 1}]


# -- TOML out of a parsed config (what a user could have written) --------------------------------

def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) \
            else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string
    if isinstance(v, list):
        return "[" + ", ".join(map(_value, v)) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {_value(x)}" for k, x in v.items()) + "}"


def to_toml(raw: dict) -> str:
    """``raw`` as TOML: plain keys first, then tables, then arrays of tables."""
    def tables_array(v):
        return isinstance(v, list) and v and all(isinstance(x, dict) for x in v)

    lines = [f"{json.dumps(k)} = {_value(v)}" for k, v in raw.items()
             if not isinstance(v, dict) and not tables_array(v)]
    for k, v in raw.items():
        if isinstance(v, dict):
            lines += [f"[{json.dumps(k)}]", *(f"{json.dumps(a)} = {_value(b)}"
                                              for a, b in v.items())]
    for k, v in raw.items():
        if tables_array(v):
            for t in v:
                lines += [f"[[{json.dumps(k)}]]", *(f"{json.dumps(a)} = {_value(b)}"
                                                    for a, b in t.items())]
    return "\n".join(lines) + "\n"


def test_to_toml_round_trips_the_shipped_configs():
    import tomllib

    for raw in BASES.values():
        assert tomllib.loads(to_toml(raw)) == raw


# -- config mutations -----------------------------------------------------------------------------

@st.composite
def mutated(draw):
    """(base name, mutated config, the words one of which the error must name)."""
    name = draw(st.sampled_from(sorted(BASES)))
    raw = copy.deepcopy(BASES[name])
    words = set()
    for _ in range(draw(st.integers(1, 3))):
        table = draw(st.sampled_from(sorted(raw)))
        words.add(table)
        if draw(st.integers(0, 9)) == 0:  # the whole table
            if draw(st.booleans()):
                del raw[table]
            else:
                raw[table] = draw(st.sampled_from(EXTREMES))
            continue
        target = raw[table]
        if table in NAMED and isinstance(target, list) and target:
            index = draw(st.integers(0, len(target) - 1))
            target = target[index]
            words.add(f"{table}[{index}]")
        if not isinstance(target, dict) or not target:
            continue
        key = draw(st.sampled_from(sorted(target)))
        words.add(key)
        action = draw(st.sampled_from(["delete", "set", "set", "element", "element", "unknown",
                                       "copy"]))  # values twice as often
        if action == "delete":
            del target[key]
        elif action == "set":
            target[key] = draw(st.sampled_from(EXTREMES))
        elif action == "element" and isinstance(target[key], list) and target[key]:
            target[key][draw(st.integers(0, len(target[key]) - 1))] = draw(
                st.sampled_from(EXTREMES))
        elif action == "unknown":
            target[key + "_x"] = 1.0
            words.add(key + "_x")
        elif action == "copy" and table in NAMED:  # a duplicate of a named entry
            raw[table].append(copy.deepcopy(target))
            words.add(f"{table}[{len(raw[table]) - 1}]")
    return name, raw, words


@st.composite
def damaged_text(draw):
    """The default config's bytes, cut, spliced or sprinkled with bytes."""
    data = bytearray(TEXT)
    for _ in range(draw(st.integers(1, 3))):
        at = draw(st.integers(0, len(data)))
        kind = draw(st.sampled_from(["cut", "drop", "insert"]))
        if kind == "cut":
            del data[at:]
        elif kind == "drop":
            del data[at:at + draw(st.integers(1, 400))]
        else:
            data[at:at] = draw(st.binary(min_size=1, max_size=8))
    return bytes(data)


def _check(path: Path) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(["check", str(path)])
    return code, out.getvalue(), err.getvalue()


def _one_error_line(err: str) -> str:
    assert "Traceback" not in err and err.count("\n") == 1 and err.endswith("\n"), err
    return err.strip()


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@FUZZ
@given(case=mutated())
def test_a_mutated_config_passes_check_or_is_refused_naming_the_key(scratch, case):
    name, raw, words = case
    path = scratch / f"{name}.toml"
    path.write_text(to_toml(raw))
    code, out, err = _check(path)
    assert code in (0, 2), (code, err)
    if code == 0:
        assert out.startswith(f"{path}: valid config") and err == ""
        return
    line = _one_error_line(err)
    assert line.startswith(f"envelope check: error: {path}: "), line
    assert any(w in line for w in words), (words, line)


@FUZZ
@given(data=damaged_text())
def test_a_damaged_config_file_passes_check_or_is_refused_in_one_line(scratch, data):
    path = scratch / "damaged.toml"
    path.write_bytes(data)
    code, out, err = _check(path)
    assert code in (0, 2), (code, err)
    if code == 2:
        assert _one_error_line(err).startswith(f"envelope check: error: {path}: ")


# -- command lines --------------------------------------------------------------------------------

BAD = ["-1", "0", "nan", "inf", "-inf", "1e300", "1e12", "1000000000000", "1e-300", "abc", "",
       "0x10", "1_000", "9" * 5000]
SCHEDULERS = ["notanaddress", "tcp://host", "tcp://:80", "http://a:1", "tcp://h:99999",
              "tcp://h:0", "tcp://h:80/path"]
OPTIONS = {  # subcommand -> option -> (good values, bad values), or a kind of path
    "check": {"": "config"},
    "simulate": {"--config": "config", "--goal": "goal", "--duration": (["0.05", "10"], BAD),
                 "--out": "out"},
    "border": {"--config": "config", "--out": "out", "--distance": (["60", "1000"], BAD)},
    "run": {"--config": "config", "--directions": (["4", "100000"], BAD),
            "--workers": (["1", "2"], BAD), "--out": "out", "--distance": (["60"], BAD),
            "--duration": (["0.05"], BAD), "--hull": (["alpha", "convex", "both"], ["concave"]),
            "--alpha": (["8", "1000"], BAD), "--backend": (["loky", "dask"], ["spark"]),
            "--scheduler": (["tcp://127.0.0.1:8786", "tls://scheduler:8786",
                             "tcp://[::1]:8786"], SCHEDULERS)},
    "compare": {"": "folders", "--out": "out"},
    "sweep": {"--config": "config",
              "--set": (["controller.weight_x=1,2"], ["x", "a.b=1", "muscles.all.max_force=-1"]),
              "--scale": (["muscles.all.max_force=0.5"], ["controller.lp=2"]),
              "--directions": (["8"], BAD), "--workers": (["1"], BAD),
              "--distance": (["60"], BAD), "--duration": (["0.5"], BAD), "--out": "out"},
    "report": {"": "folder"},
}


@pytest.fixture(scope="module")
def paths(scratch) -> dict[str, list[str]]:
    (scratch / "empty.toml").write_text("")
    (scratch / "binary.toml").write_bytes(b"\xff\xfe\x00")
    (scratch / "a_file").write_text("x")
    (scratch / "a_folder").mkdir()
    configs = [str(KOOLSTRA_TOML), str(scratch / "empty.toml"), str(scratch / "binary.toml"),
               str(scratch / "missing.toml"), str(scratch / "a_folder")]
    outs = [str(scratch / "out"), str(scratch / "a_file"), "/proc/envelope-fuzz/out",
            str(scratch / "a_file" / "sub"), str(scratch / "a_folder")]
    return {"config": configs, "out": outs, "folder": [*outs, "no/such/folder"]}


@st.composite
def command_line(draw, paths):
    """A command line of one subcommand: each option left out (required ones too) one time in
    five, its value bad one time in four; sometimes an option where none belongs."""
    def value(pool):
        good, bad = pool
        return draw(st.sampled_from(bad if draw(st.integers(0, 3)) == 0 else good))

    command = draw(st.sampled_from(sorted(OPTIONS)))
    argv = [command]
    for option, pool in OPTIONS[command].items():
        if draw(st.integers(0, 4)) == 0:
            continue
        if pool == "goal":
            values = [value((["0", "-5", "1000"], BAD))
                      for _ in range(draw(st.sampled_from([3, 3, 3, 2])))]
        elif pool == "folders":
            values = draw(st.lists(st.sampled_from(paths["folder"]), min_size=1, max_size=3))
        elif isinstance(pool, str):
            values = [draw(st.sampled_from(paths[pool]))]
        else:
            values = [value(pool)]
        argv += ([option] if option else []) + values
    if draw(st.integers(0, 9)) == 0:
        argv.insert(draw(st.integers(0, len(argv))), draw(st.sampled_from(
            ["--frob", "--debug", "-x", "--alpha"])))
    return argv


@pytest.fixture(scope="module")
def stubs():
    """The computations replaced by stubs that check what they are given: a command line that
    reaches one has passed every check before computing."""
    reached = []

    def accepted(settings: RunSettings):
        settings.validate()  # what the CLI let through is what the library accepts
        return settings

    def simulate_movement(jaw, goal_m, duration, start=None):
        assert all(math.isfinite(g) for g in goal_m) and 0 < duration <= MAX_DURATION_S
        reached.append("simulate")
        return SimpleNamespace(status=Status.REACHED, final_displacement=np.zeros(3),
                               distance_to_goal=0.0)

    def write_movement(m, out, cfg, owner, started):
        return {}

    def write_border(jaw, out, distance, owner):
        assert 0 < distance <= MAX_GOAL_DISTANCE_MM
        reached.append("border")
        return pd.DataFrame(columns=["movement", "excursion_mm", "status"])

    def build_result(cfg, settings, out, workers, backend, scheduler, hull, alpha, progress,
                     include_unsettled=False, figures=True, uncertainty=None):
        accepted(settings)
        assert checks.WORKERS.holds(workers) and checks.ALPHA.holds(alpha)
        assert backend in BACKENDS
        assert scheduler is None or scheduler_problem(scheduler) is None
        reached.append("run")
        out.mkdir(parents=True, exist_ok=True)
        (out / "metrics.csv").write_text("volume_cm3\n1.0\n")
        n = settings.directions
        return {"done": n, "directions": n, "settled": n, "not_settled": 0, "failed": 0,
                "hull": {"include_unsettled": False}}

    def compare(folders, out, labels=None):
        reached.append("compare")
        return pd.DataFrame(columns=["kind"])

    def run_sweep(config_path, axes, settings, out, workers, progress=None, figures=True):
        accepted(settings)
        reached.append("sweep")
        return pd.DataFrame(columns=["run_status"])

    def write_report(folder):
        reached.append("report")
        return folder / "report.html"

    with pytest.MonkeyPatch.context() as mp:
        for module, name, stub in ((jaw, "simulate", simulate_movement),
                                   (jaw, "write_movement", write_movement),
                                   (jaw, "write_border", write_border),
                                   (jaw, "JawModel", lambda cfg: cfg),
                                   (runs, "build_result", build_result),
                                   (runs, "compare_folders", compare),
                                   (runs, "write_sweep", run_sweep),
                                   (html_report, "write_html", write_report)):
            mp.setattr(module, name, stub)
        yield reached


@FUZZ
@given(data=st.data())
def test_a_command_line_is_refused_in_one_line_or_reaches_the_computation(paths, stubs,
                                                                        monkeypatch_cwd, data):
    argv = data.draw(command_line(paths))
    stubs.clear()
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(argv)
    assert code in (0, 2), (argv, code, err.getvalue())
    if code == 0:
        # check computes nothing (without --parameters); --debug may stand before it
        assert stubs or "check" in argv[:2] or "--help" in argv, argv
        return
    line = _one_error_line(err.getvalue())
    assert line.startswith("envelope") and "error:" in line, line
    assert any(tok in line for tok in argv if tok) or "required" in line, (argv, line)


@pytest.fixture(scope="module")
def monkeypatch_cwd(scratch):
    """Relative paths (results/<name>, no/such/folder) inside the scratch folder."""
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(scratch)
        yield
