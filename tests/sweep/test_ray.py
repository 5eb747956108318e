"""segway-sweep on a local Ray instance (``ray.init(num_cpus=2)``): the same aggregate as the local pool."""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

if os.environ.get("CI"):  # make test installs Ray (the dev extra): in CI a missing Ray fails, never skips
    ray = importlib.import_module("ray")
    importlib.import_module("ray.tune")
else:
    ray = pytest.importorskip("ray")
    pytest.importorskip("ray.tune")

sys.path.insert(0, str(Path(__file__).parent))

from sweep_helpers import SweepRun, run_cli, table

from sweep.grid import evaluate_grid

pytestmark = [pytest.mark.ray, pytest.mark.slow]  # each module starts a Ray instance (its own processes)


@pytest.fixture(scope="module")
def ray_instance() -> Iterator[None]:
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_ray_sweep_gives_the_local_aggregate(ray_instance: None, local_sweep: SweepRun, tmp_path: Path) -> None:
    on_ray = run_cli(tmp_path / "ray", "ray")
    assert on_ray.code == 0
    assert table(on_ray.stdout) == table(local_sweep.stdout)
    assert on_ray.document["families"] == local_sweep.document["families"]
    assert on_ray.document["baselines"] == local_sweep.document["baselines"]
    for d in sorted((tmp_path / "ray" / "trials").iterdir()):
        assert (d / "model.zip").is_file() and (d / "run.json").is_file() and (d / "trial.json").is_file()


def test_evaluation_grid_as_ray_tasks_matches_inline(ray_instance: None) -> None:
    agents, scenarios = ["lqr", "mrac", "pid"], ["step", "push", "noise"]
    inline = evaluate_grid(agents, scenarios, episodes=1, backend="inline")
    tasks = evaluate_grid(agents, scenarios, episodes=1, backend="ray")
    assert set(tasks) == {(a, s) for a in agents for s in scenarios}
    for key, cell in inline.items():
        assert tasks[key].costs == cell.costs and tasks[key].falls == cell.falls  # bit-identical
