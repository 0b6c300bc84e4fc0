"""``rfppo-train``: the command line of the trainer (settings from a preset, a YAML file, --set
and a few flags, in that order; --resume; --seeds A:B for a sweep)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

from rfppo.checkpoint import load_checkpoint, resolve_checkpoint_path
from rfppo.envs import ENV_ID
from rfppo.train.config import DEFAULT_PRESET, TrainConfig, make_config, preset_names, saved_config, write_config
from rfppo.train.resume_checks import check_progress, check_run_config, one_line
from rfppo.train.sweep import run_sweep, seed_range
from rfppo.train.trainer import Trainer


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rfppo-train", description=f"Train a PPO policy ({ENV_ID} by default).")
    parser.add_argument("--config", metavar="FILE", help="YAML file of TrainConfig settings")
    parser.add_argument("--preset", help=f"one of {preset_names()} (default: {DEFAULT_PRESET})")
    parser.add_argument("--total-steps", type=int)
    parser.add_argument("--seed", type=int)
    parser.add_argument("--out", metavar="DIR", help="output folder (default runs/train)")
    parser.add_argument("--resume", metavar="DIR",
                        help="continue the run whose checkpoint is in DIR, with the settings it was started with "
                             "(only --total-steps may change)")
    parser.add_argument("--init-from", metavar="PATH",
                        help="fine-tune: start from the networks of this checkpoint or run folder, or from the "
                             "actor of a policy file (fresh optimiser, counters and, for a policy file, critic; "
                             "TrainConfig init_from)")
    parser.add_argument("--env", metavar="ID", help="gymnasium env id with a Box action space")
    parser.add_argument("--no-key-points", action="store_true", help="disable Alg 2's key points (ablation)")
    parser.add_argument("--aircraft", metavar="NAME",
                        help="aircraft preset the env's scenarios fly (env_config aircraft; default paper)")
    parser.add_argument("--num-envs", type=int)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="any other TrainConfig setting (YAML value), repeatable")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--seeds", metavar="A:B", help="train seeds A..B-1 apart, each into OUT/seed-N, then "
                        "write OUT/seeds_summary.json and OUT/seeds_validation.png (mean and spread)")
    parser.add_argument("--ray", nargs="?", const="local", metavar="ADDRESS",
                        help="with --seeds: run the seeds as Ray tasks on a local Ray instance, or on the cluster "
                             "at ADDRESS (HOST:PORT, or auto); pip install 'rfppo[ray]'")
    return parser


def _settings(args) -> dict[str, Any]:
    """The settings the command line gives beyond the preset: --config's, then --set's, then the flags'."""
    import yaml

    values: dict[str, Any] = {}
    if args.config:
        with open(args.config, encoding="utf-8") as fh:
            loaded = yaml.safe_load(fh) or {}
        if not isinstance(loaded, dict):
            raise ValueError(f"'{args.config}' must hold a mapping of settings")
        values.update(loaded)
    for item in args.set:
        if "=" not in item:
            raise ValueError(f"--set expects KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        values[key.strip()] = yaml.safe_load(value)
    for key, value in (("total_steps", args.total_steps), ("seed", args.seed), ("env_id", args.env),
                       ("num_envs", args.num_envs), ("init_from", args.init_from)):
        if value is not None:
            values[key] = value
    if args.no_key_points:
        values["key_points"] = False
    if args.aircraft:
        values["env_config"] = {**values.get("env_config", {}), "aircraft": args.aircraft}
    return values


def _resume(args) -> tuple[TrainConfig, dict[str, Any], Path, str]:
    """--resume: the saved settings unchanged but for --total-steps (said on stderr), checked
    against the counters and the run folder's config.yaml; and the line that announces it."""
    given = [flag for flag, value in (("--config", args.config), ("--preset", args.preset), ("--seed", args.seed),
                                      ("--out", args.out), ("--env", args.env), ("--num-envs", args.num_envs),
                                      ("--seeds", args.seeds), ("--ray", args.ray), ("--init-from", args.init_from))
             if value is not None]
    given += [flag for flag, on in (("--no-key-points", args.no_key_points), ("--set", bool(args.set))) if on]
    if given:
        raise ValueError(f"--resume continues a run with the settings it was started with; {', '.join(given)} "
                         "cannot change them (only --total-steps can)")
    source = resolve_checkpoint_path(args.resume)
    payload = load_checkpoint(source)
    try:
        cfg = saved_config(payload["config"])
    except (ValueError, TypeError) as err:
        raise ValueError(f"checkpoint '{source}': {one_line(err)}") from None
    check_progress(payload, cfg, source)
    check_run_config(Path(args.resume) / "config.yaml", cfg, source, args.total_steps)
    note = ""
    if args.total_steps is not None and args.total_steps != cfg.total_steps:
        note = f"; total_steps changed from {cfg.total_steps} to {args.total_steps}"
        cfg = dataclasses.replace(cfg, total_steps=args.total_steps)
        cfg.check()
    announce = (f"rfppo-train: resuming {args.resume} at update {payload['update']} (step {payload['global_step']}) "
                f"with its saved settings{note}")
    return cfg, payload, source, announce


def _trainer(cfg: TrainConfig, out: Path, payload: dict[str, Any] | None, source: Path | None,
             announce: str | None) -> Trainer:
    """The Trainer of the command line; what does not fit in a resumed checkpoint names the file
    (and the resume is announced on stderr once it has been restored)."""
    try:
        trainer = Trainer(cfg, out, resume=payload)
    except ValueError as err:
        if payload is None:
            raise
        raise ValueError(f"cannot resume from '{source}': {err}") from None
    if announce:
        print(announce, file=sys.stderr)
    write_config(cfg, out)
    return trainer


def _run(args) -> tuple[Path, dict[str, Any]] | int:
    """The run the command line asks for: (its folder, Trainer.train's result), or a sweep's exit code."""
    if args.resume:
        cfg, payload, source, announce = _resume(args)
        out = Path(args.resume)
    else:
        values = _settings(args)
        if args.seeds is not None:
            if args.seed is not None:
                raise ValueError("--seeds and --seed exclude each other")
            summary = run_sweep(seed_range(args.seeds), Path(args.out or "runs/seeds"), args.preset or DEFAULT_PRESET,
                                values, args.ray, progress=not args.quiet)
            print(json.dumps(summary, indent=2))
            return 0
        if args.ray is not None:
            raise ValueError("--ray runs a seed sweep: give --seeds A:B")
        cfg = make_config(args.preset or DEFAULT_PRESET, **values)
        payload = source = announce = None
        out = Path(args.out or "runs/train")
    return out, _trainer(cfg, out, payload, source, announce).train(progress=not args.quiet)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        ran = _run(args)
    except (OSError, ValueError, TypeError, RuntimeError) as err:  # ConnectionError is an OSError
        print(f"rfppo-train: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("rfppo-train: interrupted", file=sys.stderr)
        return 130
    if isinstance(ran, int):
        return ran
    out, result = ran
    last = result["history"][-1] if result["history"] else {}
    print(json.dumps({"out": str(out), "global_step": result["global_step"], "updates": result["updates"],
                      "interrupted": result["interrupted"], "last": last}, indent=2))
    if result["interrupted"]:
        print(f"rfppo-train: stopped by {result['interrupted']} after update {result['updates']}; the checkpoint "
              f"is in {out} (continue with --resume {out})", file=sys.stderr)
        return 130
    return 0
