"""One writer per result folder: an OS file lock (``fcntl.flock``) on ``FOLDER/.lock``.

A command that writes a folder (run, sweep, compare's output) holds an exclusive lock and keeps
its PID in the lock file while it does; a command that reads one (compare, report) holds a
shared lock. Either refuses at once, naming the folder (and the writer's PID), when the other
holds it. The kernel drops a lock when its process ends, however it ends. Locking a folder
this process already writes is free (a sweep writes its comparison into the folder it holds).
A process forked meanwhile (a run's workers) closes its copies of the held locks' files at once:
a copy would hold the lock on after this process lets it go.
"""

from __future__ import annotations

import fcntl
import os
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from ..files import make_folder

LOCK_FILE = ".lock"

_writing: set[Path] = set()  # folders this process holds the exclusive lock of
_held: set[int] = set()  # the lock files' descriptors this process has open


def _close_held() -> None:
    """In a child just forked: close its copies of the lock files (closing a copy leaves the
    parent's lock in place; the kernel lets a flock go once every copy is closed)."""
    for fd in _held:
        os.close(fd)
    _held.clear()
    _writing.clear()


os.register_at_fork(after_in_child=_close_held)


class FolderBusy(ValueError):
    """A folder that another process is writing (or, for a writer, reading)."""


def _pid(fd: int) -> str:
    """The writer's PID as recorded in the lock file, or 'unknown'."""
    text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
    return text if text.isdigit() else "unknown"


@contextmanager
def writing(folder: Path) -> Iterator[None]:
    """Hold ``folder``'s exclusive lock (the folder is created); :class:`FolderBusy` if another
    process holds it."""
    folder = Path(folder)
    key = folder.resolve()
    if key in _writing:
        yield
        return
    make_folder(folder)
    fd = os.open(folder / LOCK_FILE, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        pid = _pid(fd)
        os.close(fd)
        holder = (f"being written by another envelope process (PID {pid})" if pid != "unknown"
                  else "being read by another envelope process (compare or report)")
        raise FolderBusy(f"{folder}: {holder}; wait until it has finished, or use another "
                         "folder (nothing was changed)") from None
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    _writing.add(key)
    _held.add(fd)
    try:
        yield
    finally:
        _writing.discard(key)
        _held.discard(fd)
        os.ftruncate(fd, 0)  # no PID: nobody writes
        os.close(fd)  # releases the lock


@contextmanager
def reading(folder: Path) -> Iterator[None]:
    """Hold ``folder``'s shared lock while reading it; :class:`FolderBusy` if a process is
    writing it. A folder never locked (no lock file) is read as it is, and nothing is created."""
    folder = Path(folder)
    path = folder / LOCK_FILE
    if folder.resolve() in _writing or not path.is_file() or path.is_symlink():
        yield
        return
    fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        pid = _pid(fd)
        os.close(fd)
        raise FolderBusy(f"{folder}: being written by envelope (PID {pid}); wait until it has "
                         "finished") from None
    _held.add(fd)
    try:
        yield
    finally:
        _held.discard(fd)
        os.close(fd)
