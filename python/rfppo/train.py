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
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rfppo import env_state, seeding
from rfppo.checkpoint import CHECKPOINT_FORMAT, load_checkpoint, resolve_checkpoint_path, save_checkpoint  # noqa: F401
from rfppo.networks import ActorCritic, FlatAdam
from rfppo.ppo_update import PPOUpdate
from rfppo.resume_checks import check_progress, check_run_config, check_setting_types, checkpoint_field, one_line
from rfppo.rollouts import NativeRollout, PythonRollout, RunningMeanStd, make_envs  # noqa: F401
from rfppo.hard_scenarios import HardScenarios
from rfppo.stop_signals import install_stop_handlers
from rfppo.train_log import TrainingLog, episode_summary
from rfppo.validation import Validator, validation_score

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
    # filter distillation (docs/model.md 6.6): weight of the actor mean's squared distance to the
    # field the safety filter flew where it replaced the policy's action (needs env_config safety_filter)
    distill_weight: float = 0.0
    # hard-scenario replay (docs/model.md 6.7): the probability that a training episode replays the
    # seed of a recent hard episode (failed, or the safety filter stepped in; 0: off), and how many
    # such seeds are kept (rfppo env only)
    # temporal smoothness (docs/model.md 6.8): weight of the squared change of the actor's mean from
    # one step to the next (CAPS), so that the deterministic policy does not jitter its action
    smooth_weight: float = 0.0
    hard_replay_probability: float = 0.0
    hard_replay_capacity: int = 1000
    init_log_std: float = -0.5         # initial Gaussian log std of the actions
    # fine-tuning: start from the actor, critic and observation statistics of this checkpoint (a
    # file or a run folder), with a fresh optimiser, counters and curve (docs/model.md 8)
    init_from: str | None = None
    norm_obs: bool = True
    obs_clip: float = 10.0
    reward_scale: float = 1.0          # rewards are multiplied by this before learning
    key_points: bool = True            # Alg 2 via MD-RRT* (rfppo env only)
    key_point_iterations: int = 2000
    terrain: str | None = None         # DEM path(s) for the rfppo env (default: the bundled map)
    env_config: dict[str, Any] = field(default_factory=dict)  # rfppo.EnvConfig fields
    # rfppo.EnvConfig fields the validation env takes instead of env_config's (e.g. safety_filter
    # false: a policy trained behind the filter is validated, and its best checkpoint chosen, bare)
    eval_env_config: dict[str, Any] = field(default_factory=dict)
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
                     "torch_threads", "key_point_iterations", "hard_replay_capacity"):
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
        for name in ("env_config", "eval_env_config"):
            if not isinstance(getattr(self, name), dict):
                raise ValueError(f"{name} must be a mapping of rfppo.EnvConfig settings, got {getattr(self, name)!r}")
        distill = float(self.distill_weight)
        if not (math.isfinite(distill) and distill >= 0):
            raise ValueError(f"distill_weight must be >= 0 and finite, got {self.distill_weight!r}")
        if distill > 0 and (self.env_id != "rfppo/TFTA-v0" or self.env_config.get("safety_filter") is not True):
            raise ValueError(f"distill_weight {distill} learns from the safety filter: it needs the rfppo env with "
                             "env_config safety_filter true")
        smooth = float(self.smooth_weight)
        if not (math.isfinite(smooth) and smooth >= 0):
            raise ValueError(f"smooth_weight must be >= 0 and finite, got {self.smooth_weight!r}")
        replay = float(self.hard_replay_probability)
        if not 0.0 <= replay <= 1.0:
            raise ValueError(f"hard_replay_probability must lie in [0, 1], got {self.hard_replay_probability!r}")
        if replay > 0 and self.env_id != "rfppo/TFTA-v0":
            raise ValueError(f"hard_replay_probability {replay} replays rfppo scenario seeds: it needs the rfppo env, "
                             f"not {self.env_id!r}")
        if "hard_replay_probability" in self.env_config or "hard_replay_probability" in self.eval_env_config:
            raise ValueError("hard_replay_probability is a training setting (TrainConfig.hard_replay_probability), "
                             "not one of env_config / eval_env_config")
        if self.init_from is not None and not isinstance(self.init_from, str):
            raise ValueError(f"init_from must be the path of a checkpoint or run folder, got {self.init_from!r}")
        if self.seed < 0 or self.eval_every < 0 or self.checkpoint_every < 0 or self.eval_episodes < 0:
            raise ValueError("seed, eval_every, checkpoint_every and eval_episodes must be >= 0")


