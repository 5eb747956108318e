"""A playable rollout of an agent on a scenario: ``segway-eval --video``.

:func:`write_video` runs one episode of a scenario with the shared evaluator
(:func:`eval.runner.run_scenario`, so what is filmed is what is scored), draws each frame with the
env's renderer (:class:`segway_env.rendering.SegwayRenderer`, pygame-ce: the ``render`` extra) and
writes the frames with the time, the reference ``r``, the rider mass, the force and ``J`` over them:

- ``.gif`` with Pillow (always installed: matplotlib depends on it);
- ``.mp4`` with imageio's ffmpeg plugin (``pip install imageio imageio-ffmpeg``).

Frames are taken every ``1 / fps`` s of simulated time, so the video plays in real time.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["render_frames", "write_video"]

#: Frame size of the videos (pixels), half the renderer's.
SIZE = (400, 200)


def _episode(agent: Any, scenario_name: str, episode: int) -> tuple[Any, Any]:
    from eval.runner import run_scenario
    from eval.scenarios import get_scenario

    scenario = get_scenario(scenario_name)
    if not 0 <= episode < len(scenario.episodes):
        raise ValueError(
            f"episode must be in [0, {len(scenario.episodes) - 1}] for scenario {scenario.name!r} "
            f"({len(scenario.episodes)} episodes), got {episode}"
        )
    spec = scenario.episodes[episode]
    run = run_scenario(agent, scenario, episodes=[spec])
    return spec, run.episodes[0]


def render_frames(
    agent: Any, scenario: str, episode: int = 0, fps: int = 20, seconds: float | None = None
) -> list[NDArray[np.uint8]]:
    """The frames (``(height, width, 3)`` uint8) of ``agent`` on episode ``episode`` of ``scenario``.

    ``seconds``: only the episode's first that many simulated seconds (default: all of it).
    """
    from PIL import Image, ImageDraw, ImageFont

    from eval.registry import agent_name, resolve_agent
    from segway_env.config import EnvConfig
    from segway_env.rendering import SegwayRenderer

    if not (isinstance(fps, int) and 1 <= fps <= 100):
        raise ValueError(f"fps must be an integer in [1, 100] (frames per simulated second), got {fps!r}")
    built = resolve_agent(agent)
    spec, result = _episode(built, scenario, episode)
    traj = result.trajectory
    config = EnvConfig()
    renderer = SegwayRenderer("rgb_array", config.track_limit, config.params.l, fps)
    every = max(1, round(1.0 / (fps * traj.dt)))
    frames = []
    name = agent_name(built)
    font = ImageFont.load_default(size=11)
    last = len(traj.time) if seconds is None else int(np.searchsorted(traj.time, seconds, side="right"))
    for k in range(0, last, every):
        raw = renderer.draw(traj.state[k], float(traj.reference[k]), float(spec.rider_mass))
        assert raw is not None  # rgb_array mode returns the frame
        image = Image.fromarray(raw).resize(SIZE)
        force = traj.force[min(k, len(traj.force) - 1)] if len(traj.force) else 0.0
        lines = [
            f"{name} on {scenario} ({spec.condition})",
            f"t = {traj.time[k]:5.2f} s   r = {traj.reference[k]:+.2f} m   x = {traj.state[k][0]:+.2f} m",
            f"rider {spec.rider_mass:.0f} kg   F = {force:+6.1f} N   J = {result.metrics['J']:.3g}"
            + ("   FELL" if traj.fell and k + every >= len(traj.time) else ""),
        ]
        ImageDraw.Draw(image).multiline_text((6, 4), "\n".join(lines), fill=(20, 20, 20), font=font, spacing=2)
        frames.append(np.asarray(image))
    renderer.close()
    return frames


def write_video(agent: Any, scenario: str, path: str | os.PathLike[str], episode: int = 0, fps: int = 20) -> Path:
    """Write the rollout of ``agent`` on ``scenario`` to ``path`` (``.gif`` or ``.mp4``); returns the path."""
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"video file must end in .gif or .mp4, got {str(target)!r}")
    if suffix == ".mp4":
        try:
            import imageio.v3 as iio
            import imageio_ffmpeg  # noqa: F401 - the plugin imageio writes MP4 with
        except ImportError as exc:
            raise ImportError(
                f"writing {target.name} needs imageio's ffmpeg plugin: pip install imageio imageio-ffmpeg "
                "(or write a .gif, which needs nothing more)"
            ) from exc
    frames = render_frames(agent, scenario, episode, fps)
    from eval.atomic import atomic_path

    with atomic_path(target) as tmp:
        if suffix == ".gif":
            from PIL import Image

            images = [Image.fromarray(f) for f in frames]
            images[0].save(
                tmp, format="GIF", save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0
            )
        else:
            iio.imwrite(tmp, np.stack(frames), extension=".mp4", fps=fps)
    return target
