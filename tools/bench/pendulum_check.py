"""Trainer check on a foreign task: rfppo-train's `pendulum` preset on Pendulum-v1 for 200 k steps,
then the mean return over 20 deterministic episodes (target >= -300; SB3's tuned PPO reaches about
-172 +- 104 at 100 k). Prints one JSON object.   python tools/bench/pendulum_check.py [--steps 200000]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time

import gymnasium as gym
import numpy as np

from rfppo import train


def evaluate(trainer: train.Trainer, episodes: int = 20, seed: int = 10_000) -> list[float]:
    env = gym.make("Pendulum-v1")
    returns = []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        total, done = 0.0, False
        while not done:
            a = trainer.deterministic_action(obs[None])
            obs, r, term, trunc, _ = env.step(trainer.env_action(a)[0])
            total += float(r)
            done = term or trunc
        returns.append(total)
    return returns


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    cfg = train.make_config("pendulum", total_steps=args.steps, seed=args.seed)
    with tempfile.TemporaryDirectory() as out:
        trainer = train.Trainer(cfg, out)
        t0 = time.perf_counter()
        trainer.train(progress=False)
        wall = time.perf_counter() - t0
    returns = evaluate(trainer)
    print(json.dumps({"benchmark": "pendulum_v1_check", "steps": args.steps, "seed": args.seed,
                      "train_wall_time_s": wall, "eval_episodes": len(returns),
                      "mean_return": float(np.mean(returns)), "std_return": float(np.std(returns)),
                      "target_mean_return": -300.0, "meets_target": bool(np.mean(returns) >= -300.0)}, indent=2))


if __name__ == "__main__":
    main()
