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


_TENSORBOARD_WRITER = """
import json, signal, sys, time
signal.signal(signal.SIGINT, signal.SIG_IGN)  # the trainer decides when to stop; EOF on stdin ends this
signal.signal(signal.SIGTERM, signal.SIG_IGN)
from tensorboard.compat.proto.event_pb2 import Event, SessionLog
from tensorboard.compat.proto.summary_pb2 import Summary
from tensorboard.summary.writer.event_file_writer import EventFileWriter
folder, purge = sys.argv[1], int(sys.argv[2])
writer = EventFileWriter(folder)
if purge:  # a resumed run: TensorBoard drops the events a killed run wrote after this step
    writer.add_event(Event(wall_time=time.time(), step=purge, session_log=SessionLog(status=SessionLog.START)))
for line in sys.stdin:
    for tag, value, step in json.loads(line):
        writer.add_event(Event(wall_time=time.time(), step=step,
                               summary=Summary(value=[Summary.Value(tag=tag, simple_value=float(value))])))
writer.close()
"""


class TensorBoardProcess:
    """TensorBoard's event writer in a child process, fed one JSON line per update through a
    pipe. In the training process itself, the writer's background thread halved the compiled
    update's steady-state throughput on the 2-core VM (41 k against 81 k steps/s; any Python
    thread that wakes once per update does this), so no thread runs beside the loop."""

    def __init__(self, folder: Path, global_step: int):
        import subprocess

        self.process = subprocess.Popen([sys.executable, "-c", _TENSORBOARD_WRITER, str(folder), str(global_step)],
                                        stdin=subprocess.PIPE, text=True)

    def write(self, scalars: list[tuple[str, float, int]]) -> None:
        if self.process is None or not scalars:
            return
        try:
            self.process.stdin.write(json.dumps(scalars) + "\n")
            self.process.stdin.flush()
        except (BrokenPipeError, OSError):  # the writer died: training goes on, progress.jsonl has every row
            print("rfppo-train: the TensorBoard writer stopped; progress.jsonl keeps the curve", file=sys.stderr)
            self.process = None

    def close(self) -> None:
        if self.process is None:
            return
        try:
            self.process.stdin.close()
            self.process.wait(timeout=60)
        except (OSError, Exception):  # noqa: BLE001 - closing a log must not fail a run
            self.process.kill()
        self.process = None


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
            import tensorboard  # noqa: F401  (a dependency; stay usable without it)
        except ImportError:
            return None
        return TensorBoardProcess(folder, global_step)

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
            scalars = [(f"charts/{k}", row[k], step) for k in ("episodic_return", "episodic_length", "success_rate",
                                                              "collision_rate") if k in row]
            scalars += [("charts/SPS", row["sps"], step), ("charts/learning_rate", learning_rate, step)]
            scalars += [(f"losses/{k[5:]}", v, step) for k, v in row.items() if k.startswith("loss_")]
            self.writer.write(scalars)
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(ret=f"{row.get('episodic_return', float('nan')):.1f}", sps=f"{row['sps']:.0f}")

    def validation_row(self, counters: dict[str, int], result: dict[str, float]) -> None:
        self._append({**counters, **result})
        if self.writer is not None:
            self.writer.write([(k, v, counters["global_step"]) for k, v in result.items()])

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        if self.writer is not None:
            self.writer.close()
