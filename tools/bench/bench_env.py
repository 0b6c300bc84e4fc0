"""Vector env throughput: rfppo's native TFTAVectorEnv (one C++ call per batch step, single
thread) vs gymnasium's SyncVectorEnv over the single env, random actions, same run; and the
resident memory per environment. Prints one JSON object.

    python tools/bench/bench_env.py [--steps 2000]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time

import gymnasium as gym
import numpy as np

import rfppo
from rfppo.envs import TFTAEnv, TFTAVectorEnv


REPEATS = 3  # best of three runs for each (this VM's timings vary by about +-15 %)


def best_rate(env, n: int, steps: int) -> float:
    """Env steps per second of `env` (n environments) over `steps` batch steps of random actions."""
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, n, 4)).astype(np.float32)
    env.step(actions[0])
    best = float("inf")
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for k in range(steps):
            env.step(actions[k])
        best = min(best, time.perf_counter() - t0)
    return n * steps / best


def rate_native(terrain, n: int, steps: int) -> float:
    return best_rate(TFTAVectorEnv(n, terrain, num_threads=1), n, steps)


def rate_sync(terrain, n: int, steps: int) -> float:
    return best_rate(gym.vector.SyncVectorEnv([lambda: TFTAEnv(terrain) for _ in range(n)]), n, steps)


MEMORY_PROBE = """
import os, sys
import numpy as np
import rfppo
from rfppo.envs import TFTAVectorEnv

def rss_kib():
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024

t = rfppo.Terrain.default()
n = int(sys.argv[1])
before = rss_kib()
env = TFTAVectorEnv(n, t)
env.reset(seed=0)
for _ in range(50):
    env.step(np.zeros((n, 4), np.float32))
print(before, rss_kib())
"""


def memory_kib(n: int) -> tuple[int, int]:
    """Resident memory (KiB) after loading the terrain, and after building n envs and stepping."""
    out = subprocess.run([sys.executable, "-c", MEMORY_PROBE, str(n)], capture_output=True, text=True, check=True)
    before, after = map(int, out.stdout.split())
    return before, after


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args()
    terrain = rfppo.Terrain.default()
    result: dict = {"benchmark": "vector_env_steps_per_second", "threads": 1, "action": "uniform random"}
    for n in (64, 512):
        steps = max(20, args.steps * 64 // n)
        native = rate_native(terrain, n, steps)
        sync = rate_sync(terrain, n, max(5, steps // 20))
        result[f"native_{n}_envs_steps_per_s"] = native
        result[f"sync_{n}_envs_steps_per_s"] = sync
        result[f"ratio_{n}_envs"] = native / sync
    mem = {n: memory_kib(n) for n in (1, 64, 512, 4096)}
    result["memory_kib"] = {str(n): {"terrain_loaded": b, "with_envs": a, "envs": a - b} for n, (b, a) in mem.items()}
    per_env = ((mem[4096][1] - mem[4096][0]) - (mem[64][1] - mem[64][0])) / (4096 - 64)
    result["memory_per_env_kib"] = per_env
    result["terrain_mib"] = terrain.heights.nbytes / 2**20
    result["targets"] = {"min_native_64_envs_steps_per_s": 500_000}
    result["meets_targets"] = bool(result["native_64_envs_steps_per_s"] >= 500_000 and per_env < 64)
    result["machine"] = {"cpu_count": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                         "python": platform.python_version(), "gymnasium": gym.__version__, "rfppo": rfppo.__version__}
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
