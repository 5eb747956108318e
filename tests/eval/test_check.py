"""segway-eval --check: each broken agent fails the check that names its fault; good agents pass."""

from __future__ import annotations

import pytest

from eval.check import check_agent
from eval.cli import eval_main


def _statuses(spec: str) -> dict[str, str]:
    return {c.name: c.status for c in check_agent(spec).checks}


@pytest.mark.parametrize("spec", ["lqr", "kalman-lqr", "mrac", "faulty_agents:make_good"])
def test_good_agents_pass(spec: str) -> None:
    report = check_agent(spec)
    assert report.ok, report.text()
    assert [c.name for c in report.checks] == [
        "build", "env_id", "call", "shape", "values", "deterministic", "batch", "closed loop", "episode_start", "speed",
    ]  # fmt: skip


@pytest.mark.parametrize(
    ("spec", "check", "status"),
    [
        ("faulty_agents:RaisingAgent", "call", "FAIL"),
        ("faulty_agents:NaNAgent", "values", "FAIL"),
        ("faulty_agents:FlatAgent", "shape", "warn"),
        ("faulty_agents:NoisyAgent", "deterministic", "FAIL"),
        ("faulty_agents:ForgetfulAgent", "episode_start", "FAIL"),
        ("nosuch-agent", "build", "FAIL"),
    ],
)
def test_each_fault_is_named(spec: str, check: str, status: str) -> None:
    assert _statuses(spec)[check] == status


def test_a_forgetful_agent_passes_everything_else() -> None:
    statuses = _statuses("faulty_agents:ForgetfulAgent")
    assert [k for k, v in statuses.items() if v != "ok"] == ["episode_start"]


def test_the_command_prints_the_report_and_exits_1_on_a_failure(capsys: pytest.CaptureFixture[str]) -> None:
    assert eval_main(["--check", "faulty_agents:ForgetfulAgent"]) == 1
    out = capsys.readouterr().out
    assert "FAIL  episode_start" in out and "reset the state where episode_start is true" in out
    assert eval_main(["--check", "lqr"]) == 0
    assert "lqr: ready for the board" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        eval_main(["--agent", "lqr"])  # without --check, --scenario and --out are still required
    assert "--scenario, --out (or --check AGENT)" in capsys.readouterr().err
