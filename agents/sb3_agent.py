"""An :class:`baselines.Agent` backed by a stable-baselines3 model (PPO, SAC, TD3, RecurrentPPO).

A run directory written by ``segway-train`` (and every zoo entry) holds

- ``model.zip``: the SB3 model;
- ``vecnormalize.pkl``: the observation-normalisation statistics, if the run used ``VecNormalize``;
- ``run.json``: at least ``{"algo": ..., "env_id": ...}``; a residual policy's also
  ``"residual": {"law": "lqr-ff", "scale": s}`` and ``"kind": "hybrid"``.

The agent normalises observations with the saved statistics frozen (``training=False``, the
evaluation bug CleanRL-style scripts make and a shared evaluator exists to prevent), predicts
deterministically by default, and carries a recurrent policy's LSTM state in ``state``. A
residual policy (trained on ``SegwayTrain-v0`` with ``residual=...``) returns
``clip(a_base(o) + s · a_policy, −1, 1)`` (:class:`baselines.residual.ResidualLaw`, ``o`` the
``-v1`` observation the policy sees) and is a ``hybrid`` agent (its ``kind``), never ``learned``.
"""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.algorithms import ALGORITHMS, POLICY_MODULES, algorithm_class
from baselines.residual import ResidualLaw, residual_law

__all__ = ["AgentLoadError", "SB3Agent", "load_model", "model_algorithm", "run_directory_of"]


class AgentLoadError(ValueError):
    """A model file or run directory is missing, corrupt, or inconsistent."""


def _read_run(directory: Path) -> dict[str, Any]:
    path = directory / "run.json"
    if not path.is_file():
        raise AgentLoadError(f"{path} is missing: a run directory needs run.json with 'algo' and 'env_id'")
    try:
        run = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise AgentLoadError(f"{path} is not valid JSON ({exc}); re-create it or re-run segway-train") from exc
    for key in ("algo", "env_id"):
        if key not in run:
            raise AgentLoadError(f"{path} lacks the key {key!r}")
    if run["algo"] not in ALGORITHMS:
        raise AgentLoadError(f"{path}: algo must be one of {ALGORITHMS}, got {run['algo']!r}")
    return dict(run)


def model_algorithm(path: Path) -> str | None:
    """The algorithm that wrote the SB3 model file ``path`` (``None`` if its policy is not one of ours).

    Raises :class:`AgentLoadError` for a file that is not a complete SB3 zip archive (truncated
    downloads and interrupted copies fail here, not inside torch).
    """
    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            if not {"data", "policy.pth"} <= names:
                raise AgentLoadError(
                    f"{path} is incomplete or not an SB3 model (it lacks 'data' or 'policy.pth': a truncated copy?); "
                    "copy or download it again, or pass the model.zip that segway-train or SB3's model.save() wrote"
                )
            broken = archive.testzip()
            if broken is not None:
                raise AgentLoadError(
                    f"{path} is corrupt (member {broken!r} fails its CRC check); copy or download it again"
                )
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as exc:
        if isinstance(exc, AgentLoadError):
            raise
        raise AgentLoadError(
            f"{path} is not a loadable SB3 model: truncated or not a zip file ({type(exc).__name__}: {exc}); "
            "copy or download it again, or re-run segway-train"
        ) from exc
    policy = data.get("policy_class") if isinstance(data, dict) else None
    module = policy.get("__module__") if isinstance(policy, dict) else None
    return POLICY_MODULES.get(str(module))


