"""Refactorings keep behaviour: the shipped policy (filtered and bare) and IFDS fly the 100 test
seeds exactly as tests/data/behaviour_baseline.json records them (tools/bench/behaviour_baseline.py
wrote it and compares). Its notes say when it was written: IFDS's flights are those of main before
the one-source-of-truth clean-up; the policy's were rewritten once, after the deliberate switch to
the float32 C++ policy (the numbers before are in git, commit ba3e0c1)."""

import importlib.util
from pathlib import Path

TOOL = Path(__file__).resolve().parents[2] / "tools" / "bench" / "behaviour_baseline.py"


def test_the_shipped_policy_and_ifds_fly_the_test_seeds_as_before():
    spec = importlib.util.spec_from_file_location("behaviour_baseline", TOOL)
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    import json

    stored = json.loads(tool.BASELINE.read_text())["planners"]
    now = tool.behaviour(tool.SEEDS)
    assert {k: len(v) for k, v in now.items()} == {k: tool.SEEDS for k in tool.PLANNERS}
    assert tool.differences(now, stored) == []
