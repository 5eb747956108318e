"""The ``info`` of :class:`~segway_env.vector.SegwayVectorEnv` in Gymnasium's vector layout.

Every entry is a full-length array with a ``_key`` mask of the rows it holds; the cost terms sit in
a nested dict with masks of their own. When every row reports, the masks are one shared read-only
all-True array (building a fresh mask per key and step cost as much as the rest of ``info``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from segway_env.cost import COST_TERMS

__all__ = ["add_final", "vector_info"]


def vector_info(
    rows: NDArray[np.int64],
    n: int,
    all_rows: NDArray[np.bool_],
    columns: Mapping[str, NDArray[Any]],
    cost: Mapping[str, NDArray[Any]],
) -> dict[str, Any]:
    """``info`` of ``rows`` out of ``n`` from ``columns`` and ``cost`` (float64 arrays over all rows).

    When ``rows`` are every row, the entries are the arrays themselves (the caller passes fresh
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

    info: dict[str, Any] = {}
    for key, value in columns.items():
        info[key] = pick(value)
        info[f"_{key}"] = mask
    cost_info: dict[str, Any] = {}
    for key in COST_TERMS:
        cost_info[key] = pick(cost[key])
        cost_info[f"_{key}"] = mask
    info["cost"] = cost_info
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
