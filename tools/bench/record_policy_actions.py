"""Records tests/data/shipped_policy_actions.npz when a policy is shipped: 1000 observations of
flights over the bundled map (Scenario.paper test seeds 1 000 000 - 1 000 009, 10 envs x 100 steps,
the policy's own actions plus Gaussian noise of 0.3, the env settings the policy was trained with,
flown bare) and the shipped policy's deterministic actions on them from the reference forward pass
of tests/python/test_checkpoint.py (float64 numpy). The test then checks that the shipped file gives
them bit for bit and that PolicyController (float32 C++) agrees.

    python tools/bench/record_policy_actions.py [--out tests/data/shipped_policy_actions.npz]
"""

from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
FIRST_SEED, ENVS, STEPS, NOISE = 1_000_000, 10, 100, 0.3


def _reference_actions():
    spec = importlib.util.spec_from_file_location("test_checkpoint", ROOT / "tests" / "python" / "test_checkpoint.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module._float64_reference_actions


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "tests" / "data" / "shipped_policy_actions.npz"))
    args = parser.parse_args()
    import rfppo
    from rfppo.envs import TFTAVectorEnv

    controller = rfppo.PolicyController.load(safety_filter=False)
    settings = {**controller.policy.env_config, "key_points": False, "safety_filter": False,
                "scenario_seed_low": FIRST_SEED, "scenario_seed_high": FIRST_SEED + ENVS, "sequential_scenarios": True}
    env = TFTAVectorEnv(ENVS, rfppo.Terrain.default(), **settings)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=FIRST_SEED)
    observations = []
    for _ in range(STEPS):
        observations.append(obs.copy())
        act = np.stack([controller.action(o) for o in obs]) + rng.normal(0.0, NOISE, (ENVS, 4))
        obs, *_ = env.step(np.clip(act, -1.0, 1.0).astype(np.float32))
    observations = np.concatenate(observations).astype(np.float32)
    actions = _reference_actions()(rfppo.policy.shipped_policy_path(), observations)
    np.savez_compressed(args.out, observations=observations, actions=actions)
    print(f"{args.out}: {observations.shape[0]} observations of {observations.shape[1]} values")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
