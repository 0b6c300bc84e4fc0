"""Training survives a kill: SIGKILL while checkpoints are being written loses at most one
checkpoint interval, and --resume continues steps, curve and RNG state; SIGINT stops a run
gracefully with a final checkpoint."""

import dataclasses
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rfppo import train

STEPS_PER_UPDATE = 4 * 64


def start(out: Path, total_updates: int, resume: bool = False) -> subprocess.Popen:
    # Pendulum: fast updates, so checkpoints (every update) are written many times a second.
    args = ([sys.executable, "-m", "rfppo.train", "--resume", str(out)] if resume else
            [sys.executable, "-m", "rfppo.train", "--preset", "pendulum", "--out", str(out), "--quiet",
             "--set", "num_envs=4", "--set", "num_steps=64", "--set", "num_minibatches=4",
             "--set", "checkpoint_every=1"])
    args += ["--total-steps", str(total_updates * STEPS_PER_UPDATE), "--quiet"]
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def rows(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "progress.jsonl").read_text().splitlines() if line.strip()]


def wait_for_updates(out: Path, n: int, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    t0 = time.time()
    while time.time() - t0 < timeout:
        if proc.poll() is not None:
            raise AssertionError(f"training ended early: {proc.stderr.read()}")
        log = out / "progress.jsonl"
        if log.exists() and sum(1 for _ in open(log)) >= n:
            return
        time.sleep(0.02)
    raise AssertionError("training made no progress")


def test_sigkill_then_resume_continues(tmp_path):
    out = tmp_path / "run"
    proc = start(out, total_updates=10_000)
    wait_for_updates(out, 12, proc)
    proc.send_signal(signal.SIGKILL)  # checkpoint.safetensors is rewritten after every update
    proc.wait(timeout=30)
    logged = max(r["update"] for r in rows(out))
    payload = train.load_checkpoint(out)  # never a torn file: temp file + rename
    saved = payload["update"]
    assert logged - saved <= 1, (logged, saved)  # at most one checkpoint interval lost
    assert payload["global_step"] == saved * STEPS_PER_UPDATE
    # resume in-process to inspect the state right after the restore
    cfg = dataclasses.replace(train.saved_config(payload["config"]), total_steps=(saved + 3) * STEPS_PER_UPDATE)
    trainer = train.Trainer(cfg, out, resume=payload)
    state = np.random.get_state()
    assert np.array_equal(state[1], payload["rng"]["numpy"][1]) and state[2] == payload["rng"]["numpy"][2]
    result = trainer.train(progress=False)
    assert result["global_step"] == (saved + 3) * STEPS_PER_UPDATE
    updates = [r["update"] for r in rows(out) if "loss_value_loss" in r]
    assert updates == list(range(1, saved + 4))  # the curve continues, rows after the checkpoint dropped
    assert [h["update"] for h in result["history"]] == list(range(1, saved + 4))


def test_sigkill_then_cli_resume(tmp_path):
    out = tmp_path / "run"
    proc = start(out, total_updates=10_000)
    wait_for_updates(out, 6, proc)
    proc.kill()
    proc.wait(timeout=30)
    saved = train.load_checkpoint(out)["update"]
    resumed = start(out, total_updates=saved + 2, resume=True)
    stdout, stderr = resumed.communicate(timeout=120)
    assert resumed.returncode == 0, stderr
    assert json.loads(stdout)["global_step"] == (saved + 2) * STEPS_PER_UPDATE
    assert train.load_checkpoint(out)["update"] == saved + 2


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_sigint_stops_gracefully_with_a_final_checkpoint(tmp_path, sig):
    out = tmp_path / "run"
    proc = start(out, total_updates=10_000)
    wait_for_updates(out, 4, proc)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert f"stopped by {signal.Signals(sig).name}" in stderr and "--resume" in stderr
    summary = json.loads(stdout)
    payload = train.load_checkpoint(out)
    assert payload["update"] == summary["updates"] == max(r["update"] for r in rows(out))  # nothing lost
    assert payload["global_step"] == summary["global_step"]
    assert not (out / "checkpoint.safetensors.tmp").exists()
