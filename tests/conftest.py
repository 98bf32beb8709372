"""Shared fixtures: the 2001 model's jaw (configs/koolstra2001.toml: fixed hyoid, dynjaw's
architecture; the jaw of the mechanics tests, whose numbers were measured on it) and the
default jaw (configs/default.toml: mobile hyoid, architecture from the data) built once per
session with their border movements, a small envelope run, a checked integration helper,
and the CI rule that the only checks of a path may not skip (tests/ci_rules.py)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

# One BLAS thread per test process (and for the runs it starts, which inherit the environment),
# set before numpy is first imported: the model's matrices are tiny, and OpenBLAS's second
# thread spinning against the other xdist worker or a run's own workers made SciPy's SLSQP in
# tests/test_statics_force.py take 31 s instead of 1.9 s (measured on 2 busy cores). A value
# the user sets is kept.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import pytest
# CI=true: the only checks of the browser and dask paths may not skip (a hook, found by name)
from ci_rules import pytest_runtest_makereport  # noqa: F401
from warm_cache import PARTS as WARM_PARTS

from envelope.config.loader import load_config, parse_config, read_toml
from envelope.model.jaw import JawModel

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_TOML = ROOT / "configs" / "default.toml"
KOOLSTRA_TOML = ROOT / "configs" / "koolstra2001.toml"
MOBILE_TOML = ROOT / "configs" / "mobile_hyoid.toml"
CEY_TOML = ROOT / "configs" / "cey.toml"

OPENERS = ("anterior_digastric", "geniohyoid", "anterior_mylohyoid", "posterior_mylohyoid",
           "inferior_lateral_pterygoid")
CLOSERS = ("anterior_temporalis", "middle_temporalis", "posterior_temporalis",
           "superficial_masseter", "deep_masseter", "medial_pterygoid")

# Penetration allowed at any contact or joint wall [m]: 0.5 mm is a quarter of the 2 mm
# cartilage/disc thickness and far above the ~0.2 mm static sinking the 2e6 N/m stiffness gives.
MAX_PENETRATION_M = 0.5e-3
CHUNK_S = 0.005  # sampling interval for the invariant checks (~50 steps of 0.1 ms)


@pytest.fixture(scope="session")
def jaw() -> JawModel:
    """The 2001 model's jaw (koolstra2001.toml)."""
    return JawModel(load_config(KOOLSTRA_TOML))


@pytest.fixture(scope="session")
def border_movements(jaw) -> dict:
    """The 2001 jaw's border movements (envelope.explore.border.run_border), run once."""
    from envelope.explore.border import run_border

    return run_border(jaw)


@pytest.fixture(scope="session")
def default_jaw() -> JawModel:
    """The default jaw (default.toml: mobile hyoid, architecture from the data)."""
    return JawModel(load_config(DEFAULT_TOML))


@pytest.fixture(scope="session")
def default_border(default_jaw) -> dict:
    """The default jaw's border movements, run once."""
    from envelope.explore.border import run_border

    return run_border(default_jaw)


@pytest.fixture(scope="session")
def jaw_no_gravity() -> JawModel:
    raw = read_toml(KOOLSTRA_TOML)
    raw["simulation"]["gravity_m_per_s2"] = 0.0
    return JawModel(parse_config(raw, str(KOOLSTRA_TOML)))


@pytest.fixture(scope="session")
def mirror_perm(jaw) -> np.ndarray:
    """Index permutation swapping every *_left muscle with its *_right partner (by name)."""
    names = jaw.muscle_names
    swap = {"left": "right", "right": "left"}
    perm = []
    for n in names:
        group, side = n.rsplit("_", 1)
        perm.append(names.index(f"{group}_{swap[side]}"))
    return np.array(perm)


def mirror_name(name: str) -> str:
    """The name of an element's mirror partner, its side token swapped
    (``condyle_left_lateral`` -> ``condyle_right_lateral``, ``masseter_left:long`` ->
    ``masseter_right:long``); a name without a side is its own partner."""
    swap = {"left": "right", "right": "left"}
    element, *how = name.split(":")
    return ":".join(["_".join(swap.get(t, t) for t in element.split("_")), *how])


def excitation(jaw: JawModel, groups, side=None, base=None, level=1.0) -> np.ndarray:
    u = np.zeros(jaw.n_muscles) if base is None else np.array(base, dtype=float)
    u[jaw.indices(*groups, side=side)] = level
    return u