def load_model(path: Path, algo: str, source: Path | str = "run.json") -> Any:
    """Load the SB3 model file ``path`` as ``algo``; a file written by another algorithm is a named error."""
    found = model_algorithm(path)
    if found is not None and found != algo:
        raise AgentLoadError(
            f"{source} names the algorithm {algo!r}, but {path} was written by {found!r}; "
            f'set "algo": "{found}" in run.json'
        )
    try:
        return algorithm_class(algo).load(path, device="cpu")
    except (zipfile.BadZipFile, EOFError, KeyError, ValueError, RuntimeError, pickle.UnpicklingError) as exc:
        raise AgentLoadError(f"{path} is not a loadable {algo} model ({type(exc).__name__}: {exc})") from exc
    except (AssertionError, TypeError, AttributeError) as exc:  # SB3's symptoms of a mismatched or damaged file
        raise AgentLoadError(
            f"{path} could not be loaded as {algo} ({type(exc).__name__}: {exc}); check run.json's algo and the file"
        ) from exc


def run_directory_of(path: Path) -> Path | None:
    """The run directory to load instead of the bare model file ``path``, if statistics lie beside it.

    A model trained with ``VecNormalize`` scores wrongly without its statistics, so a model file
    with ``vecnormalize*.pkl`` beside it is never loaded bare: ``DIR/model.zip`` with
    ``DIR/vecnormalize.pkl`` and ``DIR/run.json`` gives ``DIR`` (loaded with its statistics); any other
    such file is refused with the commands that load it correctly. ``None``: nothing beside it.
    """
    folder = path.parent
    # segway-train and checkpoints keep them beside the model; rl-zoo3 in <env id>/ beside <env id>.zip
    stats = sorted(folder.glob("vecnormalize*.pkl")) + sorted((folder / path.stem).glob("vecnormalize.pkl"))
    if not stats:
        return None
    if path.name == "model.zip" and (folder / "vecnormalize.pkl").is_file() and (folder / "run.json").is_file():
        return folder
    algo = model_algorithm(path) or "ppo"
    run = json.dumps({"algo": algo, "env_id": "Segway-v0"})
    if path.name == "model.zip" and (folder / "vecnormalize.pkl").is_file():  # only run.json is missing
        raise AgentLoadError(
            f"{path} has its normalisation statistics beside it (vecnormalize.pkl) but no run.json, so it cannot be "
            "loaded with them, and scored without them its numbers would be wrong. Write run.json, then load the "
            f"folder:\n  echo '{run}' > {folder}/run.json   # env_id: SegwayMeasured-v0 for a measured-output model\n"
            f"  segway-eval --agent {folder} ..."
        )
    match = [p for p in stats if p.name == "vecnormalize.pkl" or _same_steps(p, path)]
    pkl = match[0] if match else stats[0]
    raise AgentLoadError(
        f"{path} has observation-normalisation statistics beside it ({pkl.name}); scored without them its numbers "
        "would be wrong, and a bare model file cannot carry them. Load it as a run directory:\n"
        f"  mkdir -p {folder}/agent && cp {path} {folder}/agent/model.zip && cp {pkl} {folder}/agent/vecnormalize.pkl\n"
        f"  echo '{run}' > {folder}/agent/run.json   # env_id: SegwayMeasured-v0 for a measured-output model\n"
        f"  segway-eval --agent {folder}/agent ..."
    )


def _same_steps(pkl: Path, model: Path) -> bool:
    digits = "".join(c for c in model.stem if c.isdigit())
    return bool(digits) and digits == "".join(c for c in pkl.stem if c.isdigit())


#: The ids whose (``-v1`` state) observations a residual policy's base law reads.
_RESIDUAL_IDS = ("Segway-v1", "SegwayTrain-v0")


