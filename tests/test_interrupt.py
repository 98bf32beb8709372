"""Real interruption: Ctrl-C (SIGINT to the process group, as a terminal sends it) stops a
running ``envelope run`` with two loky workers, or one on a two-worker dask cluster; it exits
with status 130 keeping every finished movement, and the same command resumes, computing only
what is missing, to the endpoints of an uninterrupted run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from envelope.config.loader import load_config
from envelope.explore.directions import first_directions
from envelope.explore.record import MOVEMENTS_FILE, read_record
from envelope.explore.settings import run_key

from conftest import KOOLSTRA_TOML, ROOT

pytestmark = pytest.mark.slow  # two full runs per backend: ~40 s (make test-slow)

# START_ and RUN_TIMEOUT_S only stop a hung run (no speed is asserted): wide enough for
# `make test`'s other process and its runs loading both cores (the resumed population took over
# 120 s with the machine loaded 5-fold); the exit after the signal is part of the behaviour.
START_TIMEOUT_S = 300  # start-up, the workers' imports and the first movements (~3.5 s here)
EXIT_TIMEOUT_S = 30  # from the signal to the exit (measured 0.3 s)
RUN_TIMEOUT_S = 600  # the resumed run: the rest of the movements, borders, hulls, figures


def _argv(small_envelope, out: Path, *backend: str) -> list[str]:
    settings, _ = small_envelope
    return [sys.executable, "-m", "envelope.cli", "run", "--config", str(KOOLSTRA_TOML),
            "--directions", str(settings.directions), "--duration", str(settings.duration_s),
            "--distance", str(settings.goal_distance_mm),
            "--refine-tolerance-mm", str(settings.refine_tolerance_mm),
            "--midline-directions", str(settings.midline_directions), "--out", str(out),
            *backend]


def _lines(path: Path) -> int:
    return path.read_bytes().count(b"\n") if path.exists() else 0


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # a process of the group exists (a zombie of another owner)
        return True
    return True


def _interrupt(argv: list[str], out: Path, after_lines: int = 2) -> tuple[int, str]:
    """Start ``argv`` in its own process group, wait until ``movements.jsonl`` holds
    ``after_lines`` movements, send SIGINT to the group; return (exit status, stderr)."""
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while _lines(out / MOVEMENTS_FILE) < after_lines:
            if proc.poll() is not None:
                pytest.fail(f"the run ended (status {proc.returncode}) before {after_lines} "
                            f"movements were recorded: {proc.stderr.read().decode()[-2000:]}")
            if time.monotonic() > deadline:
                pytest.fail(f"no {after_lines} movements recorded within {START_TIMEOUT_S} s")
            time.sleep(0.01)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=EXIT_TIMEOUT_S)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    # the workers go with it: nothing of the process group outlives the run for long
    deadline = time.monotonic() + EXIT_TIMEOUT_S
    while _group_alive(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _group_alive(proc.pid), "worker processes outlived the interrupted run"
    return proc.returncode, err.decode()


def _scenario(small_envelope, out: Path, *backend: str) -> dict:
    """Interrupt the run after two movements, then run the same command again."""
    settings, _ = small_envelope
    argv = _argv(small_envelope, out, *backend)
    status, err = _interrupt(argv, out)
    key = run_key(load_config(KOOLSTRA_TOML), settings)
    kept = read_record(out, key, first_directions(settings))
    complete = (out / "manifest.json").exists()
    resumed = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True,
                             timeout=RUN_TIMEOUT_S)
    return {"status": status, "stderr": err, "kept": kept, "complete_after_interrupt": complete,
            "resumed": resumed, "record": read_record(out, key, first_directions(settings)),
            "out": out}


def _check_interrupted(run: dict, n: int) -> None:
    assert run["status"] == 130, run["stderr"][-2000:]
    assert run["stderr"].rstrip().endswith(
        "interrupted; finished movements are kept, run the same command again to resume")
    kept = run["kept"]
    # every line written is a whole movement of this run; the run was cut short
    assert kept.skipped == 0 and 2 <= len(kept.rows) < n, len(kept.rows)
    assert not run["complete_after_interrupt"]  # an interrupted folder has no manifest


def _check_resumed(run: dict, small_envelope) -> None:
    settings, reference = small_envelope
    assert run["resumed"].returncode == 0, run["resumed"].stderr[-2000:]
    kept, record = run["kept"], run["record"]
    # only the missing movements were computed: one line each, after the kept ones
    assert record.skipped == 0 and len(record.rows) == settings.directions
    assert record.rows[:len(kept.rows)] == kept.rows
    finished = sorted(record.rows, key=lambda r: r["direction_id"])
    # the endpoints are those of one uninterrupted run (computed in this process on 1 worker):
    # every field, the same numbers to the last bit (measured: identical)
    assert finished == reference
    out = run["out"]
    endpoints = pd.read_csv(out / "endpoints.csv")
    assert list(endpoints["direction_id"]) == list(range(settings.directions))
    assert (out / "manifest.json").exists() and (out / "envelope.stl").stat().st_size > 84


@pytest.fixture(scope="module")
def loky_run(small_envelope, tmp_path_factory):
    return _scenario(small_envelope, tmp_path_factory.mktemp("loky") / "run", "--workers", "2")


def test_ctrl_c_with_two_loky_workers_exits_130_keeping_the_finished_movements(
        loky_run, small_envelope):
    _check_interrupted(loky_run, small_envelope[0].directions)
    assert "Traceback" not in loky_run["stderr"]


def test_the_interrupted_loky_run_resumes_to_the_uninterrupted_endpoints(loky_run,
                                                                         small_envelope):
    _check_resumed(loky_run, small_envelope)


@pytest.fixture(scope="module")
def dask_run(small_envelope, dask_cluster, tmp_path_factory):
    return _scenario(small_envelope, tmp_path_factory.mktemp("dask") / "run", "--backend",
                     "dask", "--scheduler", dask_cluster)


def test_ctrl_c_on_a_dask_cluster_exits_130_keeping_the_finished_movements(dask_run,
                                                                           small_envelope):
    _check_interrupted(dask_run, small_envelope[0].directions)


def test_the_interrupted_dask_run_resumes_to_the_uninterrupted_endpoints(dask_run,
                                                                         small_envelope):
    _check_resumed(dask_run, small_envelope)


def test_ctrl_c_on_a_dask_cluster_prints_no_traceback(dask_run):
    assert "Traceback" not in dask_run["stderr"], dask_run["stderr"][-3000:]
