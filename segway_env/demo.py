"""``segway-demo``: a short rollout of ``Segway-v0`` with random actions, printed as a table."""

from __future__ import annotations

import argparse

import gymnasium as gym

import segway_env  # noqa: F401 - registers the ids


def rollout(env_id: str, seed: int) -> tuple[int, float, float, bool]:
    """One episode of uniformly random actions; returns (steps, return, rider mass kg, fell)."""
    env = gym.make(env_id)
    env.action_space.seed(seed)
    _, info = env.reset(seed=seed)
    total, steps, fell = 0.0, 0, False
    while True:
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        total += float(reward)
        steps += 1
        if terminated or truncated:
            fell = terminated
            break
    env.close()
    return steps, total, info["rider_mass"], fell


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=3, help="episodes per env id")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    print(f"{'env':<20}{'seed':>6}{'steps':>7}{'return':>10}{'rider kg':>10}  end")
    for env_id in ("Segway-v0", "SegwayMeasured-v0"):
        for seed in range(args.seed, args.seed + args.episodes):
            steps, ret, mass, fell = rollout(env_id, seed)
            end = "fell / left track" if fell else "time limit"
            print(f"{env_id:<20}{seed:>6}{steps:>7}{ret:>10.2f}{mass:>10.1f}  {end}")
    print("Random actions cannot balance the rider: every episode ends in a fall within about a second.")


if __name__ == "__main__":
    main()
