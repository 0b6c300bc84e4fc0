"""PPO training over a vector env (paper II.A.2): actor and critic of 4 fully connected layers
with ReLU, tanh on the actor's output, a Gaussian policy, GAE, the clipped surrogate, an MSE
critic, minibatch epochs, gradient clipping and observation normalisation whose statistics are
saved with every checkpoint and frozen at evaluation. Truncated episodes are bootstrapped with
the critic's value of their final observation; terminated ones are not.

``rfppo-train`` is the command line; :class:`TrainConfig` documents every setting.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import random
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rfppo import env_state
from rfppo.checkpoint import CHECKPOINT_FORMAT, load_checkpoint, resolve_checkpoint_path, save_checkpoint  # noqa: F401
from rfppo.networks import ActorCritic, CompiledEpoch, FlatAdam, minibatch_slices, ppo_loss

CHECKPOINT_FILE, BEST_FILE = "checkpoint.safetensors", "best.safetensors"


@dataclass
class TrainConfig:
    """Every setting of a training run (saved with each checkpoint and as config.yaml)."""

    env_id: str = "rfppo/TFTA-v0"
    num_envs: int = 32                 # environments stepped together
    num_steps: int = 64                # rollout length per environment (batch = num_envs * num_steps)
    total_steps: int = 2_000_000       # environment steps in all
    seed: int = 0
    hidden: int = 64                   # width of the 4-layer actor and critic
    lr_actor: float = 3e-4
    lr_critic: float = 1e-3
    anneal_lr: bool = True
    gamma: float = 0.99
    gae_lambda: float = 0.95
    update_epochs: int = 4
    num_minibatches: int = 4
    clip_coef: float = 0.2
    ent_coef: float = 0.0
    max_grad_norm: float = 0.5
    init_log_std: float = -0.5         # initial Gaussian log std of the actions
    norm_obs: bool = True
    obs_clip: float = 10.0
    reward_scale: float = 1.0          # rewards are multiplied by this before learning
    key_points: bool = True            # Alg 2 via MD-RRT* (rfppo env only)
    key_point_iterations: int = 2000
    terrain: str | None = None         # DEM path(s) for the rfppo env (default: the bundled map)
    env_config: dict[str, Any] = field(default_factory=dict)  # rfppo.EnvConfig fields
    eval_every: int = 10               # updates between evaluations (0: never)
    eval_episodes: int = 8             # deterministic episodes of the validation set
    eval_seed: int = 900_000           # validation scenarios: seeds from here (below 1 000 000)
    checkpoint_every: int = 10         # updates between checkpoints
    torch_threads: int = 1
    compile: bool = False              # each update epoch through torch.compile (faster past ~1 M steps)

    @property
    def batch_size(self) -> int:
        return self.num_envs * self.num_steps

    @property
    def minibatch_size(self) -> int:
        return self.batch_size // self.num_minibatches

    def validate(self) -> None:
        for name in ("anneal_lr", "norm_obs", "key_points", "compile"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be true or false, got {getattr(self, name)!r}")
        for name in ("num_envs", "num_steps", "total_steps", "hidden", "update_epochs", "num_minibatches",
                     "torch_threads", "key_point_iterations"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.batch_size % self.num_minibatches:
            raise ValueError(f"num_envs * num_steps ({self.batch_size}) must be divisible by num_minibatches")
        for name in ("lr_actor", "lr_critic", "clip_coef", "max_grad_norm", "obs_clip", "reward_scale"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be > 0, got {v}")
        for name in ("gamma", "gae_lambda"):
            if not 0.0 <= float(getattr(self, name)) <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got {getattr(self, name)}")
        if self.seed < 0 or self.eval_every < 0 or self.checkpoint_every < 0 or self.eval_episodes < 0:
            raise ValueError("seed, eval_every, checkpoint_every and eval_episodes must be >= 0")


PRESETS: dict[str, dict[str, Any]] = {
    # Tuned to learn quickly on two CPU cores (the shipped policy's recipe; docs/model.md §6 on
    # why the env's reward weights differ from the paper's, docs/benchmarks.md for its numbers).
    "default": {
        "total_steps": 10_000_000, "lr_actor": 3e-4, "init_log_std": -1.5, "eval_episodes": 128, "eval_every": 40,
        "compile": True,
        "env_config": {"progress_weight": 0.0, "progress_gain": 100.0, "step_cost": 0.1, "turn_weight": 40.0,
                       "w_h": 0.1, "w_p": 0.1, "w_o": 4.0, "goal_reward": 100.0, "crash_reward": -300.0},
    },
    # The paper's settings (section III): batch 512, both learning rates 1e-3, gamma 0.98,
    # 10 000 episodes (about 7 M steps at ~700 steps per episode).
    "paper": {"num_envs": 8, "num_steps": 64, "lr_actor": 1e-3, "lr_critic": 1e-3, "gamma": 0.98,
              "total_steps": 7_000_000},
    # A foreign task to check the trainer: Pendulum-v1.
    "pendulum": {"env_id": "Pendulum-v1", "num_envs": 4, "num_steps": 1024, "total_steps": 200_000,
                 "lr_actor": 1e-3, "lr_critic": 1e-3, "gamma": 0.9, "gae_lambda": 0.95, "update_epochs": 10,
                 "num_minibatches": 64, "hidden": 64, "init_log_std": 0.0, "reward_scale": 0.1,
                 "key_points": False, "eval_every": 0, "ent_coef": 0.0, "anneal_lr": True},
}


def make_config(preset: str = "default", **overrides: Any) -> TrainConfig:
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r} (one of {', '.join(PRESETS)})")
    values = {**PRESETS[preset], **overrides}
    if "env_config" in overrides and overrides["env_config"] is not None:  # merged, not replaced
        if not isinstance(overrides["env_config"], dict):
            raise ValueError(f"env_config must be a mapping of rfppo.EnvConfig settings, got {overrides['env_config']!r}")
        values["env_config"] = {**PRESETS[preset].get("env_config", {}), **overrides["env_config"]}
    names = {f.name for f in dataclasses.fields(TrainConfig)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ValueError(f"unknown training setting(s): {', '.join(unknown)}")
    cfg = TrainConfig(**values)
    cfg.validate()
    return cfg


def saved_config(saved: dict[str, Any]) -> TrainConfig:
    """A run's settings exactly as its checkpoint saved them (no preset merged in): what
    ``--resume`` continues with. Settings this version has and the checkpoint lacks take the
    TrainConfig defaults; settings this version does not know are refused."""
    if not isinstance(saved, dict):
        raise ValueError(f"the checkpoint's config is a {type(saved).__name__}, not a mapping of settings")
    names = {f.name for f in dataclasses.fields(TrainConfig)}
    unknown = sorted(set(saved) - names)
    if unknown:
        raise ValueError(f"the checkpoint has training setting(s) this rfppo does not know: {', '.join(unknown)}")
    if not isinstance(saved.get("env_config", {}), dict):
        raise ValueError(f"the checkpoint's env_config is not a mapping: {saved['env_config']!r}")
    cfg = TrainConfig(**saved)
    cfg.validate()
    return cfg


# ---------------------------------------------------------------------- numerics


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


def _denormals_flushed() -> bool:
    """Whether this thread currently flushes denormal floats to zero."""
    tiny = np.array([5e-324])
    return bool((tiny * 1.0)[0] == 0.0)


def _torch():
    import torch

    return torch


# ---------------------------------------------------------------------- environments


def make_envs(cfg: TrainConfig, num_envs: int):
    """A vector env with same-step autoreset (final observations in info["final_obs"])."""
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    import rfppo  # noqa: F401  (registers rfppo/TFTA-v0)

    if cfg.env_id == "rfppo/TFTA-v0":
        from rfppo.envs import TFTAVectorEnv
        from rfppo.terrain import Terrain

        terrain = Terrain.load(cfg.terrain) if cfg.terrain else Terrain.default()
        env = TFTAVectorEnv(num_envs, terrain, **cfg.env_config)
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


# ---------------------------------------------------------------------- the trainer


class PythonRollout:
    """A rollout stepped from Python, for any gymnasium vector env with same-step autoreset:
    the networks run in numpy (a snapshot of the weights per update: no autograd and no torch
    dispatch per step)."""

    def __init__(self, trainer: "Trainer"):
        self.trainer = trainer
        cfg = trainer.cfg
        T, N = cfg.num_steps, cfg.num_envs
        self.obs = np.zeros((T, N, trainer.obs_dim), np.float32)
        self.actions = np.zeros((T, N, trainer.act_dim), np.float32)
        self.log_probs = np.zeros((T, N), np.float32)
        self.rewards = np.zeros((T, N), np.float32)
        self.dones = np.zeros((T, N), np.float32)
        self.values = np.zeros((T, N), np.float32)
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
                recent.extend(tr._episode_records(info, done))
            self.rewards[t] = reward
            self.dones[t] = done
            self.next_obs = tr._norm(obs, update=True)
        next_value = policy.value(self.next_obs)
        return (self.obs, self.actions, self.log_probs, self.rewards, self.dones, self.values, next_value), recent


class NativeRollout:
    """The rfppo env's rollout in one C++ call per update (rfppo/rollout.hpp): the same steps
    as PythonRollout (tests/python/test_train.py compares the two), without a Python round
    trip per step. The noise comes from numpy's global generator, as in PythonRollout."""

    def __init__(self, trainer: "Trainer"):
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
        rms.count, episodes = self.collector.collect(noise, rms.mean, rms.var, rms.count)
        recent = [{"r": float(r), "l": int(l), "status": int(s)} for r, l, s in episodes]
        b = self.buffers
        return (b["obs"], b["actions"], b["log_probs"], b["rewards"], b["dones"], b["values"], b["next_values"]), recent


