"""Training throughput: rfppo-train's PPO against Stable-Baselines3's PPO on the same rfppo env
(TFTAVectorEnv, 32 envs, key points off), same network sizes (4 layers of 64), rollout length
(64), epochs (4) and minibatch size (512), same machine, one run: env steps per second
including the updates. Prints one JSON object.   python tools/bench/bench_train.py [--updates 10]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time

import torch

import rfppo
from rfppo import train
from rfppo.envs import TFTAVectorEnv


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=10)
    args = parser.parse_args()
    torch.set_num_threads(1)
    n_envs, n_steps, epochs, minibatch = 32, 64, 4, 512
    steps = args.updates * n_envs * n_steps

    cfg = train.make_config("default", num_envs=n_envs, num_steps=n_steps, update_epochs=epochs,
                            num_minibatches=n_envs * n_steps // minibatch, hidden=64, total_steps=steps,
                            key_points=False, eval_every=0, checkpoint_every=0, torch_threads=1)
    with tempfile.TemporaryDirectory() as out:
        trainer = train.Trainer(cfg, out)
        t0 = time.perf_counter()
        trainer.train(progress=False)
        ours = steps / (time.perf_counter() - t0)

    from stable_baselines3 import PPO

    venv = rfppo.envs.to_sb3_vec_env(TFTAVectorEnv(n_envs))
    model = PPO("MlpPolicy", venv, n_steps=n_steps, batch_size=minibatch, n_epochs=epochs, device="cpu", seed=0,
                policy_kwargs={"net_arch": {"pi": [64, 64, 64], "vf": [64, 64, 64]}}, verbose=0)
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps)
    sb3 = steps / (time.perf_counter() - t0)
    print(json.dumps({"benchmark": "training_throughput", "env_steps": steps, "num_envs": n_envs,
                      "rfppo_train_steps_per_s": ours, "sb3_ppo_steps_per_s": sb3, "ratio": ours / sb3,
                      "targets": {"min_ratio": 3.0}, "meets_targets": bool(ours / sb3 >= 3.0),
                      "machine": {"cpu_count": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                                  "torch": torch.__version__, "rfppo": rfppo.__version__}}, indent=2))


if __name__ == "__main__":
    main()
