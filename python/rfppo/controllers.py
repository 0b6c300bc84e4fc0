"""The named planners of ``rfppo-eval`` as controllers for ``rfppo.simulate`` (one place for the
evaluation harness and the Ray engine's workers)."""

from __future__ import annotations

from typing import Any, Sequence

PLANNERS = ("rfppo", "rfppo-unfiltered", "ifds", "ifds-filtered", "ifds-lookahead", "rrt")


def make_controllers(planners: Sequence[str], policy: str | None = None, rrt_time_limit: float = 1.0,
                     aircraft: str | None = None) -> dict:
    import rfppo

    unknown = [p for p in planners if p not in PLANNERS]
    if unknown or not planners:
        raise ValueError(f"unknown planner(s) {', '.join(unknown) or '(none given)'}; choose from {', '.join(PLANNERS)}")
    out: dict[str, Any] = {}
    for name in planners:
        if name in ("rfppo", "rfppo-unfiltered"):
            out[name] = rfppo.PolicyController.load(policy, safety_filter=name == "rfppo", aircraft=aircraft)
        elif name in ("ifds", "ifds-filtered"):
            out[name] = rfppo.IFDSController(safety_filter=name == "ifds-filtered",
                                             ground_field="paper")  # the paper's parameters and Eq 3
        elif name == "ifds-lookahead":
            out[name] = rfppo.IFDSController(ground_field="look-ahead")
        else:
            out[name] = rfppo.GlobalRRTController(time_limit=rrt_time_limit)
    return out
