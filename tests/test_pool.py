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

import numpy as np
import pytest

from envelope.explore import run

from conftest import ROOT


def _blocked_in_worker() -> tuple[int, bool]:
    return os.getpid(), signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, set())


def _slow(s: float) -> float:
    time.sleep(s)
    return s


@pytest.mark.skipif(not hasattr(signal, "pthread_sigmask"), reason="no signal masks")
def test_the_workers_start_with_sigint_blocked_and_the_driver_keeps_it(start_method):
    found = list(run.results(run.submit(_blocked_in_worker, [()] * 4, 2)))
    assert all(blocked for _, blocked in found)
    assert {pid for pid, _ in found} - {os.getpid()}
    assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, set())


def _state(modules: tuple[str, ...], key: str) -> tuple[list[bool], bool]:
    return [m in sys.modules for m in modules], key in run._JAWS  # noqa: SLF001


def test_forked_workers_start_with_the_modules_and_the_model_of_this_process(forked):
    """Forked workers are copies of this process once it has imported start_workers' modules
    and has the model load_model was given: every worker has both before its first job."""
    from envelope.config.loader import load_config
    from envelope.model.jaw import JawModel

    from conftest import KOOLSTRA_TOML

    jaw = JawModel(load_config(KOOLSTRA_TOML))
    modules = ("json.tool", "envelope.outputs.style")
    assert run.start_workers(2, modules) == []  # imported here, nothing started yet
    assert not run._POOLS and "json.tool" in sys.modules  # noqa: SLF001
    list(run.results(run.load_model(jaw, 2)))
    found = list(run.results(run.submit(_state, [(modules, jaw.config.hash)] * 6, 2)))
    assert found == [([True, True], True)] * 6


def _threads() -> str | None:
    return os.environ.get("NUMBA_NUM_THREADS")


def test_each_worker_gets_its_share_of_the_cores_for_its_thread_pools(start_method,
                                                                      monkeypatch):
    monkeypatch.delenv("NUMBA_NUM_THREADS", raising=False)
    found = list(run.results(run.submit(_threads, [()] * 4, 2)))
    assert found == [str(max(run._cores() // 2, 1))] * 4  # noqa: SLF001


def test_forked_workers_let_a_folder_lock_go_with_the_process_that_took_it(tmp_path, forked):
    """Workers forked while this process holds a folder's lock close their copies of its file:
    the lock goes when this process lets it go (a copy would hold it as long as the pool)."""
    from envelope.explore import lock

    with lock.writing(tmp_path / "run"):
        pids = set(run.results(run.submit(os.getpid, [()] * 4, 2)))
    assert pids and os.getpid() not in pids  # the workers are alive, forked under the lock
    with lock.writing(tmp_path / "run"):  # refused (FolderBusy) while a copy held it
        pass


def test_a_pool_whose_worker_died_while_idle_is_started_again(forked):
    pids = set(run.results(run.submit(os.getpid, [()] * 4, 2)))
    os.kill(pids.pop(), signal.SIGKILL)
    broken = run._POOLS[0][1]  # noqa: SLF001
    for _ in range(500):  # up to 5 s, until its manager thread has seen the worker end
        if broken._broken:  # noqa: SLF001
            break
        time.sleep(0.01)
    assert broken._broken  # noqa: SLF001
    again = set(run.results(run.submit(os.getpid, [()] * 4, 2)))
    assert again and os.getpid() not in again and run._POOLS[0][1] is not broken  # noqa: SLF001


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


#: what a worker that only moves and draws must not import (a second each: the meshes'
#: trimesh and scipy.spatial, the tables' pandas, the studies)
HEAVY = ("pandas", "trimesh", "scipy.spatial", "scipy.optimize", "envelope.analysis.hull",
         "envelope.studies", "envelope.api")


def test_a_drawing_worker_imports_no_mesh_or_table_code():
    """What a run's workers import before their first job: the movements' code and the figure
    modules (studies.envelope.DRAWING)."""
    from envelope.studies.envelope import DRAWING

    code = ("import importlib, sys; [importlib.import_module(m) for m in sys.argv[1:]]; "
            f"print([m for m in {HEAVY!r} if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code, "envelope.explore.run", *DRAWING],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_a_worker_draws_the_posselt_figure_from_its_parts_without_mesh_or_table_code(tmp_path):
    """The Posselt and gothic-arch figures of a run are drawn on a worker from parts made in
    the run's process (outlines, section, band, landmarks), Posselt's PNG and SVG as two jobs
    (as a run draws them on its two workers): unpickled and drawn in a fresh process, they
    import none of :data:`HEAVY` and give the bytes plot_posselt and plot_gothic_arch give."""
    import pickle

    import pandas as pd

    from envelope.analysis.hull import HullMethod, envelope_mesh
    from envelope.outputs import projection_figures as pf
    from envelope.outputs.style import by_format

    rng = np.random.default_rng(3)
    pts = rng.normal(size=(300, 3)) * [6.0, 4.0, 12.0] - [0.0, 0.0, 15.0]
    mesh = envelope_mesh(pts, HullMethod.ALPHA)
    band = {5: envelope_mesh(pts * 0.9, HullMethod.ALPHA), 95: mesh}
    marks = pd.DataFrame({"landmark": ["intercuspal_position", "maximum_opening", "edge_to_edge"],
                          "incisor_x_mm": [0.0, 5.0, np.nan], "incisor_y_mm": [0.0, 0.0, 0.0],
                          "incisor_z_mm": [0.0, -40.0, -2.0]})
    parts = [*by_format(pf.draw_posselt, pf.posselt_parts(
                 pts, mesh, tmp_path / "worker" / "posselt", "parts", None, pts[:3], marks,
                 band)),
             (pf.draw_gothic_arch, pf.gothic_arch_parts(pts[pts[:, 2] > -15], marks,
                                                        tmp_path / "worker" / "gothic", "arch"))]
    (tmp_path / "parts.pkl").write_bytes(pickle.dumps(parts))
    code = ("import pickle, sys; from envelope.outputs.style import draw; "
            "[draw(*job) for job in pickle.loads(open(sys.argv[1], 'rb').read())]; "
            f"print([m for m in {HEAVY!r} if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "parts.pkl")], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
    here = (pf.plot_posselt(pts, mesh, tmp_path / "here" / "posselt", "parts", None, pts[:3],
                            marks, band)
            + pf.plot_gothic_arch(pts[pts[:, 2] > -15], marks, tmp_path / "here" / "gothic",
                                  "arch"))
    for path in here:
        assert path.read_bytes() == (tmp_path / "worker" / path.name).read_bytes(), path.name


def test_the_public_api_is_there_on_first_use():
    import envelope as ev

    for name in ev.__all__:
        assert getattr(ev, name) is not None
    with pytest.raises(AttributeError):
        ev.no_such_name  # noqa: B018
