"""Policy files (format rfppo-policy/1, rfppo/policy_file.hpp): a trained actor, its frozen
observation statistics and the env settings it was trained with, in a safetensors file that
C++ reads with no Python (rfppo-plan --planner rfppo, the C++ API) and that PolicyController
reads through the same C++ reader. rfppo-train writes NAME.policy.safetensors next to every
checkpoint NAME.safetensors; ``export_policy`` turns any checkpoint into one."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from rfppo import _core

FORMAT = _core.POLICY_FILE_FORMAT
SUFFIX = ".policy.safetensors"


def policy_path_for(checkpoint_path: str | os.PathLike) -> Path:
    """checkpoint.safetensors -> checkpoint.policy.safetensors"""
    p = Path(checkpoint_path)
    return p.with_name(p.name[: -len(".safetensors")] + SUFFIX if p.name.endswith(".safetensors") else p.name + SUFFIX)


def is_policy_file(path: str | os.PathLike) -> bool:
    """True when the file is a safetensors file of a policy format, this version's or another
    (reads the header only; the C++ reader then names a version it does not read)."""
    from safetensors import safe_open

    try:
        with safe_open(str(path), framework="numpy") as fh:
            fmt = (fh.metadata() or {}).get("format", "")
    except Exception:  # noqa: BLE001 - not a safetensors file at all (an old pickle, junk)
        return False
    return str(fmt).startswith(FORMAT.split("/")[0] + "/")


def _actor_layers(actor_state: dict[str, Any]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(W [inputs, outputs], b) float32 per layer from the torch.nn.Linear layout of a checkpoint."""
    names = sorted({k.rsplit(".", 1)[0] for k in actor_state if k.startswith("body.")},
                   key=lambda n: int(n.split(".")[1]))
    return [(np.ascontiguousarray(np.asarray(actor_state[f"{n}.weight"], np.float32).T),
             np.asarray(actor_state[f"{n}.bias"], np.float32)) for n in names]


def policy_from_checkpoint(payload: dict[str, Any], source: str = "<checkpoint>") -> _core.PolicyFile:
    """The policy of a training checkpoint of the rfppo env (its actor, statistics, env settings)."""
    from rfppo.envs import ENV_ID, EnvConfig

    cfg = payload["config"]
    if not isinstance(cfg, dict):
        raise ValueError(f"'{source}': the field 'config' is a {type(cfg).__name__}, not a mapping of settings")
    if cfg.get("env_id") != ENV_ID:
        raise ValueError(f"'{source}' was trained on {cfg.get('env_id')!r:.80}, not {ENV_ID}")
    try:
        env = EnvConfig.from_kwargs(**cfg.get("env_config", {}))
        rms = payload["obs_rms"]
        layers, log_std = _actor_layers(payload["actor"]), np.asarray(payload["actor"]["log_std"], np.float32)
        mean, var = np.asarray(rms["mean"], np.float64), np.asarray(rms["var"], np.float64)
        normalize, obs_clip = bool(cfg.get("norm_obs", True)), float(cfg.get("obs_clip", 10.0))
    except KeyError as err:
        raise ValueError(f"'{source}': the policy lacks the field {err}") from None
    except (TypeError, AttributeError, IndexError, ValueError) as err:
        raise ValueError(f"'{source}': the policy's fields do not fit ({type(err).__name__}: {err})") from None
    return _core.PolicyFile(layers, log_std, mean, var, normalize, obs_clip, env.to_native(), env.aircraft, source)


def write_policy_file(path: str | os.PathLike, payload: dict[str, Any]) -> Path:
    """Writes the policy of checkpoint `payload` (atomically) and returns the path."""
    from safetensors.numpy import save

    import rfppo
    from rfppo.checkpoint import atomic_write_bytes

    policy = policy_from_checkpoint(payload)  # checks everything first
    tensors: dict[str, np.ndarray] = {}
    for k, (w, b) in enumerate(_actor_layers(payload["actor"])):
        tensors[f"actor/layer_{k}/weight"], tensors[f"actor/layer_{k}/bias"] = w, b
    tensors["actor/log_std"] = np.asarray(payload["actor"]["log_std"], np.float32)
    tensors["observation/mean"] = np.asarray(policy.obs_mean, np.float64)
    tensors["observation/var"] = np.asarray(policy.obs_var, np.float64)
    document = {"rfppo_version": rfppo.__version__, "observation_size": policy.observation_size, "action_size": 4,
                "normalize": policy.normalize, "obs_clip": policy.obs_clip, "aircraft": policy.aircraft,
                "env_config": policy.env_config}
    atomic_write_bytes(path, save(tensors, metadata={"format": FORMAT, "policy": json.dumps(document, allow_nan=False)}))
    return Path(path)


