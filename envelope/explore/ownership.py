"""Whose folder is it? A command writes its output folder only when the folder is absent or
empty, or holds a result of the same command and key and nothing but that command's files,
with no symbolic link anywhere under it. Checked (reading only) before anything in the folder
is created, removed or computed, and again under the folder's lock: a refusal leaves the folder
byte for byte as it was, and names what it found.

A command's files are named by :class:`Owner` patterns (``fnmatch`` on the path relative to the
folder; ``dir/**`` holds a whole subfolder). Its *marks* are the files that say whose the folder
is: ``manifest.json`` (every command's, written last: ``command`` and ``key``), the command's
stamp (a JSON file with its ``key``, written first: a run's ``run_key.json``) and its record (a
run's ``movements.jsonl``, each line with its ``run_key``). Files of the command without a mark
are refused too: nothing says this command wrote them (a user's own ``endpoints.csv``).
"""

from __future__ import annotations

import fnmatch
import os
from dataclasses import dataclass
from pathlib import Path

from ..files import json_lines, read_json

#: files every command's folder may hold: its lock, its manifest, the HTML report written into
#: a finished folder, and leftovers of an interrupted atomic write (``.name.pid.hex.tmp``)
COMMON_FILES = (".lock", "manifest.json", "report.html", ".*.tmp")
#: of them, those that say nothing of whose the folder is
HOUSEKEEPING = (".lock", ".*.tmp")
MANIFEST = "manifest.json"
#: how many unknown files a refusal lists
LISTED = 5


class FolderError(ValueError):
    """An output folder this command may not write; the message names what was found."""


@dataclass(frozen=True)
class Owner:
    """A command's claim on its output folder: the command (``run``, ``compare``, ...), the key
    of its job (for ``run`` the run key), the patterns of the files it writes, its stamp (a JSON
    file holding ``key``, written before anything else) and its record (JSON lines, each with
    its ``run_key``), if it has them."""

    command: str
    key: str
    files: tuple[str, ...]
    stamp: str | None = None
    record: str | None = None

    @property
    def marks(self) -> tuple[str, ...]:
        """The files that say a folder is this command's."""
        return tuple(f for f in (MANIFEST, self.stamp, self.record) if f)

    def owns(self, relative: str) -> bool:
        """Whether the file at ``relative`` (posix, relative to the folder) is this command's."""
        return any(_matches(relative, p) for p in (*COMMON_FILES, *self.files, *self.marks))


def _matches(relative: str, pattern: str) -> bool:
    if pattern.endswith("/**"):
        return relative.startswith(pattern[:-2])
    return "/" not in relative and fnmatch.fnmatchcase(relative, pattern)


def manifest_owner(info: dict, folder: Path) -> tuple[str | None, str | None]:
    """(command, key) a manifest names, (None, None) for one no envelope command wrote.
    Manifests of earlier versions carried no ``command``: a ``kind`` said comparison or
    population, a ``run_key`` an envelope run."""
    if isinstance(info.get("command"), str):
        return info["command"], info.get("key")
    kind = info.get("kind")
    if kind == "comparison":
        return ("sweep" if (folder / "sweep.json").is_file() else "compare"), None
    if kind == "population":
        return "population", None
    if "run_key" in info:
        return "run", info.get("run_key")
    return None, None


def _walk(folder: Path) -> tuple[list[str], list[str]]:
    """(every file, every symbolic link) under ``folder``, as posix paths relative to it; links
    are not followed."""
    files, links = [], []
    stack = [folder]
    while stack:
        here = stack.pop()
        with os.scandir(here) as entries:
            for entry in entries:
                rel = Path(entry.path).relative_to(folder).as_posix()
                if entry.is_symlink():
                    links.append(rel)
                elif entry.is_dir(follow_symlinks=False):
                    stack.append(Path(entry.path))
                else:
                    files.append(rel)
    return sorted(files), sorted(links)


