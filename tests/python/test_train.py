"""The PPO trainer at tiny scale: it runs, learns a little, and its checkpoints are safe."""

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rfppo import train


def tiny(**kw):
    base = dict(preset="pendulum", total_steps=2 * 8 * 128, num_envs=8, num_steps=128, num_minibatches=8,
                update_epochs=4, checkpoint_every=1)
    base.update(kw)
    preset = base.pop("preset")
    return train.make_config(preset, **base)


def test_pendulum_tiny_run_learns_and_checkpoints(tmp_path):
    cfg = tiny(total_steps=10 * 8 * 128)
    trainer = train.Trainer(cfg, tmp_path)
    result = trainer.train(progress=False)
    assert result["global_step"] == 10 * 8 * 128 and result["updates"] == 10
    rows = [json.loads(line) for line in (tmp_path / "progress.jsonl").read_text().splitlines()]
    assert len(rows) == 10 and all(np.isfinite(r["loss_value_loss"]) for r in rows)
    # the critic learns: its loss falls from the first updates to the last
    assert np.mean([r["loss_value_loss"] for r in rows[-3:]]) < np.mean([r["loss_value_loss"] for r in rows[:3]])
    assert (tmp_path / "checkpoint.safetensors").exists() and not (tmp_path / "checkpoint.safetensors.tmp").exists()
    # TensorBoard (written by a child process) holds every update's scalars
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(tmp_path / "tensorboard"))
    events.Reload()
    assert [e.step for e in events.Scalars("losses/value_loss")] == [r["global_step"] for r in rows]


def test_save_load_gives_identical_actions_and_resume_continues(tmp_path):
    import torch

    cfg = tiny()
    first = train.Trainer(cfg, tmp_path)
    first.train(progress=False)
    payload = train.load_checkpoint(tmp_path)
    resumed = train.Trainer(dataclasses.replace(train.saved_config(payload["config"]), total_steps=4 * 8 * 128),
                            tmp_path, resume=payload)
    obs = torch.randn(16, first.obs_dim)
    torch.testing.assert_close(resumed.nets.forward(obs), first.nets.forward(obs), rtol=0, atol=0)
    np.testing.assert_array_equal(resumed.deterministic_action(obs.numpy()), first.deterministic_action(obs.numpy()))
    torch.testing.assert_close(resumed.optimizer.m, first.optimizer.m, rtol=0, atol=0)
    np.testing.assert_array_equal(resumed.obs_rms.mean, first.obs_rms.mean)
    assert resumed.global_step == first.global_step == 2 * 8 * 128
    out = resumed.train(progress=False)
    assert out["global_step"] == 4 * 8 * 128 and out["updates"] == 4
    assert [r["update"] for r in out["history"]] == [1, 2, 3, 4]  # the curve continues


def test_same_seed_same_first_update(tmp_path):
    a = train.Trainer(tiny(total_steps=8 * 128), tmp_path / "a").train(progress=False)
    b = train.Trainer(tiny(total_steps=8 * 128), tmp_path / "b").train(progress=False)
    keys = [k for k in a["history"][0] if k.startswith("loss_")]
    assert [a["history"][0][k] for k in keys] == [b["history"][0][k] for k in keys]


