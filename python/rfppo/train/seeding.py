"""One seed for a run: Python's, numpy's and torch's generators (the C++ envs take seed + index
from the trainer's reset, OMPL's from the planner settings), and their states for checkpoints."""

from __future__ import annotations

import random
from typing import Any

import numpy as np


def seed_everything(seed: int) -> None:
    import torch

    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def rng_state() -> dict[str, Any]:
    import torch

    return {"python": random.getstate(), "numpy": np.random.get_state(), "torch": torch.get_rng_state()}


def restore_rng_state(state: dict[str, Any]) -> None:
    """Inverse of rng_state (after a checkpoint round trip: tuples come back as lists)."""
    import torch

    try:
        version, internal, gauss = state["python"]
        random.setstate((int(version), tuple(int(x) for x in internal), gauss))
        name, key, pos, has_gauss, cached = state["numpy"]
        np.random.set_state((str(name), np.asarray(key, np.uint32), int(pos), int(has_gauss), float(cached)))
        torch.set_rng_state(torch.from_numpy(np.asarray(state["torch"], np.uint8).copy()))
    except (KeyError, ValueError, TypeError, RuntimeError) as err:
        raise ValueError(f"checkpoint random generator states are unreadable: {err}") from None
