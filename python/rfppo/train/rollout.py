"""Collecting PPO rollouts: the training envs, the observation statistics, the action bounds,
and the two collectors of one :class:`RolloutBatch` per update: one C++ call for the rfppo env
(:class:`NativeRollout`) or a step loop for any gymnasium env (:class:`PythonRollout`). Both
sample from the same C++ GaussianPolicy and normalise with the same C++ statistics
(tests/python/test_train.py compares them)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rfppo.envs import ENV_ID
from rfppo.train import env_state


@dataclass
class RolloutBatch:
    """One rollout of N environments over T steps ([T, N, ...] float32 arrays, as the policy saw
    them) and the episodes that ended in it. The native collector's arrays are views of buffers it
    reuses: copy them to keep them past the next collect()."""

    obs: np.ndarray              # [T, N, D] normalised observations
    actions: np.ndarray          # [T, N, A] sampled actions (the policy's scale, before ActionBounds)
    log_probs: np.ndarray        # [T, N]
    rewards: np.ndarray          # [T, N] times reward_scale; truncations bootstrapped with V(final obs)
    dones: np.ndarray            # [T, N] 1 where an episode ended at step t
    values: np.ndarray           # [T, N] the critic's
    next_values: np.ndarray      # [N] the critic's value of the observation after the last step
    teacher_actions: np.ndarray  # [T, N, A] filter distillation: the field the safety filter flew instead
    teacher_mask: np.ndarray     # [T, N] 1 where it did (rfppo env behind the filter; 0 elsewhere)
    episodes: list[dict[str, Any]] = field(default_factory=list)  # {"r", "l", "status", "seed", "filtered"}


class RunningMeanStd:
    """Running mean and variance of observations, saved with checkpoints; updated and applied by
    the C++ code the rollouts use (rfppo/rollout.hpp), so every path normalises alike."""

    def __init__(self, shape: tuple[int, ...]):
        self.mean = np.zeros(shape, np.float64)
        self.var = np.ones(shape, np.float64)
        self.count = 1e-4

    def update(self, x: np.ndarray) -> None:
        from rfppo import _core

        self.mean, self.var = np.array(self.mean, np.float64), np.array(self.var, np.float64)  # own, writeable
        self.count = _core.update_observation_statistics(np.asarray(x, np.float32), self.mean, self.var, self.count)

    def normalize(self, x: np.ndarray, clip: float) -> np.ndarray:
        from rfppo import _core

        return _core.normalize_observations(np.asarray(x, np.float32), self.mean, self.var, clip)

    def state(self) -> dict[str, Any]:
        return {"mean": self.mean.copy(), "var": self.var.copy(), "count": self.count}

    def load(self, state: dict[str, Any]) -> None:
        mean, var = np.asarray(state["mean"], np.float64), np.asarray(state["var"], np.float64)
        if mean.shape != self.mean.shape or var.shape != self.var.shape:
            raise ValueError(f"normalisation statistics have shape {mean.shape}, the env needs {self.mean.shape}")
        self.mean, self.var, self.count = mean.copy(), var.copy(), float(state["count"])


class ObservationNormaliser:
    """Raw observations [N, ...] -> the float32 rows [N, D] the networks take: the running
    statistics (`stats`) applied, clipped to +-clip (or the rows as they are with norm_obs off)."""

    def __init__(self, obs_dim: int, enabled: bool, clip: float):
        self.stats = RunningMeanStd((obs_dim,))
        self.enabled, self.clip = enabled, clip

    def __call__(self, obs: np.ndarray, update: bool) -> np.ndarray:
        """`update`: the statistics take these observations in first (training); never at evaluation."""
        obs = np.asarray(obs).reshape(len(obs), -1).astype(np.float32)
        if not self.enabled:
            return obs
        if update:
            self.stats.update(obs)
        return self.stats.normalize(obs, self.clip)


class ActionBounds:
    """The policy's actions in [-1, 1] (the actor's tanh mean; Gaussian samples beyond) mapped to
    the env's Box and clipped to it."""

    def __init__(self, space):
        self.low, self.high = space.low.astype(np.float32), space.high.astype(np.float32)

    def to_env(self, raw: np.ndarray) -> np.ndarray:
        mid, half = (self.high + self.low) / 2, (self.high - self.low) / 2
        return np.clip(mid + half * raw, self.low, self.high)


