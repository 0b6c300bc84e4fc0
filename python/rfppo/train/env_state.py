"""The training environments' episodes in progress, saved with a checkpoint and rebuilt on
resume, so that a resumed run's next update is the one the uninterrupted run would have made.

Nothing here pickles an environment: an episode is rebuilt by replaying it. For the rfppo env
the C++ batch env reports, per environment, its scenario generator's state before the episode
was drawn and the actions flown since (``BatchEnv.episode_replays``), and replays them in one
call. For other gymnasium envs (stepped from Python), :class:`EpisodeRecorder` wraps every
sub-env and records the same: the env's ``np_random`` state (or the seed) its episode was reset
with and the actions since. That covers envs whose only randomness is their own ``np_random``
(gymnasium's convention, true of its classic-control and MuJoCo envs).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


class EpisodeRecorder(gym.Wrapper):
    """Records what replays the running episode: how it was reset, and its actions."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.episode_reset: dict[str, Any] = {"seed": None, "rng": None}
        self.episode_actions: list[np.ndarray] = []

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        rng = None if seed is not None else self.unwrapped.np_random.bit_generator.state
        self.episode_reset = {"seed": None if seed is None else int(seed), "rng": rng}
        self.episode_actions = []
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        self.episode_actions.append(np.array(action, copy=True))
        return self.env.step(action)

    def replay(self, reset: dict[str, Any], actions: np.ndarray):
        """Rebuilds a recorded episode; returns its current observation."""
        if reset.get("rng") is not None:
            self.unwrapped.np_random.bit_generator.state = _bit_generator_state(reset["rng"])
        obs, _ = self.reset(seed=reset.get("seed"))
        if reset.get("rng") is not None:  # reset() recorded the state it just consumed: the same
            self.episode_reset = {"seed": None, "rng": reset["rng"]}
        for k, action in enumerate(actions):
            obs, _, terminated, truncated, _ = self.step(action)
            if terminated or truncated:
                raise ValueError(f"the replayed episode ended at step {k + 1} of {len(actions)}: the checkpoint was "
                                 "taken on another env")
        return obs


def _bit_generator_state(state: dict[str, Any]) -> dict[str, Any]:
    """A numpy bit generator state read back from JSON (arrays came back as lists)."""
    out = {}
    for key, value in state.items():
        out[key] = _bit_generator_state(value) if isinstance(value, dict) else (
            np.asarray(value, np.uint32) if isinstance(value, (list, np.ndarray)) else value)
    return out


def _stats_wrapper(envs):
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    return envs if isinstance(envs, RecordEpisodeStatistics) else None


def snapshot(envs) -> dict[str, Any] | None:
    """The episodes in progress of a training vector env (None when it cannot say)."""
    from rfppo.envs import TFTAVectorEnv

    if isinstance(envs, TFTAVectorEnv):
        return {"kind": "rfppo", "replays": envs.native.episode_replays()}
    subs = getattr(envs.unwrapped, "envs", None)
    if not subs or not all(isinstance(e, EpisodeRecorder) for e in subs):
        return None
    space = envs.single_action_space
    out: dict[str, Any] = {"kind": "gymnasium", "episodes": [
        {"reset": e.episode_reset, "actions": (np.stack(e.episode_actions) if e.episode_actions else
                                               np.zeros((0, *space.shape), space.dtype))}
        for e in subs]}
    stats = _stats_wrapper(envs)
    if stats is not None:
        out["statistics"] = {"episode_returns": stats.episode_returns.copy(),
                             "episode_lengths": stats.episode_lengths.copy(),
                             "prev_dones": stats.prev_dones.astype(np.uint8), "episode_count": int(stats.episode_count)}
    return out


def restore(envs, state: dict[str, Any]) -> np.ndarray:
    """Rebuilds the episodes of `snapshot` in an env built with the same settings; returns the
    batch of current observations (what the uninterrupted run would observe next)."""
    from rfppo.envs import TFTAVectorEnv

    kind = state.get("kind") if isinstance(state, dict) else None
    if isinstance(envs, TFTAVectorEnv):
        if kind != "rfppo":
            raise ValueError(f"the checkpoint's environment state is of kind {kind!r}, the run's env is rfppo's")
        envs.native.restore_episode_replays(list(state["replays"]))
        return envs.native.observations().copy()
    subs = getattr(envs.unwrapped, "envs", None)
    episodes = state.get("episodes", []) if kind == "gymnasium" else None
    if episodes is None or not subs or len(subs) != len(episodes):
        raise ValueError(f"the checkpoint's environment state ({kind!r}, {len(episodes or [])} envs) does not fit "
                         f"the run's env ({len(subs or [])} envs)")
    envs.reset()  # the vector env's own bookkeeping; every sub-env is then rebuilt
    obs = [e.replay(ep["reset"], np.asarray(ep["actions"])) for e, ep in zip(subs, episodes)]
    stats = _stats_wrapper(envs)
    if stats is not None and "statistics" in state:
        s = state["statistics"]
        stats.episode_returns = np.asarray(s["episode_returns"], np.float64).copy()
        stats.episode_lengths = np.asarray(s["episode_lengths"], int).copy()
        stats.prev_dones = np.asarray(s["prev_dones"], bool).copy()
        stats.episode_count = int(s["episode_count"])
    return np.stack([np.asarray(o) for o in obs])
