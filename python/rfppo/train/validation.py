"""The trainer's validation: deterministic actions, frozen normalisation, a fixed set of
scenarios, flown every ``eval_every`` updates to choose best.safetensors (the test seeds are
rfppo-eval's). For the rfppo env env k flies Scenario.paper(eval_seed + k) under the run's env
settings (validation seeds, below the test seeds from 1 000 000); for other envs, episodes of
the same env from seed eval_seed."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from rfppo.envs import ENV_ID
from rfppo.train.rollout import make_envs


class Validator:
    """The validation envs of a run (built once) and flying them."""

    def __init__(self, cfg, terrain=None):
        self.cfg, self.terrain = cfg, terrain
        self._env = None
        self._episodes = -1

    def _environment(self, episodes: int):
        """The validation envs, built once."""
        if self._env is not None and self._episodes == episodes:
            return self._env
        cfg = self.cfg
        if cfg.env_id == ENV_ID:
            from rfppo.envs import TFTAVectorEnv

            self._env = TFTAVectorEnv(episodes, self.terrain, **{
                **cfg.env_config, **cfg.eval_env_config, "key_points": False, "scenario_seed_low": cfg.eval_seed,
                "scenario_seed_high": cfg.eval_seed + episodes, "sequential_scenarios": True})
        else:
            self._env = make_envs(dataclasses.replace(cfg, key_points=False), episodes)
        self._episodes = episodes
        return self._env

    def fly(self, episodes: int, act: Callable[[np.ndarray], np.ndarray]) -> dict[str, float]:
        """Flies every validation episode once with `act` (raw observations -> env actions)."""
        if episodes <= 0:
            return {}
        env = self._environment(episodes)
        obs, _ = env.reset(seed=self.cfg.eval_seed)
        returns = np.zeros(episodes)
        finished = np.zeros(episodes, bool)
        statuses = np.zeros(episodes, int)
        for _ in range(100_000):
            obs, r, term, trunc, info = env.step(act(obs))
            returns += np.where(finished, 0.0, r)
            done = np.logical_or(term, trunc) & ~finished
            if done.any() and "status" in info:
                statuses[done] = np.asarray(info["status"])[done]
            finished |= done
            if finished.all():
                break
        out = {"eval/return_mean": float(returns.mean())}
        if self.cfg.env_id == ENV_ID:
            from rfppo.envs import COLLISIONS, EpisodeStatus

            out["eval/success_rate"] = float(np.mean(statuses == EpisodeStatus.REACHED_GOAL))
            out["eval/collision_rate"] = float(np.mean(np.isin(statuses, COLLISIONS)))
        return out


def validation_score(result: dict[str, float]) -> list[float]:
    """What best.safetensors maximises: success rate first, then mean return (return alone for
    foreign envs)."""
    return [result.get("eval/success_rate", 0.0), result["eval/return_mean"]]
