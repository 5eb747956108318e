"""segway-sweep on the local backend: run artefacts, trial.json, agreement with the leaderboard, resume, retry."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from sweep_helpers import SweepRun, run_cli, table

from sweep.cli import main
from sweep.runner import SweepSpec, run_sweep
from sweep.stats import iqm, stratified_bootstrap_ci
from sweep.trials import Family, read_trial


def _trial_dirs(out: Path) -> list[Path]:
    return sorted(p for p in (out / "trials").iterdir() if p.is_dir())


@pytest.mark.slow
def test_local_sweep_writes_run_artefacts_and_done_trials(local_sweep: SweepRun) -> None:
    assert local_sweep.code == 0
    dirs = _trial_dirs(local_sweep.out)
    assert [d.name.rsplit("-", 1)[1] for d in dirs] == ["seed0", "seed1"]
    family_id = local_sweep.document["families"][0]["family"]["family_id"]
    assert all(d.name.startswith(f"{family_id}-") for d in dirs)
    for d in dirs:
        for name in ("model.zip", "vecnormalize.pkl", "run.json", "config.yaml", "trial.json"):
            assert (d / name).is_file(), f"{d.name}/{name}"
        record = read_trial(d)
        assert record is not None and record["status"] == "done" and len(record["attempts"]) == 1
        run = json.loads((d / "run.json").read_text())
        assert run["seed"] == record["seed"] and run["timesteps"] >= 256
        assert set(record["evaluation"]) == {"step", "push"}
    for name in ("sweep.md", "sweep.json", "sweep.png"):
        assert (local_sweep.out / name).is_file()
    lines = table(local_sweep.stdout)
    assert len(lines) == 2 + 3  # header, rule, the family, lqr, mrac
    assert (local_sweep.out / "sweep.md").read_text().count(lines[2]) == 1


#: Agreement asked of two processes' scores of the same cells (float32 kernels differ across CPUs).
_REL = 1e-6


@pytest.mark.slow
def test_trial_scores_are_the_leaderboards(local_sweep: SweepRun) -> None:
    """Each trial's score is what the shared evaluator's leaderboard gives its run directory.

    To rel 1e-6, not bit for bit: the trial was scored in another process, and a policy's float32
    forward pass may take other torch / BLAS kernels there (other CPUs differ by ~1e-10 relative).
    Any real mismatch (other seeds, episodes or normalisation) moves a score by far more.
    """
    from agents import SB3Agent
    from eval.leaderboard import run_leaderboard

    d = _trial_dirs(local_sweep.out)[1]
    record = read_trial(d)
    assert record is not None
    board = run_leaderboard(
        [SB3Agent.load(d, name=d.name), "lqr"], ["step", "push"], episodes=1, frequency=False, progress=False
    )
    rows = {r["agent"]: r for r in board.document["rows"]}
    assert record["score"] == pytest.approx(rows[d.name]["score"], rel=_REL)
    for s in ("step", "push"):
        assert record["evaluation"][s]["score"] == pytest.approx(rows[d.name]["scenarios"][s]["score"], rel=_REL)
    baselines = {b["name"]: b for b in local_sweep.document["baselines"]}
    assert baselines["lqr"]["score"] == pytest.approx(rows["lqr"]["score"], rel=_REL)
    # One seed: the headline is the board's score itself, with no (zero-width) interval.
    assert baselines["lqr"]["iqm"] == pytest.approx(rows["lqr"]["score"], rel=_REL)
    assert baselines["lqr"]["iqm_ci"] is None and baselines["lqr"]["kind"] == "classical"
    assert baselines["mrac"]["kind"] == "reference"
    assert baselines["mrac"]["score"] == 1.0


@pytest.mark.slow
def test_aggregate_is_the_iqm_of_the_trials(local_sweep: SweepRun) -> None:
    family = local_sweep.document["families"][0]
    records = [read_trial(d) for d in _trial_dirs(local_sweep.out)]
    matrix = np.array([[r["evaluation"][s]["score"] for s in ("step", "push")] for r in records if r])
    geometric = np.exp(np.log(matrix).mean(axis=1))  # each seed's leaderboard score: geometric mean over scenarios
    assert family["iqm"] == pytest.approx(iqm(geometric))
    assert family["iqm_ci"] == pytest.approx(list(stratified_bootstrap_ci(geometric)))
    assert family["per_scenario"]["step"]["iqm"] == pytest.approx(iqm(matrix[:, 0]))
    overall = sorted(r["score"] for r in records if r)
    assert family["min"] == pytest.approx(overall[0]) and family["max"] == pytest.approx(overall[-1])
    assert family["seeds_scored"] == 2 and family["seeds_failed"] == []


@pytest.mark.slow
def test_resume_skips_done_trials_and_only_evaluates_a_trained_one(local_sweep: SweepRun, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    shutil.copytree(local_sweep.out, out)
    first, second = _trial_dirs(out)
    before = (first / "trial.json").read_text()
    run_json = (second / "run.json").read_text()
    (second / "trial.json").unlink()  # interrupted after training, before the evaluation was recorded
    again = run_cli(out, "inline")
    assert again.code == 0
    assert again.document["manifest"]["trials_skipped_as_done"] == [first.name]
    assert again.document["manifest"]["trials_run"] == [second.name]
    assert (first / "trial.json").read_text() == before  # untouched
    assert (second / "run.json").read_text() == run_json  # not trained again
    record = read_trial(second)
    assert record is not None and record["status"] == "done" and record["trained_this_attempt"] is False
    assert table(again.stdout) == table(local_sweep.stdout)
    # a third run has nothing left to do
    third = run_cli(out, "inline")
    assert third.document["manifest"]["trials_run"] == []
    assert table(third.stdout) == table(local_sweep.stdout)


def _one_trial_spec() -> SweepSpec:
    overrides = {"n_timesteps": 128, "n_envs": 2, "n_steps": 64, "batch_size": 64, "n_epochs": 1, "eval_freq": 0}
    return SweepSpec((Family("ppo", "Segway-v0", overrides),), (3,), ("step",), episodes=1)


def test_a_crashing_trial_is_retried_once_and_recorded(tmp_path: Path) -> None:
    spec = _one_trial_spec()
    trial_id = f"{spec.families[0].family_id}-seed3"
    lines: list[str] = []
    result = run_sweep(spec, tmp_path, backend="inline", inject_failures={trial_id: 1}, log=lines.append)
    assert result.failed == []
    record = result.records[0]
    assert record["status"] == "done"
    assert [a["status"] for a in record["attempts"]] == ["failed", "done"]
    assert "InjectedFailure" in record["attempts"][0]["error"] and "Traceback" in record["attempts"][0]["traceback"]
    assert any("retrying 1 failed trial" in line and trial_id in line for line in lines)


def test_a_trial_failing_twice_is_reported_not_dropped_and_resumes_later(tmp_path: Path) -> None:
    from sweep.report import write_report

    spec = _one_trial_spec()
    trial_id = f"{spec.families[0].family_id}-seed3"
    result = run_sweep(spec, tmp_path, backend="inline", inject_failures={trial_id: 2})
    assert result.failed == [trial_id]
    assert read_trial(tmp_path / "trials" / trial_id)["status"] == "failed"  # type: ignore[index]
    document = write_report(result, tmp_path, plot=False)
    family = document["families"][0]
    assert family["seeds_failed"] == [3] and family["iqm"] is None
    assert family["trials"][0]["error"].startswith("InjectedFailure")
    assert "seed 3" in (tmp_path / "sweep.md").read_text()
    # run again without the fault: the failed trial is attempted again (attempt 3) and finishes
    result = run_sweep(spec, tmp_path, backend="inline")
    record = result.records[0]
    assert record["status"] == "done" and len(record["attempts"]) == 3


def test_cli_errors_name_the_problem(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--seeds", "0", "--out", str(tmp_path)]) == 2
    assert "--algos" in capsys.readouterr().err
    assert main(["--algos", "ppo", "--seeds", "0", "--scenarios", "stpe", "--out", str(tmp_path)]) == 2
    assert "stpe" in capsys.readouterr().err
    assert main(["--algos", "ppo", "--seeds", "0", "--hyperparams", "learning_rat=1", "--out", str(tmp_path)]) == 2
    assert "learning_rat" in capsys.readouterr().err
    assert main(["--algos", "ppo", "--seeds", "0", "0", "--out", str(tmp_path)]) == 2
    assert "distinct" in capsys.readouterr().err
    assert main(["--algos", "ppo", "--seeds", "0", "--baselines", "lqrr", "--out", str(tmp_path)]) == 2
    assert "lqrr" in capsys.readouterr().err


def test_grid_makes_one_family_per_combination() -> None:
    from sweep.cli import build_parser, families_from_args

    args = build_parser().parse_args(
        ["--algos", "ppo", "--seeds", "0", "--grid", "learning_rate=1e-3,3e-4", "n_epochs=5,10", "--out", "x"]
    )
    families = families_from_args(args)
    assert len(families) == 4 and len({f.family_id for f in families}) == 4
    assert {(f.overrides["learning_rate"], f.overrides["n_epochs"]) for f in families} == {
        (1e-3, 5),
        (1e-3, 10),
        (3e-4, 5),
        (3e-4, 10),
    }


def test_zoo_families_follow_the_zoo_recipe() -> None:
    from sweep.cli import build_parser, families_from_args
    from train.zoo import ZOO

    families = families_from_args(
        build_parser().parse_args(["--zoo", "--seeds", "0", "--timesteps", "500", "--out", "x"])
    )
    sb3_entries = [e for e in ZOO if e.trainer != "train.ars"]  # train.ars entries are no SB3 runs
    assert sb3_entries
    assert [f.name for f in families] == [e.name for e in sb3_entries]
    for family, entry in zip(families, sb3_entries, strict=True):
        assert (family.algo, family.env_id) == (entry.algo, entry.env_id)
        assert family.config().n_timesteps == 500


def test_ray_backend_without_ray_says_how_to_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    code = main(["--algos", "ppo", "--seeds", "0", "--backend", "ray", "--scenarios", "step", "--out", str(tmp_path)])
    assert code == 2
    assert 'pip install "segway-gym[ray]"' in capsys.readouterr().err
    assert not (tmp_path / "trials").exists()


@pytest.mark.slow
def test_resume_refuses_a_trial_trained_with_another_config(local_sweep: SweepRun, tmp_path: Path) -> None:
    import yaml

    out = tmp_path / "sweep"
    shutil.copytree(local_sweep.out, out)
    first = _trial_dirs(out)[0]
    cfg = yaml.safe_load((first / "config.yaml").read_text())
    cfg["hyperparams"]["gamma"] = 0.5  # as if the YAML defaults had changed since the trial was trained
    (first / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    with pytest.raises(ValueError, match=r"different configuration.*\['hyperparams'\].*new --out"):
        run_sweep(
            SweepSpec(
                (Family("ppo", "Segway-v0", local_sweep.document["families"][0]["family"]["overrides"]),),
                (0, 1),
                ("step", "push"),
                episodes=1,
                baselines=("lqr",),
            ),
            out,
            backend="inline",
        )


@pytest.mark.slow
def test_a_worker_that_dies_is_reported_and_retried(tmp_path: Path) -> None:
    spec = _one_trial_spec()
    trial_id = f"{spec.families[0].family_id}-seed3"
    result = run_sweep(spec, tmp_path, backend="local", workers=1, inject_crashes={trial_id: 1})
    record = result.records[0]
    assert record["status"] == "done" and result.failed == []
    assert [a["status"] for a in record["attempts"]] == ["failed", "done"]
    assert "worker lost" in record["attempts"][0]["error"]
    with pytest.raises(ValueError, match="inject_crashes"):
        run_sweep(spec, tmp_path, backend="inline", inject_crashes={trial_id: 1})


def test_sanity_probes_and_the_reference_are_not_labelled_classical() -> None:
    from sweep.report import _kind

    assert [_kind(a) for a in ("balance-only", "zero-force", "mrac", "lqr")] == [
        "sanity", "sanity", "reference", "classical",
    ]  # fmt: skip