PRESETS: dict[str, dict[str, Any]] = {
    # Tuned to learn quickly on two CPU cores (the recipe of the policy shipped until 2026-12-16 and of the large-transport one; docs/model.md §6 on
    # why the env's reward weights differ from the paper's, docs/benchmarks.md for its numbers).
    "default": {
        "total_steps": 10_000_000, "lr_actor": 3e-4, "init_log_std": -1.5, "eval_episodes": 128, "eval_every": 40,
        "compile": True,
        "env_config": {"progress_weight": 0.0, "progress_gain": 100.0, "step_cost": 0.1, "turn_weight": 40.0,
                       "w_h": 0.1, "w_p": 0.1, "w_o": 4.0, "goal_reward": 100.0, "crash_reward": -300.0},
    },
    # Terrain following and masking (docs/model.md 6.2): the look-ahead ground field, the band
    # term that keeps growing away from the band, the radar-exposure term, turns and pitch
    # changes charged apart, Eq 12 on the threat's volume, a = 0 passing threats beside them;
    # trained behind the safety filter with the shield term and the foresight observation,
    # validated bare (6.4, 6.5). The shipped policy's recipe (its best validation checkpoint).
    "terrain-following": {
        "total_steps": 6_000_000, "lr_actor": 3e-4, "init_log_std": -1.5, "eval_episodes": 128, "eval_every": 40,
        "compile": True,
        "env_config": {"ground_field": "look-ahead", "progress_weight": 0.0, "progress_gain": 100.0,
                       "step_cost": 0.1, "track_turn_weight": 40.0, "climb_turn_weight": 5.0, "w_h": 0.0,
                       "band_weight": 0.3, "in_band_weight": 0.05, "exposure_weight": 0.1,
                       "threat_on_volume": True, "w_p": 0.1,
                       "w_o": 4.0, "goal_reward": 100.0, "crash_reward": -300.0,
                       # trained behind the filter (with a wider margin than its default 300 m), charged 2 per
                       # step it replaced (docs/model.md 6.5)
                       "safety_filter": True, "safety_margin_m": 700.0, "shield_weight": 2.0,
                       "foresight_observation": True,
                       # a = 0 passes threats beside them, not over them (theta 0: Eq 5's horizontal
                       # tangent; rho, sigma 2: measured best fixed pair for it, docs/model.md 6.2)
                       "action_rho": 2.0, "action_sigma": 2.0, "action_theta": 0.0},
        "eval_env_config": {"safety_filter": False},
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
    check_setting_types(saved, TrainConfig)
    cfg = TrainConfig(**saved)
    cfg.validate()
    return cfg


def _starting_point(path: str) -> dict[str, Any]:
    """init_from's payload: a checkpoint (or run folder), or a policy file (its actor and statistics)."""
    from rfppo.policy_file import is_policy_file, starting_point

    return starting_point(path) if os.path.isfile(path) and is_policy_file(path) else load_checkpoint(path)


def _denormals_flushed() -> bool:
    """Whether this thread currently flushes denormal floats to zero."""
    tiny = np.array([5e-324])
    return bool((tiny * 1.0)[0] == 0.0)


def _torch():
    import torch

    return torch


# ---------------------------------------------------------------------- the trainer


class Trainer:
    """PPO on a vector env (CleanRL's loop: collect -> advantages -> update -> log), with
    validation, atomic checkpoints and exact resumption (docs/model.md section 8)."""

    def __init__(self, cfg: TrainConfig, out_dir: str | os.PathLike, resume: dict[str, Any] | None = None):
        torch = _torch()
        self.cfg = cfg
        self.out = Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        torch.set_num_threads(cfg.torch_threads)
        seeding.seed_everything(cfg.seed)
        self.envs = make_envs(cfg, cfg.num_envs)
        self.obs_dim = int(np.prod(self.envs.single_observation_space.shape))
        space = self.envs.single_action_space
        self.act_dim = int(np.prod(space.shape))
        self.act_low, self.act_high = space.low.astype(np.float32), space.high.astype(np.float32)
        # Actor and critic side by side in one flat tensor, one backward and one Adam step per
        # minibatch for both (they share no parameters; see rfppo.networks).
        self.nets = ActorCritic(self.obs_dim, self.act_dim, cfg.hidden, cfg.init_log_std)
        self.optimizer = FlatAdam(self.nets, cfg.lr_actor, cfg.lr_critic, eps=1e-5)
        self.ppo = PPOUpdate(cfg, self.nets, self.optimizer)
        self.obs_rms = RunningMeanStd((self.obs_dim,))
        self.validator = Validator(cfg, getattr(self.envs, "terrain", None))
        self.hard = HardScenarios(cfg.hard_replay_capacity) if cfg.hard_replay_probability > 0 else None
        self.global_step = self.update = self.episodes = 0
        self.history: list[dict[str, Any]] = []
        self.best_score: list[float] | None = None
        self.force_python_rollout = False  # tests: the step-by-step loop on the rfppo env too
        self.interrupted: str | None = None
        self._resume_obs = None
        if resume is not None:
            self._restore(resume)
        elif cfg.init_from is not None:
            self._initialise_from(_starting_point(cfg.init_from), cfg.init_from)

    # -- checkpoint state
    def payload(self) -> dict[str, Any]:
        return {"format": CHECKPOINT_FORMAT, "config": dataclasses.asdict(self.cfg), "obs_dim": self.obs_dim,
                "act_dim": self.act_dim, "act_low": self.act_low.tolist(), "act_high": self.act_high.tolist(),
                "actor": self.nets.actor_state_dict(), "critic": self.nets.critic_state_dict(),
                "optimizer": self.optimizer.state_dict(),
                "obs_rms": self.obs_rms.state(), "global_step": self.global_step, "update": self.update,
                "episodes": self.episodes, "history": self.history, "best_score": self.best_score,
                "rng": seeding.rng_state(), "env_state": env_state.snapshot(self.envs),
                "hard_scenarios": self.hard.state() if self.hard is not None else []}

    def _load_networks(self, p: dict[str, Any], optimizer: bool) -> None:
        """The checkpoint's actor, critic, observation statistics and (optionally) optimiser state."""
        torch = _torch()
        if p["obs_dim"] != self.obs_dim or p["act_dim"] != self.act_dim:
            raise ValueError(f"checkpoint spaces (obs {p['obs_dim']}, act {p['act_dim']}) do not match the env "
                             f"(obs {self.obs_dim}, act {self.act_dim})")

        def tensors(state: dict[str, Any]) -> dict[str, Any]:
            return {k: torch.from_numpy(np.array(v)) if isinstance(v, np.ndarray) else v for k, v in state.items()}

        try:
            self.nets.load_state_dicts(tensors(p["actor"]), tensors(p["critic"]))
            if optimizer:
                self.optimizer.load_state_dict(tensors(p["optimizer"]))
        except (RuntimeError, KeyError, ValueError, TypeError, AttributeError) as err:
            raise ValueError(f"the checkpoint's actor, critic{', optimizer' if optimizer else ''} do not fit the "
                             f"networks: {one_line(err)}") from None
        with checkpoint_field("obs_rms"):
            self.obs_rms.load(p["obs_rms"])

    def _initialise_from(self, p: dict[str, Any], source: str) -> None:
        """Fine-tuning (init_from): the networks and statistics of `p`, everything else afresh (a
        policy file has no critic: the fresh one stays)."""
        if "critic" not in p:
            p = {**p, "critic": self.nets.critic_state_dict()}
        try:
            self._load_networks(p, optimizer=False)
        except ValueError as err:
            raise ValueError(f"init_from '{source}': {err}") from None

    def _restore(self, p: dict[str, Any]) -> None:
        """The run's state from checkpoint payload `p`; ValueError naming the field that does not fit."""
        self._load_networks(p, optimizer=True)
        self.global_step, self.update, self.episodes = int(p["global_step"]), int(p["update"]), int(p.get("episodes", 0))
        with checkpoint_field("history"):
            self.history = list(p.get("history", []))
            if not all(isinstance(row, dict) for row in self.history):
                raise ValueError("it must be a list of objects")
        self.best_score = p.get("best_score")
        if p.get("rng"):
            with checkpoint_field("rng"):
                seeding.restore_rng_state(p["rng"])
        if self.hard is not None:
            with checkpoint_field("hard_scenarios"):
                self.hard.load(p.get("hard_scenarios", []))
                self.envs.native.set_hard_scenario_seeds(self.hard.seeds)
        # The episodes in progress: rebuilt when the checkpoint has them (then training goes on
        # exactly as if never stopped), else the envs start afresh (checkpoints converted from /2).
        with checkpoint_field("env_state"):
            self._resume_obs = env_state.restore(self.envs, p["env_state"]) if p.get("env_state") else None

    # -- policy
    def _norm(self, obs: np.ndarray, update: bool) -> np.ndarray:
        obs = np.asarray(obs).reshape(len(obs), -1).astype(np.float32)
        if not self.cfg.norm_obs:
            return obs
        if update:
            self.obs_rms.update(obs)
        return self.obs_rms.normalize(obs, self.cfg.obs_clip)

    def _env_action(self, raw: np.ndarray) -> np.ndarray:
        # tanh output in [-1, 1] scaled to the env's bounds; Gaussian samples clipped to them
        mid, half = (self.act_high + self.act_low) / 2, (self.act_high - self.act_low) / 2
        return np.clip(mid + half * raw, self.act_low, self.act_high)

    def deterministic_action(self, obs: np.ndarray) -> np.ndarray:
        """The actor's mean (tanh output in [-1, 1]) for raw observations [N, ...], frozen
        normalisation: what PolicyController flies (the same C++ policy)."""
        return self.nets.gaussian_policy(with_critic=False).mean(self._norm(np.asarray(obs), update=False))

    def evaluate(self, episodes: int) -> dict[str, float]:
        return self.validator.evaluate(episodes, lambda obs: self._env_action(self.deterministic_action(obs)))

    # -- the loop
    def train(self, progress: bool = True) -> dict[str, Any]:
        num_updates = max(1, self.cfg.total_steps // self.cfg.batch_size)
        log = TrainingLog(self.out, self.update, self.global_step, num_updates - self.update, progress)
        self.interrupted = None
        restore = install_stop_handlers(self._stop, lambda: self.interrupted is not None)
        # Denormal floats flushed to zero while training (this thread's processor state, numpy
        # included; restored afterwards): the actor's tiny initial output layer and Adam's second
        # moments produce values below 1e-38, which x86 handles far slower (a minibatch update
        # took 2.9 ms with them, 1.9 ms without, in a micro-benchmark).
        torch = _torch()
        flushed_before = _denormals_flushed()
        torch.set_flush_denormal(True)
        try:
            self._loop(num_updates, log)
        finally:
            torch.set_flush_denormal(flushed_before)
            restore()
        self._save(CHECKPOINT_FILE)
        log.close()
        return {"global_step": self.global_step, "updates": self.update, "history": self.history,
                "interrupted": self.interrupted}

    def _stop(self, signal_name: str) -> None:
        self.interrupted = signal_name

    def _loop(self, num_updates: int, log: TrainingLog) -> None:
        cfg = self.cfg
        rollout = self._start_rollouts()
        t_start, steps_at_start = time.perf_counter(), self.global_step
        while self.update < num_updates and self.interrupted is None:
            if cfg.anneal_lr:
                frac = 1.0 - self.update / num_updates
                self.optimizer.set_learning_rates(frac * cfg.lr_actor, frac * cfg.lr_critic)
            buffers, recent = rollout.collect()                      # collect
            if self.hard is not None and self.hard.update(recent):   # the hard episodes to replay
                self.envs.native.set_hard_scenario_seeds(self.hard.seeds)
            losses = self._update(*buffers)                          # advantages and update
            self.global_step += cfg.batch_size
            self.episodes += len(recent)
            self.update += 1
            elapsed = time.perf_counter() - t_start                  # log
            row = {"update": self.update, "global_step": self.global_step, "episodes": self.episodes,
                   "sps": (self.global_step - steps_at_start) / max(elapsed, 1e-9), "time_s": elapsed,
                   **{f"loss_{k}": v for k, v in losses.items()}, **episode_summary(recent),
                   **({"hard_scenarios": len(self.hard)} if self.hard is not None else {})}
            self.history.append(row)
            log.update_row(row, self.optimizer.lr_actor)
            if cfg.eval_every and self.update % cfg.eval_every == 0:  # validate, keep the best
                self._validate(log)
            if cfg.checkpoint_every and self.update % cfg.checkpoint_every == 0:
                self._save(CHECKPOINT_FILE)

    def _save(self, name: str) -> None:
        """A checkpoint, and for the rfppo env its policy file beside it (NAME.policy.safetensors,
        what rfppo-plan and the C++ API read)."""
        payload = self.payload()
        save_checkpoint(self.out / name, payload)
        if self.cfg.env_id == "rfppo/TFTA-v0":
            from rfppo.policy_file import policy_path_for, write_policy_file

            write_policy_file(policy_path_for(self.out / name), payload)

    def _update(self, *buffers) -> dict[str, float]:
        return self.ppo(*buffers)

    def _start_rollouts(self):
        """The rfppo env collects a rollout in one C++ call; any other env steps from Python.
        A resumed run goes on with its restored episodes (their observations already counted)."""
        from rfppo.envs import TFTAVectorEnv

        native = isinstance(self.envs, TFTAVectorEnv) and not self.force_python_rollout
        rollout = NativeRollout(self) if native else PythonRollout(self)
        resumed_obs, self._resume_obs = self._resume_obs, None
        if resumed_obs is not None:
            rollout.start(resumed_obs, update_stats=False)
        else:
            obs, _ = self.envs.reset(seed=self.cfg.seed + 7919 * self.update)
            rollout.start(obs)
        return rollout

    def _validate(self, log: TrainingLog) -> None:
        """Validation, and best.safetensors: the checkpoint with the highest validation score so
        far. Model selection uses only the validation seeds, never the test seeds."""
        result = self.evaluate(self.cfg.eval_episodes)
        if not result:
            return
        self.history[-1].update(result)
        log.validation_row({"update": self.update, "global_step": self.global_step, "episodes": self.episodes}, result)
        score = validation_score(result)
        if self.best_score is None or score > self.best_score:
            self.best_score = score
            self._save(BEST_FILE)


def write_config(cfg: TrainConfig, out: Path) -> None:
    import yaml

    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "config.yaml.tmp"
    tmp.write_text(yaml.safe_dump(dataclasses.asdict(cfg), sort_keys=False))
    os.replace(tmp, out / "config.yaml")


# ---------------------------------------------------------------------- seed sweeps


def train_one_seed(seed: int, out_dir: str | os.PathLike, preset: str, values: dict[str, Any]) -> dict[str, Any]:
    """One run of a sweep into out_dir: a fresh run, or (when out_dir holds its checkpoint, as after
    a worker died) that run continued from the checkpoint. Returns where and how far it got."""
    out = Path(out_dir)
    t0 = time.perf_counter()
    resumed = (out / "checkpoint.safetensors").exists()
    if resumed:
        payload = load_checkpoint(out)
        cfg = saved_config(payload["config"])
        check_progress(payload, cfg, out / CHECKPOINT_FILE)
    else:
        cfg, payload = make_config(preset, **{**values, "seed": int(seed)}), None
        write_config(cfg, out)
    result = Trainer(cfg, out, resume=payload).train(progress=False)
    return {"seed": int(seed), "out_dir": str(out), "global_step": result["global_step"], "resumed": resumed,
            "interrupted": result["interrupted"], "wall_time_s": round(time.perf_counter() - t0, 1)}


def _validation_rows(progress: Path) -> list[dict[str, float]]:
    rows = []
    with open(progress, encoding="utf-8") as fh:
        for line in fh:
            row = json.loads(line)
            if "eval/return_mean" in row:
                rows.append(row)
    return rows


def seeds_summary(runs: list[dict[str, Any]], out_root: str | os.PathLike) -> dict[str, Any]:
    """The seeds' validation curves side by side: per validation step (the steps every run
    reached), mean, std, min and max of each eval/ metric over the seeds; written as
    seeds_summary.json and the figure seeds_validation.png in out_root."""
    root = Path(out_root)
    curves = {r["seed"]: _validation_rows(Path(r["out_dir"]) / "progress.jsonl") for r in runs}
    by_step = {seed: {row["global_step"]: row for row in c} for seed, c in curves.items()}
    steps = sorted(set.intersection(*[set(rows) for rows in by_step.values()])) if by_step else []
    keys = sorted({k for c in curves.values() for row in c for k in row if k.startswith("eval/")})
    table: dict[str, dict[str, list[float]]] = {k: {"mean": [], "std": [], "min": [], "max": []} for k in keys}
    for step in steps:
        for k in keys:
            v = np.array([rows[step][k] for rows in by_step.values() if k in rows[step]], dtype=np.float64)
            for stat, fn in (("mean", np.mean), ("std", np.std), ("min", np.min), ("max", np.max)):
                table[k][stat].append(float(fn(v)) if v.size else float("nan"))
    final = {k: {str(seed): (c[-1][k] if c and k in c[-1] else None) for seed, c in curves.items()} for k in keys}
    summary = {"seeds": [r["seed"] for r in runs], "runs": runs, "steps": steps, "curves": table, "final": final}
    root.mkdir(parents=True, exist_ok=True)
    tmp = root / "seeds_summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, root / "seeds_summary.json")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = [k for k in ("eval/success_rate", "eval/return_mean") if k in table] or keys[:1]
    fig, axes = plt.subplots(1, max(len(shown), 1), figsize=(5.5 * max(len(shown), 1), 3.8), squeeze=False)
    for ax, k in zip(axes[0], shown):
        for seed, c in curves.items():
            ax.plot([row["global_step"] for row in c if k in row], [row[k] for row in c if k in row],
                    lw=0.8, alpha=0.5, label=f"seed {seed}")
        mean, std = np.array(table[k]["mean"]), np.array(table[k]["std"])
        ax.plot(steps, mean, color="black", lw=2, label="mean")
        ax.fill_between(steps, mean - std, mean + std, color="black", alpha=0.15, label="± std")
        ax.set_xlabel("environment steps")
        ax.set_title(k)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(root / "seeds_validation.png", dpi=120)
    plt.close(fig)
    return summary


def _seed_range(text: str) -> list[int]:
    a, sep, b = text.partition(":")
    if not sep or not a.strip().isdigit() or not b.strip().isdigit() or int(b) <= int(a):
        raise ValueError(f"--seeds takes A:B with integers 0 <= A < B (seeds A..B-1), got {text!r}")
    return list(range(int(a), int(b)))


def _sweep(args, values: dict[str, Any]) -> int:
    seeds = _seed_range(args.seeds)
    root = Path(args.out or "runs/seeds")
    make_config(args.preset or "default", **{**values, "seed": seeds[0]})  # bad settings fail here, once
    if args.ray is not None:
        from rfppo import distributed

        joined = distributed.connect(args.ray)
        print(f"rfppo-train: {len(seeds)} seeds on {joined}", file=sys.stderr)
        try:
            runs, info = distributed.train_seeds(train_one_seed, seeds, root, args.preset or "default", values,
                                                 progress=not args.quiet)
        finally:
            distributed.shutdown()
    else:
        runs = [train_one_seed(s, root / f"seed-{s}", args.preset or "default", values) for s in seeds]
        info = {"retried_runs": 0}
    summary = seeds_summary(runs, root)
    summary_short = {k: {"mean": v["mean"][-1], "std": v["std"][-1]} for k, v in summary["curves"].items() if v["mean"]}
    print(json.dumps({"out": str(root), "seeds": seeds, **info, "final_validation": summary_short}, indent=2))
    return 0


# ---------------------------------------------------------------------- command line


def _resume(args) -> tuple[TrainConfig, dict[str, Any], Path, str]:
    """--resume: the saved settings unchanged but for --total-steps (said on stderr), checked
    against the counters and the run folder's config.yaml; and the line that announces it."""
    given = [flag for flag, value in (("--config", args.config), ("--preset", args.preset), ("--seed", args.seed),
                                      ("--out", args.out), ("--env", args.env), ("--num-envs", args.num_envs),
                                      ("--seeds", args.seeds), ("--ray", args.ray), ("--init-from", args.init_from))
             if value is not None]
    given += [flag for flag, on in (("--no-key-points", args.no_key_points), ("--set", bool(args.set))) if on]
    if given:
        raise ValueError(f"--resume continues a run with the settings it was started with; {', '.join(given)} "
                         "cannot change them (only --total-steps can)")
    source = resolve_checkpoint_path(args.resume)
    payload = load_checkpoint(source)
    try:
        cfg = saved_config(payload["config"])
    except (ValueError, TypeError) as err:
        raise ValueError(f"checkpoint '{source}': {one_line(err)}") from None
    check_progress(payload, cfg, source)
    check_run_config(Path(args.resume) / "config.yaml", cfg, source, args.total_steps)
    note = ""
    if args.total_steps is not None and args.total_steps != cfg.total_steps:
        note = f"; total_steps changed from {cfg.total_steps} to {args.total_steps}"
        cfg = dataclasses.replace(cfg, total_steps=args.total_steps)
        cfg.validate()
    announce = (f"rfppo-train: resuming {args.resume} at update {payload['update']} (step {payload['global_step']}) "
                f"with its saved settings{note}")
    return cfg, payload, source, announce


def _trainer(cfg: TrainConfig, out: Path, payload: dict[str, Any] | None, source: Path | None,
             announce: str | None) -> Trainer:
    """The Trainer of the command line; what does not fit in a resumed checkpoint names the file
    (and the resume is announced on stderr once it has been restored)."""
    try:
        trainer = Trainer(cfg, out, resume=payload)
    except ValueError as err:
        if payload is None:
            raise
        raise ValueError(f"cannot resume from '{source}': {err}") from None
    if announce:
        print(announce, file=sys.stderr)
    write_config(cfg, out)
    return trainer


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
    parser.add_argument("--init-from", metavar="PATH",
                        help="fine-tune: start from the networks of this checkpoint or run folder, or from the "
                             "actor of a policy file (fresh optimiser, counters and, for a policy file, critic; "
                             "TrainConfig init_from)")
    parser.add_argument("--env", metavar="ID", help="gymnasium env id with a Box action space")
    parser.add_argument("--no-key-points", action="store_true", help="disable Alg 2's key points (ablation)")
    parser.add_argument("--aircraft", metavar="NAME",
                        help="aircraft preset the env's scenarios fly (env_config aircraft; default paper)")
    parser.add_argument("--num-envs", type=int)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="any other TrainConfig setting (YAML value), repeatable")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--seeds", metavar="A:B", help="train seeds A..B-1 apart, each into OUT/seed-N, then "
                        "write OUT/seeds_summary.json and OUT/seeds_validation.png (mean and spread)")
    parser.add_argument("--ray", nargs="?", const="local", metavar="ADDRESS",
                        help="with --seeds: run the seeds as Ray tasks on a local Ray instance, or on the cluster "
                             "at ADDRESS (HOST:PORT, or auto); pip install 'rfppo[ray]'")
    args = parser.parse_args(argv)
    try:
        import yaml

        if args.resume:
            cfg, payload, source, announce = _resume(args)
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
                               ("num_envs", args.num_envs), ("init_from", args.init_from)):
                if value is not None:
                    values[key] = value
            if args.no_key_points:
                values["key_points"] = False
            if args.aircraft:
                values["env_config"] = {**values.get("env_config", {}), "aircraft": args.aircraft}
            if args.seeds is not None:
                if args.seed is not None:
                    raise ValueError("--seeds and --seed exclude each other")
                return _sweep(args, values)
            if args.ray is not None:
                raise ValueError("--ray runs a seed sweep: give --seeds A:B")
            cfg = make_config(args.preset or "default", **values)
            payload = source = announce = None
            out = Path(args.out or "runs/train")
        trainer = _trainer(cfg, out, payload, source, announce)
        result = trainer.train(progress=not args.quiet)
    except (OSError, ValueError, TypeError, RuntimeError) as err:  # ConnectionError is an OSError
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
