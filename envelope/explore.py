"""The envelope run: unreachable goals in many directions, fanned out over worker processes,
every finished movement appended to disk at once, resumable.

A run is keyed by the sha256 of its config and settings. Its folder holds ``movements.jsonl``
(append-only, one flushed JSON line per finished direction) and ``manifest.json`` with the key;
a restarted run with the same key skips the directions already finished (failed ones are tried
again), a different key is refused. Only this module knows about processes.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from .config import JawConfig, config_hash, parse_config
from .determinants import movement_limits
from .export import endpoint_row
from .model.jaw import JawModel
from .simulate import Status, simulate

MOVEMENTS_FILE = "movements.jsonl"
BACKENDS = ("loky", "dask")


class RunError(RuntimeError):
    """A run that cannot start or continue (bad settings, mismatching results folder)."""


@dataclass(frozen=True)
class RunSettings:
    """Settings of an envelope run (besides the config)."""

    directions: int = 400
    goal_distance_mm: float = 60.0
    duration_s: float = 0.5

    def validate(self) -> None:
        if not isinstance(self.directions, int) or self.directions < 4:
            raise RunError(f"--directions: expected an integer >= 4, got {self.directions!r}")
        if not (math.isfinite(self.goal_distance_mm) and self.goal_distance_mm > 0):
            raise RunError(f"goal distance: expected a number > 0 mm, got "
                           f"{self.goal_distance_mm!r}")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise RunError(f"--duration: expected a number > 0 s, got {self.duration_s!r}")


def run_key(config: JawConfig, settings: RunSettings) -> str:
    """sha256 of the config and the settings together."""
    return config_hash({"config": config.raw, "settings": asdict(settings)})


def directions(n: int) -> np.ndarray:
    """``n`` unit directions, evenly spread (Fibonacci lattice about the y axis) and exactly
    mirror-symmetric about the midsagittal plane: direction ``n - 1 - i`` is direction ``i``
    with y negated."""
    golden = math.pi * (3.0 - math.sqrt(5.0))
    out = np.empty((n, 3))
    for i in range((n + 1) // 2):
        y = 1.0 - (2.0 * i + 1.0) / n
        r = math.sqrt(max(0.0, 1.0 - y * y))
        phi = golden * i
        out[i] = (r * math.cos(phi), y, r * math.sin(phi))
        out[n - 1 - i] = (out[i, 0], -out[i, 1], out[i, 2])
    if n % 2:
        out[n // 2, 1] = 0.0
    return out


_JAWS: dict[str, JawModel] = {}


def _jaw(raw: dict, path: str) -> JawModel:
    """The worker process's model for this config (built once per process)."""
    key = config_hash(raw)
    if key not in _JAWS:
        _JAWS[key] = JawModel(parse_config(raw, path))
    return _JAWS[key]


def run_direction(raw: dict, path: str, settings: RunSettings, direction_id: int,
                  direction: tuple[float, float, float]) -> dict:
    """One envelope movement (top level, picklable): the ``endpoints.csv`` row with what limited
    it (:mod:`envelope.determinants`). A failure in
    the movement is a row with its status and message, never an exception."""
    u = np.asarray(direction, dtype=float)
    row = {"direction_id": direction_id, "direction_x": u[0], "direction_y": u[1],
           "direction_z": u[2]}
    try:
        jaw = _jaw(raw, path)
        m = simulate(jaw, u * settings.goal_distance_mm / 1000.0, settings.duration_s)
        row.update(endpoint_row(m, jaw.config.simulation.still_window_s))
        row.update(movement_limits(m, jaw.kernel))
    except Exception as exc:  # a failing movement is data, not the end of the run
        row.update(status=Status.DIVERGED.value, message=f"{type(exc).__name__}: {exc}")
    return row


def read_movements(folder: Path) -> list[dict]:
    """Rows already finished in ``folder`` (a torn last line from a crash is ignored)."""
    path = folder / MOVEMENTS_FILE
    if not path.exists():
        return []
    rows = []
    for line in path.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return rows


def _parallel_rows(raw, path, settings, todo, workers, backend, scheduler) -> Iterator[dict]:
    from joblib import Parallel, delayed, parallel_config

    jobs = [(raw, path, settings, int(i), tuple(map(float, d))) for i, d in todo]
    tasks = (delayed(run_direction)(*job) for job in jobs)
    if backend == "dask":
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
                yield from Parallel(n_jobs=-1, return_as="generator_unordered")(tasks)
        finally:
            client.close()
    elif workers == 1:  # in this process: no pool start-up, and debuggable
        for job in jobs:
            yield run_direction(*job)
    else:
        yield from Parallel(n_jobs=workers, return_as="generator_unordered",
                            batch_size=1)(tasks)


def is_valid(row: dict) -> bool:
    """Whether a movement's stop point belongs in the hull (failed movements do not)."""
    return row["status"] in (Status.REACHED.value, Status.STOPPED.value,
                             Status.NOT_SETTLED.value)


def run_envelope(config: JawConfig, settings: RunSettings, out: Path, workers: int = 2,
                 backend: str = "loky", scheduler: str | None = None,
                 progress: Callable[[int, int, int], None] | None = None) -> list[dict]:
    """Run (or resume) every direction of an envelope into ``out``; returns all rows sorted by
    direction. ``progress(done, total, failed)`` is called after each result."""
    settings.validate()
    if backend not in BACKENDS:
        raise RunError(f"--backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    if backend == "dask" and not scheduler:
        raise RunError("--backend dask needs --scheduler ADDRESS (e.g. tcp://10.0.0.5:8786)")
    if backend == "loky" and (not isinstance(workers, int) or workers < 1):
        raise RunError(f"--workers: expected an integer >= 1, got {workers!r}")
    out.mkdir(parents=True, exist_ok=True)
    key = run_key(config, settings)
    stamp = out / "run_key.json"
    if stamp.exists():
        old = json.loads(stamp.read_text())
        if old.get("key") != key:
            raise RunError(
                f"{out} holds results of another config or settings (run key "
                f"{old.get('key', '?')[:12]}, config {old.get('config')}, settings "
                f"{old.get('settings')}); this run is {key[:12]}. Use another --out; nothing "
                "was overwritten.")
    else:
        stamp.write_text(json.dumps({"key": key, "config": config.path,
                                     "settings": asdict(settings)}, indent=2) + "\n")
    dirs = directions(settings.directions)
    # failed movements are tried again: a failure from a since-fixed bug must not stick, and a
    # deterministic one simply fails again (the later line of an id wins when read back)
    done = {r["direction_id"]: r for r in read_movements(out) if is_valid(r)}
    todo = [(i, d) for i, d in enumerate(dirs) if i not in done]
    failed = 0
    total = len(dirs)
    if progress:
        progress(len(done), total, failed)
    with (out / MOVEMENTS_FILE).open("a") as f:
        for row in _parallel_rows(config.raw, config.path, settings, todo, workers, backend,
                                  scheduler):
            f.write(json.dumps(row) + "\n")
            f.flush()
            done[row["direction_id"]] = row
            failed += not is_valid(row)
            if progress:
                progress(len(done), total, failed)
    return [done[i] for i in sorted(done)]
