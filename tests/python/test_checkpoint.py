"""Checkpoints and policy files never run code when read; the old pickle format is refused with
the way to convert it; the shipped policy gives the actions recorded when it was shipped."""

import math
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rfppo
from rfppo import checkpoint, train
from rfppo.envs import ENV_ID

DATA = Path(__file__).parent.parent / "data"


class _RunsCode:
    """Unpickling this runs a shell command that creates the marker file."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch '{self.marker}'",))


def _hostile_files(tmp_path: Path) -> list[tuple[Path, Path]]:
    """(file, marker) pairs: a torch.save archive and a bare pickle, each carrying the payload
    inside an otherwise plausible old-format checkpoint."""
    import torch

    out = []
    for kind in ("torch", "pickle"):
        marker = tmp_path / f"ran_{kind}"
        path = tmp_path / f"hostile_{kind}" / "checkpoint.pt"
        path.parent.mkdir()
        payload = {"format": "rfppo-checkpoint/2", "config": {"env_id": ENV_ID}, "code": _RunsCode(marker)}
        if kind == "torch":
            torch.save(payload, path)
        else:
            path.write_bytes(pickle.dumps(payload, protocol=4))
        out.append((path, marker))
    return out


def test_a_checkpoint_crafted_to_run_code_is_refused_without_running_it(tmp_path):
    for path, marker in _hostile_files(tmp_path):
        for load in (checkpoint.load_checkpoint, rfppo.PolicyController.load, lambda p: checkpoint.load_checkpoint(p.parent)):
            with pytest.raises(ValueError, match="old pickle format.*rfppo-convert-checkpoint"):
                load(path)
        with pytest.raises(ValueError, match="cannot be converted"):  # the converter does not run it either
            checkpoint.convert_legacy_checkpoint(path)
        assert not marker.exists(), "the file's code ran"


def test_the_command_lines_refuse_a_hostile_checkpoint_without_running_it(tmp_path):
    for path, marker in _hostile_files(tmp_path):
        for args in (["rfppo.evaluation", "--policy", str(path), "--scenarios", "1", "--planners", "rfppo",
                      "--out", str(tmp_path / "eval")],
                     ["rfppo.train", "--resume", str(path.parent)],
                     ["rfppo.checkpoint", str(path)]):
            proc = subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, timeout=120)
            assert proc.returncode == 2, (args, proc.stderr)
            assert "pickle" in proc.stderr, proc.stderr
            assert not marker.exists(), f"{args[0]} ran the file's code"


def _float64_reference_actions(path, observations):
    """The reference forward pass: the actor in float64 numpy (x = W x + b per layer, ReLU
    between, tanh) from the weights of the policy file (read as plain tensors) — how rfppo
    computed actions before the float32 C++ policy."""
    from safetensors.numpy import load_file

    t = load_file(str(path))
    layers = sorted({k.split("/")[1] for k in t if k.startswith("actor/layer_")}, key=lambda n: int(n.split("_")[1]))
    inv_std = 1.0 / np.sqrt(t["observation/var"] + 1e-8)
    out = []
    for o in observations:
        x = np.clip((np.asarray(o, np.float64) - t["observation/mean"]) * inv_std, -10.0, 10.0)
        for k, n in enumerate(layers):
            x = np.ascontiguousarray(t[f"actor/{n}/weight"].T, np.float64) @ x + t[f"actor/{n}/bias"].astype(np.float64)
            if k < len(layers) - 1:
                x = np.maximum(x, 0.0)
        out.append(np.tanh(x))
    return np.stack(out)


def test_the_shipped_policy_gives_its_recorded_actions():
    # observations of real flights and the shipped policy's actions on them, recorded when it was
    # shipped (tests/data/README.md)
    ref = np.load(DATA / "shipped_policy_actions.npz")
    # the shipped file holds the same weights and statistics, bit for bit: the reference forward
    # pass gives the recorded actions exactly
    np.testing.assert_array_equal(_float64_reference_actions(rfppo.policy.shipped_policy_path(), ref["observations"]),
                                  ref["actions"])
    # and PolicyController (the C++ policy in float32, as the training rollouts ran it) agrees
    controller = rfppo.PolicyController.load()
    assert ref["observations"].shape == (1000, controller.native_config.observation_size)
    actions = np.stack([controller.action(o) for o in ref["observations"]])
    np.testing.assert_allclose(actions, ref["actions"], atol=2e-5, rtol=0)


def test_payload_round_trip_keeps_arrays_dtypes_and_non_finite_values(tmp_path):
    payload = {"format": "x", "config": {"a": 1, "nested": {"b": [1.5, float("nan"), float("-inf")]}},
               "actor": {"body.0.weight": np.arange(6, dtype=np.float32).reshape(2, 3)},
               "critic": {}, "obs_rms": {"mean": np.array([1e-300, 2.0]), "var": np.ones(2), "count": 3.0},
               "obs_dim": 2, "act_dim": 1, "global_step": 10, "update": 1,
               "rng": ["MT19937", np.arange(4, dtype=np.uint32), 3, 0, 0.0], "empty": np.zeros((0, 4), np.float32),
               "flag": True, "none": None, "a/b": np.ones(1), "a": {"b": np.zeros(1)}}
    path = tmp_path / "c.safetensors"
    checkpoint.save_checkpoint(path, payload)
    back = checkpoint.load_checkpoint(path)
    assert back["config"]["a"] == 1 and back["config"]["nested"]["b"][0] == 1.5
    assert math.isnan(back["config"]["nested"]["b"][1]) and back["config"]["nested"]["b"][2] == -math.inf
    w = back["actor"]["body.0.weight"]
    assert w.dtype == np.float32 and np.array_equal(w, payload["actor"]["body.0.weight"])
    assert back["obs_rms"]["mean"][0] == 1e-300 and back["rng"][1].dtype == np.uint32
    assert back["empty"].shape == (0, 4) and back["flag"] is True and back["none"] is None
    assert back["format"] == checkpoint.CHECKPOINT_FORMAT
    assert back["a/b"][0] == 1.0 and back["a"]["b"][0] == 0.0  # a '/' in a key is not a level
    assert not (tmp_path / "c.safetensors.tmp").exists()


def test_unsaveable_values_are_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match="'config/when' holds a object"):
        checkpoint.save_checkpoint(tmp_path / "c.safetensors", {"config": {"when": object()}})
    with pytest.raises(ValueError, match="keys must be strings"):
        checkpoint.save_checkpoint(tmp_path / "c.safetensors", {"config": {3: 1}})
    assert not (tmp_path / "c.safetensors").exists()


def test_an_old_checkpoint_converts_and_resumes_with_the_same_weights(tmp_path):
    import torch

    cfg = train.make_config("pendulum", num_envs=2, num_steps=64, num_minibatches=2, total_steps=128)
    trainer = train.Trainer(cfg, tmp_path / "run")
    trainer.train(progress=False)
    old = trainer.payload()  # written as rfppo-checkpoint/2 was: torch.save, statistics as lists
    old.pop("env_state")
    old["format"] = "rfppo-checkpoint/2"
    old["obs_rms"] = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in old["obs_rms"].items()}
    legacy = tmp_path / "old" / "best.pt"
    legacy.parent.mkdir()
    torch.save(old, legacy)
    with pytest.raises(ValueError, match="rfppo-convert-checkpoint"):
        checkpoint.load_checkpoint(legacy)
    proc = subprocess.run([sys.executable, "-m", "rfppo.checkpoint", str(legacy)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    converted = Path(proc.stdout.strip())
    assert converted == legacy.with_suffix(".safetensors")
    payload = checkpoint.load_checkpoint(converted)
    resumed = train.Trainer(train.saved_config(payload["config"]), tmp_path / "resumed", resume=payload)
    obs = torch.randn(8, trainer.obs_dim)
    torch.testing.assert_close(resumed.nets.forward(obs), trainer.nets.forward(obs), rtol=0, atol=0)
    torch.testing.assert_close(resumed.optimizer.v, trainer.optimizer.v, rtol=0, atol=0)


def test_corrupt_files_are_refused_with_the_path(tmp_path):
    good = tmp_path / "good.safetensors"
    checkpoint.save_checkpoint(good, {"format": "x", "config": {}, "actor": {"w": np.ones(3, np.float32)}, "critic": {},
                                      "obs_rms": {}, "obs_dim": 1, "act_dim": 1, "global_step": 0, "update": 0})
    data = good.read_bytes()
    bad = tmp_path / "bad.safetensors"
    for content in (data[: len(data) // 2], data[:8], b"", b"{}", b"\x10\x00\x00\x00\x00\x00\x00\x00{not json}xxxxxx"):
        bad.write_bytes(content)
        with pytest.raises(ValueError, match="bad.safetensors"):
            checkpoint.load_checkpoint(bad)
    from safetensors.numpy import save_file

    save_file({"w": np.ones(2, np.float32)}, str(bad), metadata={"format": "someone-else/1"})
    with pytest.raises(ValueError, match="not an rfppo checkpoint"):
        checkpoint.load_checkpoint(bad)
    with pytest.raises(FileNotFoundError):
        checkpoint.load_checkpoint(tmp_path / "missing.safetensors")