def test_corrupt_and_foreign_checkpoints_are_refused(tmp_path):
    train.Trainer(tiny(total_steps=8 * 128), tmp_path).train(progress=False)
    good = (tmp_path / "checkpoint.safetensors").read_bytes()
    bad = tmp_path / "bad.safetensors"
    for content in (good[: len(good) // 2], b"\x00" * 100, b"hello"):
        bad.write_bytes(content)
        with pytest.raises(ValueError, match="not a readable checkpoint"):
            train.load_checkpoint(bad)
    payload = train.load_checkpoint(tmp_path)
    payload.pop("actor")
    train.save_checkpoint(bad, payload)
    with pytest.raises(ValueError, match="lacks the field 'actor'"):
        train.load_checkpoint(bad)
    with pytest.raises(FileNotFoundError):
        train.load_checkpoint(tmp_path / "missing.safetensors")


def _stop_during_the_second_update(trainer):
    """As a SIGINT during the second update would: the run stops after it."""
    update = trainer.ppo

    def update_then_stop(batch):
        if trainer.update == 1:  # the second update is in progress
            trainer.stop("SIGINT")
        return update(batch)

    trainer.ppo = update_then_stop


SMALL = {"shaped": dict(num_envs=4, num_steps=32, num_minibatches=4, eval_every=0, compile=False,
                         key_point_iterations=300),
         "paper": dict(num_envs=4, num_steps=32, num_minibatches=4, eval_every=0, key_point_iterations=300),
         "pendulum": dict(num_envs=2, num_steps=96, num_minibatches=4)}


@pytest.mark.parametrize("preset", sorted(SMALL))
def test_a_resumed_run_keeps_its_settings_and_makes_the_uninterrupted_runs_next_update(tmp_path, preset):
    import torch

    per_update = SMALL[preset]["num_envs"] * SMALL[preset]["num_steps"]
    cfg = train.make_config(preset, total_steps=3 * per_update, checkpoint_every=1, **SMALL[preset])
    whole = train.Trainer(cfg, tmp_path / "whole")
    whole_out = whole.train(progress=False)
    part = train.Trainer(cfg, tmp_path / "part")  # stopped after its second update, as Ctrl-C would
    _stop_during_the_second_update(part)
    assert part.train(progress=False)["updates"] == 2
    payload = train.load_checkpoint(tmp_path / "part")
    saved = train.saved_config(payload["config"])
    assert dataclasses.asdict(saved) == dataclasses.asdict(cfg)  # field by field, env_config included
    resumed = train.Trainer(saved, tmp_path / "part", resume=payload)
    out = resumed.train(progress=False)
    assert out["updates"] == 3
    keys = sorted(k for k in whole_out["history"][2] if k.startswith(("loss_", "episodic_", "success", "collision")))
    assert [out["history"][2][k] for k in keys] == [whole_out["history"][2][k] for k in keys]
    assert torch.equal(resumed.nets.flat, whole.nets.flat)
    np.testing.assert_array_equal(resumed.obs_rms.mean, whole.obs_rms.mean)


def test_cli_resume_changes_nothing_but_total_steps_and_says_so(tmp_path):
    import yaml

    out = tmp_path / "run"
    base = [sys.executable, "-m", "rfppo.train", "--quiet"]
    first = subprocess.run(base + ["--preset", "paper", "--out", str(out), "--total-steps", "128", "--no-key-points",
                                   "--set", "num_envs=2", "--set", "num_steps=32", "--set", "num_minibatches=2",
                                   "--set", "eval_every=0"], capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    saved = yaml.safe_load((out / "config.yaml").read_text())
    assert saved["env_config"] == {}  # the paper preset's: no reward shaping
    again = subprocess.run(base + ["--resume", str(out), "--total-steps", "192"], capture_output=True, text=True,
                           timeout=300)
    assert again.returncode == 0, again.stderr
    assert "total_steps changed from 128 to 192" in again.stderr
    assert yaml.safe_load((out / "config.yaml").read_text()) == {**saved, "total_steps": 192}
    assert train.load_checkpoint(out)["config"] == {**saved, "total_steps": 192}
    refused = subprocess.run(base + ["--resume", str(out), "--seed", "3", "--set", "w_h=1"], capture_output=True,
                             text=True, timeout=300)
    assert refused.returncode == 2 and "--seed, --set cannot change them" in refused.stderr
    refused = subprocess.run(base + ["--resume", str(out), "--seed", "0"], capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and "--seed cannot change them" in refused.stderr  # 0 is a value too


def test_rfppo_env_tiny_run_with_key_points(tmp_path):
    cfg = train.make_config("shaped", num_envs=4, num_steps=32, total_steps=2 * 4 * 32, eval_every=1,
                            eval_episodes=2, env_config={"route_length_m": 30000.0}, compile=False)
    trainer = train.Trainer(cfg, tmp_path)
    out = trainer.train(progress=False)
    assert out["global_step"] == 256
    assert "eval/success_rate" in out["history"][-1]
    # a policy file beside every checkpoint, flying the trainer's own deterministic action
    import rfppo

    assert (tmp_path / "best.policy.safetensors").exists()
    controller = rfppo.PolicyController.load(tmp_path / "checkpoint.policy.safetensors")
    obs, _ = trainer.envs.reset(seed=3)
    np.testing.assert_array_equal(np.stack([controller.action(o) for o in obs]), trainer.deterministic_action(obs))
    assert controller.env_config.route_length_m == 30000.0  # the env settings travel with the policy


def test_the_shaped_preset_is_still_called_default_too():
    assert dataclasses.asdict(train.make_config("default")) == dataclasses.asdict(train.make_config("shaped"))
    assert dataclasses.asdict(train.make_config()) == dataclasses.asdict(train.make_config("shaped"))


def test_bad_configs():
    with pytest.raises(ValueError, match="unknown preset"):
        train.make_config("nope")
    with pytest.raises(ValueError, match="unknown training setting"):
        train.make_config("shaped", learning_rate=3)
    with pytest.raises(ValueError, match="gamma"):
        train.make_config("shaped", gamma=1.5)
    with pytest.raises(ValueError, match="divisible"):
        train.make_config("shaped", num_envs=3, num_steps=3, num_minibatches=4)
    with pytest.raises(ValueError, match="compile must be true or false, got 'maybe'"):
        train.make_config("shaped", compile="maybe")
    with pytest.raises(ValueError, match="eval_env_config must be a mapping"):
        train.make_config("shaped", eval_env_config="safety_filter=false")
    with pytest.raises(ValueError, match="distill_weight must be >= 0 and finite, got -1"):
        train.make_config("shaped", distill_weight=-1.0)
    with pytest.raises(ValueError, match="distill_weight 0.5 learns from the safety filter"):
        train.make_config("shaped", distill_weight=0.5)  # no filter: nothing to learn from
    with pytest.raises(ValueError, match="hard_replay_probability must lie in \\[0, 1\\], got 1.5"):
        train.make_config("shaped", hard_replay_probability=1.5)
    with pytest.raises(ValueError, match="needs the rfppo env"):
        train.make_config("pendulum", hard_replay_probability=0.5)
    with pytest.raises(ValueError, match="a training setting"):
        train.make_config("shaped", env_config={"hard_replay_probability": 0.5})
    with pytest.raises(ValueError, match="smooth_weight must be >= 0 and finite, got -1"):
        train.make_config("shaped", smooth_weight=-1.0)
    with pytest.raises(ValueError, match="hard_replay_capacity must be >= 1, got 0"):
        train.make_config("shaped", hard_replay_capacity=0)


def _loss(mean, value, log_std, actions, old_logp, adv, ret, teacher, taught, distill, next_mean=None,
          smooth_mask=None, smooth=0.0):
    """ppo_loss of one minibatch of these rows (clip 0.2, no entropy bonus)."""
    import torch

    from rfppo.train.ppo import LossWeights, UpdateBatch, ppo_loss

    mask = torch.zeros(len(mean)) if smooth_mask is None else smooth_mask
    mb = UpdateBatch(None, actions, old_logp, adv, ret, teacher, taught, None, mask)
    return ppo_loss(mean, value, log_std, mb, LossWeights(0.2, 0.0, distill, smooth), next_mean)


def test_the_distillation_term_pulls_only_the_taught_rows_toward_the_teacher():
    """ppo_loss's filter distillation: zero without taught rows (the loss is PPO's); with them,
    distill_weight x the mean squared distance over those rows, whose gradient moves only their
    means, toward the teacher."""
    import torch

    torch.manual_seed(0)
    n = 6
    mean = torch.tanh(torch.randn(n, 4)).requires_grad_(True)
    value, log_std = torch.zeros(n), torch.full((4,), -0.5)
    actions, old_logp, adv, ret = torch.randn(n, 4), torch.randn(n), torch.randn(n), torch.zeros(n)
    teacher = torch.rand(n, 4) * 2 - 1
    none = torch.zeros(n)
    plain, stats = _loss(mean, value, log_std, actions, old_logp, adv, ret, teacher, none, 5.0)
    reference, _ = _loss(mean, value, log_std, actions, old_logp, adv, ret, teacher, none, 0.0)
    assert float(stats[5]) == 0.0 and plain.item() == pytest.approx(reference.item())
    taught = torch.tensor([0, 1, 0, 0, 1, 0], dtype=torch.float32)
    with_term, stats = _loss(mean, value, log_std, actions, old_logp, adv, ret, teacher, taught, 5.0)
    expected = ((mean - teacher) ** 2).sum(-1)[taught == 1].mean()
    assert stats[5].item() == pytest.approx(expected.item())
    assert (with_term - plain).item() == pytest.approx(5.0 * expected.item(), rel=1e-5)
    (grad_with,) = torch.autograd.grad(with_term, mean)
    (grad_plain,) = torch.autograd.grad(plain, mean)
    delta = grad_with - grad_plain
    assert torch.all(delta[taught == 0] == 0)
    np.testing.assert_allclose(delta[taught == 1].numpy(), (5.0 * 2 * (mean - teacher) / 2)[taught == 1].detach().numpy(),
                               rtol=1e-5)


def test_next_observations_pair_each_step_with_the_next_of_its_episode():
    from rfppo.train.ppo import next_observations

    obs = np.arange(4 * 2 * 3, dtype=np.float32).reshape(4, 2, 3)
    dones = np.zeros((4, 2), np.float32)
    dones[1, 0] = 1.0  # env 0's episode ended at step 1: step 2 is another episode's
    next_obs, mask = next_observations(obs, dones)
    np.testing.assert_array_equal(next_obs[:3], obs[1:])
    np.testing.assert_array_equal(mask, [[1, 1], [0, 1], [1, 1], [0, 0]])  # the last step's next is not held


def test_the_smoothness_term_pulls_consecutive_means_together_on_masked_rows_only():
    """ppo_loss's temporal smoothness (CAPS): smooth_weight x the mean over masked rows of
    ||mu(s_t) - mu(s_t+1)||^2; rows with mask 0 do not count, and a gradient step on the term brings
    the two means closer."""
    import torch

    torch.manual_seed(1)
    n = 5
    mean = torch.tanh(torch.randn(n, 4)).requires_grad_(True)
    next_mean = torch.tanh(torch.randn(n, 4)).requires_grad_(True)
    value, log_std = torch.zeros(n), torch.full((4,), -0.5)
    actions, old_logp, adv, ret = torch.randn(n, 4), torch.randn(n), torch.randn(n), torch.zeros(n)
    none = torch.zeros(n)
    args = (mean, value, log_std, actions, old_logp, adv, ret, torch.zeros(n, 4), none, 0.0)
    plain, stats = _loss(*args)
    assert float(stats[6]) == 0.0
    mask = torch.tensor([1, 0, 1, 1, 0], dtype=torch.float32)
    with_term, stats = _loss(*args, next_mean=next_mean, smooth_mask=mask, smooth=3.0)
    expected = ((mean - next_mean) ** 2).sum(-1)[mask == 1].mean()
    assert stats[6].item() == pytest.approx(expected.item())
    assert (with_term - plain).item() == pytest.approx(3.0 * expected.item(), rel=1e-5)
    other = next_mean.detach().clone()
    other[mask == 0] += 5.0  # unmasked rows: another episode's observation, no say
    again, _ = _loss(*args, next_mean=other, smooth_mask=mask, smooth=3.0)
    assert again.item() == pytest.approx(with_term.item(), rel=1e-6)
    grad_mean, grad_next = torch.autograd.grad(with_term - plain, (mean, next_mean))
    step = 0.01
    closer = ((mean - step * grad_mean) - (next_mean - step * grad_next)).detach()
    assert ((closer ** 2).sum(-1)[mask == 1] < ((mean - next_mean) ** 2).sum(-1)[mask == 1].detach()).all()


def test_validation_takes_its_own_env_settings(pyrenees):
    """eval_env_config overrides env_config for validation only: a run trained behind the filter
    is validated bare."""
    from rfppo.train.validation import Validator

    cfg = train.make_config("shaped", env_config={"safety_filter": True, "shield_weight": 1.0},
                            eval_env_config={"safety_filter": False})
    env = Validator(cfg, pyrenees)._environment(2)
    assert env.config.safety_filter is False and env.config.shield_weight == 1.0
    assert Validator(train.make_config("shaped", env_config={"safety_filter": True}), pyrenees)._environment(2).config.safety_filter


def test_cli_errors_are_one_line(tmp_path):
    out = ["--out", str(tmp_path / "o")]
    for args, word in ((["--preset", "nope", *out], "unknown preset"), (["--set", "bogus=1", *out], "unknown training setting"),
                       (["--resume", str(tmp_path / "none")], "no checkpoint"),
                       (["--resume", str(tmp_path / "none"), *out], "--out cannot change them"),
                       (["--env", "NotAnEnv-v9", "--total-steps", "10", *out], "NotAnEnv")):
        r = subprocess.run([sys.executable, "-m", "rfppo.train", *args, "--quiet"],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and word in r.stderr and r.stderr.strip().count("\n") == 0, (args, r.stderr)


def test_policy_controller_flies_simulate_with_the_env_observation(tmp_path, pyrenees):
    import rfppo
    from rfppo.envs import TFTAVectorEnv

    cfg = train.make_config("shaped", num_envs=2, num_steps=16, total_steps=2 * 2 * 16, eval_every=0,
                            key_points=False, compile=False)
    train.Trainer(cfg, tmp_path).train(progress=False)
    controller = rfppo.PolicyController.load(tmp_path)
    scenario = rfppo.Scenario.paper(3, pyrenees)
    # The controller's observation is the env's, step for step (one code path).
    env = TFTAVectorEnv(1, pyrenees, scenarios=[scenario])
    obs, _ = env.reset(seed=0)
    sim = rfppo._core.FlightSimulator(scenario.native)
    np.testing.assert_array_equal(rfppo._core.observation(sim, controller.native_config, [0, 0, 0, 0]), obs[0])
    # on unless asked otherwise, with the settings of the policy's env config
    assert controller.safety_filter == {"horizon_steps": 30, "margin_m": 300.0, "threat_acceleration_m_s2": 2.0,
                                        "map_edge_guard": 0}
    flight = rfppo.simulate(scenario, controller, max_steps=200, safety_filter=False)
    assert flight.metrics()["steps"] > 0 and np.all(np.isfinite(flight.actions))
    assert flight.metrics()["safety_filter_steps"] == 0
    with pytest.raises(ValueError, match="Pendulum"):
        train.Trainer(tiny(total_steps=8 * 128), tmp_path / "p").train(progress=False)
        rfppo.PolicyController.load(tmp_path / "p")


def test_training_restores_the_denormal_setting(tmp_path):
    # The trainer flushes denormals while it runs; the caller's processor state comes back.
    from rfppo.train.trainer import denormals_flushed

    assert not denormals_flushed()
    train.Trainer(tiny(total_steps=8 * 128), tmp_path).train(progress=False)
    assert not denormals_flushed() and np.array([5e-324])[0] * 1.0 > 0.0


def _rfppo_run(tmp_path, name, updates=3, **kw):
    """A tiny rfppo-env run (episodes truncate inside the rollouts); returns the trainer and
    each update's rollout buffers."""
    kw.setdefault("env_config", {"max_steps": 20})
    kw.setdefault("checkpoint_every", 0)
    cfg = train.make_config("shaped", num_envs=8, num_steps=32, total_steps=8 * 32 * updates, key_points=False,
                            eval_every=0, **kw)
    return train.Trainer(cfg, tmp_path / name)


BATCH_FIELDS = ("obs", "actions", "log_probs", "rewards", "dones", "values", "next_values", "teacher_actions",
                "teacher_mask")


def _train_capturing(trainer):
    """Trains; returns each update's rollout batch (copies of its arrays)."""
    seen = []
    update = trainer.ppo

    def capture(batch):
        seen.append([np.array(getattr(batch, name), copy=True) for name in BATCH_FIELDS])
        return update(batch)

    trainer.ppo = capture
    trainer.train(progress=False)
    return seen


# Behind the filter with a wide margin and every threat perceived: the filter steps in within the
# 20-step episodes, so filter distillation has rows to learn from.
TAUGHT = {"max_steps": 20, "safety_filter": True, "safety_margin_m": 8000.0, "sensor_range_m": 100_000.0}


@pytest.mark.parametrize("settings", [{}, {"distill_weight": 1.0, "env_config": TAUGHT},
                                      {"hard_replay_probability": 0.5}], ids=["bare", "taught", "hard-replay"])
def test_native_rollout_matches_the_python_loop(tmp_path, settings, monkeypatch):
    """The C++ rollout collector and the step-by-step Python loop (used for foreign envs) give
    the same buffers (filter distillation's targets too), episodes and weights on the rfppo env
    (to float rounding)."""
    native = _rfppo_run(tmp_path, "native", compile=False, **settings)
    start = native.nets.flat.detach().numpy().copy()
    a = _train_capturing(native)
    if "distill_weight" in settings:
        assert sum(update[-1].sum() for update in a) > 0  # some rows were taught
    from rfppo.train import rollout

    monkeypatch.setattr(rollout.NativeRollout, "supports", staticmethod(lambda envs: False))  # the Python loop
    python = _rfppo_run(tmp_path, "python", compile=False, **settings)  # (re)seeds numpy's global generator
    b = _train_capturing(python)
    assert len(a) == len(b) == 3
    for update_a, update_b in zip(a, b):
        for x, y in zip(update_a, update_b):  # BATCH_FIELDS
            np.testing.assert_allclose(x, y, rtol=1e-4, atol=1e-4)
    assert native.episodes == python.episodes > 0  # truncations were bootstrapped on both sides
    if native.hard is not None:  # the same failures kept, and replayed
        assert native.hard.seeds == python.hard.seeds and len(native.hard) > 0
    # the same training to float rounding: the buffers' last-digit differences (float32 rewards,
    # the running observation statistics) grow over the updates, by how much depends on the
    # processor (1.4e-4 of 0.03 moved, on one), so the two moves are compared, not the digits
    moved = native.nets.flat.numpy() - start
    gap = native.nets.flat.numpy() - python.nets.flat.numpy()
    assert np.abs(moved).max() > 1e-3  # it trained
    assert np.linalg.norm(gap) <= 1e-2 * np.linalg.norm(moved)
    np.testing.assert_allclose(native.obs_rms.mean, python.obs_rms.mean, rtol=1e-5, atol=1e-7)
    assert native.obs_rms.count == python.obs_rms.count


def test_compiled_update_matches_the_eager_update(tmp_path):
    """torch.compile's epoch (the default preset's) is the eager update's maths, the filter
    distillation term included (behind the filter, so some rows are taught)."""
    distill = dict(distill_weight=1.0, smooth_weight=0.5, env_config=TAUGHT)
    eager = _rfppo_run(tmp_path, "eager", updates=2, compile=False, **distill)
    eager.train(progress=False)
    compiled = _rfppo_run(tmp_path, "compiled", updates=2, compile=True, **distill)
    compiled.train(progress=False)
    assert compiled.ppo.compiled_epoch is not None, "torch.compile fell back to eager on this machine"
    assert max(row["loss_distill_loss"] for row in eager.history) > 0
    np.testing.assert_allclose(compiled.nets.flat.numpy(), eager.nets.flat.numpy(), rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(compiled.optimizer.v.numpy(), eager.optimizer.v.numpy(), rtol=1e-3, atol=1e-10)
    assert compiled.optimizer.steps == eager.optimizer.steps == 2 * 4 * 4
    for row_c, row_e in zip(compiled.history, eager.history):
        assert row_c["loss_value_loss"] == pytest.approx(row_e["loss_value_loss"], rel=1e-4)
        assert row_c["loss_distill_loss"] == pytest.approx(row_e["loss_distill_loss"], rel=1e-4)
        assert row_c["loss_smooth_loss"] == pytest.approx(row_e["loss_smooth_loss"], rel=1e-4)
    assert min(row["loss_smooth_loss"] for row in eager.history) > 0


def test_a_compiler_failure_falls_back_to_the_eager_update_once(tmp_path, capsys):
    trainer = _rfppo_run(tmp_path, "fallback", updates=1, compile=True)

    def broken(*args):
        raise RuntimeError("no C++ compiler")

    trainer.ppo.compiled_epoch._compiled = broken
    trainer.train(progress=False)
    assert trainer.ppo.compiled_epoch is None and trainer.optimizer.steps == 16
    assert "torch.compile is unusable here (RuntimeError: no C++ compiler)" in capsys.readouterr().err
    # after a successful compiled step, an error is an error
    trainer = _rfppo_run(tmp_path, "raises", updates=2, compile=True)
    trainer.ppo.compile_checked = True
    trainer.ppo.compiled_epoch._compiled = broken
    with pytest.raises(RuntimeError, match="no C"):
        trainer.train(progress=False)


def test_rollout_collector_refuses_bad_shapes():
    from rfppo import _core
    from rfppo.envs import TFTAVectorEnv

    env = TFTAVectorEnv(2, route_length_m=30000.0)
    env.reset(seed=0)
    collector = _core.RolloutCollector(env.native, 4, 0.99)
    d = env.single_observation_space.shape[0]
    layer = lambda i, o: (np.zeros((i, o), np.float32), np.zeros(o, np.float32))  # noqa: E731
    with pytest.raises(ValueError, match="inputs"):
        collector.set_policy([layer(d + 1, 4)], [layer(d, 1)], np.zeros(4, np.float32))
    with pytest.raises(ValueError, match="previous layer"):
        collector.set_policy([layer(d, 8), layer(9, 4)], [layer(d, 1)], np.zeros(4, np.float32))
    with pytest.raises(RuntimeError, match="before setPolicy"):
        collector.collect(np.zeros((4, 2, 4), np.float32), np.zeros(d), np.ones(d), 1.0)
    collector.set_policy([layer(d, 8), layer(8, 4)], [layer(d, 1)], np.zeros(4, np.float32))
    with pytest.raises(ValueError, match=r"noise must have shape \(4, 2, 4\)"):
        collector.collect(np.zeros((3, 2, 4), np.float32), np.zeros(d), np.ones(d), 1.0)
    with pytest.raises(ValueError, match="statistics"):
        collector.collect(np.zeros((4, 2, 4), np.float32), np.zeros(d - 1), np.ones(d - 1), 1.0)
    count, episodes, seeds = collector.collect(np.zeros((4, 2, 4), np.float32), np.zeros(d), np.ones(d), 1.0)
    assert count == 1.0 + 4 * 2 and episodes.shape[1] == 4 and seeds.shape == (len(episodes),)


def test_a_policy_trained_for_an_aircraft_says_so_and_flies_only_it(tmp_path, pyrenees):
    import yaml

    import rfppo

    out = tmp_path / "run"
    run = subprocess.run([sys.executable, "-m", "rfppo.train", "--quiet", "--preset", "paper", "--out", str(out),
                          "--aircraft", "medium-transport", "--total-steps", "64", "--no-key-points",
                          "--set", "num_envs=2", "--set", "num_steps=32", "--set", "num_minibatches=2",
                          "--set", "eval_every=0"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert yaml.safe_load((out / "config.yaml").read_text())["env_config"] == {"aircraft": "medium-transport"}
    policy = out / "checkpoint.policy.safetensors"
    controller = rfppo.PolicyController.load(policy, aircraft="medium-transport")
    assert controller.aircraft == "medium-transport"
    with pytest.raises(ValueError, match="trained for aircraft 'medium-transport', not 'paper'"):
        rfppo.PolicyController.load(policy, aircraft="paper")
    flight = rfppo.simulate(rfppo.Scenario.paper(1, pyrenees, aircraft="medium-transport"), controller)
    assert len(flight.positions) > 1
    refused = subprocess.run([sys.executable, "-m", "rfppo.train", "--quiet", "--aircraft", "b52", "--out",
                              str(tmp_path / "x"), "--total-steps", "10"], capture_output=True, text=True, timeout=120)
    assert refused.returncode == 2 and "one of paper, large-transport, medium-transport, got 'b52'" in refused.stderr


def test_the_terrain_following_preset_is_the_shipped_policys_recipe():
    """rfppo-train --preset terrain-following trains with exactly the settings the shipped policy
    was trained with (its policy_config.yaml), so the shipped policy can be reproduced (a setting
    added since takes its default, which is how the policy was trained)."""
    import yaml

    import rfppo

    saved = yaml.safe_load((Path(rfppo.policy.shipped_policy_path()).parent / "policy_config.yaml").read_text())
    assert dataclasses.asdict(train.make_config("terrain-following")) == dataclasses.asdict(train.TrainConfig(**saved))


def test_hard_scenario_list_keeps_recent_failures_once_and_drops_solved_ones():
    from rfppo.train.hard_scenarios import HardScenarios

    hard = HardScenarios(capacity=3)
    goal, threat, left = 1, 3, 4
    assert hard.update([{"seed": 10, "status": threat}, {"seed": 11, "status": goal}, {"seed": 12, "status": left}])
    assert hard.seeds == [10, 12]
    assert hard.update([{"seed": 10, "status": threat}])  # failed again: now the most recent
    assert hard.seeds == [12, 10]
    assert not hard.update([{"seed": 99, "status": goal}])  # a success not on the list changes nothing
    hard.update([{"seed": s, "status": threat} for s in (20, 21)])
    assert hard.seeds == [10, 20, 21]  # capacity 3: the oldest (12) went
    hard.update([{"seed": 20, "status": goal}])  # solved: it leaves
    assert hard.seeds == [10, 21]
    hard.update([{"seed": 30, "status": goal, "filtered": 4}, {"seed": 10, "status": goal, "filtered": 1}])
    assert hard.seeds == [21, 30, 10]  # reached the goal only because the safety filter stepped in: hard
    again = HardScenarios(capacity=3)
    again.load(hard.state())
    assert again.seeds == hard.seeds
    with pytest.raises(ValueError, match="distinct"):
        again.load([1, 1])
    with pytest.raises(ValueError, match="without its seed"):
        hard.update([{"status": threat}])
    with pytest.raises(ValueError, match="capacity >= 1, got 0"):
        HardScenarios(0)


def test_hard_scenario_replay_trains_on_the_failed_seeds_and_resumes_exactly(tmp_path):
    """With replay on, the training env's episodes come back to the seeds on the list (the
    20-step episodes all end at the step limit, a failure), the validation env never replays, and
    a run stopped and resumed makes the uninterrupted run's next update, list included."""
    import torch

    whole = _rfppo_run(tmp_path, "whole", hard_replay_probability=1.0, hard_replay_capacity=5,
                       checkpoint_every=1)
    ended = []
    take_in = whole.hard.update

    def record(episodes):
        ended.extend(int(ep["seed"]) for ep in episodes)
        return take_in(episodes)

    whole.hard.update = record
    whole.train(progress=False)
    # 8 envs, 20-step episodes, 3 rollouts of 32 steps: the episodes begun at steps 0 and 20 drew
    # fresh seeds (the list was empty), every later one (40, 60, 80) one of the list's
    assert len(ended) == 8 * 4 and len(set(ended)) <= 16
    assert [row["hard_scenarios"] for row in whole.history] == [5, 5, 5]
    assert set(whole.envs.native.hard_scenario_seeds) <= set(ended)
    assert whole.validator._environment(4).native.hard_scenario_seeds == []  # validation: its own seeds
    part = _rfppo_run(tmp_path, "part", hard_replay_probability=1.0, hard_replay_capacity=5, checkpoint_every=1)
    _stop_during_the_second_update(part)
    part.train(progress=False)
    payload = train.load_checkpoint(tmp_path / "part")
    resumed = train.Trainer(train.saved_config(payload["config"]), tmp_path / "part", resume=payload)
    assert resumed.envs.native.hard_scenario_seeds == list(payload["hard_scenarios"])
    resumed.train(progress=False)
    assert resumed.hard.seeds == whole.hard.seeds
    assert torch.equal(resumed.nets.flat, whole.nets.flat)


def test_init_from_fine_tunes_the_checkpoints_networks_with_a_fresh_optimiser(tmp_path):
    """init_from starts a run from another run's actor, critic and observation statistics, with
    a fresh optimiser and counters; a checkpoint of other networks, or none, is refused by name."""
    import torch

    first = _rfppo_run(tmp_path, "first", updates=2, checkpoint_every=1)
    first.train(progress=False)
    tuned = _rfppo_run(tmp_path, "tuned", updates=1, init_from=str(tmp_path / "first"))
    assert torch.equal(tuned.nets.flat, first.nets.flat)
    np.testing.assert_array_equal(tuned.obs_rms.mean, first.obs_rms.mean)
    assert tuned.global_step == tuned.update == 0 and tuned.optimizer.steps == 0 and not tuned.history
    tuned.train(progress=False)
    assert not torch.equal(tuned.nets.flat, first.nets.flat)  # it trains on from there
    with pytest.raises(ValueError, match="init_from .*first.*shape"):
        _rfppo_run(tmp_path, "wide", updates=1, hidden=32, init_from=str(tmp_path / "first"))
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        _rfppo_run(tmp_path, "none", updates=1, init_from=str(tmp_path / "missing"))
    with pytest.raises(ValueError, match="init_from must be the path"):
        train.make_config("shaped", init_from=3)


def test_init_zero_action_head_starts_at_the_action_maps_centre_with_the_features_and_critic(tmp_path):
    """init_zero_action_head: the actor's output layer is zero (its mean action 0 = the action map's
    centre for any observation), every other layer, the log std and the critic are init_from's;
    without init_from, or not a bool, it is refused by name."""
    import torch

    first = _rfppo_run(tmp_path, "first", updates=1, checkpoint_every=1)
    first.train(progress=False)
    for source in (tmp_path / "first", tmp_path / "first" / "checkpoint.policy.safetensors"):
        tuned = _rfppo_run(tmp_path, "tuned", updates=1, init_from=str(source), init_zero_action_head=True)
        mine, theirs = tuned.nets.actor_state_dict(), first.nets.actor_state_dict()
        head = max(int(k.split(".")[1]) for k in mine if k.startswith("body."))
        for key, value in mine.items():
            if key.startswith(f"body.{head}."):
                assert not torch.any(value) and torch.any(theirs[key]), key
            else:
                assert torch.equal(value, theirs[key]), key
        if source.is_dir():  # a checkpoint holds the critic
            for key, value in tuned.nets.critic_state_dict().items():
                assert torch.equal(value, first.nets.critic_state_dict()[key]), key
        mean, _ = tuned.nets.forward(torch.randn(5, tuned.obs_dim))
        assert torch.equal(mean, torch.zeros_like(mean))
        assert not torch.equal(first.nets.forward(torch.randn(5, tuned.obs_dim))[0], torch.zeros_like(mean))
    with pytest.raises(ValueError, match="init_zero_action_head .*needs init_from"):
        train.make_config("shaped", init_zero_action_head=True)
    with pytest.raises(ValueError, match="init_zero_action_head must be true or false"):
        train.make_config("shaped", init_from="x", init_zero_action_head="yes")


def test_init_from_a_policy_file_takes_its_actor_and_statistics_and_keeps_a_fresh_critic(tmp_path):
    """The curriculum of issue 30: a transport run fine-tuned from the paper preset's policy file
    (which holds no critic)."""
    import torch

    first = _rfppo_run(tmp_path, "first", updates=1, checkpoint_every=1)
    first.train(progress=False)
    policy = tmp_path / "first" / "checkpoint.policy.safetensors"
    assert policy.exists()
    tuned = _rfppo_run(tmp_path, "tuned", updates=1, init_from=str(policy), seed=5)
    fresh = _rfppo_run(tmp_path, "fresh", updates=1, seed=5)
    actor = {k: v for k, v in first.nets.actor_state_dict().items()}
    for key, value in tuned.nets.actor_state_dict().items():
        assert torch.equal(value, actor[key]), key
    for key, value in tuned.nets.critic_state_dict().items():  # the fresh critic of the same seed
        assert torch.equal(value, fresh.nets.critic_state_dict()[key]), key
    np.testing.assert_array_equal(tuned.obs_rms.mean, first.obs_rms.mean)
    assert tuned.obs_rms.count == 1e6 and tuned.global_step == 0