def _writable(path: Path) -> str | None:
    """Why an existing record file cannot be appended to, or None (probed by opening it for
    appending, which changes nothing)."""
    if path.is_dir():
        return "is a folder, not a file"
    try:
        os.close(os.open(path, os.O_WRONLY | os.O_APPEND | os.O_NOFOLLOW))
    except OSError as exc:
        return f"cannot be written ({exc.strerror})"
    return None


def _record_keys(path: Path) -> set[str]:
    """The run keys the lines of a movement record name (unreadable lines name none)."""
    values = (v for _, v in json_lines(path) if isinstance(v, dict))
    return {k for k in (v.get("run_key") for v in values) if isinstance(k, str)}


def check(folder: Path, owner: Owner) -> None:
    """Refuse ``folder`` (:class:`FolderError`) unless ``owner`` may write it: absent or
    empty, or marked as its own (its manifest names this command and key, its records this
    key) and holding nothing but its files, no symbolic link anywhere under it, its records
    writable. Reads only."""
    folder = Path(folder)
    what = f"envelope {owner.command}"
    if not folder.exists() and not folder.is_symlink():
        return
    if not folder.is_dir():
        raise FolderError(f"{folder}: exists and is not a folder")
    files, links = _walk(folder)
    if links:
        raise FolderError(f"{folder}: holds symbolic links ({', '.join(links[:LISTED])}); "
                          f"{what} follows no link in its output folder: remove them or use "
                          "another folder (nothing was changed)")
    if all(_matches(f, HOUSEKEEPING[0]) or _matches(f, HOUSEKEEPING[1]) for f in files):
        return  # as good as empty: a lock, or a temporary file of an interrupted write
    marks = [f for f in owner.marks if f in files]
    if MANIFEST in marks:
        try:
            info = read_json(folder / MANIFEST)
        except ValueError as exc:
            raise FolderError(f"{exc}; not a manifest {what} wrote: use another folder "
                              "(nothing was changed)") from None
        command, key = manifest_owner(info, folder)
        if command is None:
            raise FolderError(f"{folder}: holds a {MANIFEST} no envelope command wrote; use "
                              "another folder (nothing was changed)")
        if command != owner.command:
            raise FolderError(f"{folder}: holds the result of envelope {command} (its "
                              f"{MANIFEST}); {what} writes into an empty folder or its own: "
                              "use another folder (nothing was changed)")
        if key is not None and key != owner.key:
            raise FolderError(f"{folder}: holds the result of another {what} (key {key[:12]} "
                              f"in {MANIFEST}; this one is {owner.key[:12]}): use another "
                              "folder (nothing was changed)")
    stamped = None
    if owner.stamp and owner.stamp in files:
        try:
            stamped = read_json(folder / owner.stamp).get("key")
        except ValueError:  # damaged: the record decides (a run rebuilds its stamp)
            stamped = None
        if isinstance(stamped, str) and stamped != owner.key:
            raise FolderError(f"{folder}: holds the result of another {what} (key "
                              f"{stamped[:12]} in {owner.stamp}; this one is {owner.key[:12]}): "
                              "use another folder (nothing was changed)")
    for name in (owner.stamp, owner.record):
        if name and (name in files or (folder / name).is_dir()):
            if problem := _writable(folder / name):
                raise FolderError(f"{folder / name}: {problem}; {what} cannot write or resume "
                                  "here (nothing was changed)")
    if owner.record and owner.record in files:
        others = _record_keys(folder / owner.record) - {owner.key}
        if others:
            raise FolderError(f"{folder / owner.record}: holds movements of another {what} "
                              f"(key {min(others)[:12]}; this one is {owner.key[:12]}): use "
                              "another folder (nothing was changed)")
    unknown = [f for f in files if not owner.owns(f)]
    if unknown:
        more = f" and {len(unknown) - LISTED} more" if len(unknown) > LISTED else ""
        raise FolderError(f"{folder}: holds files {what} does not write "
                          f"({', '.join(unknown[:LISTED])}{more}); use another folder or an "
                          "empty one (nothing was changed)")
    if not marks:
        raise FolderError(f"{folder}: holds {', '.join(files[:LISTED])} but nothing that says "
                          f"{what} wrote them (no {' or '.join(owner.marks)}): use another "
                          "folder (nothing was changed)")