def make_envs(cfg, num_envs: int):
    """The training envs of `cfg` (a TrainConfig): the native TFTAVectorEnv for the rfppo env, else
    a gymnasium vector env with same-step autoreset (final observations in info["final_obs"])."""
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    import rfppo  # noqa: F401  (registers the rfppo env)

    if cfg.env_id == ENV_ID:
        from rfppo.envs import TFTAVectorEnv
        from rfppo.terrain import Terrain

        terrain = Terrain.load(cfg.terrain) if cfg.terrain else Terrain.default()
        replay = cfg.hard_replay_probability  # training envs only; validation builds its own, never replaying
        env = TFTAVectorEnv(num_envs, terrain, **cfg.env_config,
                            **({"hard_replay_probability": replay} if replay > 0 else {}))
        if cfg.key_points:
            env.use_md_rrt_key_points(max_iterations=cfg.key_point_iterations)
        return env
    try:
        env = gym.make_vec(cfg.env_id, num_envs=num_envs, vectorization_mode="sync",
                           vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP},
                           wrappers=[env_state.EpisodeRecorder])  # what a checkpoint needs to resume
    except gym.error.Error as err:
        raise ValueError(f"cannot make env {cfg.env_id!r}: {err}") from None
    if not isinstance(env.single_action_space, gym.spaces.Box):
        raise ValueError(f"env {cfg.env_id!r} has a {type(env.single_action_space).__name__} action space; "
                         "the trainer needs a Box")
    return gym.wrappers.vector.RecordEpisodeStatistics(env)


def make_rollout(envs, cfg, nets, normaliser: ObservationNormaliser, bounds: ActionBounds):
    """The collector for `envs`: one C++ call per update where the env allows it, else Python's loop."""
    if NativeRollout.supports(envs):
        return NativeRollout(envs, cfg, nets, normaliser)
    return PythonRollout(envs, cfg, nets, normaliser, bounds)


def episode_records(info: dict[str, Any], done: np.ndarray) -> list[dict[str, Any]]:
    """Return, length, status, scenario seed and filtered steps of the episodes that ended
    (`done`) in a vector env step (what the env reports of them)."""
    out = []
    ep = info.get("episode")
    status = info.get("status")
    seeds = info.get("scenario_seed")
    filtered = info.get("filtered_steps")
    for i in np.flatnonzero(done):
        rec = {}
        if ep is not None:
            rec["r"] = float(ep["r"][i])
            rec["l"] = int(ep["l"][i])
        if status is not None:
            rec["status"] = int(status[i])
        if seeds is not None:
            rec["seed"] = int(seeds[i])
        if filtered is not None:
            rec["filtered"] = int(filtered[i])
        out.append(rec)
    return out


