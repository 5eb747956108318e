"""The benchmark suite runs, reports every contender and ratio, and writes its report atomically."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from benchmarks.__main__ import main
from benchmarks.external import measure_leaderboard
from benchmarks.report import write_atomic
from benchmarks.suite import (
    RHS_NAME,
    RK4_NAME,
    SCALAR_NAME,
    SINGLE_IDS,
    VECTOR_NAMES,
    measure_resets,
    measure_single,
    measure_vector,
)
from benchmarks.timing import lqr_gain


def test_single_and_vector_measurements_cover_every_contender() -> None:
    single = measure_single(steps=30, rounds=1)
    assert set(single.step_us) == {*SINGLE_IDS, RHS_NAME, RK4_NAME, SCALAR_NAME} and all(
        v > 0 for v in single.step_us.values()
    )
    vector = measure_vector(sizes=(1, 3), env_steps=30, sync_env_steps=30, rounds=1)
    assert vector.sizes == (1, 3) and tuple(vector.sps) == VECTOR_NAMES and vector.threads >= 1
    for rates in vector.sps.values():
        assert set(rates) == {1, 3} and all(r is not None and r > 0 for r in rates.values())


def test_reset_share_counts_the_episode_starts() -> None:
    """Random actions on 64 rows for 40 steps: riders fall, so episodes start, and their time is part of the step."""
    r = measure_resets(num_envs=64, steps=40)
    assert r.resets_per_step > 0 and 0.0 < r.reset_ms < r.step_ms and 0.0 < r.share < 1.0


def test_lqr_gain_keeps_the_nominal_rider_up() -> None:
    """The benchmark's 'LQR actions' really balance: a 10 s episode without a fall."""
    import gymnasium as gym

    env = gym.make("Segway-v0", rider_mass_range=None, reference="step")
    obs, _ = env.reset(seed=0)
    k = lqr_gain()
    for _ in range(1000):
        err = obs[:4].astype(np.float64) - [obs[4], obs[5], 0.0, 0.0]
        obs, _, terminated, truncated, _ = env.step(np.clip([-(err @ k)], -1, 1).astype(np.float32))
        assert not terminated
    assert truncated


def test_bad_sizes_are_rejected() -> None:
    with pytest.raises(ValueError, match="steps must be an integer >= 1"):
        measure_single(steps=0)
    with pytest.raises(ValueError, match=r"sizes\[i\] must be an integer >= 1"):
        measure_vector(sizes=(0,))


