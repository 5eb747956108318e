"""PNG plots of a leaderboard: the score heatmap, step envelopes across masses, mass-sweep curves, Bode overlays.

Each figure is rendered to memory (Agg backend) and written with :func:`eval.atomic.write_bytes`.
"""

from __future__ import annotations

import io
import math
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure

from eval.atomic import write_bytes
from eval.frequency import FrequencyReport
from eval.runner import ScenarioRun
from eval.scenarios import SINE_AMPLITUDE, SLOW_SINE_OMEGA, TRAINING_RANGE

if TYPE_CHECKING:
    from eval.board import Board

__all__ = ["BodeJob", "bode_job", "draw_bode", "plot_bode", "write_plots"]


def _save(fig: Figure, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return write_bytes(path, buf.getvalue())


def _agent_colour(index: int, count: int) -> Any:
    """A distinct colour per agent: ``tab10`` up to ten agents, ``tab20`` beyond (tab10 repeats after ten)."""
    return plt.get_cmap("tab10" if count <= 10 else "tab20")(index % 20)


def _mass_colours(masses: list[float]) -> list[Any]:
    cmap = plt.get_cmap("viridis")
    lo, hi = min(masses), max(masses)
    return [cmap(0.0 if hi == lo else (m - lo) / (hi - lo)) for m in masses]


def plot_scores(board: Board, path: Path) -> Path:
    """Heatmap of agents × scenarios: every score in its cell, colour on a log scale centred on MRAC's 1.

    Rows are the board's rows in rank order, labelled with their kind; the first columns are the
    overall score on the published seeds and on the fresh ones (where the board ran them).
    """
    rows = board.document["rows"]
    scen = [s.name for s in board.scenarios]
    fresh = any(r.get("fresh") for r in rows)
    columns = ["overall", *(["overall (fresh seeds)"] if fresh else []), *scen]
    values = np.full((len(rows), len(columns)), np.nan)
    for i, r in enumerate(rows):
        cells = [r["score"], *([(r.get("fresh") or {}).get("score")] if fresh else [])]
        cells += [r["scenarios"][s]["score"] for s in scen]
        values[i] = [np.nan if v is None else v for v in cells]
    logs = np.log10(values)
    finite = logs[np.isfinite(logs)]
    span = max(1.0, float(np.max(np.abs(finite)))) if finite.size else 1.0
    norm = TwoSlopeNorm(vmin=-span, vcenter=0.0, vmax=span)
    fig, ax = plt.subplots(figsize=(1.2 + 0.85 * len(columns), 1.4 + 0.42 * len(rows)))
    cmap = plt.get_cmap("RdYlGn").with_extremes(bad="lightgrey")
    image = ax.imshow(np.ma.masked_invalid(logs), cmap=cmap, norm=norm, aspect="auto")
    for (i, j), v in np.ndenumerate(values):
        text = "n/a" if not np.isfinite(v) else f"{v:.0f}" if v >= 10 else f"{v:.2f}" if v >= 0.1 else f"{v:.1g}"
        dark = np.isfinite(v) and abs(math.log10(v)) > 0.6 * span
        ax.text(j, i, text, ha="center", va="center", fontsize=7, color="white" if dark else "black")
    ax.set_xticks(np.arange(len(columns)), columns, rotation=35, ha="right")
    ax.set_yticks(np.arange(len(rows)), [f"{r['agent']} ({r['kind']})" for r in rows])
    ax.axvline(len(columns) - len(scen) - 0.5, color="k", lw=1.5)
    ticks = [t for t in (0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0) if abs(math.log10(t)) <= span]
    bar = fig.colorbar(image, ax=ax, ticks=[math.log10(t) for t in ticks], fraction=0.03, pad=0.02)
    bar.ax.set_yticklabels([f"{t:g}" for t in ticks])
    bar.set_label("score J(MRAC)/J(agent), log scale")
    ax.set_title("Scores per scenario (MRAC = 1; higher is better; grey: n/a)")
    fig.tight_layout()
    return _save(fig, path)


def _sweep_runs(board: Board) -> list[tuple[str, ScenarioRun]]:
    return [(a.name, r) for a in board.agents if isinstance(r := a.runs.get("mass-sweep"), ScenarioRun)]


#: Agents per row of the step-envelope figure (each agent gets a position and a tilt panel).
_ENVELOPE_COLUMNS = 4


def plot_step_envelopes(board: Board, path: Path) -> Path | None:
    """Per agent: cart position and tilt of the 1 m step at every rider mass, with their envelope.

    Agents fill a grid of :data:`_ENVELOPE_COLUMNS` columns, two panel rows (x, θ) per agent row;
    one legend entry per rider mass (its first seed), since the seeds of a mass share its colour.
    """
    runs = _sweep_runs(board)
    if not runs:
        return None
    n_cols = min(_ENVELOPE_COLUMNS, len(runs))
    n_rows = math.ceil(len(runs) / n_cols)
    fig, axes = plt.subplots(2 * n_rows, n_cols, figsize=(4.4 * n_cols, 5.6 * n_rows), squeeze=False, sharex=True)
    for j, (name, run) in enumerate(runs):
        eps = [e for e in run.episodes if e.spec.condition.startswith("step")]
        masses = [e.spec.rider_mass for e in eps]
        colours = _mass_colours(masses)
        falls = sum(e.trajectory.fell for e in eps)
        grid_row, col = divmod(j, n_cols)
        for row, (idx, label) in enumerate(((0, "cart position x (m)"), (2, "tilt θ (rad)"))):
            ax = axes[2 * grid_row + row, col]
            t_common = eps[0].trajectory.time if eps else np.zeros(0)
            stack = []
            labelled: set[float] = set()
            for e, c in zip(eps, colours, strict=True):
                tr = e.trajectory
                mass = e.spec.rider_mass
                ax.plot(
                    tr.time,
                    tr.state[:, idx],
                    "-" if e.spec.in_training_range else "--",
                    color=c,
                    lw=1.0,
                    label=None if mass in labelled else f"{mass:g} kg" + ("" if e.spec.in_training_range else " (out)"),
                )
                labelled.add(mass)
                if not tr.fell and tr.time.size == t_common.size:
                    stack.append(tr.state[:, idx])
            if stack:
                s = np.stack(stack)
                ax.fill_between(t_common, s.min(0), s.max(0), color="grey", alpha=0.25, lw=0, label="envelope")
            if row == 0:
                ax.axhline(1.0, color="k", lw=0.6, ls=":")
                ax.set_title(f"{name}: 1 m step" + (f" ({falls} of {len(eps)} fell)" if falls else ""), fontsize=10)
                if j == 0:
                    ax.legend(fontsize=6, ncol=2)
            else:
                ax.set_xlabel("time (s)")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
    for j in range(len(runs), n_rows * n_cols):
        grid_row, col = divmod(j, n_cols)
        axes[2 * grid_row, col].set_visible(False)
        axes[2 * grid_row + 1, col].set_visible(False)
    fig.tight_layout()
    return _save(fig, path)


def plot_mass_sweep(board: Board, path: Path) -> Path | None:
    """Tracking cost J against rider mass for the step and the sine, training range shaded, falls marked."""
    runs = _sweep_runs(board)
    if not runs:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(14, 4.5))
    for ax, kind in zip(axes, ("step", "sine"), strict=True):
        ax.axvspan(TRAINING_RANGE.low, TRAINING_RANGE.high, color="tab:green", alpha=0.1, label="training range")
        for k, (name, run) in enumerate(runs):
            eps = [e for e in run.episodes if e.spec.condition.startswith(kind)]
            masses = sorted({e.spec.rider_mass for e in eps})
            mean_j = [np.mean([float(e.metrics["J"]) for e in eps if e.spec.rider_mass == m]) for m in masses]
            (line,) = ax.plot(masses, mean_j, "o-", label=name, color=_agent_colour(k, len(runs)))
            fell = [m for m in masses if any(e.metrics["fell"] for e in eps if e.spec.rider_mass == m)]
            if fell:
                ax.plot(fell, [mean_j[masses.index(m)] for m in fell], "x", color=line.get_color(), ms=12, mew=2)
        ax.set_yscale("log")
        ax.set_xlabel("rider mass (kg)")
        ax.set_ylabel("tracking cost J (log)")
        sine = f"{SINE_AMPLITUDE:g} m {SLOW_SINE_OMEGA:g} rad/s sine"
        ax.set_title(f"Mass sweep, {'1 m step' if kind == 'step' else sine} (x = fell)")
        ax.grid(alpha=0.3, which="both")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center right", fontsize=8)
    fig.tight_layout(rect=(0, 0, 0.86, 1))
    return _save(fig, path)