class CheckedRun:
    """Advance a state in ~5 ms chunks and check the physical invariants at every sample."""

    def __init__(self):
        self.max_penetration = 0.0

    def __call__(self, jaw: JawModel, state, u, duration_s: float, time_step_s=None):
        samples = [jaw.snapshot(state)]
        n = int(round(duration_s / CHUNK_S))
        for _ in range(n):
            jaw.advance(state, u, CHUNK_S, time_step_s)
            s = jaw.snapshot(state)
            pen = -float(np.min(s.gap))
            self.max_penetration = max(self.max_penetration, pen)
            assert np.all(np.isfinite(s.incisor)), f"non-finite incisor at t={s.t}"
            assert pen < MAX_PENETRATION_M, f"penetration {pen * 1e3:.3f} mm at t={s.t:.3f} s"
            # activations are exact exponentials towards u in [0, 1]: rounding only
            assert np.all(s.activation >= -1e-12) and np.all(s.activation <= 1 + 1e-12)
            # compressive contacts, tension-only ligaments and muscles: sign is exact (max(0,.))
            assert np.all(s.contact_force >= 0.0)
            assert np.all(s.wall_force >= 0.0)
            assert np.all(s.ligament_force >= 0.0)
            assert np.all(s.muscle_force >= 0.0)
            samples.append(s)
        return samples


@pytest.fixture
def checked_run() -> CheckedRun:
    return CheckedRun()


#: the start methods of a run's pool this platform has (envelope.explore.run.START_METHOD)
START_METHODS = ["fork", "loky"] if sys.platform.startswith("linux") else ["loky"]


def _pool_started_by(method: str, monkeypatch):
    from envelope.explore import run

    run.stop_pool()  # workers of this test's own starting
    monkeypatch.setattr(run, "START_METHOD", method)
    yield method
    run.stop_pool()


@pytest.fixture(params=START_METHODS)
def start_method(request, monkeypatch):
    """A test of the pool with its workers forked from this process and as loky's fresh
    interpreters (the start of the other platforms), each a pool of its own."""
    yield from _pool_started_by(request.param, monkeypatch)


@pytest.fixture
def forked(monkeypatch):
    """A test of the pool with its workers forked from this process, a pool of its own."""
    if "fork" not in START_METHODS:
        pytest.skip("no fork on this platform")
    yield from _pool_started_by("fork", monkeypatch)


