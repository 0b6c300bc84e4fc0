"""The PPO trainer (paper II.A.2; CleanRL's loop): rollout -> GAE -> minibatch update -> log, with
validation on its own seeds, atomic checkpoints every few updates, and exact resumption.

Actor and critic of 4 fully connected layers with ReLU, tanh on the actor's output, a Gaussian
policy, GAE, the clipped surrogate, an MSE critic, minibatch epochs, gradient clipping and
observation normalisation whose statistics are saved with every checkpoint and frozen at
evaluation. Truncated episodes are bootstrapped with the critic's value of their final
observation; terminated ones are not (docs/model.md section 8)."""

from __future__ import annotations

import dataclasses
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from rfppo.checkpoint import CHECKPOINT_FORMAT, load_checkpoint, save_checkpoint
from rfppo.envs import ENV_ID
from rfppo.train import env_state, seeding
from rfppo.train.config import TrainConfig
from rfppo.train.hard_scenarios import HardScenarios
from rfppo.train.log import TrainingLog, episode_summary
from rfppo.train.networks import ActorCritic
from rfppo.train.optimiser import FlatAdam
from rfppo.train.ppo import PPOUpdate
from rfppo.train.resume_checks import checkpoint_field, one_line
from rfppo.train.rollout import ActionBounds, ObservationNormaliser, make_envs, make_rollout
from rfppo.train.stop_signals import install_stop_handlers
from rfppo.train.validation import Validator, validation_score

CHECKPOINT_FILE, BEST_FILE = "checkpoint.safetensors", "best.safetensors"



WIDENABLE_BLOCKS = ("radar_sites", "wind")  # optional observation blocks at the end: a fine-tune may add them

