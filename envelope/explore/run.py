"""The envelope run: unreachable goals in many directions, fanned out over worker processes,
every finished movement appended to disk at once (:mod:`envelope.explore.record`), resumable.

A run is keyed by the sha256 of its config and settings (:func:`envelope.explore.settings.
run_key`). A restarted run with the same key skips the directions already finished (failed
ones are tried again); a different key is refused. Only this module knows about processes.
"""

from __future__ import annotations

import functools
import gc
import importlib
import itertools
import logging
import multiprocessing
import os
import pickle
import signal
import sys
import threading
import time
from concurrent.futures import (FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor,
                                as_completed, wait)
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator
from urllib.parse import urlsplit

import numpy as np

from ..analysis.determinants import movement_limits
from ..analysis.statics import movement_holding
from ..config.loader import duration_problem, parse_config
from ..config.parameters import JawConfig, config_hash
from ..control.movement import Status, Trajectory, prepare, simulate
from ..files import open_record as open_record_file
from ..model.jaw import JawModel
from ..model.rigid import orientation_angles, quat_to_matrix
from . import lock, ownership
from .directions import first_directions
from .record import MOVEMENTS_FILE, append_movement, is_valid, open_record, run_owner
from .settings import RunError, RunSettings

BACKENDS = ("loky", "dask")
PATH_SAMPLE_S = 0.01  # the path a record line keeps, one sample every 10 ms (--hull path)
#: how often a worker process looks whether its parent is still alive [s]
PARENT_POLL_S = 0.5
log = logging.getLogger(__name__)


def scheduler_problem(address: str) -> str | None:
    """What is wrong with a dask scheduler address (expected tcp://host:port), or None."""
    try:
        parts = urlsplit(address)
        port = parts.port
    except ValueError as exc:
        return f"not an address ({exc})"
    if parts.scheme not in ("tcp", "tls") or not parts.hostname or port is None or not (
            0 < port and parts.path in ("", "/")):
        return "expected tcp://HOST:PORT (e.g. tcp://10.0.0.5:8786)"
    return None


_JAWS: dict[str, JawModel] = {}


def _worker_started(env: dict[str, str]) -> None:
    """A worker process's first instruction (the pool's initializer): the thread-pool variables
    ``env`` set, and a daemon thread that ends the worker as soon as its parent has died (the
    parent's kill -9 leaves workers to be re-parented; they would finish their queue for
    nobody), polling the parent's PID every :data:`PARENT_POLL_S`."""
    os.environ.update(env)
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="envelope-parent-watch", daemon=True).start()


class Shipped:
    """A config's raw dict as its jobs carry it to the worker processes: hashed and pickled
    once by the sender (a job then carries bytes; hashing and unpickling the dict in every job
    cost about 1.3 ms of a 27 ms movement), unpickled only by a worker that has not yet built
    that config's model."""

    __slots__ = ("key", "blob")

    def __init__(self, raw: dict):
        self.key, self.blob = config_hash(raw), pickle.dumps(raw, pickle.HIGHEST_PROTOCOL)

    def __getstate__(self):
        return self.key, self.blob

    def __setstate__(self, state) -> None:
        self.key, self.blob = state


def worker_model(raw: dict | Shipped, path: str) -> JawModel:
    """The worker process's model for the config ``raw`` (read from ``path``; built once per
    process and config, or forked with the pool from the run's process: :func:`load_model`)."""
    key = raw.key if isinstance(raw, Shipped) else config_hash(raw)
    if key not in _JAWS:
        _JAWS[key] = JawModel(parse_config(
            pickle.loads(raw.blob) if isinstance(raw, Shipped) else raw, path))
    return _JAWS[key]


