"""What a report records of where it came from: the versions of rfppo and its libraries, the
machine, and the policy file's hash."""

from __future__ import annotations

import hashlib
import os
import platform
from typing import Any

import numpy as np


def versions() -> dict[str, str]:
    import rfppo
    from rfppo import _core

    out = {"rfppo": rfppo.__version__, "python": platform.python_version(), "numpy": np.__version__}
    for mod in ("torch", "gymnasium", "matplotlib", "plotly"):
        try:
            out[mod] = __import__(mod).__version__
        except ImportError:
            out[mod] = "not installed"
    out.update({k: str(v) for k, v in _core.library_versions().items()})
    return out


def machine() -> dict[str, Any]:
    mem = None
    try:
        mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    except (ValueError, OSError, AttributeError):
        pass
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"system": platform.system(), "release": platform.release(), "cpu": cpu, "cpu_count": os.cpu_count(),
            "memory_gib": None if mem is None else round(mem, 1)}


def policy_sha256(policy: str | os.PathLike | None) -> str | None:
    """The SHA-256 of the policy file a checkpoint, run folder or policy file resolves to (None: no policy)."""
    if policy is None:
        return None
    from rfppo.policy_file import resolve_policy_file

    return hashlib.sha256(resolve_policy_file(policy).read_bytes()).hexdigest()