@pytest.fixture(scope="module")
def dask_cluster():
    """A two-worker dask cluster on the loopback interface: its scheduler address (its HTTP
    server on a free port: two test processes each start one)."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=":0") as cluster:
        yield cluster.scheduler_address


@pytest.fixture(scope="session")
def small_envelope(tmp_path_factory):
    """A small envelope of the 2001 jaw, computed once in this process (1 worker): its
    settings and its rows sorted by direction. 16 directions: an even number, so that every
    direction has its mirror image (envelope.explore.directions)."""
    from envelope.explore.run import run_directions
    from envelope.explore.settings import RunSettings

    settings = RunSettings(directions=16, goal_distance_mm=60.0, duration_s=0.2,
                           refine_tolerance_mm=0.0, midline_directions=0)
    rows = run_directions(load_config(KOOLSTRA_TOML), settings,
                        tmp_path_factory.mktemp("small_envelope"), workers=1)
    return settings, rows


# -- pytest-xdist (`make test`: -n 2 --dist loadgroup) ---------------------------------------

#: above this the warm-up says how long it compiled (a warm cache takes about 4 s)
WARM_CACHE_S = 20.0


def pytest_configure(config):
    """With test processes (xdist's ``-n``), before they start: fill numba's cache once, the
    movement loop and the functions called from Python compiled at once in two processes
    (tests/warm_cache.py; about two minutes on a fresh clone, a few seconds once cached).
    Without it every test process, and every run a test starts before the cache is filled,
    compiled the same model for itself (on a fresh clone, as CI has: several times over on
    both cores, and the control LP's entry points in both test processes at once)."""
    if os.environ.get("PYTEST_XDIST_WORKER") or not config.getoption("numprocesses", None):
        return
    started = time.monotonic()
    script = Path(__file__).with_name("warm_cache.py")
    procs = [subprocess.Popen([sys.executable, str(script), part], cwd=ROOT,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for part in WARM_PARTS]
    for proc, out in [(p, p.communicate()[0]) for p in procs]:
        if proc.returncode:  # the tests that need that part fail on their own; this says why
            sys.stderr.write(f"tests/warm_cache.py {proc.args[-1]} failed:\n{out[-3000:]}\n")
    took = time.monotonic() - started
    if took > WARM_CACHE_S:
        sys.stderr.write(f"compiled the model into numba's cache in {took:.0f} s (once: the "
                         "test processes load it)\n")


_SHARED_SCOPES = ("module", "class", "package")
#: the tests (or the first test of a group, whose setup runs its module's fixture) that took
#: 10 s or more in a serial run, with that time in seconds (measured on 2 busy cores, pytest
#: --durations): sent first, longest first, so that no long job is left for the end. A test
#: marked slow and not listed counts 20 s (slow ones that take less are listed with their
#: time); the rest are short. Only the order depends on it.
_SECONDS = {
    "test_ctrl_c_with_two_loky_workers_exits_130_keeping_the_finished_movements": 75,
    "test_ctrl_c_on_a_dask_cluster_exits_130_keeping_the_finished_movements": 65,
    "test_an_example_runs_and_writes_its_outputs[sweep]": 70,
    "test_a_population_writes_its_tables_meshes_figures_and_manifest": 100,  # + flat, dask
    "test_an_example_runs_and_writes_its_outputs[comparison]": 53,
    "test_an_interrupted_sweep_resumes_without_recomputing": 25,
    "test_border_writes_the_table_and_every_movement": 34,
    "test_run_uncertainty_gives_percentiles_of_every_measure_and_the_band": 29,
    "test_an_example_runs_and_writes_its_outputs[envelope_run]": 28,
    "test_a_run_of_other_settings_is_refused_before_anything_changes[argv0-words0]": 45,
    "test_workers_end_when_their_parent_is_killed": 22,
    "test_resuming_says_how_many_movements_are_reused_and_computed": 21,
    "test_a_cold_cache_prints_the_compile_notice_before_the_first_movement": 19,
    "test_a_mutated_config_passes_check_or_is_refused_naming_the_key": 19,
    "test_two_workers_equal_one": 18,
    "test_dask_backend_equals_local": 25,
    "test_run_of_the_mobile_hyoid": 4,
    "test_page_is_self_contained_with_every_figure_embedded": 40,  # + the browser tests
    "test_a_damaged_config_file_passes_check_or_is_refused_in_one_line": 15,
    "test_a_loaded_result_is_the_object_a_run_returns": 15,
    "test_the_border_table_is_border_csv": 12,
    "test_a_command_line_is_refused_in_one_line_or_reaches_the_computation": 12,
    "test_run_writes_a_watertight_envelope_matching_its_metrics": 11,
    "test_random_folder_operations_lose_nothing_and_refusals_change_nothing": 11,
    "test_an_envelope_carries_the_holding_and_force_measures": 8,
}


@pytest.hookimpl(trylast=True)  # after pytest's own reordering for parametrized fixtures
def pytest_collection_modifyitems(config, items):
    """In an xdist worker: keep together the tests that share a module- or class-scoped
    fixture (an xdist_group per set of such tests, so that a module's envelope run, dask
    cluster or interrupted run is computed once, on one worker), and send the long groups and
    tests first, longest first (``_SECONDS``: the short tests fill the end on both workers).
    Serial runs are left as collected."""
    if "PYTEST_XDIST_WORKER" not in os.environ:
        return
    parent: dict[int, int] = {}

    def find(i: int) -> int:
        while parent.setdefault(i, i) != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    owner: dict[tuple, int] = {}  # (module, fixture) -> the first test that uses it
    for i, item in enumerate(items):
        find(i)
        info = getattr(item, "_fixtureinfo", None)
        for name, defs in (info.name2fixturedefs.items() if info else ()):
            if defs and defs[-1].scope in _SHARED_SCOPES:
                key = (item.module.__name__ if hasattr(item, "module") else "", name)
                j = owner.setdefault(key, i)
                parent[find(i)] = find(j)
    members: dict[int, list[int]] = {}
    for i in range(len(items)):
        members.setdefault(find(i), []).append(i)
    for idx in members.values():
        if len(idx) > 1:  # named by its first test: the same name in every worker
            for i in idx:
                items[i].add_marker(pytest.mark.xdist_group(items[idx[0]].nodeid))

    def seconds(i: int) -> float:
        listed = _SECONDS.get(items[i].name)
        return listed if listed is not None else 20.0 if items[i].get_closest_marker("slow") else 0.0

    units = sorted(members.values(), key=lambda idx: (-sum(map(seconds, idx)), idx[0]))
    items[:] = [items[i] for idx in units for i in idx]