@dataclass(frozen=True)
class BodeJob:
    """What one Bode figure needs (picklable, so a worker process can draw it).

    ``sine`` holds the ``sine`` scenario's finite empirical points as
    ``(ω, amplitude ratio, phase lag, tilt gain)``.
    """

    name: str
    report: FrequencyReport
    sine: tuple[tuple[float, float, float, float], ...]


def bode_job(board: Board, agent_index: int) -> BodeJob | None:
    """The :class:`BodeJob` of one agent, or ``None`` when it has no frequency curves."""
    a = board.agents[agent_index]
    rep = a.frequency
    if rep is None or not rep.points:
        return None
    points: list[tuple[float, float, float, float]] = []
    sine = a.runs.get("sine")
    if isinstance(sine, ScenarioRun):
        for e in sine.episodes:
            if math.isfinite(float(e.metrics["amplitude_ratio"])):
                points.append(
                    (
                        float(e.spec.reference.omega),  # type: ignore[attr-defined]
                        float(e.metrics["amplitude_ratio"]),
                        float(e.metrics["phase_lag"]),
                        float(e.metrics["tilt_gain"]),
                    )
                )
    return BodeJob(a.name, rep, tuple(points))


def plot_bode(board: Board, agent_index: int, path: Path) -> Path | None:
    """Bode overlay of T_x and T_θ across rider masses for one agent, with the empirical sine response."""
    job = bode_job(board, agent_index)
    return None if job is None else draw_bode(job, path)


