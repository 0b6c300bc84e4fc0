"""Seed sweeps (``rfppo-train --seeds A:B``): one run per seed (here one after the other, or as
Ray tasks), then their validation curves side by side in seeds_summary.json and the figure
seeds_validation.png."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from rfppo.checkpoint import load_checkpoint
from rfppo.train.config import make_config, saved_config, write_config
from rfppo.train.resume_checks import check_progress
from rfppo.train.trainer import CHECKPOINT_FILE, Trainer


def train_one_seed(seed: int, out_dir: str | os.PathLike, preset: str, values: dict[str, Any]) -> dict[str, Any]:
    """One run of a sweep into out_dir: a fresh run, or (when out_dir holds its checkpoint, as after
    a worker died) that run continued from the checkpoint. Returns where and how far it got."""
    out = Path(out_dir)
    t0 = time.perf_counter()
    resumed = (out / CHECKPOINT_FILE).exists()
    if resumed:
        payload = load_checkpoint(out)
        cfg = saved_config(payload["config"])
        check_progress(payload, cfg, out / CHECKPOINT_FILE)
    else:
        cfg, payload = make_config(preset, **{**values, "seed": int(seed)}), None
        write_config(cfg, out)
    result = Trainer(cfg, out, resume=payload).train(progress=False)
    return {"seed": int(seed), "out_dir": str(out), "global_step": result["global_step"], "resumed": resumed,
            "interrupted": result["interrupted"], "wall_time_s": round(time.perf_counter() - t0, 1)}


def seed_range(text: str) -> list[int]:
    """--seeds A:B as [A, ..., B-1]."""
    a, sep, b = text.partition(":")
    if not sep or not a.strip().isdigit() or not b.strip().isdigit() or int(b) <= int(a):
        raise ValueError(f"--seeds takes A:B with integers 0 <= A < B (seeds A..B-1), got {text!r}")
    return list(range(int(a), int(b)))


def run_sweep(seeds: list[int], root: Path, preset: str, values: dict[str, Any], ray: str | None,
              progress: bool) -> dict[str, Any]:
    """Every seed's run into root/seed-N (on Ray at address `ray` when given), then the summary;
    returns what rfppo-train prints."""
    import sys

    make_config(preset, **{**values, "seed": seeds[0]})  # bad settings fail here, once
    if ray is not None:
        from rfppo import distributed

        joined = distributed.connect(ray)
        print(f"rfppo-train: {len(seeds)} seeds on {joined}", file=sys.stderr)
        try:
            runs, info = distributed.train_seeds(train_one_seed, seeds, root, preset, values, progress=progress)
        finally:
            distributed.shutdown()
    else:
        runs = [train_one_seed(s, root / f"seed-{s}", preset, values) for s in seeds]
        info = {"retried_runs": 0}
    summary = seeds_summary(runs, root)
    final = {k: {"mean": v["mean"][-1], "std": v["std"][-1]} for k, v in summary["curves"].items() if v["mean"]}
    return {"out": str(root), "seeds": seeds, **info, "final_validation": final}


def _validation_rows(progress: Path) -> list[dict[str, float]]:
    rows = []
    with open(progress, encoding="utf-8") as fh:
        for line in fh:
            row = json.loads(line)
            if "eval/return_mean" in row:
                rows.append(row)
    return rows


def seeds_summary(runs: list[dict[str, Any]], out_root: str | os.PathLike) -> dict[str, Any]:
    """The seeds' validation curves side by side: per validation step (the steps every run
    reached), mean, std, min and max of each eval/ metric over the seeds; written as
    seeds_summary.json and the figure seeds_validation.png in out_root."""
    root = Path(out_root)
    curves = {r["seed"]: _validation_rows(Path(r["out_dir"]) / "progress.jsonl") for r in runs}
    by_step = {seed: {row["global_step"]: row for row in c} for seed, c in curves.items()}
    steps = sorted(set.intersection(*[set(rows) for rows in by_step.values()])) if by_step else []
    keys = sorted({k for c in curves.values() for row in c for k in row if k.startswith("eval/")})
    table: dict[str, dict[str, list[float]]] = {k: {"mean": [], "std": [], "min": [], "max": []} for k in keys}
    for step in steps:
        for k in keys:
            v = np.array([rows[step][k] for rows in by_step.values() if k in rows[step]], dtype=np.float64)
            for stat, fn in (("mean", np.mean), ("std", np.std), ("min", np.min), ("max", np.max)):
                table[k][stat].append(float(fn(v)) if v.size else float("nan"))
    final = {k: {str(seed): (c[-1][k] if c and k in c[-1] else None) for seed, c in curves.items()} for k in keys}
    summary = {"seeds": [r["seed"] for r in runs], "runs": runs, "steps": steps, "curves": table, "final": final}
    root.mkdir(parents=True, exist_ok=True)
    tmp = root / "seeds_summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, root / "seeds_summary.json")
    plot_seeds(root / "seeds_validation.png", curves, steps, table)
    return summary


def plot_seeds(path: Path, curves: dict[int, list[dict]], steps: list[int], table: dict[str, dict]) -> None:
    """Success rate and return (or the first eval/ metric) against steps: each seed, their mean and +- std."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = [k for k in ("eval/success_rate", "eval/return_mean") if k in table] or sorted(table)[:1]
    fig, axes = plt.subplots(1, max(len(shown), 1), figsize=(5.5 * max(len(shown), 1), 3.8), squeeze=False)
    for ax, k in zip(axes[0], shown):
        for seed, c in curves.items():
            ax.plot([row["global_step"] for row in c if k in row], [row[k] for row in c if k in row],
                    lw=0.8, alpha=0.5, label=f"seed {seed}")
        mean, std = np.array(table[k]["mean"]), np.array(table[k]["std"])
        ax.plot(steps, mean, color="black", lw=2, label="mean")
        ax.fill_between(steps, mean - std, mean + std, color="black", alpha=0.15, label="± std")
        ax.set_xlabel("environment steps")
        ax.set_title(k)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
