"""Console scripts: ``segway-leaderboard`` (the project's main job) and ``segway-eval``.

``segway-leaderboard --out out/leaderboard`` runs every default agent on every scenario and writes
the board; ``segway-eval --agent NAME --scenario NAME --out DIR`` runs one agent (and MRAC, which
every score needs) on one scenario, or on ``all``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from baselines.protocol import Agent
from eval.cli_checks import int_option, prepare_output_dir
from eval.leaderboard import failures, run_leaderboard, write_board
from eval.registry import agent_names
from eval.scenarios import DEFAULT_SCENARIOS, SCENARIO_NAMES, get_scenario

__all__ = ["eval_main", "leaderboard_main"]


def _print_summary(document: dict[str, Any], out: str, plots: bool = True) -> None:
    rows = document["rows"]

    def cell(entry: dict[str, Any] | None) -> str:
        if entry is None or entry["score"] is None:
            return f"{'n/a':>7} {'':<12}"
        return f"{entry['score']:>7.3f} [{entry['score_ci'][0]:.2f}, {entry['score_ci'][1]:.2f}]"

    print(f"{'rank':>4}  {'agent':<16} {'kind':<11} {'env':<18} {'score':>7} {'95 % CI':<12}  fresh seeds")
    for i, r in enumerate(rows, 1):
        print(f"{i:>4}  {r['agent']:<16} {r['kind']:<11} {r['env_id']:<18} {cell(r)}  {cell(r.get('fresh'))}")
    versus = document.get("learned_vs_classical", {}).get("overall")
    if versus is not None:
        lo, hi = versus["ratio_ci"]
        print(
            f"best learned vs best classical: {versus['learned']} / {versus['classical']} = "
            f"{versus['ratio']:.3f} [{lo:.2f}, {hi:.2f}]"
        )
    print(
        f"wrote {out}/LEADERBOARD.md, leaderboard.csv, leaderboard.json, index.html"
        + (" and the PNG plots" if plots else "")
    )


def _animations(specs: Sequence[str | Agent], board: Any) -> dict[str, bytes]:
    """A short GIF per board row (the specs in the board's order: MRAC last when it was added)."""
    from eval.html import write_animations
    from eval.registry import REFERENCE_AGENT

    specs = list(specs) if REFERENCE_AGENT in specs else [*specs, REFERENCE_AGENT]
    return write_animations(specs, [a.name for a in board.agents])


def _exit_code(board: Any, prog: str) -> int:
    """1, with every reason printed, if an agent failed a run (its n/a on the board is not a score)."""
    failed = failures(board)
    for line in failed:
        print(f"{prog}: error: {line}", file=sys.stderr)
    if failed:
        print(
            f"{prog}: {len(failed)} run(s) failed and show n/a on the board; fix the agent's predict "
            "(segway-eval --check MODULE:FACTORY tests it) or leave it out",
            file=sys.stderr,
        )
    return 1 if failed else 0


def leaderboard_main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``segway-leaderboard``."""
    parser = argparse.ArgumentParser(
        prog="segway-leaderboard",
        description="Score every registered agent on every scenario against MRAC and write the leaderboard.",
    )
    parser.add_argument("--out", required=True, help="output folder (created); files are replaced atomically")
    parser.add_argument(
        "--agents",
        nargs="+",
        default=None,
        metavar="AGENT",
        help=f"agents: registered names, run directories, SB3 .zip files or module:attribute "
        f"(default: every registered agent, now {' '.join(agent_names())}; mrac is always added)",
    )
    parser.add_argument("--agent", action="append", default=[], metavar="AGENT", help="one more agent (repeatable)")
    parser.add_argument(
        "--scenarios",
        nargs="+",
        default=list(DEFAULT_SCENARIOS),
        metavar="NAME",
        help=f"scenarios, or 'all' (default: {' '.join(DEFAULT_SCENARIOS)}; the pymunk ones, "
        f"{' '.join(n for n in SCENARIO_NAMES if n not in DEFAULT_SCENARIOS)}, are opt-in)",
    )
    parser.add_argument(
        "--episodes",
        type=int_option("--episodes", 1),
        default=None,
        help="seeds per condition (default: each scenario's)",
    )
    parser.add_argument(
        "--fresh-seeds",
        type=int_option("--fresh-seeds", 0),
        default=None,
        metavar="K",
        help="also run every scenario on K fresh seeds per condition drawn at run time, disjoint from the published "
        "ones (default: a quarter of each scenario's seeds, at least 2; 0: none)",
    )
    parser.add_argument(
        "--fresh-entropy",
        type=int_option("--fresh-entropy", 0),
        default=None,
        help="the entropy to draw the fresh seeds from (default: the OS's; a board's manifest records it)",
    )
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    parser.add_argument("--no-frequency", action="store_true", help="skip the frequency analysis")
    parser.add_argument(
        "--no-animations", action="store_true", help="no per-agent animation in index.html (saves ~2 s per agent)"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.scenarios == ["all"]:
        args.scenarios = list(SCENARIO_NAMES)
    try:
        prepare_output_dir(args.out)  # before minutes of evaluation, not after
        for s in args.scenarios:
            get_scenario(s)
        specs = [*(agent_names() if args.agents is None else args.agents), *args.agent]
        board = run_leaderboard(
            specs,
            args.scenarios,
            episodes=args.episodes,
            frequency=not args.no_frequency,
            progress=not args.quiet,
            argv=["segway-leaderboard", *(sys.argv[1:] if argv is None else argv)],
            log=lambda m: print(m, file=sys.stderr),
            fresh_seeds="auto" if args.fresh_seeds is None else args.fresh_seeds,
            fresh_entropy=args.fresh_entropy,
        )
        animations = None if args.no_animations else _animations(specs, board)
        write_board(board, args.out, plots=not args.no_plots, animations=animations)
    except (ValueError, TypeError, FileNotFoundError, ImportError) as exc:
        print(f"segway-leaderboard: error: {exc}", file=sys.stderr)
        return 2
    _print_summary(board.document, args.out, plots=not args.no_plots)
    print(f"wall time {board.wall_time:.1f} s")
    return _exit_code(board, "segway-leaderboard")


def eval_main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``segway-eval``."""
    parser = argparse.ArgumentParser(
        prog="segway-eval",
        description="Evaluate one agent on one scenario (or all) against MRAC and write the results.",
    )
    parser.add_argument(
        "--check",
        metavar="AGENT",
        help="check an agent against the protocol (shapes, dtype, determinism, state handling, speed) and exit",
    )
    parser.add_argument(
        "--agent",
        help=f"a registered name ({', '.join(agent_names())}), an SB3 model file path/to/model.zip "
        "(optionally algo:path.zip) or module:attribute naming an object with predict()",
    )
    parser.add_argument("--scenario", help=f"one of {', '.join(SCENARIO_NAMES)}, or 'all'")
    parser.add_argument("--episodes", type=int_option("--episodes", 1), default=None, help="seeds per condition")
    parser.add_argument("--out", help="output folder (created)")
    parser.add_argument(
        "--video",
        metavar="FILE",
        help="write one episode of --scenario as a .gif (or .mp4) with the time, r and rider mass drawn, and exit",
    )
    parser.add_argument(
        "--video-episode", type=int_option("--video-episode", 0), default=0, help="which episode (default 0)"
    )
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.check is not None:
        from eval.check import check_agent

        report = check_agent(args.check)
        print(report.text())
        return 0 if report.ok else 1
    needed = ("agent", "scenario") if args.video is not None else ("agent", "scenario", "out")
    missing = [f"--{k}" for k in needed if getattr(args, k) is None]
    if missing:
        parser.error(f"the following arguments are required: {', '.join(missing)} (or --check AGENT)")
    if args.video is not None:
        from eval.video import write_video

        try:
            print(f"wrote {write_video(args.agent, args.scenario, args.video, episode=args.video_episode)}")
        except (ValueError, TypeError, FileNotFoundError, ImportError) as exc:
            print(f"segway-eval: error: {exc}", file=sys.stderr)
            return 2
        return 0
    try:
        prepare_output_dir(args.out)  # before minutes of evaluation, not after
        scenarios = list(SCENARIO_NAMES) if args.scenario == "all" else [get_scenario(args.scenario).name]
        board = run_leaderboard(
            [args.agent],
            scenarios,
            episodes=args.episodes,
            progress=not args.quiet,
            argv=["segway-eval", *(sys.argv[1:] if argv is None else argv)],
            log=lambda m: print(m, file=sys.stderr),
        )
        write_board(board, args.out, plots=not args.no_plots, title=f"segway-eval: {args.agent} on {args.scenario}")
    except (ValueError, TypeError, FileNotFoundError, ImportError) as exc:
        print(f"segway-eval: error: {exc}", file=sys.stderr)
        return 2
    _print_summary(board.document, args.out, plots=not args.no_plots)
    return _exit_code(board, "segway-eval")


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(leaderboard_main())
