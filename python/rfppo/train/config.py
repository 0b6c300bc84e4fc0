"""Every setting of a training run (:class:`TrainConfig`), the named recipes (``PRESETS``), and
how a run's settings are made, checked, saved and read back.

Three experiments are in the settings and off by default, each behind one switch; what they
measured is in docs/lab-notes.md: filter distillation (``distill_weight``), hard-scenario replay
(``hard_replay_probability``) and temporal smoothness (``smooth_weight``)."""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rfppo.envs import ENV_ID
from rfppo.train.resume_checks import check_setting_types


@dataclass
class TrainConfig:
    """Every setting of a training run (saved with each checkpoint and as config.yaml).

    "Validation" is the trainer's: deterministic episodes on the validation seeds (``eval_*``
    settings, ``eval/`` keys of progress.jsonl) that choose best.safetensors. ``rfppo-eval`` flies
    the test seeds; :meth:`check` checks the settings themselves."""

    env_id: str = ENV_ID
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
    # experiment, off (docs/model.md 6.6): filter distillation, the weight of the actor mean's squared
    # distance to the field the safety filter flew where it replaced the policy's action (needs
    # env_config safety_filter)
    distill_weight: float = 0.0
    # experiment, off (docs/model.md 6.8): temporal smoothness (CAPS), the weight of the squared change
    # of the actor's mean from one step to the next
    smooth_weight: float = 0.0
    # experiment, off (docs/model.md 6.7): hard-scenario replay, the probability that a training
    # episode replays the seed of a recent hard episode (failed, or the safety filter stepped in), and
    # how many such seeds are kept (rfppo env only)
    hard_replay_probability: float = 0.0
    hard_replay_capacity: int = 1000
    init_log_std: float = -0.5         # initial Gaussian log std of the actions
    # fine-tuning: start from the actor, critic and observation statistics of this checkpoint (a
    # file or a run folder), with a fresh optimiser, counters and curve (docs/model.md 8)
    init_from: str | None = None
    # with init_from: zero the actor's output layer, so that the policy starts flying the action
    # map's centre with init_from's features and critic (a new action map; docs/model.md 8)
    init_zero_action_head: bool = False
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
    eval_every: int = 10               # updates between validations (0: never)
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

    def check(self) -> None:
        """ValueError naming the first setting out of its range."""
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
        self._check_experiments()
        if self.init_from is not None and not isinstance(self.init_from, str):
            raise ValueError(f"init_from must be the path of a checkpoint or run folder, got {self.init_from!r}")
        if not isinstance(self.init_zero_action_head, bool):
            raise ValueError(f"init_zero_action_head must be true or false, got {self.init_zero_action_head!r}")
        if self.init_zero_action_head and self.init_from is None:
            raise ValueError("init_zero_action_head zeroes the output layer of init_from's actor: it needs init_from")
        if self.seed < 0 or self.eval_every < 0 or self.checkpoint_every < 0 or self.eval_episodes < 0:
            raise ValueError("seed, eval_every, checkpoint_every and eval_episodes must be >= 0")

    def _check_experiments(self) -> None:
        distill = float(self.distill_weight)
        if not (math.isfinite(distill) and distill >= 0):
            raise ValueError(f"distill_weight must be >= 0 and finite, got {self.distill_weight!r}")
        if distill > 0 and (self.env_id != ENV_ID or self.env_config.get("safety_filter") is not True):
            raise ValueError(f"distill_weight {distill} learns from the safety filter: it needs the rfppo env with "
                             "env_config safety_filter true")
        smooth = float(self.smooth_weight)
        if not (math.isfinite(smooth) and smooth >= 0):
            raise ValueError(f"smooth_weight must be >= 0 and finite, got {self.smooth_weight!r}")
        replay = float(self.hard_replay_probability)
        if not 0.0 <= replay <= 1.0:
            raise ValueError(f"hard_replay_probability must lie in [0, 1], got {self.hard_replay_probability!r}")
        if replay > 0 and self.env_id != ENV_ID:
            raise ValueError(f"hard_replay_probability {replay} replays rfppo scenario seeds: it needs the rfppo env, "
                             f"not {self.env_id!r}")
        if "hard_replay_probability" in self.env_config or "hard_replay_probability" in self.eval_env_config:
            raise ValueError("hard_replay_probability is a training setting (TrainConfig.hard_replay_probability), "
                             "not one of env_config / eval_env_config")


