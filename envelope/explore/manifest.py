"""``manifest.json``: the last file written into a finished folder, listing every file it covers
with its size and sha256. A command that rewrites a folder removes the manifest first, so a
folder is complete exactly when its manifest is present and its files match it (:func:`read`).
"""

from __future__ import annotations

from pathlib import Path, PurePosixPath
from typing import Iterable

from ..files import read_json, sha256, write_json

MANIFEST = "manifest.json"


class ManifestError(ValueError):
    """A folder without a readable manifest, or whose files differ from it."""


def remove(folder: Path) -> None:
    """Mark ``folder`` incomplete before its outputs are rewritten."""
    (Path(folder) / MANIFEST).unlink(missing_ok=True)


def write(folder: Path, command: str, key: str, manifest: dict, files: Iterable[Path]) -> dict:
    """Write ``manifest`` into ``folder`` by atomic rename, headed by the ``command`` and the
    ``key`` of its job (whose folder it is: :mod:`envelope.explore.ownership`) and followed by a
    ``files`` entry (relative path -> bytes, sha256) for each of ``files``; returns what was
    written."""
    folder = Path(folder)
    entries = {p.relative_to(folder).as_posix(): {"bytes": p.stat().st_size, "sha256": sha256(p)}
               for p in sorted(set(map(Path, files)))}
    data = {"command": command, "key": key, **manifest, "files": entries}
    write_json(folder / MANIFEST, data)
    return data


def read(folder: Path) -> dict:
    """The manifest of a complete ``folder``: :class:`ManifestError` when it is missing or not
    a JSON object, lists no files, or a file it lists is missing or altered."""
    folder = Path(folder)
    path = folder / MANIFEST
    if not path.is_file():
        raise ManifestError(f"{folder}: incomplete: no {MANIFEST} (written last by every "
                            "envelope command); run the same command again to finish it")
    try:
        data = read_json(path)
    except ValueError as exc:
        raise ManifestError(str(exc)) from None
    files = data.get("files")
    if not isinstance(files, dict) or not files:
        raise ManifestError(f"{path}: lists no files with their sha256 (written by an older "
                            "envelope, or edited); run the same command again to rewrite it")
    problems = []
    for name, entry in files.items():
        rel = PurePosixPath(name)
        if rel.is_absolute() or ".." in rel.parts or not isinstance(entry, dict):
            raise ManifestError(f"{path}: files: {name!r} is not an entry of this folder")
        p = folder / rel
        if p.is_symlink():
            problems.append(f"{name} is a symbolic link")
        elif not p.is_file():
            problems.append(f"{name} is missing")
        elif p.stat().st_size != entry.get("bytes") or sha256(p) != entry.get("sha256"):
            problems.append(f"{name} was altered")
    if problems:
        more = f" (and {len(problems) - 3} more)" if len(problems) > 3 else ""
        raise ManifestError(f"{folder}: incomplete or altered since {MANIFEST} was written: "
                            f"{'; '.join(problems[:3])}{more}; run the same command again to "
                            "rebuild it")
    return data


def holds_run(folder: Path, key: str, figures: bool = False) -> bool:
    """Whether ``folder`` holds a finished, unaltered result of run ``key`` (reused by sweep
    and population instead of computing it again), with ``figures`` one that has its
    figures."""
    try:
        info = read(folder)
    except ManifestError:
        return False
    return info.get("run_key") == key and (info.get("figures", True) or not figures)
