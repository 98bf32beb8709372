"""Reading and writing the files of a result folder, safely: every file written whole (into a
temporary file created exclusively, then renamed into place), no symbolic link followed (a link
planted where a file goes is replaced, not written through), the record appended to only
through a descriptor opened without following links; their sha256, the time stamps and the
versions a folder records."""

from __future__ import annotations

import datetime as _dt
import hashlib
import importlib.metadata
import json
import os
import platform
import secrets
from pathlib import Path
from typing import BinaryIO

#: the packages whose versions every result folder records
DEPENDENCIES = ("numpy", "scipy", "numba", "joblib", "trimesh", "pandas", "matplotlib", "tqdm")


def package_version(name: str = "envelope") -> str:
    """The installed version of a package ('0+unknown' for a source tree never installed,
    'not installed' for another package that is missing)."""
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return "0+unknown" if name == "envelope" else "not installed"


def versions() -> dict[str, str]:
    """The versions of Python, envelope and :data:`DEPENDENCIES` ('not installed' if absent)."""
    return {"python": platform.python_version(),
            **{pkg: package_version(pkg) for pkg in ("envelope", *DEPENDENCIES)}}


def now() -> str:
    """The present UTC time, ISO 8601 to the second."""
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def read_json(path: Path) -> dict:
    """The JSON object in ``path``; ValueError names the file and what is wrong."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not readable as JSON ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data


def write_bytes(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` whole: into a temporary file beside it, created exclusively
    and without following links (``O_EXCL | O_NOFOLLOW``), flushed to disk, then renamed over
    ``path`` (a rename replaces a link at ``path`` instead of writing through it). Returns
    ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_text(path: Path, text: str) -> Path:
    """Write ``text`` (UTF-8) as :func:`write_bytes` does."""
    return write_bytes(path, text.encode("utf-8"))


def write_json(path: Path, data: dict) -> Path:
    """Write ``data`` as indented JSON, whole (:func:`write_bytes`)."""
    return write_text(path, json.dumps(data, indent=2, default=str) + "\n")


#: a line of :func:`json_lines` that is not UTF-8 JSON
NOT_JSON = object()
_LINES: dict[str, tuple[bytes, list]] = {}  # the records read last: whole lines, their values
_KEPT_RECORDS = 4


def json_lines(path: Path) -> list[tuple[bytes, object]]:
    """Every non-blank line of the file at ``path`` (none if it is missing) with its JSON value,
    :data:`NOT_JSON` for a line that is not UTF-8 JSON; the values are shared: read, never
    change them. A record read again that still begins with the lines read before (appended
    to: a run reads its record again every refinement round) has only its new lines parsed."""
    path = Path(path)
    data = path.read_bytes() if path.is_file() else b""
    key = os.path.abspath(path)
    seen, values = _LINES.pop(key, (b"", []))
    if not data.startswith(seen):
        seen, values = b"", []
    whole = data.rfind(b"\n") + 1  # a torn last line is parsed, not kept
    values = values + [(line, _json(line)) for line in data[len(seen):whole].split(b"\n")
                       if line.strip()]
    _LINES[key] = (data[:whole], values)
    while len(_LINES) > _KEPT_RECORDS:
        del _LINES[next(iter(_LINES))]
    tail = data[whole:]
    return values + ([(tail, _json(tail))] if tail.strip() else [])


def _json(line: bytes) -> object:
    try:
        return json.loads(line.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        return NOT_JSON


def open_record(path: Path) -> BinaryIO:
    """An append-only record file, opened for reading and appending without following a link
    (created if missing)."""
    fd = os.open(path, os.O_RDWR | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    return os.fdopen(fd, "a+b")


def make_folder(path: Path) -> Path:
    """Create the folder ``path`` (and its missing parents); an existing one must be a real
    folder, not a link to one."""
    path = Path(path)
    if path.is_symlink():
        raise FileExistsError(f"{path}: is a symbolic link; expected a folder")
    path.mkdir(parents=True, exist_ok=True)
    return path


def sha256(path: Path) -> str:
    """The sha256 of the file at ``path`` (hex)."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