PRESETS: dict[str, dict[str, Any]] = {
    # The shipped policy's recipe (docs/model.md 6.2-6.5; tools/train_policy.sh): the look-ahead
    # ground field, the band and radar-exposure terms, turns and pitch changes charged apart, Eq 12
    # on the threat's volume; trained behind the safety filter with the shield term and the
    # foresight observation, validated bare; the shipped file is its best validation checkpoint.
    "terrain-following": {
        "total_steps": 6_000_000, "lr_actor": 3e-4, "init_log_std": -1.5, "eval_episodes": 128, "eval_every": 40,
        "compile": True,
        "env_config": {"ground_field": "look-ahead", "progress_weight": 0.0, "progress_gain": 100.0,
                       "step_cost": 0.1, "track_turn_weight": 40.0, "climb_turn_weight": 5.0, "w_h": 0.0,
                       "band_weight": 0.3, "in_band_weight": 0.05, "exposure_weight": 0.1,
                       "threat_on_volume": True, "w_p": 0.1,
                       "w_o": 4.0, "goal_reward": 100.0, "crash_reward": -300.0,
                       # behind the filter (a wider margin than its default 300 m), charged 2 per step it
                       # replaced (docs/model.md 6.5)
                       "safety_filter": True, "safety_margin_m": 700.0, "shield_weight": 2.0,
                       "foresight_observation": True,
                       # a = 0 passes threats beside them, not over them (theta 0: Eq 5's horizontal
                       # tangent; rho, sigma 2: the best fixed pair for it, docs/model.md 6.2)
                       "action_rho": 2.0, "action_sigma": 2.0, "action_theta": 0.0},
        "eval_env_config": {"safety_filter": False},
    },
    # The paper's env (Eq 3's ground field, no filter) with the reward weights that train on it
    # (docs/model.md 6): what rfppo-train trains without --preset; the recipe of the large-transport
    # policy and of the paper-preset policy shipped before terrain-following (docs/benchmarks.md).
    "shaped": {
        "total_steps": 10_000_000, "lr_actor": 3e-4, "init_log_std": -1.5, "eval_episodes": 128, "eval_every": 40,
        "compile": True,
        "env_config": {"progress_weight": 0.0, "progress_gain": 100.0, "step_cost": 0.1, "turn_weight": 40.0,
                       "w_h": 0.1, "w_p": 0.1, "w_o": 4.0, "goal_reward": 100.0, "crash_reward": -300.0},
    },
    # The paper's settings (section III): batch 512, both learning rates 1e-3, gamma 0.98,
    # 10 000 episodes (about 7 M steps at ~700 steps per episode); the paper's reward weights.
    "paper": {"num_envs": 8, "num_steps": 64, "lr_actor": 1e-3, "lr_critic": 1e-3, "gamma": 0.98,
              "total_steps": 7_000_000},
    # A foreign task to check the trainer: Pendulum-v1.
    "pendulum": {"env_id": "Pendulum-v1", "num_envs": 4, "num_steps": 1024, "total_steps": 200_000,
                 "lr_actor": 1e-3, "lr_critic": 1e-3, "gamma": 0.9, "gae_lambda": 0.95, "update_epochs": 10,
                 "num_minibatches": 64, "hidden": 64, "init_log_std": 0.0, "reward_scale": 0.1,
                 "key_points": False, "eval_every": 0, "ent_coef": 0.0, "anneal_lr": True},
}


# The C-130 class's smoothing stage (docs/model.md 6.9, 5.1; data/README.md): the action low-pass,
# the filter's map-edge guard, the band held from below, and the flown path's turns charged until
# the flights are about as smooth as IFDS's. Measured stage by stage in docs/lab-notes.md 6.9; for
# the 747 class the same stages flew below the band's floor on gentle terrain, so its recipe (and
# its shipped policy) stays without them.
TRANSPORT_SMOOTHING = {
    "medium-transport": {"smooth_weight": 2.0, "env_config": {
        "action_smoothing": 0.12, "in_band_weight": 0.3, "band_weight": 1.0, "safety_map_edge_guard": 1,
        "track_turn_weight": 400.0, "climb_turn_weight": 600.0}},
    "large-transport": {"smooth_weight": 0.0, "env_config": {}},
}


