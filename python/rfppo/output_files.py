"""Output files written atomically: into a temporary file beside the target (same suffix, so
that writers choosing the format by extension still work), synced, then renamed over it. A
failure or an interruption leaves the previous file as it was and no partial one."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Iterator


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yields a temporary path beside `path`; on leaving without an error it replaces `path`."""
    target = Path(path)
    if target.is_dir():
        raise ValueError(f"cannot write '{target}': it is a directory")
    tmp = target.with_name(f".{target.stem}.{os.getpid()}.tmp{target.suffix}")
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


def write_text_atomically(path: str | os.PathLike, text: str) -> None:
    """A text file written as checkpoints are (checkpoint.atomic_write_bytes)."""
    from rfppo.checkpoint import atomic_write_bytes

    if Path(path).is_dir():
        raise ValueError(f"cannot write '{path}': it is a directory")
    atomic_write_bytes(path, text.encode("utf-8"))
