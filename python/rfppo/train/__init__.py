"""Training a policy with PPO (``rfppo-train``; docs/model.md section 8). A run is

    cfg = make_config("terrain-following", total_steps=1_000_000)   # config.py: TrainConfig, PRESETS
    Trainer(cfg, "runs/train").train()                               # trainer.py: the loop

and its modules are the loop's parts, one concept each:

- config.py: every setting (TrainConfig), the presets, making, checking and saving a run's settings
- trainer.py: Trainer, rollout -> GAE -> update -> log, validation, checkpoints, resumption
- rollout.py: the training envs, RolloutBatch and its two collectors (C++ for the rfppo env, Python for others)
- ppo.py: GAE, the loss and the minibatch epochs (eager, or compiled by torch.compile)
- networks.py: the actor and critic (stacked in one flat tensor); optimiser.py: Adam and clipping on it
- validation.py: the validation episodes that choose best.safetensors
- log.py: progress.jsonl, TensorBoard, the progress bar
- hard_scenarios.py: the hard-scenario replay experiment (off by default)
- env_state.py, seeding.py, resume_checks.py, stop_signals.py: what exact resumption and clean stops need
- sweep.py: one run per seed and their summary (--seeds A:B); cli.py: the command line
"""

from rfppo.checkpoint import CHECKPOINT_FORMAT, load_checkpoint, resolve_checkpoint_path, save_checkpoint
from rfppo.train.cli import main
from rfppo.train.config import (DEFAULT_PRESET, PRESET_ALIASES, PRESETS, TrainConfig, make_config, saved_config,
                                write_config)
from rfppo.train.rollout import RolloutBatch
from rfppo.train.sweep import seeds_summary, train_one_seed
from rfppo.train.trainer import BEST_FILE, CHECKPOINT_FILE, Trainer

__all__ = ["BEST_FILE", "CHECKPOINT_FILE", "CHECKPOINT_FORMAT", "DEFAULT_PRESET", "PRESETS", "PRESET_ALIASES",
           "RolloutBatch", "TrainConfig", "Trainer", "load_checkpoint", "main", "make_config",
           "resolve_checkpoint_path", "save_checkpoint", "saved_config", "seeds_summary", "train_one_seed",
           "write_config"]