class SB3Agent:
    """A trained SB3 model as an agent; build it with :meth:`load`.

    Parameters
    ----------
    model : stable_baselines3 BaseAlgorithm
        The loaded model.
    env_id : str
        The env the model was trained on (``"Segway-v0"`` or ``"SegwayMeasured-v0"``).
    obs_normalizer : VecNormalize or None
        Frozen normalisation statistics, or ``None`` for raw observations.
    name : str
        Name on the leaderboard.
    history : int
        Steps of observation history the policy sees (0: none).
    formulation : str or None
        ``"Segway-v1"`` / ``"SegwayMeasured-v1"`` for a model trained on the learnable formulation:
        the agent runs on ``env_id`` (the ``-v0`` id) and maps each observation with
        :func:`segway_env.formulation.v1_features` before the policy sees it.
    residual : ResidualLaw or None
        The classical law the policy's action is added to (a ``-v1`` state model, no history):
        the agent returns ``residual.combine(o, a_policy)``; ``None``: the policy's action.
    """

    def __init__(
        self,
        model: Any,
        env_id: str,
        obs_normalizer: Any | None = None,
        name: str = "sb3",
        history: int = 0,
        formulation: str | None = None,
        residual: ResidualLaw | None = None,
    ) -> None:
        self.model = model
        self.env_id = env_id
        self.formulation = formulation
        self._observe: Any = None
        if formulation is not None:
            from segway_env.formulation import BASE_IDS

            if BASE_IDS.get(formulation) != env_id:
                raise ValueError(f"formulation {formulation!r} runs on {BASE_IDS.get(formulation)!r}, not {env_id!r}")
            self._observe = "state" if env_id == "Segway-v0" else "measured"
        self.obs_normalizer = obs_normalizer
        self.name = name
        self.history = history
        #: Training seed of this model and the recipe's other seeds (a multi-seed zoo entry; see :mod:`eval.seeds`).
        self.seed_label: str | None = None
        self.seed_variants: dict[str, SB3Agent] = {}
        #: Env steps and CPU minutes of its training (:func:`agents.budget.training_budget` of ``run.json``).
        self.training_budget: dict[str, float] | None = None
        self.recurrent = type(model).__name__ == "RecurrentPPO"
        if self.recurrent and history:
            raise ValueError("a recurrent policy with an observation history is not supported; use one or the other")
        if residual is not None and (history or self.recurrent or (formulation or env_id) not in _RESIDUAL_IDS):
            raise ValueError(
                f"residual={residual!r} needs a memoryless model on -v1 state observations (formulation 'Segway-v1' "
                f"or 'SegwayTrain-v0'), got env_id={env_id!r}, formulation={formulation!r}, history={history}"
            )
        self.residual = residual
        #: ``"hybrid"`` for a residual policy (:func:`eval.registry.agent_kind`); ``None``: the loader decides.
        self.kind: str | None = None if residual is None else "hybrid"

    @classmethod
    def load(cls, directory: str | Path, name: str | None = None) -> SB3Agent:
        """Load the agent of a run directory (see the module docstring); clear errors when files are bad."""
        directory = Path(directory)
        if not directory.is_dir():
            raise AgentLoadError(f"{directory} is not a directory; pass a segway-train --out folder or a zoo entry")
        run = _read_run(directory)
        model_path = directory / "model.zip"
        if not model_path.is_file():
            raise AgentLoadError(f"{model_path} is missing; the run saved no final model (see its checkpoints/)")
        model = load_model(model_path, run["algo"], source=directory / "run.json")
        normalizer = None
        vn_path = directory / "vecnormalize.pkl"
        if vn_path.is_file():
            try:
                with vn_path.open("rb") as f:
                    normalizer = pickle.load(f)
            except (pickle.UnpicklingError, EOFError, AttributeError, ValueError) as exc:
                raise AgentLoadError(f"{vn_path} is corrupt ({type(exc).__name__}: {exc})") from exc
            normalizer.training = False
            normalizer.norm_reward = False
        elif run.get("normalize", False):
            raise AgentLoadError(f"{vn_path} is missing but run.json says the model was trained with VecNormalize")
        expected = model.observation_space.shape
        import gymnasium as gym

        import segway_env  # noqa: F401 - registers the ids

        env_shape = gym.spec(run["env_id"]).kwargs.get("observe", "state")
        history = int(run.get("history", 0))
        dim = 6 if env_shape == "state" else 4
        if history:
            dim = history * (dim + 1)
        if expected != (dim,):
            raise AgentLoadError(
                f"{model_path} expects observations of shape {expected}, but {run['env_id']} with history={history} gives ({dim},)"
            )
        from segway_env.formulation import BASE_IDS

        try:
            residual = residual_law(run.get("residual"))
        except ValueError as exc:
            raise AgentLoadError(f"{directory / 'run.json'}: {exc}") from exc
        if run["env_id"] in BASE_IDS:  # trained on -v1: runs on the -v0 env, mapping what it observes
            agent = cls(
                model,
                BASE_IDS[run["env_id"]],
                normalizer,
                name or directory.name,
                history,
                formulation=run["env_id"],
                residual=residual,
            )
        else:
            agent = cls(model, run["env_id"], normalizer, name or directory.name, history=history, residual=residual)
        if "seed" in run:
            agent.seed_label = f"seed {run['seed']}"
        from agents.budget import training_budget

        agent.training_budget = training_budget(run)
        seeds = directory / "seeds"  # a multi-seed entry (train.ship): the recipe's other seeds
        for sub in sorted(seeds.iterdir() if seeds.is_dir() else []):
            variant = cls.load(sub, name=f"{agent.name} ({sub.name})")
            agent.seed_variants[variant.seed_label or sub.name] = variant
        return agent

    def predict(
        self,
        observation: NDArray[Any] | dict[str, NDArray[Any]],
        state: Any = None,
        episode_start: NDArray[Any] | None = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """Normalised action in [-1, 1], ``(n, 1)`` for ``(n, obs_dim)`` (``(1,)`` for one observation).

        Deterministic by default: the benchmark scores the policy's mean action. The recurrent
        policy's LSTM state, or the observation history of a history-based policy, travels in
        ``state`` and is reset where ``episode_start`` is true.
        """
        obs = np.asarray(observation, dtype=np.float32)
        if self._observe is not None:  # the -v1 observation of the -v0 one (segway_env.formulation)
            from segway_env.formulation import v1_features

            obs = v1_features(obs, self._observe)
        single = obs.ndim == 1
        batch = obs[None] if single else obs
        if self.history:
            return self._predict_history(batch, single, state, episode_start, deterministic)
        seen = batch  # the -v1 observation, before normalisation: what a residual's base law reads
        if self.obs_normalizer is not None:
            batch = self.obs_normalizer.normalize_obs(batch).astype(np.float32)
        if self.recurrent:
            starts = np.ones(len(batch), dtype=bool) if state is None else episode_start
            if starts is None:
                starts = np.zeros(len(batch), dtype=bool)
            action, state = self.model.predict(batch, state=state, episode_start=starts, deterministic=deterministic)
        else:
            action, _ = self.model.predict(batch, deterministic=deterministic)
            state = None
        action = np.clip(np.asarray(action, dtype=np.float32).reshape(len(batch), 1), -1.0, 1.0)
        if self.residual is not None:
            action = self.residual.combine(seen, action[:, 0])
        return (action[0] if single else action), state

    def _predict_history(
        self,
        batch: NDArray[np.float32],
        single: bool,
        state: Any,
        episode_start: NDArray[Any] | None,
        deterministic: bool,
    ) -> tuple[NDArray[np.float32], Any]:
        """The same history as :class:`segway_env.history.HistoryObservation` builds, kept in ``state``."""
        from segway_env.history import history_advance, history_features

        hist = history_advance(batch, self.history, state, episode_start)
        features = history_features(hist)
        if self.obs_normalizer is not None:
            features = self.obs_normalizer.normalize_obs(features).astype(np.float32)
        action, _ = self.model.predict(features, deterministic=deterministic)
        action = np.clip(np.asarray(action, dtype=np.float32).reshape(len(batch), 1), -1.0, 1.0)
        return (action[0] if single else action), (hist[0], hist[1], action)
