"""The record of a run, ``movements.jsonl``: append-only, one JSON line per finished direction,
written whole (flushed and fsynced), each carrying the run key; ``run_key.json``, which says
whose folder it is; and the files a run folder may hold (:data:`RUN_FILES`). Lines that are
torn, not JSON or not a movement of this run are skipped and their movements computed again; a
second line for a finished direction is ignored (the first is kept); one logged warning counts
each. A line of this run toward a direction that only a later refinement round asks for waits
for that round (a finished run resumed reads its refinements' lines round by round)."""

from __future__ import annotations

import json
import logging
import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..config.parameters import JawConfig
from ..control.movement import Status
from ..files import open_record as open_record_file
from ..files import json_lines, read_json, write_json
from ..frame import INCISOR_COLUMNS
from . import manifest, ownership
from .settings import RunSettings, run_key

log = logging.getLogger(__name__)


MOVEMENTS_FILE = "movements.jsonl"
RUN_KEY_FILE = "run_key.json"
#: the files of an envelope run's folder besides its stamp, record and the common ones
#: (:mod:`envelope.explore.ownership`): the outputs of ``envelope run`` (README: Outputs)
RUN_FILES = ("config.json", "endpoints.csv", "endpoints.columns.json", "metrics.csv",
             "metrics.columns.json", "landmarks.csv", "landmarks.columns.json",
             "convergence.csv", "convergence.columns.json", "envelope.stl", "envelope_*.stl",
             "posselt.png", "posselt.svg", "gothic_arch.png", "gothic_arch.svg", "border/**",
             "uncertainty/**")
STATUSES = {s.value for s in Status}
POINT_FIELDS = INCISOR_COLUMNS  # what the hull is built of


def run_owner(config: JawConfig, settings: RunSettings) -> ownership.Owner:
    """Whose folder a run's is: ``envelope run`` with this run key."""
    return ownership.Owner("run", run_key(config, settings), RUN_FILES, stamp=RUN_KEY_FILE,
                        record=MOVEMENTS_FILE)


@dataclass
class Record:
    """What ``movements.jsonl`` holds for one run."""

    rows: list[dict]  # its movements, the first line of each direction (run key removed)
    skipped: int  # lines torn, not UTF-8 JSON, or not a movement of this run
    duplicates: int  # later lines for a direction already finished (ignored)
    later: int = 0  # lines toward directions only a later refinement round asks for


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _direction_id(obj, key: str) -> int | None:
    """The direction id of a parsed record line of run ``key`` (an integer), else None."""
    i = obj.get("direction_id") if isinstance(obj, dict) and obj.get("run_key") == key else None
    return i if isinstance(i, int) and not isinstance(i, bool) else None


def _movement(obj: dict, i: int | None, dirs: np.ndarray) -> dict | None:
    """The movement a parsed record line of this run holds, ``i`` its direction id
    (:func:`_direction_id`; None for a line of another run or without one): an id in range
    of the directions ``dirs`` whose direction is the line's, a known status, a message, and a
    finite stopping point where the hull uses it. None otherwise."""
    if i is None or not 0 <= i < len(dirs):
        return None
    row = {k: v for k, v in obj.items() if k != "run_key"}
    u = [row.get(f"direction_{c}") for c in "xyz"]
    if not all(_finite(x) for x in u) or np.abs(np.subtract(u, dirs[i])).max() > 1e-9:
        return None  # another refinement's direction under this id
    if row.get("status") not in STATUSES or not isinstance(row.get("message"), str):
        return None
    if is_valid(row) and not all(_finite(row.get(f)) for f in POINT_FIELDS):
        return None
    return row


def read_record(out: Path, key: str, dirs: np.ndarray, most: int | None = None) -> Record:
    """The movements of run ``key`` (directions ``dirs``, by id) recorded in ``out``: per
    direction its lines up to the first that gave a stopping point (a failed movement is tried
    again, so its later line counts); a line after that one is a duplicate, ignored. ``most``:
    the most directions the run can have (:attr:`RunSettings.most_directions`); a line toward
    an id from ``len(dirs)`` up to it counts as ``later``, not as skipped."""
    record = Record([], 0, 0)
    finished = set()
    most = len(dirs) if most is None else most
    for _, obj in json_lines(Path(out) / MOVEMENTS_FILE):
        i = _direction_id(obj, key)
        if i is not None and len(dirs) <= i < most:  # a later refinement round's direction
            record.later += 1
            continue
        row = _movement(obj, i, dirs)
        if row is None:
            record.skipped += 1
        elif row["direction_id"] in finished:
            record.duplicates += 1
        else:
            record.rows.append(row)
            if is_valid(row):
                finished.add(row["direction_id"])
    return record


