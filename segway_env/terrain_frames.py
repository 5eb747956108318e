"""A frame strip of the wheeled Segway on terrain: ``python -m segway_env.terrain_frames``.

Drives ``SegwayWheeled-v0`` (:mod:`segway_env.wheeled`) with an LQR and saves rendered frames, each
with a close-up of the wheel on the ground, as one PNG (``docs/rough_terrain_frames.png``).
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile

import control as ct
import numpy as np
from numpy.typing import NDArray

from segway_env.dynamics import linearize
from segway_env.rigid import check_positive_int
from segway_env.wheeled import ROUGH_TERRAIN_SEED, SegwayWheeledEnv

__all__ = ["frame_strip", "main"]


def _lqr_gain(env: SegwayWheeledEnv) -> NDArray[np.float64]:
    """Normalised-action gain of a continuous LQR on the env's weights, nominal cart model (a demo driver)."""
    A, B = linearize(env.params)
    K, _, _ = ct.lqr(A, B, env.weights.state_matrix, env.weights.input_matrix(env.max_force))
    return np.asarray(-np.asarray(K)[0] / env.max_force, dtype=np.float64)


def frame_strip(
    path: str,
    *,
    terrain: str = "rough",
    seed: int = ROUGH_TERRAIN_SEED,
    frames: int = 6,
    every: float = 0.8,
    reference: str = "step",
) -> list[float]:
    """Drive ``SegwayWheeled-v0`` with an LQR and save ``frames`` rendered frames as one PNG.

    Parameters
    ----------
    path : str
        Output PNG; written atomically (a temporary file, then ``os.replace``).
    terrain, seed, reference : str, int, str
        The episode: terrain preset, reset seed, reference name.
    frames : int
        Number of frames, taken every ``every`` s from t = 0.
    every : float
        Time between frames, s.

    Returns
    -------
    list of float
        The times of the frames, s (shorter if the rider fell).
    """
    import matplotlib  # the plotting stack loads only when a strip is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    check_positive_int("frames", frames)
    if not (math.isfinite(every) and every > 0):
        raise ValueError(f"every must be a finite number > 0 s, got {every!r}")
    env = SegwayWheeledEnv("rgb_array", terrain=terrain, reference=reference, rider_mass_range=None)
    gain = _lqr_gain(env)
    obs, _ = env.reset(seed=seed)
    shots: list[tuple[float, NDArray[np.uint8]]] = []
    period = max(1, round(every / env.dt))
    centres: list[tuple[int, int]] = []
    for k in range(period * (frames - 1) + 1):
        if k % period == 0:
            frame = env.render()
            world = env.wheeled_world
            if frame is not None and world is not None:
                shots.append((k * env.dt, frame))
                centres.append(env._renderer._px(world.wheel.position.x, world.wheel.position.y))
        err = np.array([obs[0] - obs[4], obs[1] - obs[5], obs[2], obs[3]])
        obs, _, terminated, _, _ = env.step(np.array([np.clip(gain @ err, -1.0, 1.0)], dtype=np.float32))
        if terminated:
            break
    env.close()
    cols = 2
    rows = math.ceil(len(shots) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(cols * 6.4, rows * 3.4), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (t, frame), (cx, cy) in zip(axes.flat, shots, centres, strict=False):
        ax.imshow(frame)
        ax.set_title(f"t = {t:.1f} s", fontsize=10)
        # a close-up of the wheel on the ground, so 1-4 cm of terrain can be seen
        crop = frame[max(0, cy - 40) : cy + 30, max(0, cx - 80) : cx + 80]
        inset = ax.inset_axes((0.02, 0.45, 0.42, 0.5))
        inset.imshow(crop, interpolation="nearest")
        inset.set_xticks([])
        inset.set_yticks([])
        inset.set_title("close-up of the wheel", fontsize=7, pad=2)
    fig.suptitle(f"SegwayWheeled-v0, terrain={terrain!r}, LQR on a 1 m {reference}, seed {seed}")
    fig.tight_layout()
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=directory)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=80)
        os.chmod(tmp, 0o644)  # mkstemp makes it private
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)
    return [t for t, _ in shots]


def main(argv: list[str] | None = None) -> None:
    """``python -m segway_env.terrain_frames``: save a frame strip of the wheeled Segway on terrain."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--out", default="docs/rough_terrain_frames.png", help="output PNG")
    parser.add_argument("--terrain", default="rough", choices=["flat", "slope", "bumps", "rough"])
    parser.add_argument(
        "--seed",
        type=int,
        default=ROUGH_TERRAIN_SEED,
        help="reset seed: initial state and roughness (default: the first episode of the rough-terrain scenario)",
    )
    parser.add_argument("--frames", type=int, default=6, help="number of frames")
    parser.add_argument("--every", type=float, default=0.8, help="time between frames, s")
    args = parser.parse_args(argv)
    times = frame_strip(args.out, terrain=args.terrain, seed=args.seed, frames=args.frames, every=args.every)
    print(f"wrote {args.out}: {len(times)} frames at t = {', '.join(f'{t:.1f}' for t in times)} s")


if __name__ == "__main__":
    main()