def run_direction(raw: dict | Shipped, path: str, settings: RunSettings, direction_id: int,
                  direction: tuple[float, float, float]) -> dict:
    """One envelope movement (top level, picklable) of the config ``raw`` (read from ``path``):
    the ``endpoints.csv`` row with what limited it (:mod:`envelope.analysis.determinants`). A
    failure in the movement is a row with its status and message, never an exception."""
    u = np.asarray(direction, dtype=float)
    row = {"direction_id": direction_id, "direction_x": u[0], "direction_y": u[1],
           "direction_z": u[2]}
    try:
        jaw = worker_model(raw, path)
        m = simulate(jaw, u * settings.goal_distance_mm / 1000.0, settings.duration_s,
                     time_step_s=jaw.config.simulation.envelope_time_step_s)
        row.update(endpoint_row(m, jaw.config.simulation.still_window_s))
        row.update(movement_limits(m, jaw.kernel))
        row.update(movement_holding(m, jaw.kernel))
        step = max(1, int(round(PATH_SAMPLE_S / jaw.config.controller.control_interval_s)))
        path = np.vstack([m.displacement[::step], m.displacement[-1:]]) * 1000.0
        row["path_mm"] = np.round(path, 3).tolist()
    except Exception as exc:  # a failing movement is data, not the end of the run
        row.update(status=Status.DIVERGED.value, message=f"{type(exc).__name__}: {exc}")
    return row


def backend_problem(backend: str, scheduler: str | None) -> str | None:
    """What is wrong with a backend and its scheduler address (flags named), or None."""
    if backend not in BACKENDS:
        return f"--backend: expected one of {', '.join(BACKENDS)}, got {backend!r}"
    if backend == "dask" and not scheduler:
        return "--backend dask needs --scheduler ADDRESS (e.g. tcp://10.0.0.5:8786)"
    if backend == "dask" and (problem := scheduler_problem(scheduler)):
        return f"--scheduler {scheduler}: {problem}"
    return None


def _quiet_dask() -> None:
    """Silence distributed's and tornado's loggers: a client closed while its gather is in
    flight (Ctrl-C) makes them log the cancelled communication as a traceback (distributed's
    logging config gives tornado.application a level of its own)."""
    for name in ("distributed", "tornado", "tornado.application", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


#: the thread-pool variables a worker gets (as joblib sets them): each worker's share of the
#: cores, so that numba's and the BLAS's threads do not oversubscribe them (a forked worker
#: keeps the thread pools this process had started, the BLAS's among them: the movements' and
#: the figures' code runs on one thread; the variables reach what starts later)
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                    "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMBA_NUM_THREADS",
                    "NUMEXPR_NUM_THREADS")
#: an idle worker process ends after this long [s] (the next job starts a new one)
IDLE_WORKER_S = 300


#: how the pool's worker processes start. "fork" (Linux): each is a copy of this process made
#: when the pool starts, with every module this process has imported and the model it has
#: compiled or loaded (:func:`load_model`), in a few milliseconds; they last as long as this
#: process (or until :func:`stop_pool`), their memory mostly shared with it. "loky" elsewhere
#: (Windows has no fork; on macOS a forked copy of a process that has loaded the system's
#: frameworks may crash): fresh interpreters, which import the code and load the compiled
#: model again, 3-4 s of CPU each; an idle one ends after :data:`IDLE_WORKER_S`.
START_METHOD = "fork" if sys.platform.startswith("linux") else "loky"