def _ends_in_newline(f) -> bool:
    """Whether the record open in ``f`` (binary, readable) is empty or ends with a newline."""
    if f.seek(0, os.SEEK_END) == 0:
        return True
    f.seek(-1, os.SEEK_END)
    return f.read(1) == b"\n"


def _read_stamp(path: Path) -> dict | None:
    """``run_key.json`` as written (an object with its key), or None if missing or damaged."""
    try:
        stamp = read_json(path)
    except ValueError:
        return None
    return stamp if isinstance(stamp.get("key"), str) else None


def _write_stamp(out: Path, key: str, config: JawConfig, settings: RunSettings,
                 record: Record) -> None:
    """Write ``run_key.json`` for a new run, or rebuild a missing or damaged one from the
    arguments (the folder check has found every recorded movement of this run)."""
    path = out / RUN_KEY_FILE
    if _read_stamp(path) is not None:
        return
    if path.exists() or record.rows:
        log.warning("%s: %s; rebuilt from the arguments (the %d movements recorded are of this "
                    "run)", path, "damaged" if path.exists() else "missing", len(record.rows))
    write_json(path, {"key": key, "config": config.path, "settings": asdict(settings)})


def is_valid(row: dict) -> bool:
    """Whether a movement gave a stopping point (failed movements do not; they are tried
    again when the run resumes)."""
    return row["status"] in (Status.REACHED.value, Status.STOPPED.value,
                             Status.NOT_SETTLED.value)


def is_settled(row: dict) -> bool:
    """Whether a movement came to rest (reached its goal or settled on the border): its
    stopping point makes the hull."""
    return row["status"] in (Status.REACHED.value, Status.STOPPED.value)


def open_record(out: Path, config: JawConfig, settings: RunSettings,
                dirs: np.ndarray) -> tuple[str, dict[int, dict]]:
    """Make ``out`` (whose lock the caller holds) ready to record the movements of run
    (``config``, ``settings``) toward ``dirs``: refuse a folder that is not this run's
    (:func:`envelope.explore.ownership.check`), write or rebuild ``run_key.json``, remove the
    manifest (the folder changes from here on), warn about skipped and duplicate record lines
    and end the record with a newline. Returns the run key and the movements already recorded
    that gave a stopping point, by direction id (failed ones are tried again: a failure from
    a since-fixed bug must not stick, and a deterministic one simply fails again)."""
    owner = run_owner(config, settings)
    ownership.check(out, owner)
    record = read_record(out, owner.key, dirs, settings.most_directions)
    _write_stamp(out, owner.key, config, settings, record)
    manifest.remove(out)
    if record.skipped:
        log.warning("%s: skipped %d line(s) that are torn, not UTF-8 JSON or not a movement "
                    "of this run; those movements are computed again",
                    out / MOVEMENTS_FILE, record.skipped)
    if record.duplicates:
        log.warning("%s: ignored %d later line(s) for directions already finished; the first "
                    "line of each is kept", out / MOVEMENTS_FILE, record.duplicates)
    with open_record_file(out / MOVEMENTS_FILE) as f:
        if not _ends_in_newline(f):
            f.write(b"\n")  # a torn last line stays a line of its own
    return owner.key, {r["direction_id"]: r for r in record.rows if is_valid(r)}


def claim(out: Path, config: JawConfig, settings: RunSettings) -> None:
    """Mark ``out`` (whose lock the caller holds) as run (``config``, ``settings``)'s before
    anything else is written into it (a run's uncertainty population, in ``out/uncertainty``):
    refuse a folder that is not this run's, write ``run_key.json`` if it has none."""
    owner = run_owner(config, settings)
    ownership.check(out, owner)
    _write_stamp(out, owner.key, config, settings, Record(rows=[], skipped=0, duplicates=0))


def append_movement(f, key: str, row: dict) -> None:
    """Append one movement of run ``key`` to the record open in ``f`` (binary, append), on disk
    (flushed and fsynced) before it counts as done."""
    f.write((json.dumps({"run_key": key, **row}) + "\n").encode())
    f.flush()
    os.fsync(f.fileno())
