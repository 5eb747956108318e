"""The ``info`` of :class:`~segway_env.vector.SegwayVectorEnv` in Gymnasium's vector layout.

Every entry is a full-length array with a ``_key`` mask of the rows it holds; the cost terms sit in
a nested dict with masks of their own. When every row reports, the masks are one shared read-only
all-True array (building a fresh mask per key and step cost as much as the rest of ``info``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from segway_env.cost import COST_TERMS
from segway_env.layout import FORCE, PUSH, REFERENCE, REFERENCE_RATE, RIDER_MASS, TIME

__all__ = ["add_final", "vector_info"]

#: The ``info`` entries taken from rows of the step's block (:data:`segway_env.layout.ROW_INFO`), in order;
#: ``"state"`` comes from the state block.
_COLUMNS: tuple[tuple[str, int], ...] = (
    ("time", TIME),
    ("rider_mass", RIDER_MASS),
    ("reference", REFERENCE),
    ("reference_rate", REFERENCE_RATE),
    ("state", -1),
    ("force", FORCE),
    ("push", PUSH),
)
_KEYS = tuple(key for name, _ in _COLUMNS for key in (name, f"_{name}"))
_COST_KEYS = tuple(key for name in COST_TERMS for key in (name, f"_{name}"))


def vector_info(
    rows: NDArray[np.int64],
    n: int,
    all_rows: NDArray[np.bool_],
    out: NDArray[np.float64],
    state_out: NDArray[np.float64],
) -> dict[str, Any]:
    """``info`` of ``rows`` out of ``n`` from the step's block ``out`` (``(len(ROW_INFO), n)``) and states ``state_out``.

    When ``rows`` are every row, the entries are views of the two arrays (the caller passes fresh
    ones) and the masks the read-only all-True ``all_rows``; else copies, zero outside ``rows``.
    """
    if len(rows) == n:
        mask = all_rows

        def pick(source: NDArray[Any]) -> NDArray[Any]:
            return source

    else:
        mask = np.zeros(n, dtype=np.bool_)
        mask[rows] = True
        mask.setflags(write=False)

        def pick(source: NDArray[Any]) -> NDArray[Any]:
            full = np.zeros(source.shape)
            full[rows] = source[rows]
            return full

    block = list(out)  # one view per row of the block
    values: list[Any] = [mask] * len(_KEYS)
    values[::2] = [pick(state_out if j < 0 else block[j]) for _, j in _COLUMNS]
    costs: list[Any] = [mask] * len(_COST_KEYS)
    costs[::2] = [pick(block[j]) for j in range(len(COST_TERMS))]
    info = dict(zip(_KEYS, values, strict=True))
    info["cost"] = dict(zip(_COST_KEYS, costs, strict=True))
    info["_cost"] = mask
    return info


def add_final(
    info: dict[str, Any], rows: NDArray[np.int64], final_obs: NDArray[np.float32], final_info: dict[str, Any], n: int
) -> None:
    """``final_obs`` / ``final_info`` of the rows done this step (Gymnasium's SAME_STEP layout)."""
    mask = np.zeros(n, dtype=np.bool_)
    mask[rows] = True
    obs = np.full(n, None, dtype=object)
    for j, i in enumerate(rows.tolist()):
        obs[i] = final_obs[j]
    info["final_obs"] = obs
    info["_final_obs"] = mask
    info["final_info"] = final_info
    info["_final_info"] = mask.copy()