class Trainer:
    def __init__(self, cfg: TrainConfig, out_dir: str | os.PathLike, resume: dict[str, Any] | None = None):
        torch = _torch()
        self.cfg = cfg
        self.out = Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        torch.set_num_threads(cfg.torch_threads)
        random.seed(cfg.seed)
        np.random.seed(cfg.seed)
        torch.manual_seed(cfg.seed)
        self.envs = make_envs(cfg, cfg.num_envs)
        self.obs_dim = int(np.prod(self.envs.single_observation_space.shape))
        space = self.envs.single_action_space
        self.act_dim = int(np.prod(space.shape))
        self.act_low, self.act_high = space.low.astype(np.float32), space.high.astype(np.float32)
        # Actor and critic side by side in one flat tensor, one backward and one Adam step per
        # minibatch for both (they share no parameters; see rfppo.networks).
        self.nets = ActorCritic(self.obs_dim, self.act_dim, cfg.hidden, cfg.init_log_std)
        self.optimizer = FlatAdam(self.nets, cfg.lr_actor, cfg.lr_critic, eps=1e-5)
        self.obs_rms = RunningMeanStd((self.obs_dim,))
        self.global_step = 0
        self.update = 0
        self.episodes = 0
        self.history: list[dict[str, Any]] = []
        self.best_score: list[float] | None = None
        self.force_python_rollout = False  # tests: the step-by-step loop on the rfppo env too
        self._compiled_epoch = (CompiledEpoch(self.nets, self.optimizer, cfg.clip_coef, cfg.ent_coef, cfg.max_grad_norm,
                                              cfg.batch_size, cfg.minibatch_size) if cfg.compile else None)
        self._compile_checked = False
        if resume is not None:
            self._restore(resume)

    # -- checkpoint state
    def payload(self) -> dict[str, Any]:
        torch = _torch()
        return {"format": CHECKPOINT_FORMAT, "config": dataclasses.asdict(self.cfg), "obs_dim": self.obs_dim,
                "act_dim": self.act_dim, "act_low": self.act_low.tolist(), "act_high": self.act_high.tolist(),
                "actor": self.nets.actor_state_dict(), "critic": self.nets.critic_state_dict(),
                "optimizer": self.optimizer.state_dict(),
                "obs_rms": self.obs_rms.state(), "global_step": self.global_step, "update": self.update,
                "episodes": self.episodes, "history": self.history, "best_score": self.best_score,
                "rng": {"python": random.getstate(), "numpy": np.random.get_state(),
                        "torch": torch.get_rng_state()},
                "env_state": env_state.snapshot(self.envs)}

    def _restore(self, p: dict[str, Any]) -> None:
        torch = _torch()
        if p["obs_dim"] != self.obs_dim or p["act_dim"] != self.act_dim:
            raise ValueError(f"checkpoint spaces (obs {p['obs_dim']}, act {p['act_dim']}) do not match the env "
                             f"(obs {self.obs_dim}, act {self.act_dim})")
        def tensors(state: dict[str, Any]) -> dict[str, Any]:
            return {k: torch.from_numpy(np.array(v)) if isinstance(v, np.ndarray) else v for k, v in state.items()}

        try:
            self.nets.load_state_dicts(tensors(p["actor"]), tensors(p["critic"]))
            self.optimizer.load_state_dict(tensors(p["optimizer"]))
        except (RuntimeError, KeyError, ValueError, TypeError, AttributeError) as err:
            raise ValueError(f"checkpoint weights do not fit the networks: {err}") from None
        self.obs_rms.load(p["obs_rms"])
        self.global_step, self.update, self.episodes = int(p["global_step"]), int(p["update"]), int(p.get("episodes", 0))
        self.history = list(p.get("history", []))
        self.best_score = p.get("best_score")
        rng = p.get("rng") or {}
        try:
            if rng:
                version, internal, gauss = rng["python"]
                random.setstate((int(version), tuple(int(x) for x in internal), gauss))
                name, key, pos, has_gauss, cached = rng["numpy"]
                np.random.set_state((str(name), np.asarray(key, np.uint32), int(pos), int(has_gauss), float(cached)))
                torch.set_rng_state(torch.from_numpy(np.asarray(rng["torch"], np.uint8).copy()))
        except (KeyError, ValueError, TypeError, RuntimeError) as err:
            raise ValueError(f"checkpoint random generator states are unreadable: {err}") from None
        # The episodes in progress: rebuilt when the checkpoint has them (then training goes on
        # exactly as if never stopped), else the envs start afresh (checkpoints converted from /2).
        self._resume_obs = env_state.restore(self.envs, p["env_state"]) if p.get("env_state") else None

    # -- policy
    def _norm(self, obs: np.ndarray, update: bool) -> np.ndarray:
        obs = np.asarray(obs).reshape(len(obs), -1).astype(np.float32)
        if not self.cfg.norm_obs:
            return obs.astype(np.float32)
        if update:
            self.obs_rms.update(obs)
        return self.obs_rms.normalize(obs, self.cfg.obs_clip)

    def _env_action(self, raw: np.ndarray) -> np.ndarray:
        # tanh output in [-1, 1] scaled to the env's bounds; Gaussian samples clipped to them
        mid, half = (self.act_high + self.act_low) / 2, (self.act_high - self.act_low) / 2
        return np.clip(mid + half * raw, self.act_low, self.act_high)

    # -- the loop
    def train(self, progress: bool = True) -> dict[str, Any]:
        num_updates = max(1, self.cfg.total_steps // self.cfg.batch_size)
        self._truncate_log()
        writer = self._writer()
        bar = self._progress(num_updates, progress)
        self.interrupted = None
        restore = self._install_stop_handlers()
        # Denormal floats flushed to zero while training (this thread's processor state, numpy
        # included; restored afterwards): the actor's tiny initial output layer and Adam's second
        # moments produce values below 1e-38, which x86 handles far slower (a minibatch update
        # took 2.9 ms with them, 1.9 ms without, in a micro-benchmark).
        torch = _torch()
        flushed_before = _denormals_flushed()
        torch.set_flush_denormal(True)
        try:
            self._loop(num_updates, writer, bar)
        finally:
            torch.set_flush_denormal(flushed_before)
            restore()
        save_checkpoint(self.out / CHECKPOINT_FILE, self.payload())
        if bar is not None:
            bar.close()
        if writer is not None:
            writer.close()
        return {"global_step": self.global_step, "updates": self.update, "history": self.history,
                "interrupted": self.interrupted}

    def _install_stop_handlers(self):
        """SIGINT / SIGTERM ask the loop to stop after the update in progress (then the final
        checkpoint is written); a second SIGINT interrupts at once. Main thread only."""
        import signal
        import threading

        if threading.current_thread() is not threading.main_thread():
            return lambda: None
        previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

        def handler(signum, frame):
            if self.interrupted is not None and signum == signal.SIGINT:
                raise KeyboardInterrupt
            self.interrupted = signal.Signals(signum).name

        for sig in previous:
            signal.signal(sig, handler)

        def restore():
            for sig, h in previous.items():
                signal.signal(sig, h)

        return restore

    def _truncate_log(self) -> None:
        """On resume, drop the progress.jsonl rows a killed run wrote after its last checkpoint
        (atomically), so the curve continues without duplicates."""
        log = self.out / "progress.jsonl"
        if not log.exists():
            return
        keep = []
        with open(log, encoding="utf-8") as fh:
            for line in fh:
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:
                    continue  # a line cut by the kill
                if int(row.get("update", 0)) <= self.update:
                    keep.append(json.dumps(row))
        tmp = log.with_name(log.name + ".tmp")
        tmp.write_text("".join(k + "\n" for k in keep), encoding="utf-8")
        os.replace(tmp, log)

    def _loop(self, num_updates: int, writer, bar) -> None:
        cfg = self.cfg
        rollout = self._rollout_source()
        resumed_obs, self._resume_obs = getattr(self, "_resume_obs", None), None
        if resumed_obs is not None:  # the restored episodes go on; their observations are counted already
            rollout.start(resumed_obs, update_stats=False)
        else:
            obs, _ = self.envs.reset(seed=cfg.seed + 7919 * self.update)
            rollout.start(obs)
        t_start = time.perf_counter()
        steps_at_start = self.global_step
        while self.update < num_updates and self.interrupted is None:
            if cfg.anneal_lr:
                frac = 1.0 - self.update / num_updates
                self.optimizer.set_learning_rates(frac * cfg.lr_actor, frac * cfg.lr_critic)
            buffers, recent = rollout.collect()
            self.global_step += cfg.num_steps * cfg.num_envs
            self.episodes += len(recent)
            losses = self._update(*buffers)
            self.update += 1
            elapsed = time.perf_counter() - t_start
            sps = (self.global_step - steps_at_start) / max(elapsed, 1e-9)
            row = self._log(writer, losses, recent, sps, elapsed)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(ret=f"{row.get('episodic_return', float('nan')):.1f}", sps=f"{sps:.0f}")
            if cfg.eval_every and self.update % cfg.eval_every == 0:
                result = self.evaluate(cfg.eval_episodes)
                self._log_eval(writer, result)
                self._keep_best(result)
            if cfg.checkpoint_every and self.update % cfg.checkpoint_every == 0:
                save_checkpoint(self.out / CHECKPOINT_FILE, self.payload())

    def _rollout_source(self):
        """The rfppo env collects a rollout in one C++ call; any other env steps from Python."""
        from rfppo.envs import TFTAVectorEnv

        if isinstance(self.envs, TFTAVectorEnv) and not self.force_python_rollout:
            return NativeRollout(self)
        return PythonRollout(self)

    def _update(self, obs_buf, act_buf, logp_buf, rew_buf, done_buf, val_buf, next_value) -> dict[str, float]:
        torch = _torch()
        cfg = self.cfg
        T = cfg.num_steps
        # GAE in numpy (float64), the minibatch epochs in torch
        adv = np.zeros((T, cfg.num_envs))
        last = np.zeros(cfg.num_envs)
        for t in reversed(range(T)):
            nv = next_value if t == T - 1 else val_buf[t + 1]
            nonterminal = 1.0 - done_buf[t]
            delta = rew_buf[t] + cfg.gamma * nv * nonterminal - val_buf[t]
            last = delta + cfg.gamma * cfg.gae_lambda * nonterminal * last
            adv[t] = last
        ret = adv + val_buf
        b_obs = torch.from_numpy(obs_buf.reshape(-1, self.obs_dim))
        b_act = torch.from_numpy(act_buf.reshape(-1, self.act_dim))
        b_logp = torch.from_numpy(logp_buf.reshape(-1))
        b_adv = torch.from_numpy(adv.reshape(-1).astype(np.float32))
        b_ret = torch.from_numpy(ret.reshape(-1).astype(np.float32))
        parts: list = []  # per minibatch: policy loss, value loss, entropy, approx kl, clip fraction
        for _ in range(cfg.update_epochs):
            perm = torch.from_numpy(np.random.permutation(cfg.batch_size))
            parts.extend(self._epoch(perm, b_obs, b_act, b_logp, b_adv, b_ret))
        sums = torch.stack(parts).double().sum(0)
        n = len(parts)
        stats = dict(zip(("policy_loss", "value_loss", "entropy", "approx_kl", "clipfrac"), (sums / n).tolist()))
        b_val = val_buf.reshape(-1).astype(np.float64)
        var_y = float(np.var(ret))
        stats["explained_variance"] = float("nan") if var_y == 0 else 1.0 - float(np.var(ret.reshape(-1) - b_val)) / var_y
        return stats

    def _epoch(self, perm, obs, actions, old_log_probs, advantages, returns) -> list:
        """One epoch over a shuffled batch (minibatch k: rows perm[k*mbs:(k+1)*mbs]); the stats
        of each minibatch (see networks.ppo_loss)."""
        if self._compiled_epoch is not None:
            try:
                stats = self._compiled_epoch(perm, obs, actions, old_log_probs, advantages, returns)
                self._compile_checked = True
                return list(stats)
            except Exception as err:  # noqa: BLE001 - any compiler failure: the eager update is the same maths
                if self._compile_checked:
                    raise  # it compiled and ran before: a real error, not the compiler's
                print(f"rfppo-train: torch.compile is unusable here ({type(err).__name__}: "
                      f"{str(err).splitlines()[0] if str(err) else ''}); using the eager update", file=sys.stderr)
                self._compiled_epoch = None
        cfg = self.cfg
        nets = self.nets
        # one gather per buffer, then the minibatches are contiguous views
        e_obs, e_act, e_logp, e_adv, e_ret = (b[perm] for b in (obs, actions, old_log_probs, advantages, returns))
        out = []
        for start, end in minibatch_slices(cfg.batch_size, cfg.minibatch_size):
            sl = slice(start, end)
            mean, value = nets.forward(e_obs[sl])
            loss, stats = ppo_loss(mean, value, nets.log_std, e_act[sl], e_logp[sl], e_adv[sl], e_ret[sl],
                                   cfg.clip_coef, cfg.ent_coef)
            nets.zero_grad()
            loss.backward()
            nets.clip_grad_norms(cfg.max_grad_norm)
            self.optimizer.step()
            out.append(stats)
        return out

    def _episode_records(self, info: dict[str, Any], done: np.ndarray) -> list[dict[str, Any]]:
        out = []
        ep = info.get("episode")
        status = info.get("status")
        for i in np.flatnonzero(done):
            rec = {}
            if ep is not None:
                rec["r"] = float(ep["r"][i])
                rec["l"] = int(ep["l"][i])
            if status is not None:
                rec["status"] = int(status[i])
            out.append(rec)
        return out

    def deterministic_action(self, obs: np.ndarray) -> np.ndarray:
        """The actor's mean (tanh output in [-1, 1]) for raw observations [N, ...], frozen
        normalisation: what PolicyController flies (the same C++ policy)."""
        return self.nets.gaussian_policy(with_critic=False).mean(self._norm(np.asarray(obs), update=False))

    def _validation_env(self, episodes: int):
        """The validation set: env k flies the scenario of seed eval_seed + k (for the rfppo env:
        Scenario.paper(eval_seed + k) under the run's env settings), built once."""
        cached = getattr(self, "_eval_env", None)
        if cached is not None and cached[0] == episodes:
            return cached[1]
        if self.cfg.env_id == "rfppo/TFTA-v0":
            from rfppo.envs import TFTAVectorEnv

            env = TFTAVectorEnv(episodes, self.envs.terrain, **{
                **self.cfg.env_config, "key_points": False, "scenario_seed_low": self.cfg.eval_seed,
                "scenario_seed_high": self.cfg.eval_seed + episodes, "sequential_scenarios": True})
        else:
            env = make_envs(dataclasses.replace(self.cfg, key_points=False), episodes)
        self._eval_env = (episodes, env)
        return env

    # -- evaluation (deterministic actions, frozen normalisation, fixed validation scenarios)
    def evaluate(self, episodes: int) -> dict[str, float]:
        if episodes <= 0:
            return {}
        env = self._validation_env(episodes)
        obs, _ = env.reset(seed=self.cfg.eval_seed)
        returns = np.zeros(episodes)
        finished = np.zeros(episodes, bool)
        statuses = np.zeros(episodes, int)
        for _ in range(100_000):
            a = self.deterministic_action(obs)
            obs, r, term, trunc, info = env.step(self._env_action(a))
            returns += np.where(finished, 0.0, r)
            done = np.logical_or(term, trunc) & ~finished
            if done.any() and "status" in info:
                statuses[done] = np.asarray(info["status"])[done]
            finished |= done
            if finished.all():
                break
        out = {"eval/return_mean": float(returns.mean())}
        if self.cfg.env_id == "rfppo/TFTA-v0":
            from rfppo.envs import COLLISIONS, EpisodeStatus

            out["eval/success_rate"] = float(np.mean(statuses == EpisodeStatus.REACHED_GOAL))
            out["eval/collision_rate"] = float(np.mean(np.isin(statuses, COLLISIONS)))
        return out

    # -- logging
    def _writer(self):
        try:
            from torch.utils.tensorboard import SummaryWriter
        except ImportError:  # tensorboard is a dependency; stay usable without it
            return None
        return SummaryWriter(str(self.out / "tensorboard"), purge_step=self.global_step or None)

    @staticmethod
    def _progress(total: int, enabled: bool):
        if not enabled:
            return None
        from tqdm import tqdm

        return tqdm(total=total, unit="update", dynamic_ncols=True, file=sys.stderr)

    def _log(self, writer, losses: dict[str, float], recent: list[dict[str, Any]], sps: float,
             elapsed: float) -> dict[str, Any]:
        # sps and time_s count from the start of this train() call (a resumed run restarts them)
        row: dict[str, Any] = {"update": self.update, "global_step": self.global_step, "episodes": self.episodes,
                               "sps": sps, "time_s": elapsed, **{f"loss_{k}": v for k, v in losses.items()}}
        if recent:
            rs = [e["r"] for e in recent if "r" in e]
            if rs:
                row["episodic_return"] = float(np.mean(rs))
                row["episodic_length"] = float(np.mean([e["l"] for e in recent if "l" in e]))
            st = [e["status"] for e in recent if "status" in e]
            if st:
                st = np.asarray(st)
                from rfppo.envs import COLLISIONS, EpisodeStatus

                row["success_rate"] = float(np.mean(st == EpisodeStatus.REACHED_GOAL))
                row["collision_rate"] = float(np.mean(np.isin(st, COLLISIONS)))
        self.history.append(row)
        with open(self.out / "progress.jsonl", "a", encoding="utf-8") as fh:
            fh.write(json.dumps(row) + "\n")
        if writer is not None:
            for k in ("episodic_return", "episodic_length", "success_rate", "collision_rate"):
                if k in row:
                    writer.add_scalar(f"charts/{k}", row[k], self.global_step)
            writer.add_scalar("charts/SPS", sps, self.global_step)
            writer.add_scalar("charts/learning_rate", self.optimizer.lr_actor, self.global_step)
            for k, v in losses.items():
                writer.add_scalar(f"losses/{k}", v, self.global_step)
        return row

    def _keep_best(self, result: dict[str, float]) -> None:
        """best.safetensors: the checkpoint with the highest validation score so far (success rate first,
        then mean return; mean return alone for foreign envs). Model selection uses only the
        validation seeds, never the test seeds."""
        if not result:
            return
        score = [result.get("eval/success_rate", 0.0), result["eval/return_mean"]]
        if self.best_score is None or score > self.best_score:
            self.best_score = score
            save_checkpoint(self.out / BEST_FILE, self.payload())

    def _log_eval(self, writer, result: dict[str, float]) -> None:
        if not result:
            return
        self.history[-1].update(result)
        with open(self.out / "progress.jsonl", "a", encoding="utf-8") as fh:
            fh.write(json.dumps({"update": self.update, "global_step": self.global_step, "episodes": self.episodes,
                                 **result}) + "\n")
        if writer is not None:
            for k, v in result.items():
                writer.add_scalar(k, v, self.global_step)


def write_config(cfg: TrainConfig, out: Path) -> None:
    import yaml

    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "config.yaml.tmp"
    tmp.write_text(yaml.safe_dump(dataclasses.asdict(cfg), sort_keys=False))
    os.replace(tmp, out / "config.yaml")


# ---------------------------------------------------------------------- command line


def _resume(args) -> tuple[TrainConfig, dict[str, Any]]:
    """--resume: the saved settings unchanged but for --total-steps (said on stderr)."""
    given = [flag for flag, value in (("--config", args.config), ("--preset", args.preset), ("--seed", args.seed),
                                      ("--out", args.out), ("--env", args.env), ("--num-envs", args.num_envs),
                                      ("--no-key-points", args.no_key_points), ("--set", args.set)) if value]
    if given:
        raise ValueError(f"--resume continues a run with the settings it was started with; {', '.join(given)} "
                         "cannot change them (only --total-steps can)")
    payload = load_checkpoint(args.resume)
    cfg = saved_config(payload["config"])
    note = ""
    if args.total_steps and args.total_steps != cfg.total_steps:
        note = f"; total_steps changed from {cfg.total_steps} to {args.total_steps}"
        cfg = dataclasses.replace(cfg, total_steps=args.total_steps)
        cfg.validate()
    print(f"rfppo-train: resuming {args.resume} at update {payload['update']} (step {payload['global_step']}) "
          f"with its saved settings{note}", file=sys.stderr)
    return cfg, payload


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="rfppo-train", description="Train a PPO policy (rfppo/TFTA-v0 by default).")
    parser.add_argument("--config", metavar="FILE", help="YAML file of TrainConfig settings")
    parser.add_argument("--preset", help=f"one of {', '.join(PRESETS)} (default: default)")
    parser.add_argument("--total-steps", type=int)
    parser.add_argument("--seed", type=int)
    parser.add_argument("--out", metavar="DIR", help="output folder (default runs/train)")
    parser.add_argument("--resume", metavar="DIR",
                        help="continue the run whose checkpoint is in DIR, with the settings it was started with "
                             "(only --total-steps may change)")
    parser.add_argument("--env", metavar="ID", help="gymnasium env id with a Box action space")
    parser.add_argument("--no-key-points", action="store_true", help="disable Alg 2's key points (ablation)")
    parser.add_argument("--num-envs", type=int)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="any other TrainConfig setting (YAML value), repeatable")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    try:
        import yaml

        if args.resume:
            cfg, payload = _resume(args)
            out = Path(args.resume)
        else:
            values: dict[str, Any] = {}
            if args.config:
                with open(args.config, encoding="utf-8") as fh:
                    loaded = yaml.safe_load(fh) or {}
                if not isinstance(loaded, dict):
                    raise ValueError(f"'{args.config}' must hold a mapping of settings")
                values.update(loaded)
            for item in args.set:
                if "=" not in item:
                    raise ValueError(f"--set expects KEY=VALUE, got {item!r}")
                key, value = item.split("=", 1)
                values[key.strip()] = yaml.safe_load(value)
            for key, value in (("total_steps", args.total_steps), ("seed", args.seed), ("env_id", args.env),
                               ("num_envs", args.num_envs)):
                if value is not None:
                    values[key] = value
            if args.no_key_points:
                values["key_points"] = False
            cfg = make_config(args.preset or "default", **values)
            payload = None
            out = Path(args.out or "runs/train")
        write_config(cfg, out)
        trainer = Trainer(cfg, out, resume=payload)
        result = trainer.train(progress=not args.quiet)
    except (OSError, ValueError, TypeError) as err:
        print(f"rfppo-train: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("rfppo-train: interrupted", file=sys.stderr)
        return 130
    last = result["history"][-1] if result["history"] else {}
    print(json.dumps({"out": str(out), "global_step": result["global_step"], "updates": result["updates"],
                      "interrupted": result["interrupted"], "last": last}, indent=2))
    if result["interrupted"]:
        print(f"rfppo-train: stopped by {result['interrupted']} after update {result['updates']}; the checkpoint "
              f"is in {out} (continue with --resume {out})", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