class PythonRollout:
    """A rollout stepped from Python, for any gymnasium vector env with same-step autoreset:
    the policy is the C++ GaussianPolicy of the native rollout (a snapshot of the weights per
    update: no autograd and no torch dispatch per step)."""

    def __init__(self, envs, cfg, nets, normaliser: ObservationNormaliser, bounds: ActionBounds):
        self.envs, self.cfg, self.nets, self.normalise, self.bounds = envs, cfg, nets, normaliser, bounds
        T, N, A = cfg.num_steps, cfg.num_envs, nets.act_dim
        self.batch = RolloutBatch(
            obs=np.zeros((T, N, nets.obs_dim), np.float32), actions=np.zeros((T, N, A), np.float32),
            log_probs=np.zeros((T, N), np.float32), rewards=np.zeros((T, N), np.float32),
            dones=np.zeros((T, N), np.float32), values=np.zeros((T, N), np.float32), next_values=np.zeros(N, np.float32),
            teacher_actions=np.zeros((T, N, A), np.float32), teacher_mask=np.zeros((T, N), np.float32))
        self.next_obs: np.ndarray | None = None

    def start(self, obs: np.ndarray, update_stats: bool = True) -> None:
        """The envs' current observations (`update_stats` false: already counted, as on resume)."""
        self.next_obs = self.normalise(obs, update=update_stats)

    def collect(self) -> RolloutBatch:
        cfg, b = self.cfg, self.batch
        policy = self.nets.gaussian_policy()  # the C++ policy the native rollout samples from too
        b.episodes = []
        for t in range(cfg.num_steps):
            b.obs[t] = self.next_obs
            noise = np.random.standard_normal((cfg.num_envs, self.nets.act_dim)).astype(np.float32)
            b.actions[t], b.log_probs[t], b.values[t] = policy.sample(self.next_obs, noise)
            obs, reward, term, trunc, info = self.envs.step(self.bounds.to_env(b.actions[t]))
            reward = np.asarray(reward, np.float64) * cfg.reward_scale
            done = np.logical_or(term, trunc)
            if done.any():
                final = info["final_obs"]
                final = np.stack([np.asarray(f, np.float64) for f in final]) if final.dtype == object else final
                # Bootstrap truncated (not terminated) episodes with V(final observation).
                trunc_only = np.logical_and(trunc, ~np.asarray(term))
                if trunc_only.any():
                    reward[trunc_only] += cfg.gamma * policy.value(self.normalise(final[trunc_only], update=False))
                b.episodes.extend(episode_records(info, done))
            b.rewards[t] = reward
            b.dones[t] = done
            if "teacher_mask" in info:
                b.teacher_actions[t], b.teacher_mask[t] = info["teacher_action"], info["teacher_mask"]
            self.next_obs = self.normalise(obs, update=True)
        b.next_values = policy.value(self.next_obs)
        return b


class NativeRollout:
    """The rfppo env's rollout in one C++ call per update (rfppo/rollout.hpp): the same steps
    as PythonRollout without a Python round trip per step. The noise comes from numpy's global
    generator, as in PythonRollout."""

    @staticmethod
    def supports(envs) -> bool:
        from rfppo.envs import TFTAVectorEnv

        return isinstance(envs, TFTAVectorEnv)

    def __init__(self, envs, cfg, nets, normaliser: ObservationNormaliser):
        from rfppo import _core

        self.cfg, self.nets, self.normalise = cfg, nets, normaliser
        self.collector = _core.RolloutCollector(envs.native, cfg.num_steps, cfg.gamma, cfg.reward_scale,
                                                cfg.norm_obs, cfg.obs_clip)
        self.buffers = self.collector.buffers()

    def start(self, obs: np.ndarray, update_stats: bool = True) -> None:
        if update_stats:
            self.normalise(obs, update=True)  # the statistics take the first observations in

    def collect(self) -> RolloutBatch:
        cfg = self.cfg
        actor, critic = self.nets.numpy_layers()
        self.collector.set_policy(actor, critic, self.nets.log_std.detach().numpy())
        noise = np.random.standard_normal((cfg.num_steps, cfg.num_envs, self.nets.act_dim)).astype(np.float32)
        rms = self.normalise.stats
        rms.mean, rms.var = np.array(rms.mean, np.float64), np.array(rms.var, np.float64)  # own, writeable
        rms.count, episodes, seeds = self.collector.collect(noise, rms.mean, rms.var, rms.count)
        b = self.buffers
        return RolloutBatch(b["obs"], b["actions"], b["log_probs"], b["rewards"], b["dones"], b["values"],
                            b["next_values"], b["teacher_actions"], b["teacher_mask"],
                            [{"r": float(r), "l": int(l), "status": int(s), "filtered": int(f), "seed": int(seed)}
                             for (r, l, s, f), seed in zip(episodes, seeds)])
