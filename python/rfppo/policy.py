"""A trained policy as a controller for ``rfppo.simulate``: the actor's deterministic action
(its mean) from a checkpoint's weights and frozen normalisation, computed by the same C++ code
(rfppo/gaussian_policy.hpp) that sampled the training rollouts."""

from __future__ import annotations

import os
from importlib import resources
from typing import Any

import numpy as np

from rfppo import _core

SHIPPED_POLICY = "policy.safetensors"
SHIPPED_TRAINING_LOG = "policy_training.jsonl"


def shipped_policy_path() -> str:
    return str(resources.files("rfppo") / "data" / SHIPPED_POLICY)


def shipped_training_log() -> str:
    """The shipped policy's training curve (progress.jsonl of its run)."""
    return str(resources.files("rfppo") / "data" / SHIPPED_TRAINING_LOG)


class PolicyController:
    """Flies ``rfppo.simulate`` with a policy trained by ``rfppo-train`` on rfppo/TFTA-v0.

    ``safety_filter`` (default on): ``simulate`` puts the look-ahead safety filter between the
    policy and the aircraft (docs/model.md, section 5): True for its defaults, a dict of
    settings, False for the bare policy."""

    def __init__(self, payload: dict[str, Any], source: str = "<payload>", safety_filter: bool | dict = True):
        from rfppo.envs import EnvConfig
        from rfppo.flight import SAFETY_FILTER_SETTINGS, _safety_filter_settings

        _safety_filter_settings(safety_filter)

        cfg = payload["config"]
        if cfg.get("env_id") != "rfppo/TFTA-v0":
            raise ValueError(f"'{source}' was trained on {cfg.get('env_id')!r}, not rfppo/TFTA-v0")
        self.source = source
        self.env_config = EnvConfig.from_kwargs(**cfg.get("env_config", {}))
        # True: the filter with the settings of the policy's env config (the defaults unless set)
        ec = self.env_config
        self.safety_filter = ({name: getattr(ec, "safety_" + name) for name in SAFETY_FILTER_SETTINGS}
                              if safety_filter is True else safety_filter)
        self.native_config = _core.NativeEnvConfig(self.env_config.to_native())
        if payload["obs_dim"] != self.native_config.observation_size or payload["act_dim"] != 4:
            raise ValueError(f"'{source}' expects observations of {payload['obs_dim']} values, "
                             f"the env config gives {self.native_config.observation_size}")
        # the actor as the C++ policy the training rollouts sampled from (torch.nn.Linear layout in the file)
        state = payload["actor"]
        names = sorted({k.rsplit(".", 1)[0] for k in state if k.startswith("body.")}, key=lambda n: int(n.split(".")[1]))
        layers = [(np.ascontiguousarray(np.asarray(state[f"{n}.weight"], np.float32).T),
                   np.asarray(state[f"{n}.bias"], np.float32)) for n in names]
        self.policy = _core.GaussianPolicy(layers, [], np.asarray(state["log_std"], np.float32), payload["obs_dim"])
        rms = payload["obs_rms"]
        self.mean = np.asarray(rms["mean"], np.float64)
        self.var = np.asarray(rms["var"], np.float64)
        self.norm = bool(cfg.get("norm_obs", True))
        self.clip = float(cfg.get("obs_clip", 10.0))
        self.previous = np.zeros(4, np.float32)

    @classmethod
    def load(cls, path: str | os.PathLike | None = None, safety_filter: bool | dict = True) -> PolicyController:
        """From a checkpoint file or run folder; None loads the policy shipped in rfppo/data."""
        from rfppo.checkpoint import load_checkpoint

        target = shipped_policy_path() if path is None else os.fspath(path)
        if path is None and not os.path.exists(target):
            raise FileNotFoundError(f"no shipped policy in this rfppo build ({target}); train one with rfppo-train")
        return cls(load_checkpoint(target), target, safety_filter)

    def action(self, observation: np.ndarray) -> np.ndarray:
        """The deterministic action in [-1, 1]^4 for one observation (float32, as trained)."""
        x = np.asarray(observation, np.float32).reshape(1, -1)
        if self.norm:
            x = _core.normalize_observations(x, self.mean, self.var, self.clip)
        return self.policy.mean(x)[0]

    def reset(self, scenario) -> None:
        self.previous = np.zeros(4, np.float32)

    def act(self, state) -> tuple[float, float, float, float]:
        obs = _core.observation(state.simulator, self.native_config, self.previous.tolist())
        a = self.action(obs)
        self.previous = a
        return self.native_config.map_action(a.tolist())
