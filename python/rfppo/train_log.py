"""A training run's record: progress.jsonl (one row per update, one per validation), TensorBoard
scalars and the progress bar. A resumed run first drops the rows a killed run wrote after its
last checkpoint, so the curve goes on without duplicates."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np


def episode_summary(recent: list[dict[str, Any]]) -> dict[str, float]:
    """Mean return and length of the episodes that ended in an update, and (rfppo env) the
    fractions that reached the goal and that collided."""
    out: dict[str, float] = {}
    returns = [e["r"] for e in recent if "r" in e]
    if returns:
        out["episodic_return"] = float(np.mean(returns))
        out["episodic_length"] = float(np.mean([e["l"] for e in recent if "l" in e]))
    statuses = np.asarray([e["status"] for e in recent if "status" in e])
    if len(statuses):
        from rfppo.envs import COLLISIONS, EpisodeStatus

        out["success_rate"] = float(np.mean(statuses == EpisodeStatus.REACHED_GOAL))
        out["collision_rate"] = float(np.mean(np.isin(statuses, COLLISIONS)))
    return out


class TrainingLog:
    def __init__(self, out: Path, update: int, global_step: int, total_updates: int, progress: bool):
        self.path = Path(out) / "progress.jsonl"
        self._truncate(update)
        self.writer = self._tensorboard(Path(out) / "tensorboard", global_step)
        self.bar = None
        if progress:
            from tqdm import tqdm

            self.bar = tqdm(total=total_updates, initial=0, unit="update", dynamic_ncols=True, file=sys.stderr)

    @staticmethod
    def _tensorboard(folder: Path, global_step: int):
        try:
            from torch.utils.tensorboard import SummaryWriter
        except ImportError:  # tensorboard is a dependency; stay usable without it
            return None
        return SummaryWriter(str(folder), purge_step=global_step or None)

    def _truncate(self, update: int) -> None:
        """Drops the rows after `update` (atomically): those of a killed run's lost updates."""
        if not self.path.exists():
            return
        keep = []
        with open(self.path, encoding="utf-8") as fh:
            for line in fh:
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:
                    continue  # a line cut by the kill
                if int(row.get("update", 0)) <= update:
                    keep.append(json.dumps(row))
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text("".join(k + "\n" for k in keep), encoding="utf-8")
        os.replace(tmp, self.path)

    def _append(self, row: dict[str, Any]) -> None:
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(row) + "\n")

    def update_row(self, row: dict[str, Any], learning_rate: float) -> None:
        """One update's row (losses prefixed loss_, episode summary, sps, time_s)."""
        self._append(row)
        step = row["global_step"]
        if self.writer is not None:
            for k in ("episodic_return", "episodic_length", "success_rate", "collision_rate"):
                if k in row:
                    self.writer.add_scalar(f"charts/{k}", row[k], step)
            self.writer.add_scalar("charts/SPS", row["sps"], step)
            self.writer.add_scalar("charts/learning_rate", learning_rate, step)
            for k, v in row.items():
                if k.startswith("loss_"):
                    self.writer.add_scalar(f"losses/{k[5:]}", v, step)
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(ret=f"{row.get('episodic_return', float('nan')):.1f}", sps=f"{row['sps']:.0f}")

    def validation_row(self, counters: dict[str, int], result: dict[str, float]) -> None:
        self._append({**counters, **result})
        if self.writer is not None:
            for k, v in result.items():
                self.writer.add_scalar(k, v, counters["global_step"])

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        if self.writer is not None:
            self.writer.close()