def draw_bode(job: BodeJob, path: Path) -> Path:
    """Draw and write the Bode figure of ``job`` (see :func:`plot_bode`)."""
    rep = job.report
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
    masses = [p.rider_mass for p in rep.points]
    colours = _mass_colours(masses)
    drawn = [False, False]
    for p, c in zip(rep.points, colours, strict=True):
        style = "-" if p.in_training_range else "--"
        label = f"{p.rider_mass:g} kg" + ("" if p.in_training_range else " (out)") + ("" if p.stable else " UNSTABLE")
        lw = 1.2 if p.stable else 0.6
        for col, (mag, ph) in enumerate(((p.magnitude_x, p.phase_x), (p.magnitude_theta, p.phase_theta))):
            if mag is None or ph is None or not np.any(mag):  # T ≡ 0 has no magnitude in dB to draw
                continue
            drawn[col] = True
            axes[0, col].semilogx(rep.omega, 20 * np.log10(np.maximum(mag, 1e-12)), style, color=c, lw=lw, label=label)
            axes[1, col].semilogx(rep.omega, ph, style, color=c, lw=lw)
    if job.sine:
        om = [q[0] for q in job.sine]
        ratio = [q[1] for q in job.sine]
        lag = [q[2] for q in job.sine]
        tg = [q[3] for q in job.sine]
        # Draw each simulated phase on the branch (±360°) nearest the linear curve at the nominal mass.
        nominal = min(rep.points, key=lambda p: abs(p.rider_mass - 100.0))
        phase = -np.asarray(lag)
        if nominal.phase_x is not None:
            curve = np.interp(om, rep.omega, nominal.phase_x)
            phase = phase + 360.0 * np.round((curve - phase) / 360.0)
        axes[0, 0].semilogx(om, 20 * np.log10(ratio), "kD", ms=6, label="simulated sine (100 kg)")
        axes[1, 0].semilogx(om, phase, "kD", ms=6)
        axes[0, 1].semilogx(om, 20 * np.log10(tg), "kD", ms=6, label="simulated sine (100 kg)")
    axes[0, 0].set_title(f"{job.name}: T(r → x) across masses ({rep.source})")
    axes[0, 1].set_title(f"{job.name}: T(r → θ) across masses")
    axes[0, 0].set_ylabel("|T_x| (dB)")
    axes[0, 1].set_ylabel("|T_θ| (dB, rad/m)")
    axes[1, 0].set_ylabel("phase (deg)")
    axes[1, 1].set_ylabel("phase (deg)")
    for ax in axes.flat:
        ax.grid(alpha=0.3, which="both")
    for ax in axes[1]:
        ax.set_xlabel("ω (rad/s)")
    unstable = "" if any(p.stable for p in rep.points) else "\n(and the closed loop is unstable at every mass)"
    for col, signal in enumerate(("x", "θ")):
        if not drawn[col]:
            axes[0, col].set_xscale("log")
            axes[0, col].set_xlim(rep.omega[0], rep.omega[-1])
            axes[0, col].text(
                0.5, 0.5, f"T(r → {signal}) ≡ 0 at every mass:\nthe controller does not use r" + unstable,
                transform=axes[0, col].transAxes, ha="center", va="center",
            )  # fmt: skip
    for ax, kwargs in ((axes[0, 0], {"ncol": 2}), (axes[0, 1], {"loc": "lower left"})):
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, **kwargs)
    fig.tight_layout()
    return _save(fig, path)


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)


def write_plots(board: Board, out: Path, pool: Executor | None = None) -> list[Path]:
    """Write every plot of ``board`` into ``out``; return the paths written (always in the same order).

    With ``pool`` (:func:`eval.pool.executor`) the Bode figures are drawn in its workers while this
    process draws the board-wide figures.
    """
    jobs = [(j, out / f"bode_{_slug(a.name)}.png") for i, a in enumerate(board.agents) if (j := bode_job(board, i))]
    futures = [pool.submit(draw_bode, j, p) for j, p in jobs] if pool is not None else []
    paths: list[Path | None] = [
        plot_scores(board, out / "scores.png"),
        plot_step_envelopes(board, out / "step_envelopes.png"),
        plot_mass_sweep(board, out / "mass_sweep.png"),
    ]
    if pool is not None:
        paths.extend(f.result() for f in futures)
    else:
        paths.extend(draw_bode(j, p) for j, p in jobs)
    return [p for p in paths if p is not None]
