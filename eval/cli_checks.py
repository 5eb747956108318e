"""Checks every console script runs on its input before any work: the output folder and integer options.

A command that evaluates or trains for minutes must not fail at the end because ``--out`` points
into a read-only folder or below a file: :func:`prepare_output_dir` creates the folder and writes
(and removes) a probe file there first. :func:`int_option` is an ``argparse`` type that refuses an
out-of-range integer (``--seed -1``) with the option's name, the constraint and the value.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = ["SEED_MAX", "OutputPathError", "int_option", "prepare_output_dir"]

#: The largest seed numpy's and SB3's generators accept (``2**32 - 1``).
SEED_MAX = 2**32 - 1


class OutputPathError(ValueError):
    """The output path cannot be used: it is a file, lies below a file, or cannot be created or written."""


def _existing_ancestor(path: Path) -> tuple[Path, list[Path]]:
    """The nearest existing ancestor of ``path`` (or ``path``) and the folders below it that are missing."""
    missing: list[Path] = []
    current = path
    while not current.exists() and current != current.parent:
        missing.append(current)
        current = current.parent
    return current, missing


def _remove_created(created: list[Path]) -> None:
    for folder in created:  # deepest first: undo exactly what this check made
        try:
            folder.rmdir()
        except OSError:
            break


def prepare_output_dir(path: str | os.PathLike[str], option: str = "--out") -> Path:
    """Create the folder ``path`` (with missing parents) and prove a file can be written in it.

    The probe file is removed again; if the check fails, the folders it created are removed too,
    so a refused command leaves nothing behind. Raises :class:`OutputPathError` naming ``option``.

    >>> import pathlib, tempfile
    >>> base = pathlib.Path(tempfile.mkdtemp())
    >>> prepare_output_dir(base / "new" / "run") == base / "new" / "run", sorted(p.name for p in (base / "new" / "run").iterdir())
    (True, [])
    >>> _ = (base / "file").write_text("x")
    >>> prepare_output_dir(base / "file" / "run")
    Traceback (most recent call last):
    ...
    eval.cli_checks.OutputPathError: --out ...: ... is a file, so no folder can be created below it; choose a path that is not inside a file
    """
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise OutputPathError(
            f"{option} {str(target)!r} is a file, not a folder; pass a folder path (created if missing)"
        )
    ancestor, missing = _existing_ancestor(target)
    if not ancestor.is_dir():
        raise OutputPathError(
            f"{option} {str(target)!r}: {str(ancestor)!r} is a file, so no folder can be created below it; "
            "choose a path that is not inside a file"
        )
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        _remove_created([m for m in missing if m.exists()])
        raise OutputPathError(
            f"{option} {str(target)!r} cannot be created ({exc.strerror or exc}); choose a folder you can write to"
        ) from exc
    try:
        fd, probe = tempfile.mkstemp(prefix=".write-check-", dir=target)
        try:
            os.write(fd, b"segway-gym write check\n")
            os.fsync(fd)
        finally:
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        _remove_created(missing)
        raise OutputPathError(
            f"{option} {str(target)!r} is not writable ({exc.strerror or exc}); choose a folder you can write to "
            "or fix its permissions (a read-only mount, a full disk?)"
        ) from exc
    return target


def int_option(option: str, minimum: int, maximum: int | None = None) -> Callable[[str], int]:
    """An ``argparse`` ``type=`` that reads an integer in ``[minimum, maximum]`` or refuses it with the option's name.

    >>> seed = int_option("--seed", 0, SEED_MAX)
    >>> seed("7")
    7
    >>> seed("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: --seed must be an integer in [0, 4294967295], got -1; pass e.g. --seed 0
    """
    bounds = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{option} must be an integer {bounds}, got {text!r}; pass e.g. {option} {minimum}"
            ) from None
        if value < minimum or (maximum is not None and value > maximum):
            raise argparse.ArgumentTypeError(
                f"{option} must be an integer {bounds}, got {value}; pass e.g. {option} {minimum}"
            )
        return value

    parse.__name__ = option.lstrip("-").replace("-", "_")  # argparse names the type in its messages
    return parse