def test_missing_leaderboard_is_reported_not_faked(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(shutil, "which", lambda name, path=None: None)
    result = measure_leaderboard()
    assert result.wall_s is None and result.note.startswith("n/a")


def test_write_atomic_replaces_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "B.md"
    write_atomic(target, "one")
    write_atomic(target, "two")
    assert target.read_text() == "two" and [p.name for p in tmp_path.iterdir()] == ["B.md"]


@pytest.mark.slow
def test_quick_run_writes_the_report_with_ratios(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "BENCHMARKS.md"
    assert main(["--quick", "--no-leaderboard", "--no-load", "--output", str(out)]) == 0
    text = out.read_text()
    assert text == capsys.readouterr().out
    for needle in (
        "CartPole-v1",
        "Pendulum-v1",
        "CartPoleVectorEnv",
        "SyncVectorEnv",
        "DummyVecEnv",
        "| SAC | 2 |",
        "| PPO | 2 |",
        "compile (empty cache): ",
        "the default `threads='auto'`",
        "## Episode starts: share of the step time",
        "## Under load\n\nNot measured in this run (`--no-load`).",
        "Episode starts at most 10% of the step time",
        "## Targets",
        "## MPC solve time: `MPCAgent` on evaluator episodes",
        "| `tilt v",
        "| `large-tilt v1` | 4 | 0 |",
        "QPs solved",
    ):
        assert needle in text
    assert "ratio to CartPole-v1" in text and "skipped (--no-leaderboard)" in text


def test_mpc_solve_time_measurement_counts_every_solve() -> None:
    """The structure of the MPC figure (not a timing threshold): one timed solve per QP row, consistent summary."""
    from benchmarks.mpc import measure_mpc
    from benchmarks.report import _mpc_lines

    res = measure_mpc("tilt", episodes=1)
    assert res.scenario.startswith("tilt v") and res.episodes == 6
    assert res.rows == 6 * 1000  # the MPC keeps every rider up from ±0.2, ±0.3, ±0.35 rad
    assert 0 < res.qps < res.rows and len(res.solve_ms) == res.qps and res.fallbacks == 0
    s = res.summary()
    assert 0.0 < s["median"] <= s["p95"] <= s["max"] and s["mean"] <= s["max"]
    assert s["per_row"] == pytest.approx(sum(res.solve_ms) / res.rows)
    table = "\n".join(_mpc_lines((res,)))
    assert f"| `{res.scenario}` | 6 | 0 | 6000 | {res.qps} | 0 | {res.inaccurate} |" in table and "QPs solved" in table


def test_mpc_measurement_on_large_tilts_keeps_every_rider() -> None:
    """Past the tilt from which the LQR falls backwards: every rider kept, no solve fell back."""
    from benchmarks.mpc import LARGE_TILTS, large_tilt_scenario, measure_mpc

    res = measure_mpc(large_tilt_scenario())
    assert res.episodes == len(LARGE_TILTS) and res.falls == 0 and res.fallbacks == 0
    assert res.rows == len(LARGE_TILTS) * 1000 and len(res.solve_ms) == res.qps > 0


def test_mpc_measurement_without_a_binding_constraint_reports_no_solve() -> None:
    from benchmarks.mpc import measure_mpc
    from benchmarks.report import _mpc_lines

    res = measure_mpc("step", episodes=1)
    assert res.qps == 0 and res.solve_ms == () and res.rows == 1000
    s = res.summary()
    assert s["per_row"] == 0.0 and all(np.isnan(s[k]) for k in ("mean", "median", "p95", "max"))
    assert "| n/a | n/a | n/a | n/a | 0.0000 |" in "\n".join(_mpc_lines((res,)))
    assert "Not measured" in "\n".join(_mpc_lines(()))


def test_mpc_measurement_of_a_kalman_row_counts_its_mpc() -> None:
    """A Kalman row that applies the MPC to its estimate: the counts are those of its MPC; a plain LQR is refused."""
    from benchmarks.mpc import measure_mpc

    res = measure_mpc("tilt-edge", episodes=1, agent="kalman-lqr-ff")
    assert res.episodes == 4 and res.rows == 4 * 1000 and res.falls == 0
    assert len(res.solve_ms) == res.qps + res.retries and res.qps > 0
    with pytest.raises(ValueError, match="does not plan with MPCAgent"):
        measure_mpc("step", episodes=1, agent="lqr")


def test_subset_report_judges_under_load_by_the_rounds_ratios() -> None:
    """--only's report: the vector and load tables and their targets; the load verdict uses auto / threads=1
    round by round (a median of the rounds' ratios), and misses when that median is below 0.95."""
    from benchmarks.report import render_subset
    from benchmarks.suite import LOAD_NAMES, LoadResult, VectorResult

    vector = VectorResult((4096,), {name: {4096: 1e6 * (i + 1)} for i, name in enumerate(VECTOR_NAMES)}, 5, 2)
    sps = dict(zip(LOAD_NAMES, (4e6, 3e6, 3.1e6, 1e6), strict=True))
    spread = {name: (0.5, 1.5) for name in LOAD_NAMES}
    met = render_subset(
        vector, LoadResult(4096, 2, "2.0", sps, 7, spread, (0.97, (0.9, 1.1)), (1.01, (0.8, 1.2))), "cmd"
    )
    assert "## Vector env" in met and "## Under load: 2 busy processes" in met and "(0.750; 0.50-1.50)" in met
    assert "0.97x its one-thread speed (median of the rounds' ratios; range 0.90-1.10; a second threads=1 env" in met
    assert "gives 1.01, 0.80-1.20), 0.750x CartPoleVectorEnv" in met
    assert met.rstrip().endswith("0.750x CartPoleVectorEnv, met.")
    missed = render_subset(
        None, LoadResult(4096, 2, "2.0", sps, 7, spread, (0.90, (0.8, 1.0)), (1.0, (0.9, 1.1))), "cmd"
    )
    assert "## Vector env" not in missed and "**missed**" in missed


def test_only_rejects_an_unknown_section() -> None:
    with pytest.raises(SystemExit, match="--only takes a comma-separated subset of vector, load, got 'single'"):
        main(["--only", "single"])