class Trainer:
    """PPO on a vector env. Build it from a TrainConfig and an output folder (and, to resume, the
    payload of its last checkpoint); train() runs until total_steps or a stop signal."""

    def __init__(self, cfg: TrainConfig, out_dir: str | os.PathLike, resume: dict[str, Any] | None = None):
        import torch

        self.cfg = cfg
        self.out = Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        torch.set_num_threads(cfg.torch_threads)
        seeding.seed_everything(cfg.seed)
        self.envs = make_envs(cfg, cfg.num_envs)
        self.obs_dim = int(np.prod(self.envs.single_observation_space.shape))
        self.act_dim = int(np.prod(self.envs.single_action_space.shape))
        self.bounds = ActionBounds(self.envs.single_action_space)
        # Actor and critic side by side in one flat tensor, one backward and one Adam step per
        # minibatch for both (they share no parameters; see rfppo.train.networks).
        self.nets = ActorCritic(self.obs_dim, self.act_dim, cfg.hidden, cfg.init_log_std)
        self.optimizer = FlatAdam(self.nets, cfg.lr_actor, cfg.lr_critic, eps=1e-5)
        self.ppo = PPOUpdate(cfg, self.nets, self.optimizer)
        self.normaliser = ObservationNormaliser(self.obs_dim, cfg.norm_obs, cfg.obs_clip)
        self.validator = Validator(cfg, getattr(self.envs, "terrain", None))
        self.hard = HardScenarios(cfg.hard_replay_capacity) if cfg.hard_replay_probability > 0 else None
        self.global_step = self.update = self.episodes = 0
        self.history: list[dict[str, Any]] = []
        self.best_score: list[float] | None = None
        self.interrupted: str | None = None
        self._resume_obs = None
        if resume is not None:
            self._restore(resume)
        elif cfg.init_from is not None:
            self._initialise_from(_starting_point(cfg.init_from), cfg.init_from)

    @property
    def obs_rms(self):
        """The observation statistics (saved with checkpoints, frozen at evaluation)."""
        return self.normaliser.stats

    # -- the loop
    def train(self, progress: bool = True) -> dict[str, Any]:
        num_updates = max(1, self.cfg.total_steps // self.cfg.batch_size)
        log = TrainingLog(self.out, self.update, self.global_step, num_updates - self.update, progress)
        self.interrupted = None
        restore = install_stop_handlers(self.stop, lambda: self.interrupted is not None)
        # Denormal floats flushed to zero while training (this thread's processor state, numpy
        # included; restored afterwards): the actor's tiny initial output layer and Adam's second
        # moments produce values below 1e-38, which x86 handles far slower (a minibatch update
        # took 2.9 ms with them, 1.9 ms without, in a micro-benchmark).
        import torch

        flushed_before = denormals_flushed()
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

    def _loop(self, num_updates: int, log: TrainingLog) -> None:
        cfg = self.cfg
        rollout = self._start_rollout()
        started = (time.perf_counter(), self.global_step)
        while self.update < num_updates and self.interrupted is None:
            if cfg.anneal_lr:                                          # learning rates fall linearly to 0
                frac = 1.0 - self.update / num_updates
                self.optimizer.set_learning_rates(frac * cfg.lr_actor, frac * cfg.lr_critic)
            batch = rollout.collect()                                  # rollout
            if self.hard is not None and self.hard.update(batch.episodes):  # experiment: hard episodes replayed
                self.envs.native.set_hard_scenario_seeds(self.hard.seeds)
            losses = self.ppo(batch)                                   # GAE, then the minibatch epochs
            self.global_step += cfg.batch_size
            self.episodes += len(batch.episodes)
            self.update += 1
            self._log_update(log, losses, batch.episodes, started)     # log
            if cfg.eval_every and self.update % cfg.eval_every == 0:   # validate, keep the best
                self._validate(log)
            if cfg.checkpoint_every and self.update % cfg.checkpoint_every == 0:
                self._save(CHECKPOINT_FILE)

    def stop(self, reason: str) -> None:
        """Stop after the update in progress (a signal's name: the run's `interrupted`)."""
        self.interrupted = reason

    def _start_rollout(self):
        """The rollout collector, started on the envs' first observations (a resumed run goes on
        with its restored episodes, their observations already counted)."""
        rollout = make_rollout(self.envs, self.cfg, self.nets, self.normaliser, self.bounds)
        resumed_obs, self._resume_obs = self._resume_obs, None
        if resumed_obs is not None:
            rollout.start(resumed_obs, update_stats=False)
        else:
            obs, _ = self.envs.reset(seed=self.cfg.seed + 7919 * self.update)
            rollout.start(obs)
        return rollout

    def _log_update(self, log: TrainingLog, losses: dict[str, float], episodes: list, started: tuple) -> None:
        elapsed = time.perf_counter() - started[0]
        row = {"update": self.update, "global_step": self.global_step, "episodes": self.episodes,
               "sps": (self.global_step - started[1]) / max(elapsed, 1e-9), "time_s": elapsed,
               **{f"loss_{k}": v for k, v in losses.items()}, **episode_summary(episodes),
               **({"hard_scenarios": len(self.hard)} if self.hard is not None else {})}
        self.history.append(row)
        log.update_row(row, self.optimizer.lr_actor)

    def _validate(self, log: TrainingLog) -> None:
        """Validation, and best.safetensors: the checkpoint with the highest validation score so
        far. Model selection uses only the validation seeds, never the test seeds."""
        result = self.validation_result(self.cfg.eval_episodes)
        if not result:
            return
        self.history[-1].update(result)
        log.validation_row({"update": self.update, "global_step": self.global_step, "episodes": self.episodes}, result)
        score = validation_score(result)
        if self.best_score is None or score > self.best_score:
            self.best_score = score
            self._save(BEST_FILE)

    # -- the policy
    def env_action(self, raw: np.ndarray) -> np.ndarray:
        """The policy's actions in [-1, 1] as the env's (scaled to its bounds, clipped)."""
        return self.bounds.to_env(raw)

    def deterministic_action(self, obs: np.ndarray) -> np.ndarray:
        """The actor's mean (tanh output in [-1, 1]) for raw observations [N, ...], frozen
        normalisation: what PolicyController flies (the same C++ policy)."""
        return self.nets.gaussian_policy(with_critic=False).mean(self.normaliser(np.asarray(obs), update=False))

    def validation_result(self, episodes: int) -> dict[str, float]:
        """The first `episodes` validation episodes flown with the deterministic policy (eval/ keys)."""
        return self.validator.fly(episodes, lambda obs: self.env_action(self.deterministic_action(obs)))

    # -- checkpoints
    def payload(self) -> dict[str, Any]:
        return {"format": CHECKPOINT_FORMAT, "config": dataclasses.asdict(self.cfg), "obs_dim": self.obs_dim,
                "act_dim": self.act_dim, "act_low": self.bounds.low.tolist(), "act_high": self.bounds.high.tolist(),
                "actor": self.nets.actor_state_dict(), "critic": self.nets.critic_state_dict(),
                "optimizer": self.optimizer.state_dict(),
                "obs_rms": self.obs_rms.state(), "global_step": self.global_step, "update": self.update,
                "episodes": self.episodes, "history": self.history, "best_score": self.best_score,
                "rng": seeding.rng_state(), "env_state": env_state.snapshot(self.envs),
                "hard_scenarios": self.hard.state() if self.hard is not None else []}

    def _save(self, name: str) -> None:
        """A checkpoint, and for the rfppo env its policy file beside it (NAME.policy.safetensors,
        what rfppo-plan and the C++ API read)."""
        payload = self.payload()
        save_checkpoint(self.out / name, payload)
        if self.cfg.env_id == ENV_ID:
            from rfppo.policy_file import policy_path_for, write_policy_file

            write_policy_file(policy_path_for(self.out / name), payload)

    def _load_networks(self, p: dict[str, Any], optimizer: bool) -> None:
        """The checkpoint's actor, critic, observation statistics and (optionally) optimiser state."""
        import torch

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
        p = self._widened_for_site_observation(p, source)
        if self.cfg.init_zero_action_head:
            p = {**p, "actor": _zero_action_head(p["actor"])}
        try:
            self._load_networks(p, optimizer=False)
        except ValueError as err:
            raise ValueError(f"init_from '{source}': {err}") from None

    def _widened_for_site_observation(self, p: dict[str, Any], source: str) -> dict[str, Any]:
        """A policy trained without the radar-site (or wind) observation, fine-tuned with it: those
        blocks are the observation's last, so the old observation is its prefix; the first layers
        take the new inputs with zero weights (the policy starts as it was) and their statistics
        start at 0, 1."""
        old = int(p.get("obs_dim", self.obs_dim))
        if old == self.obs_dim:
            return p
        from rfppo.envs import EnvConfig, observation_layout

        layout = [b for b in observation_layout(EnvConfig.from_kwargs(**self.cfg.env_config)) if b["size"] > 0]
        extra, added = self.obs_dim - old, 0
        while layout and layout[-1]["name"] in WIDENABLE_BLOCKS and added < extra:
            added += layout.pop()["size"]
        if added != extra:
            return p  # the networks' own check names the mismatch
        import torch

        def widen(net: dict[str, Any], key: str) -> dict[str, Any]:
            w = torch.as_tensor(np.asarray(net[key]), dtype=torch.float32)
            return {**net, key: torch.cat([w, torch.zeros(w.shape[0], extra)], dim=1)}

        rms = p["obs_rms"]
        print(f"init_from '{source}': observation {old} -> {self.obs_dim} (the new blocks added with zero "
              "weights)", flush=True)
        return {**p, "obs_dim": self.obs_dim, "actor": widen(p["actor"], "body.0.weight"),
                "critic": p["critic"] if p["critic"]["0.weight"].shape[1] == self.obs_dim else widen(p["critic"], "0.weight"),
                "obs_rms": {"mean": np.concatenate([np.asarray(rms["mean"]), np.zeros(extra)]),
                            "var": np.concatenate([np.asarray(rms["var"]), np.ones(extra)]), "count": rms["count"]}}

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


def _zero_action_head(actor: dict[str, Any]) -> dict[str, Any]:
    """The actor with its output layer (the highest-numbered layer of its body) all zero: its mean
    action is 0 for every observation, its features and log std kept."""
    last = max(int(k.split(".")[1]) for k in actor if k.startswith("body."))
    head = (f"body.{last}.weight", f"body.{last}.bias")
    return {k: np.zeros_like(np.asarray(v)) if k in head else v for k, v in actor.items()}


def _starting_point(path: str) -> dict[str, Any]:
    """init_from's payload: a checkpoint (or run folder), or a policy file (its actor and statistics)."""
    from rfppo.policy_file import is_policy_file, starting_point

    return starting_point(path) if os.path.isfile(path) and is_policy_file(path) else load_checkpoint(path)


def denormals_flushed() -> bool:
    """Whether this thread currently flushes denormal floats to zero."""
    tiny = np.array([5e-324])
    return bool((tiny * 1.0)[0] == 0.0)