def _transport_recipe(aircraft: str, total_steps: int) -> dict[str, Any]:
    """The terrain-following recipe for a transport (issue 30, docs/model.md 2.2): its air-defence
    sites (Scenario.generate's settings, spaced for its turn radius, perceived at 25 km), fine-tuned
    from the paper preset's shipped policy (the same observation; a curriculum from the agile point),
    with the class's smoothing stage (TRANSPORT_SMOOTHING). The shipped policies were trained in
    stages, each from the last one's best checkpoint (data/README.md); this is the last stage's
    settings in one run from the paper policy, not what was run."""
    from rfppo import _core
    from rfppo.policy import shipped_policy_path

    sites = _core.class_scenario_settings(_core.Aircraft.preset(aircraft))
    stage = TRANSPORT_SMOOTHING[aircraft]
    recipe = {**PRESETS["terrain-following"], "total_steps": total_steps, "init_from": str(shipped_policy_path("paper")),
              "smooth_weight": stage["smooth_weight"]}
    recipe["env_config"] = {**PRESETS["terrain-following"]["env_config"], "aircraft": aircraft,
                            "threat_set": sites["threat_set"], "site_turn_radius_m": sites["site_turn_radius_m"],
                            "sensor_range_m": sites["site_sensor_range_m"], **stage["env_config"]}
    return recipe


# Known radar sites (docs/model.md 2.3, 2.4, 6.10): the terrain-following recipe fine-tuned from the shipped policy
# on scenarios with six radar sites near the route (each known before take-off with probability 0.8), the site
# observation added (with zero weights at first: the policy starts as shipped), the depth in the known sites'
# coverage charged, and every flight on the corridor through their coverage (its settings the scenario's defaults,
# docs/model.md 2.4). The shipped policy-sites file is this recipe's run (data/README.md).
def _sites_recipe() -> dict[str, Any]:
    from rfppo.policy import shipped_policy_path

    return {**PRESETS["terrain-following"], "total_steps": 4_000_000, "init_from": str(shipped_policy_path("paper")),
            "env_config": {**PRESETS["terrain-following"]["env_config"], "radar_sites": 6,
                           "radar_site_known_probability": 0.8, "site_observation": True, "site_exposure_weight": 0.5,
                           "site_corridor": True}}


# Wind (docs/model.md 4.4): the terrain-following recipe fine-tuned from the shipped policy in a steady wind of
# up to 20 m/s from any direction with light gusts, the wind observation added (zero weights at first).
def _wind_recipe() -> dict[str, Any]:
    from rfppo.policy import shipped_policy_path

    return {**PRESETS["terrain-following"], "total_steps": 4_000_000, "init_from": str(shipped_policy_path("paper")),
            "env_config": {**PRESETS["terrain-following"]["env_config"], "wind_observation": True,
                           "wind_max_m_s": 20.0, "wind_gust_sigma_m_s": 1.5}}


PRESETS["terrain-following-sites"] = _sites_recipe()
PRESETS["terrain-following-wind"] = _wind_recipe()
PRESETS["terrain-following-medium-transport"] = _transport_recipe("medium-transport", 4_000_000)
PRESETS["terrain-following-large-transport"] = _transport_recipe("large-transport", 4_000_000)
DEFAULT_PRESET = "shaped"
PRESET_ALIASES = {"default": "shaped"}  # the name "shaped" had before: accepted on the command line and in code


def preset_names() -> str:
    return ", ".join([*PRESETS, *(f"{old} (= {new})" for old, new in PRESET_ALIASES.items())])


def make_config(preset: str = DEFAULT_PRESET, **overrides: Any) -> TrainConfig:
    """A preset's settings with `overrides` (env_config merged into the preset's), checked."""
    name = PRESET_ALIASES.get(preset, preset)
    if name not in PRESETS:
        raise ValueError(f"unknown preset {preset!r} (one of {preset_names()})")
    values = {**PRESETS[name], **overrides}
    if "env_config" in overrides and overrides["env_config"] is not None:  # merged, not replaced
        if not isinstance(overrides["env_config"], dict):
            raise ValueError(f"env_config must be a mapping of rfppo.EnvConfig settings, got {overrides['env_config']!r}")
        values["env_config"] = {**PRESETS[name].get("env_config", {}), **overrides["env_config"]}
    names = {f.name for f in dataclasses.fields(TrainConfig)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ValueError(f"unknown training setting(s): {', '.join(unknown)}")
    cfg = TrainConfig(**values)
    cfg.check()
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
    cfg.check()
    return cfg


def write_config(cfg: TrainConfig, out: str | os.PathLike) -> None:
    """OUT/config.yaml: the run's effective settings (atomically)."""
    import yaml

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "config.yaml.tmp"
    tmp.write_text(yaml.safe_dump(dataclasses.asdict(cfg), sort_keys=False))
    os.replace(tmp, out / "config.yaml")
