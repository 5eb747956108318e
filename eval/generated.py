"""Generated blocks in hand-written Markdown: replace one between its markers, check it or write it.

The README's headline table (:mod:`eval.headline`) and RECIPE.md's measured tables
(:mod:`train.recipe`) are written by commands from generated files; a ``--check`` that a test
runs fails when the document is stale.
"""

from __future__ import annotations

import sys
from pathlib import Path

from eval.atomic import write_text

__all__ = ["refresh", "replace_block"]


def replace_block(text: str, begin: str, end: str, body: str, document: str) -> str:
    """``text`` with the lines between ``begin`` and ``end`` replaced by ``body`` (markers kept).

    Raises ``ValueError`` naming ``document`` and both markers when they are missing or out of order.
    """
    start, stop = text.find(begin), text.find(end)
    if start < 0 or stop < start:
        raise ValueError(f"{document} has no generated block: put the lines {begin!r} and {end!r} where it belongs")
    return text[:start] + begin + "\n" + body + "\n" + end + text[stop + len(end) :]


def refresh(path: Path, text: str, wanted: str, check: bool, stale: str) -> int:
    """Write ``wanted`` over ``path`` (whose content is ``text``) if they differ; ``check``: write nothing.

    Returns 0, or with ``check`` 1 when the file is stale, printing ``path: stale`` to stderr.
    """
    if check:
        if wanted != text:
            print(f"{path}: {stale}", file=sys.stderr)
            return 1
        return 0
    if wanted != text:
        write_text(path, wanted)
    return 0
