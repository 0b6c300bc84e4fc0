"""The RL environment ``ENV_ID`` (registered with gymnasium) as a gymnasium ``Env`` and as a native
``VectorEnv`` that steps all environments in one C++ call (GIL released, one shared terrain).

The observation's layout (``observation_layout``), the action's mapping to the field parameters
(a = 0: the IFDS baseline) and the reward's terms (``REWARD_TERMS``, Eq 10-13 and ours, each in
``info``) are docs/model.md section 6's; the C++ BatchEnv builds them and publishes both lists
(``_core.observation_layout``, ``_core.reward_terms``).
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from rfppo import _core, settings
from rfppo.scenario import Scenario
from rfppo.terrain import Terrain

ENV_ID = "rfppo/TFTA-v0"  # the env id, written here only
REWARD_TERMS = tuple(term["name"] for term in _core.reward_terms())  # from C++ (reward_terms.hpp)
OBSERVATION_LIMIT = float(_core.OBSERVATION_LIMIT)  # every observation component lies in [-limit, limit]
STATUS_NAMES = {int(code): str(name) for code, name in _core.EPISODE_STATUSES.items()}  # from C++
EpisodeStatus = enum.IntEnum("EpisodeStatus", {name.upper(): code for code, name in STATUS_NAMES.items()})
EpisodeStatus.__doc__ = "Episode outcome codes of the env (info['status']): FlightStatus values and Alg 2's UNREACHABLE."
COLLISIONS = (EpisodeStatus.TERRAIN_COLLISION, EpisodeStatus.THREAT_COLLISION)


EnvConfig = settings.make_dataclass(
    "EnvConfig", _core.env_config_settings(), "Every setting of the environment, with SI defaults (degrees where "
    "the name says so); made from the C++ table (envConfigSettings in cpp/src/env_config.cpp).", __name__, "env config")


def observation_layout(config: EnvConfig | None = None) -> list[dict[str, Any]]:
    """The observation's blocks for `config` (default: the default EnvConfig), in order, from C++
    (observation.cpp): [{name, start, size, scale, doc}], every block listed, size 0 where the
    config has none of it."""
    return _core.observation_layout(_core.NativeEnvConfig((config or EnvConfig()).to_native()))


def _terrain(terrain: Terrain | str | Sequence[str] | None) -> Terrain:
    if terrain is None:
        return Terrain.default()
    if isinstance(terrain, Terrain):
        return terrain
    return Terrain.load(terrain)


def _native_env(terrain, num_envs: int, scenarios, config: dict[str, Any]):
    cfg = EnvConfig.from_kwargs(**config)
    t = _terrain(terrain)
    native_scenarios = []
    for k, s in enumerate(scenarios or ()):
        if not isinstance(s, Scenario):
            raise TypeError(f"scenario {k} must be an rfppo.Scenario, got {type(s).__name__}")
        if s.terrain.native is not t.native:
            raise ValueError(f"scenario {k} is on another terrain than the environment")
        native_scenarios.append(s.native)
    env = _core.BatchEnv(t.native, int(num_envs), cfg.to_native(), native_scenarios)
    return t, cfg, env


def _spaces(obs_dim: int):
    obs = gym.spaces.Box(-OBSERVATION_LIMIT, OBSERVATION_LIMIT, (obs_dim,), np.float32)
    act = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
    return obs, act


class _NativeEnvMixin:
    """What the single and the vector env share: the C++ batch env and its key-point hook."""

    _env: _core.BatchEnv
    terrain: Terrain

    @property
    def native(self) -> _core.BatchEnv:
        return self._env

    def set_key_point_judge(self, judge) -> None:
        """judge(position, track, climb, time, scenario) -> (reachable, fail_step), or None."""
        self._env.set_judge(judge)

    def use_md_rrt_key_points(self, max_iterations: int = 5000, time_limit: float = 0.2, **planner_params) -> None:
        """Alg 2 with MD-RRT* in C++ (no Python in the loop); see rfppo.MdRrtStar for parameters."""
        self._env.set_md_rrt_judge(self.terrain.native, _core.MdRrtStarConfig(dict(planner_params)),
                                   int(max_iterations), float(time_limit))


class TFTAEnv(_NativeEnvMixin, gym.Env):
    """One TF/TA episode at a time (the batch of one: the same C++ code path as the vector env
    and as ``rfppo.simulate``)."""

    metadata = {"render_modes": []}

    def __init__(self, terrain: Terrain | str | Sequence[str] | None = None,
                 scenarios: Sequence[Scenario] | None = None, render_mode: str | None = None,
                 **config: Any):
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported (none are)")
        self.terrain, self.config, self._env = _native_env(terrain, 1, scenarios, config)
        self.observation_space, self.action_space = _spaces(self._env.observation_size)
        self._obs = self._env.observations()
        self._final = self._env.final_observations()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        episode_seed = int(self.np_random.integers(0, 2**63 - 1))
        self._env.reset_one(0, episode_seed)
        return self._obs[0].copy(), {"scenario": Scenario._wrap(self._env.scenario(0), self.terrain)}

    def step(self, action):
        a = _as_actions(action).reshape(1, 4)
        self._env.step(a)  # validates: NaN/inf -> ValueError
        done = bool(self._env.final_mask()[0])
        obs = (self._final if done else self._obs)[0].copy()
        terms = self._env.reward_terms()[0]
        info: dict[str, Any] = {name: float(terms[k]) for k, name in enumerate(REWARD_TERMS)}
        # filter distillation (docs/model.md 6.6): the filter's field as an action where it replaced the proposal
        info["teacher_action"] = self._env.teacher_actions()[0].copy()
        info["teacher_mask"] = float(self._env.teacher_mask()[0])
        if done:
            info["status"] = STATUS_NAMES.get(int(self._env.end_status()[0]), "?")
            info["episode"] = {"r": float(self._env.episode_returns()[0]), "l": int(self._env.episode_lengths()[0])}
        return (obs, float(self._env.rewards()[0]), bool(self._env.terminated()[0]),
                bool(self._env.truncated()[0]), info)


class TFTAVectorEnv(_NativeEnvMixin, gym.vector.VectorEnv):
    """N environments stepped in one C++ call with the GIL released, sharing one terrain.

    Autoreset is "same-step": an environment whose episode ends is reset within that step; its
    last observation is in ``info["final_obs"]`` (rows where ``info["_final_obs"]``)."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, terrain: Terrain | str | Sequence[str] | None = None,
                 scenarios: Sequence[Scenario] | None = None, render_mode: str | None = None,
                 **config: Any):
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported (none are)")
        if int(num_envs) < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        self.num_envs = int(num_envs)
        self.terrain, self.config, self._env = _native_env(terrain, self.num_envs, scenarios, config)
        self.single_observation_space, self.single_action_space = _spaces(self._env.observation_size)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._obs = self._env.observations()
        self._views = (self._env.final_observations(), self._env.final_mask(), self._env.rewards(),
                       self._env.terminated(), self._env.truncated(), self._env.reward_terms(),
                       self._env.end_status(), self._env.episode_returns(), self._env.episode_lengths(),
                       self._env.teacher_actions(), self._env.teacher_mask(), self._env.scenario_seeds(),
                       self._env.episode_filtered_steps())

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        base = int(self.np_random.integers(0, 2**62)) if seed is None else int(seed)
        if base < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        self._env.reset(base)
        return self._obs.copy(), {}

    def step(self, actions):
        a = _as_actions(actions)
        if a.shape != (self.num_envs, 4):
            raise ValueError(f"actions must have shape ({self.num_envs}, 4), got {a.shape}")
        self._env.step(a)  # validates: NaN/inf -> ValueError naming the environment
        (final_obs, mask, rewards, term, trunc, terms, status, returns, lengths, teacher, taught, seeds,
         filtered) = self._views
        terms = terms.copy()
        infos: dict[str, Any] = {name: terms[:, k] for k, name in enumerate(REWARD_TERMS)}
        # filter distillation (docs/model.md 6.6): the filter's field as an action where it replaced the proposal
        infos["teacher_action"], infos["teacher_mask"] = teacher.copy(), taught.copy()
        done = mask.view(np.bool_)
        if done.any():
            done = done.copy()
            infos["final_obs"] = final_obs.copy()
            infos["_final_obs"] = done
            infos["status"] = status.copy()
            infos["_status"] = done
            infos["scenario_seed"] = seeds.copy()  # the ended episode's scenario (hard-scenario replay)
            infos["_scenario_seed"] = done
            infos["filtered_steps"] = filtered.copy()  # steps of the ended episode the safety filter replaced
            infos["_filtered_steps"] = done
            infos["episode"] = {"r": returns.copy(), "l": lengths.copy(), "_r": done, "_l": done}
            infos["_episode"] = done
        return (self._obs.copy(), np.array(rewards, dtype=np.float64), term.view(np.bool_).copy(),
                trunc.view(np.bool_).copy(), infos)


