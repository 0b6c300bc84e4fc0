"""Fig 8: convergence with and without Alg 2's key points, from two training logs of the same
recipe and seed (``rfppo-train --preset default`` with and without ``--no-key-points``). Prints
JSON: per run, the validation success (128 deterministic episodes, seeds 900000+) against training
episodes and steps, the first episode count at which it reaches each threshold, and the best;
writes the figure.

    python tools/bench/key_points_convergence.py --with runs/p1_kp --without runs/p0_nokp \
        [--png docs/images/fig8_key_points.png]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from rfppo import paper_figures


def summary(path: Path, thresholds=(0.93, 0.95)) -> dict:
    c = paper_figures.read_training_log(path)
    out = {"log": str(path), "evaluations": int(len(c["success"])),
           "best_success": float(np.nanmax(c["success"])),
           "best_at_episodes": int(c["episodes"][int(np.nanargmax(c["success"]))]),
           "final_success": float(c["success"][-1]), "steps": int(c["steps"][-1]),
           "episodes": int(c["episodes"][-1]),
           "mean_success_last_10_evals": float(np.mean(c["success"][-10:]))}
    # thresholds on the mean of 5 consecutive evaluations (one evaluation is noisy: 128 episodes)
    smooth = np.convolve(c["success"], np.ones(5) / 5, mode="valid")
    out["best_success_mean_of_5"] = float(smooth.max()) if smooth.size else None
    for th in thresholds:
        hit = np.flatnonzero(smooth >= th) + 4
        out[f"first_episodes_mean5_success_ge_{th}"] = int(c["episodes"][hit[0]]) if hit.size else None
        out[f"first_steps_mean5_success_ge_{th}"] = int(c["steps"][hit[0]]) if hit.size else None
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--with", dest="with_kp", required=True, help="run folder or progress.jsonl (key points)")
    parser.add_argument("--without", required=True, help="run folder or progress.jsonl (--no-key-points)")
    parser.add_argument("--png", default=None)
    args = parser.parse_args()
    logs = {}
    for label, p in (("with key points", args.with_kp), ("without key points", args.without)):
        p = Path(p)
        logs[label] = p / "progress.jsonl" if p.is_dir() else p
    result = {"benchmark": "key_points_convergence", "runs": {k: summary(v) for k, v in logs.items()}}
    if args.png:
        Path(args.png).parent.mkdir(parents=True, exist_ok=True)
        result["png"] = paper_figures.training_curve_png(args.png, logs)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
