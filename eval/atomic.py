"""Atomic file output: every file the evaluator writes appears whole or not at all.

Each writer writes a temporary file in the destination's folder and renames it over the target
with :func:`os.replace` (atomic on POSIX and Windows), so a run interrupted midway never leaves a
half-written ``leaderboard.json`` or PNG behind, only the previous complete version or nothing.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

__all__ = ["atomic_path", "write_bytes", "write_json", "write_text"]


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success it replaces ``path``, on error it is removed.

    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(d / "a.txt") as tmp:
    ...     _ = tmp.write_text("done")
    >>> (d / "a.txt").read_text(), sorted(p.name for p in d.iterdir())
    ('done', ['a.txt'])
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    tmp = Path(name)
    # mkstemp creates the file 0600; give the result the permissions a plain open() would.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        yield tmp
        os.replace(tmp, target)
    except BaseException:
        # Also on KeyboardInterrupt: the half-written temporary file must not survive.
        tmp.unlink(missing_ok=True)
        raise


def _write(path: str | os.PathLike[str], mode: str, writer: Callable[[IO[Any]], object]) -> Path:
    target = Path(path)
    with atomic_path(target) as tmp:
        encoding = None if "b" in mode else "utf-8"
        with open(tmp, mode, encoding=encoding) as fh:
            writer(fh)
            fh.flush()
            os.fsync(fh.fileno())
    return target


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; return the path."""
    return _write(path, "w", lambda fh: fh.write(text))


def write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    return _write(path, "wb", lambda fh: fh.write(data))


def write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented JSON (NaN/inf are not allowed: pass ``None``) to ``path`` atomically."""
    text = json.dumps(obj, indent=2, allow_nan=False, sort_keys=False) + "\n"
    return write_text(path, text)
