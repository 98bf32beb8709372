"""The worker pool of a run (envelope.explore.run): its workers never see Ctrl-C (SIGINT is
blocked from their first instruction, so none is interrupted halfway through its imports and
prints a traceback; the driver stops them), a stopped pool leaves no worker and runs no job
on, and a worker or ``import envelope`` imports only what it needs."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from envelope.explore import run

from conftest import ROOT


def _blocked_in_worker() -> tuple[int, bool]:
    return os.getpid(), signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, set())


def _slow(s: float) -> float:
    time.sleep(s)
    return s


@pytest.mark.skipif(not hasattr(signal, "pthread_sigmask"), reason="no signal masks")
def test_the_workers_start_with_sigint_blocked_and_the_driver_keeps_it():
    run.stop_pool()  # workers of this test's own starting
    try:
        found = list(run.results(run.submit(_blocked_in_worker, [()] * 4, 2)))
        assert all(blocked for _, blocked in found)
        assert {pid for pid, _ in found} - {os.getpid()}
        assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, set())
    finally:
        run.stop_pool()


def test_a_stopped_pool_cancels_what_has_not_started_and_leaves_no_worker():
    pids = {p for p, _ in run.results(run.submit(_blocked_in_worker, [()] * 4, 2))}
    futures = run.submit(_slow, [(0.3,)] * 12, 2)
    run.stop_pool()
    assert sum(f.cancelled() for f in futures) >= 6
    assert all(f.done() for f in futures)
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            for _ in range(100):  # reaped by the pool's manager thread
                os.kill(pid, 0)
                time.sleep(0.05)


def test_a_consumer_that_stops_early_stops_the_pool():
    rows = run.parallel_map(_slow, [(0.05,)] * 20, 2, "loky", None)
    assert next(rows) == 0.05
    rows.close()
    assert not run._POOLS  # noqa: SLF001 (the pool it used is gone)


@pytest.mark.parametrize("module, absent", [
    ("envelope", ("envelope.api", "matplotlib", "pandas", "trimesh", "scipy")),
    ("envelope.explore.run", ("envelope.api", "envelope.studies", "matplotlib", "trimesh",
                              "scipy.optimize")),
    # half a second each: only the commands that draw samples, or draw figures in this process
    ("envelope.cli", ("scipy.stats", "matplotlib")),
])
def test_imports_stay_light(module, absent):
    code = f"import sys, {module}; print([m for m in {absent!r} if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == "[]"


def test_the_public_api_is_there_on_first_use():
    import envelope as ev

    for name in ev.__all__:
        assert getattr(ev, name) is not None
    with pytest.raises(AttributeError):
        ev.no_such_name  # noqa: B018
