"""``python -m benchmarks``: run every measurement, print the report and write ``BENCHMARKS.md``."""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence

from benchmarks.external import LeaderboardResult, machine_info, measure_compile, measure_leaderboard
from benchmarks.mpc import MPCSolveResult, large_tilt_scenario, measure_mpc
from benchmarks.report import Results, render, render_subset, write_atomic
from benchmarks.suite import (
    measure_resets,
    measure_single,
    measure_under_load,
    measure_vector,
)
from benchmarks.training import measure_training


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; ``--quick`` shrinks every measurement to a smoke run (seconds, numbers not meaningful)."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    parser.add_argument(
        "--output", default=None, help="Markdown report to write (default BENCHMARKS.md; with --only, none)"
    )
    parser.add_argument("--quick", action="store_true", help="tiny sizes: checks that everything runs")
    parser.add_argument(
        "--no-leaderboard", action="store_true", help="skip the segway-leaderboard wall-time measurement"
    )
    parser.add_argument("--no-mpc", action="store_true", help="skip the MPC solve-time measurement")
    parser.add_argument("--no-load", action="store_true", help="skip the measurement with a busy process per core")
    parser.add_argument(
        "--leaderboard-timeout", type=float, default=150.0, help="stop segway-leaderboard after this many s"
    )
    parser.add_argument(
        "--only",
        default=None,
        help="a comma-separated subset of 'vector' (the vector-env table at 4096 envs) and 'load' (the table under "
        "load): measure and print only these, with their targets (a minute or two instead of the whole run)",
    )
    args = parser.parse_args(argv)
    command = "python -m benchmarks" + (" " + " ".join(argv if argv is not None else sys.argv[1:])).rstrip()
    if args.only is not None:
        return _subset(args.only, args.output, command.strip())
    start = time.perf_counter()
    machine = machine_info()
    machine["load_start"] = _load()

    def log(message: str) -> None:
        print(f"[{time.perf_counter() - start:6.1f} s] {message}", file=sys.stderr, flush=True)

    log("kernel compile time (fresh processes)")
    compile_s = measure_compile()
    if args.quick:
        log("single env (quick)")
        single = measure_single(steps=200, rounds=1)
        log("vector env (quick)")
        vector = measure_vector(sizes=(1, 8), env_steps=400, sync_env_steps=200, rounds=1)
        log("episode starts (quick)")
        resets = measure_resets(num_envs=64, steps=20)
        log("PPO and SAC (quick)")
        training = measure_training(sizes=(2,), ppo_steps=256, sac_steps=128, rounds=1)
    else:
        log("single env")
        single = measure_single()
        log("vector env")
        vector = measure_vector()
        log("episode starts")
        resets = measure_resets()
        log("PPO and SAC")
        training = measure_training()
    load = None
    if not args.no_load:
        log("vector env with a busy process per core")
        load = measure_under_load(num_envs=256, env_steps=2_000, rounds=1) if args.quick else measure_under_load()
    mpc: tuple[MPCSolveResult, ...] = ()
    if not args.no_mpc:
        log("MPC solve time (tilt, tilt-edge, heavy-step, large tilts)")
        # The board's scenarios where a constraint binds, and the benchmark's own large tilts.
        quick = 1 if args.quick else None
        mpc = (
            *(measure_mpc(name, episodes=quick) for name in ("tilt", "tilt-edge", "heavy-step")),
            measure_mpc(large_tilt_scenario()),
        )
    if args.no_leaderboard:
        board = LeaderboardResult(None, "skipped (--no-leaderboard)")
    else:
        log("segway-leaderboard")
        board = measure_leaderboard(timeout_s=args.leaderboard_timeout)
    machine["load_end"] = _load()
    text = render(
        Results(
            machine,
            single,
            vector,
            training,
            compile_s,
            board,
            command.strip(),
            time.perf_counter() - start,
            mpc,
            resets,
            load,
        )
    )
    print(text)
    output = args.output or "BENCHMARKS.md"
    write_atomic(output, text + "\n")
    log(f"wrote {output}")
    return 0


#: The sections ``--only`` can run.
SUBSETS = ("vector", "load")


def _subset(only: str, output: str | None, command: str) -> int:
    """Measure and print the sections named in ``only`` (:data:`SUBSETS`); write ``output`` if given."""
    names = [name.strip() for name in only.split(",") if name.strip()]
    unknown = [name for name in names if name not in SUBSETS]
    if unknown or not names:
        raise SystemExit(f"--only takes a comma-separated subset of {', '.join(SUBSETS)}, got {only!r}")
    load_start = _load()
    vector = measure_vector(sizes=(4096,)) if "vector" in names else None
    load = measure_under_load() if "load" in names else None
    text = render_subset(vector, load, command) + f"\nLoad average at start {load_start}, at end {_load()}.\n"
    print(text)
    if output is not None:
        write_atomic(output, text)
    return 0


def _load() -> str:
    if not hasattr(os, "getloadavg"):
        return "n/a"
    return "/".join(f"{v:.2f}" for v in os.getloadavg())


if __name__ == "__main__":
    raise SystemExit(main())
