"""Training throughput: rfppo-train's PPO against Stable-Baselines3's PPO on the same rfppo env
(TFTAVectorEnv, 32 envs, key points off), same network sizes (4 layers of 64), rollout length
(64), epochs (4) and minibatch size (512), the same number of torch threads (--threads, default 1), same machine, one run: env
steps per second including the updates. Prints one JSON object.

Steady-state throughput (the target) counts the updates after the first --warmup ones, for
both trainers; rfppo-train's first updates include torch.compile's one-off compilation, which
is reported on its own, with the end-to-end rate of the whole run beside it.
    python tools/bench/bench_train.py [--updates 60] [--warmup 10] [--no-compile]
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
    parser.add_argument("--updates", type=int, default=60, help="updates timed after the warm-up")
    parser.add_argument("--warmup", type=int, default=10, help="updates before the timing starts")
    parser.add_argument("--no-compile", action="store_true", help="rfppo-train's eager update")
    parser.add_argument("--threads", type=int, default=1, help="torch threads, for both trainers")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    n_envs, n_steps, epochs, minibatch = 32, 64, 4, 512
    batch = n_envs * n_steps
    total_updates = args.warmup + args.updates
    steps = total_updates * batch

    cfg = train.make_config("shaped", num_envs=n_envs, num_steps=n_steps, update_epochs=epochs,
                            num_minibatches=batch // minibatch, hidden=64, total_steps=steps, key_points=False,
                            eval_every=0, checkpoint_every=0, torch_threads=args.threads, compile=not args.no_compile)
    with tempfile.TemporaryDirectory() as out:
        trainer = train.Trainer(cfg, out)
        t0 = time.perf_counter()
        trainer.train(progress=False)
        ours_total = time.perf_counter() - t0
        times = [row["time_s"] for row in trainer.history]
    ours = args.updates * batch / (times[-1] - times[args.warmup - 1])
    # the warm-up updates beyond what steady-state updates take: compilation and first-call costs
    ours_startup = times[args.warmup - 1] - args.warmup * (times[-1] - times[args.warmup - 1]) / args.updates

    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    class RolloutClock(BaseCallback):
        def __init__(self):
            super().__init__()
            self.starts: list[float] = []

        def _on_rollout_start(self) -> None:
            self.starts.append(time.perf_counter())

        def _on_step(self) -> bool:
            return True

    venv = rfppo.envs.to_sb3_vec_env(TFTAVectorEnv(n_envs))
    model = PPO("MlpPolicy", venv, n_steps=n_steps, batch_size=minibatch, n_epochs=epochs, device="cpu", seed=0,
                policy_kwargs={"net_arch": {"pi": [64, 64, 64], "vf": [64, 64, 64]}}, verbose=0)
    clock = RolloutClock()
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps, callback=clock)
    t_end = time.perf_counter()
    sb3_total = t_end - t0
    # rollout k starts after update k - 1: updates warmup .. end span starts[warmup] .. t_end
    sb3 = args.updates * batch / (t_end - clock.starts[args.warmup])
    ratio = ours / sb3
    print(json.dumps({
        "benchmark": "training_throughput", "num_envs": n_envs, "rollout": n_steps, "epochs": epochs,
        "minibatch": minibatch, "warmup_updates": args.warmup, "timed_updates": args.updates,
        "compile": cfg.compile, "torch_threads": args.threads,
        "rfppo_train_steps_per_s": ours, "sb3_ppo_steps_per_s": sb3, "ratio": ratio,
        "rfppo_train_startup_s": ours_startup,
        "end_to_end": {"env_steps": steps, "rfppo_train_s": ours_total, "sb3_ppo_s": sb3_total,
                       "ratio": sb3_total / ours_total},
        "targets": {"min_ratio": 3.0}, "meets_targets": bool(ratio >= 3.0),
        "machine": {"cpu_count": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                    "torch": torch.__version__, "rfppo": rfppo.__version__}}, indent=2))


if __name__ == "__main__":
    main()