def with_env_settings(path: str | os.PathLike, out: str | os.PathLike, **settings: Any) -> Path:
    """Writes (atomically) a copy of policy file `path` whose env settings have `settings` changed
    (``rfppo.EnvConfig`` names, checked by the env's own table before anything is written): the same
    weights flown another way, e.g. with the valley corridor (docs/model.md 2.5). The copy is read
    back through the C++ reader."""
    from safetensors import safe_open
    from safetensors.numpy import save

    from rfppo.checkpoint import atomic_write_bytes
    from rfppo.envs import EnvConfig

    _core.PolicyFile.load(str(path))  # every check of the C++ reader first
    with safe_open(str(path), framework="numpy") as fh:
        metadata = dict(fh.metadata() or {})
        tensors = {name: fh.get_tensor(name) for name in fh.keys()}
    document = json.loads(metadata["policy"])
    env = {**document["env_config"], **settings}
    _core.NativeEnvConfig(EnvConfig.from_kwargs(**env).to_native())  # unknown, mistyped or out of range: ValueError
    document["env_config"] = env
    metadata["policy"] = json.dumps(document, allow_nan=False)
    atomic_write_bytes(out, save(tensors, metadata=metadata))
    _core.PolicyFile.load(str(out))
    return Path(out)


def resolve_policy_file(path: str | os.PathLike) -> Path:
    """The one file load_policy reads for `path`: the path itself, or for a run folder its
    checkpoint's policy file when there is one, else the checkpoint. Missing: FileNotFoundError."""
    from rfppo.checkpoint import resolve_checkpoint_path

    path = Path(path)
    if path.is_dir():
        candidate = policy_path_for(resolve_checkpoint_path(path))
        path = candidate if candidate.exists() else resolve_checkpoint_path(path)
    if not path.exists():
        raise FileNotFoundError(f"no policy or checkpoint at '{path}'")
    return path


def load_policy(path: str | os.PathLike) -> _core.PolicyFile:
    """A policy from a policy file, a training checkpoint or a run folder (its checkpoint's policy
    file when there is one, else the checkpoint). Missing: FileNotFoundError; bad: ValueError."""
    from rfppo.checkpoint import load_checkpoint

    path = resolve_policy_file(path)
    if is_policy_file(path):
        return _core.PolicyFile.load(str(path))
    return policy_from_checkpoint(load_checkpoint(path), str(path))


def starting_point(path: str | os.PathLike) -> dict[str, Any]:
    """What fine-tuning (rfppo-train --init-from) takes from a policy file: the actor (in the
    checkpoint's torch layout), its log std and the frozen observation statistics (as a running
    estimate over the 10^6 observations they stand for), and the spaces — a policy file holds no
    critic, so the trainer keeps its fresh one. The file is read and checked by the C++ reader first."""
    from safetensors.numpy import load_file

    policy = _core.PolicyFile.load(str(path))  # every check of the C++ reader (ranges, shapes, bounds)
    tensors = load_file(str(path))
    actor: dict[str, Any] = {}
    k = 0
    while f"actor/layer_{k}/weight" in tensors:
        actor[f"body.{2 * k}.weight"] = np.ascontiguousarray(tensors[f"actor/layer_{k}/weight"].T)
        actor[f"body.{2 * k}.bias"] = tensors[f"actor/layer_{k}/bias"]
        k += 1
    actor["log_std"] = tensors["actor/log_std"]
    return {"obs_dim": policy.observation_size, "act_dim": 4, "actor": actor, "aircraft": policy.aircraft,
            "obs_rms": {"mean": np.asarray(policy.obs_mean), "var": np.asarray(policy.obs_var), "count": 1e6}}
