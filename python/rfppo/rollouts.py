"""Collecting PPO rollouts: the training envs, the observation statistics, and the two ways
a rollout is collected, one C++ call per update for the rfppo env (NativeRollout) or a step
loop for any gymnasium env (PythonRollout). Both sample from the same C++ GaussianPolicy and
normalise with the same C++ statistics."""

from __future__ import annotations

from typing import Any

import numpy as np

from rfppo import env_state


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


def make_envs(cfg, num_envs: int):
    """A vector env with same-step autoreset (final observations in info["final_obs"])."""
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    import rfppo  # noqa: F401  (registers rfppo/TFTA-v0)

    if cfg.env_id == "rfppo/TFTA-v0":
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

    def __init__(self, trainer):
        self.trainer = trainer
        cfg = trainer.cfg
        T, N = cfg.num_steps, cfg.num_envs
        self.obs = np.zeros((T, N, trainer.obs_dim), np.float32)
        self.actions = np.zeros((T, N, trainer.act_dim), np.float32)
        self.log_probs = np.zeros((T, N), np.float32)
        self.rewards = np.zeros((T, N), np.float32)
        self.dones = np.zeros((T, N), np.float32)
        self.values = np.zeros((T, N), np.float32)
        self.teacher_actions = np.zeros((T, N, trainer.act_dim), np.float32)  # filter distillation (rfppo env only)
        self.teacher_mask = np.zeros((T, N), np.float32)
        self.next_obs: np.ndarray | None = None

    def start(self, obs: np.ndarray, update_stats: bool = True) -> None:
        self.next_obs = self.trainer._norm(obs, update=update_stats)

    def collect(self):
        tr, cfg = self.trainer, self.trainer.cfg
        policy = tr.nets.gaussian_policy()  # the C++ policy the native rollout samples from too
        A = tr.act_dim
        recent: list[dict[str, Any]] = []
        for t in range(cfg.num_steps):
            self.obs[t] = self.next_obs
            noise = np.random.standard_normal((cfg.num_envs, A)).astype(np.float32)
            self.actions[t], self.log_probs[t], self.values[t] = policy.sample(self.next_obs, noise)
            obs, reward, term, trunc, info = tr.envs.step(tr._env_action(self.actions[t]))
            reward = np.asarray(reward, np.float64) * cfg.reward_scale
            done = np.logical_or(term, trunc)
            if done.any():
                final = info["final_obs"]
                final = np.stack([np.asarray(f, np.float64) for f in final]) if final.dtype == object else final
                # Bootstrap truncated (not terminated) episodes with V(final observation).
                trunc_only = np.logical_and(trunc, ~np.asarray(term))
                if trunc_only.any():
                    reward[trunc_only] += cfg.gamma * policy.value(tr._norm(final[trunc_only], update=False))
                recent.extend(episode_records(info, done))
            self.rewards[t] = reward
            self.dones[t] = done
            if "teacher_mask" in info:
                self.teacher_actions[t], self.teacher_mask[t] = info["teacher_action"], info["teacher_mask"]
            self.next_obs = tr._norm(obs, update=True)
        next_value = policy.value(self.next_obs)
        return (self.obs, self.actions, self.log_probs, self.rewards, self.dones, self.values, next_value,
                self.teacher_actions, self.teacher_mask), recent


class NativeRollout:
    """The rfppo env's rollout in one C++ call per update (rfppo/rollout.hpp): the same steps
    as PythonRollout (tests/python/test_train.py compares the two), without a Python round
    trip per step. The noise comes from numpy's global generator, as in PythonRollout."""

    def __init__(self, trainer):
        from rfppo import _core

        self.trainer = trainer
        cfg = trainer.cfg
        self.collector = _core.RolloutCollector(trainer.envs.native, cfg.num_steps, cfg.gamma, cfg.reward_scale,
                                                cfg.norm_obs, cfg.obs_clip)
        self.buffers = self.collector.buffers()

    def start(self, obs: np.ndarray, update_stats: bool = True) -> None:
        if update_stats:
            self.trainer._norm(obs, update=True)  # the statistics take the first observations in

    def collect(self):
        tr, cfg = self.trainer, self.trainer.cfg
        actor, critic = tr.nets.numpy_layers()
        self.collector.set_policy(actor, critic, tr.nets.log_std.detach().numpy())
        noise = np.random.standard_normal((cfg.num_steps, cfg.num_envs, tr.act_dim)).astype(np.float32)
        rms = tr.obs_rms
        rms.mean, rms.var = np.array(rms.mean, np.float64), np.array(rms.var, np.float64)  # own, writeable
        rms.count, episodes, seeds = self.collector.collect(noise, rms.mean, rms.var, rms.count)
        recent = [{"r": float(r), "l": int(l), "status": int(s), "filtered": int(f), "seed": int(seed)}
                  for (r, l, s, f), seed in zip(episodes, seeds)]
        b = self.buffers
        return (b["obs"], b["actions"], b["log_probs"], b["rewards"], b["dones"], b["values"], b["next_values"],
                b["teacher_actions"], b["teacher_mask"]), recent