@contextmanager
def _sigint_blocked() -> Iterator[None]:
    """SIGINT blocked in this thread while it runs: a worker process (or thread) started
    meanwhile inherits the mask, so Ctrl-C never interrupts a worker (halfway through its
    imports or a result it sends: a traceback on the terminal); this process takes the
    signal once unblocked, and stops the workers (:func:`results`)."""
    if not hasattr(signal, "pthread_sigmask"):  # Windows: no signal masks
        yield
        return
    if START_METHOD == "loky":
        # multiprocessing's resource tracker, which loky starts with the first worker,
        # unblocks SIGINT after starting: started first, it is left running
        from multiprocessing import resource_tracker

        resource_tracker.ensure_running()
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _pool(workers: int):
    """The executor of ``workers`` processes (:data:`START_METHOD`), started on first use and
    kept for the next jobs (their imports and compiled model stay loaded; loky's reusable
    executor keeps its own, and is asked at every call)."""
    if START_METHOD == "fork" and _POOLS and _POOLS[0][0] == workers:
        return _POOLS[0][1]
    threads = str(max(_cores() // workers, 1))
    env = {var: os.environ.get(var, threads) for var in THREAD_VARIABLES}
    if START_METHOD == "loky":
        from joblib.externals.loky import get_reusable_executor

        _POOLS[:] = [(workers, get_reusable_executor(
            max_workers=workers, timeout=IDLE_WORKER_S, env=env, initializer=_worker_started,
            initargs=(env,)))]
    else:
        stop_pool()
        _POOLS.append((workers, ProcessPoolExecutor(
            workers, mp_context=multiprocessing.get_context("fork"),
            initializer=_worker_started, initargs=(env,))))
    return _POOLS[0][1]


@functools.cache
def _cores() -> int:
    """loky's count of the cores this process may use, read once: it reads the cgroup files
    at every call (0.1-0.7 ms, and :func:`submit` runs at every movement)."""
    from joblib.externals.loky import cpu_count

    return cpu_count()


_POOLS: list[tuple[int, Executor]] = []  # (workers, the executor :func:`_pool` last returned)


def has_pool(backend: str, workers: int) -> bool:
    """Whether a job on ``backend`` with ``workers`` runs on a loky pool of this process's
    own, which can draw its figures too (with one worker or on dask they are drawn here)."""
    return backend == "loky" and workers > 1


def submit(fn: Callable, jobs: list[tuple], workers: int) -> list[Future]:
    """``fn(*job)`` for every job on the pool of ``workers`` loky processes (started here if
    it is not yet), in order; collect them with :func:`results`."""
    if not jobs:
        return []
    with _sigint_blocked():
        try:
            futures = [_pool(workers).submit(fn, *job) for job in jobs]
        except BrokenProcessPool:  # a worker died while the pool was idle: start another
            stop_pool()
            futures = [_pool(workers).submit(fn, *job) for job in jobs]
    _SUBMITTED[:] = [f for f in _SUBMITTED if not f.done()] + futures
    return futures


_SUBMITTED: list[Future] = []  # what :func:`stop_pool` cancels


def results(futures: list[Future]) -> Iterator:
    """The results of :func:`submit`'s futures as each finishes (in no set order). When
    anything stops the collecting (Ctrl-C, a failed job, the consumer closing the generator),
    the pool is stopped with it (:func:`stop_pool`): no job runs on for nobody."""
    with stopped_on_error(True):
        for future in as_completed(futures):
            yield future.result()


def stop_pool() -> None:
    """Cancel every job not yet started and end the worker processes once those running have
    finished (a movement or a figure: no worker writes after this returns; the next
    :func:`submit` starts new ones)."""
    for future in _SUBMITTED:
        future.cancel()
    _SUBMITTED.clear()
    while _POOLS:
        _POOLS.pop()[1].shutdown(wait=True)


@contextmanager
def stopped_on_error(pooled: bool) -> Iterator[None]:
    """With ``pooled``, :func:`stop_pool` when what runs inside raises or is interrupted (in
    a generator also when its consumer closes it early): no job it submitted runs on for
    nobody."""
    try:
        yield
    except BaseException:
        if pooled:
            stop_pool()
        raise


def start_workers(workers: int, modules: tuple[str, ...] = ()) -> list[Future]:
    """Have the pool of ``workers`` processes import the model's and the controller's code
    (this module) and ``modules`` while this process goes on with its own preparation. Forked
    workers (:data:`START_METHOD`) are copies of this process, which imports ``modules``
    here and starts the pool once it has the compiled model (:func:`load_model`); loky's
    start now and take ``workers`` jobs that import them (most often one each: a worker
    without one imports what it needs at its first job)."""
    if START_METHOD == "fork":
        _imported(modules)
        return []
    return submit(_imported, [(modules,)] * workers, workers)


def load_model(jaw: JawModel, workers: int) -> list[Future]:
    """The pool's ``workers`` get the model ``jaw`` and its compiled movement loop: called
    once this process has compiled the loop or loaded it from numba's cache. Forked workers
    start now, as copies of this process that hold ``jaw``; loky's take ``workers`` jobs that
    build the model from its config and load the compiled loop from the cache (on a cold
    cache every process would compile it at once). Each worker then leaves what it holds out
    of the garbage collector's passes (:func:`gc.freeze`: the model stays for its life)."""
    cfg = jaw.config
    if START_METHOD == "fork":  # this process keeps only the model its pool last started with
        _JAWS.clear()
        _JAWS[cfg.hash] = jaw
    return submit(_jaw_loaded, [(Shipped(cfg.raw), cfg.path)] * workers, workers)


def _imported(modules: tuple[str, ...]) -> None:
    for name in modules:
        importlib.import_module(name)


def _jaw_loaded(raw: Shipped, path: str) -> None:
    prepare(worker_model(raw, path))
    # what the worker holds from now to its end (modules, the compiled model) is left out of
    # the garbage collector's passes: its exit frees it in 0.1 s instead of 0.5 s (the run's
    # end waits for its workers' exit)
    gc.freeze()


def parallel_map(fn: Callable, jobs: list[tuple], workers: int, backend: str,
                 scheduler: str | None) -> Iterator:
    """``fn(*job)`` for every job, yielded as each finishes (in no set order): in this process
    with one loky worker, on ``workers`` loky processes (:func:`submit`), or on the dask
    cluster at ``scheduler`` (one flat list of tasks; ``fn`` top level and picklable)."""
    if backend == "dask":
        from joblib import Parallel, delayed, parallel_config
        try:
            from dask.distributed import Client
        except ImportError:
            raise RunError("--backend dask needs the cluster extra: pip install "
                           "'envelope[cluster]'") from None
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise RunError(f"--scheduler {scheduler}: cannot reach the dask scheduler "
                           f"({exc})") from None
        try:
            with parallel_config(backend="dask"):
                yield from Parallel(n_jobs=-1, return_as="generator_unordered")(
                    delayed(fn)(*job) for job in jobs)
        except (KeyboardInterrupt, GeneratorExit):
            _quiet_dask()  # the run is cut short: its interruption line is the message
            raise
        finally:
            client.close()
    elif workers == 1:  # in this process: no pool start-up, and debuggable
        for job in jobs:
            yield fn(*job)
    else:
        yield from _stream(fn, jobs, workers)


def _stream(fn: Callable, jobs: list[tuple], workers: int) -> Iterator:
    """``fn(*job)`` on the pool, a few jobs ahead of the workers (twice as many as there are
    workers in flight, as joblib dispatches): a job submitted meanwhile by another caller
    (a figure) waits behind these few only. Stopped as :func:`results` is."""
    todo = iter(jobs)
    running: set[Future] = set()
    with stopped_on_error(True):
        while True:
            running.update(submit(fn, list(itertools.islice(todo, 2 * workers - len(running))),
                                  workers))
            if not running:
                return
            done, running = wait(running, return_when=FIRST_COMPLETED)
            for future in done:
                yield future.result()


def _parallel_rows(raw, path, settings, todo, workers, backend, scheduler) -> Iterator[dict]:
    shipped = Shipped(raw)
    jobs = [(shipped, path, settings, int(i), tuple(map(float, d))) for i, d in todo]
    return parallel_map(run_direction, jobs, workers, backend, scheduler)


def run_directions(config: JawConfig, settings: RunSettings, out: Path, workers: int = 2,
                 backend: str = "loky", scheduler: str | None = None,
                 progress: Callable[[int, int, int], None] | None = None,
                 dirs: np.ndarray | None = None, announce: bool = True) -> list[dict]:
    """Run (or resume) every direction of an envelope into ``out``: ``dirs`` (unit vectors,
    id = row), by default the settings' first sphere (:func:`directions`); returns all rows
    sorted by direction. ``progress(done, total, failed)`` is called after each result. A
    folder that is not this run's is refused before anything in it changes; resuming logs
    how many movements were recorded and how many are computed (unless not ``announce``)."""
    settings.validate()
    problem = duration_problem(config, settings.duration_s)
    if problem:
        raise RunError(f"--duration {settings.duration_s:g}: {problem}")
    if problem := backend_problem(backend, scheduler):
        raise RunError(problem)
    if backend == "loky" and (not isinstance(workers, int) or workers < 1):
        raise RunError(f"--workers: expected an integer >= 1, got {workers!r}")
    ownership.check(out, run_owner(config, settings))
    with lock.writing(out):
        dirs = first_directions(settings) if dirs is None else np.asarray(dirs, float)
        key, done = open_record(out, config, settings, dirs)
        todo = [(i, d) for i, d in enumerate(dirs) if i not in done]
        if done and announce:
            log.info("%s: resuming: %d movements of this run recorded, %d to compute", out,
                     len(done), len(todo))
        failed = 0
        total = len(dirs)
        if progress:
            progress(len(done), total, failed)
        with open_record_file(out / MOVEMENTS_FILE) as f:
            for row in _parallel_rows(config.raw, config.path, settings, todo, workers, backend,
                                      scheduler):
                append_movement(f, key, row)
                done[row["direction_id"]] = row
                failed += not is_valid(row)
                if progress:
                    progress(len(done), total, failed)
        return [done[i] for i in sorted(done)]


def endpoint_row(m: Trajectory, window_s: float) -> dict:
    """Where the movement ended: the row of ``endpoints.csv`` without the direction columns
    (the end pose in full: with the hyoid's orientation, from which ``envelope force`` takes
    the posture); ``window_s`` is the still window over which the end spread is measured."""
    row = {f"goal_{c}_mm": float(m.goal[i] * 1000.0) for i, c in enumerate("xyz")}
    for prefix, v in (("incisor", m.incisor[-1] - m.rest_incisor),
                      ("condyle_left", m.condyles[-1, 0] - m.rest_condyles[0]),
                      ("condyle_right", m.condyles[-1, 1] - m.rest_condyles[1]),
                      ("hyoid", m.hyoid[-1] - m.rest_hyoid)):
        row.update({f"{prefix}_{c}_mm": float(v[i] * 1000.0) for i, c in enumerate("xyz")})
    deg = np.degrees(m.angles[-1])
    row.update(azimuth_deg=float(deg[0]), elevation_deg=float(deg[1]), roll_deg=float(deg[2]))
    hyoid = np.degrees(orientation_angles(quat_to_matrix(m.end_state.hyoid[3:7])))
    row.update(hyoid_azimuth_deg=float(hyoid[0]), hyoid_elevation_deg=float(hyoid[1]),
               hyoid_roll_deg=float(hyoid[2]))
    row.update(status=m.status.value, message=m.message,
               distance_to_goal_mm=m.distance_to_goal * 1000.0,
               time_to_stop_s=m.time_within(1e-3),
               end_spread_mm=m.end_spread(window_s) * 1000.0,
               tooth_gap_mm=float(m.tooth_gap[-1] * 1000.0),
               path_overshoot_mm=m.path_overshoot * 1000.0,
               total_muscle_force_n=float(m.muscle_force[-1].sum()),
               total_passive_force_n=float(m.muscle_passive[-1].sum()),
               muscles_at_upper_bound=";".join(
                   n for n, u in zip(m.muscle_names, m.upper_bound[-1]) if u))
    return row