def _as_actions(actions) -> np.ndarray:
    """float32 actions; finite values are clamped to [-1, 1] first (as the env does), so a huge
    finite value is not turned into inf by the cast; NaN and inf stay and are refused."""
    a = np.asarray(actions)
    if a.dtype == np.float32:
        return a  # nothing to cast (the env validates and clamps)
    a = a.astype(np.float64)
    return np.where(np.isfinite(a), np.clip(a, -1.0, 1.0), a).astype(np.float32)


def register() -> None:
    if ENV_ID not in gym.registry:
        gym.register(ENV_ID, entry_point="rfppo.envs:TFTAEnv", vector_entry_point="rfppo.envs:TFTAVectorEnv")


def to_sb3_vec_env(env: TFTAVectorEnv):
    """Adapts the native vector env to Stable-Baselines3's ``VecEnv`` API (SB3 is imported
    only here)."""
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    class _Adapter(VecEnv):
        def __init__(self, inner: TFTAVectorEnv):
            self.inner = inner
            super().__init__(inner.num_envs, inner.single_observation_space, inner.single_action_space)
            self._actions = None
            self._seed = None

        def reset(self):
            obs, _ = self.inner.reset(seed=self._seed)
            self._seed = None
            return obs

        def step_async(self, actions):
            self._actions = actions

        def step_wait(self):
            obs, rew, term, trunc, info = self.inner.step(self._actions)
            dones = term | trunc
            infos = [{} for _ in range(self.num_envs)]
            for i in np.flatnonzero(dones):
                infos[i]["terminal_observation"] = info["final_obs"][i]
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                infos[i]["episode"] = {"r": float(info["episode"]["r"][i]), "l": int(info["episode"]["l"][i])}
            return obs, rew.astype(np.float32), dones, infos

        def seed(self, seed=None):
            self._seed = seed
            return [None if seed is None else seed + i for i in range(self.num_envs)]

        def close(self):
            pass

        def get_attr(self, attr_name, indices=None):
            return [getattr(self.inner, attr_name)] * len(self._get_indices(indices))

        def set_attr(self, attr_name, value, indices=None):
            setattr(self.inner, attr_name, value)

        def env_method(self, method_name, *args, indices=None, **kwargs):
            raise NotImplementedError("the native vector env has no per-environment methods")

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False] * len(self._get_indices(indices))

    return _Adapter(env)
