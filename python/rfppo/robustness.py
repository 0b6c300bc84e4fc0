"""The real world's errors applied to scenarios (``rfppo-eval --perturb``, tools/bench/bench_robustness.py):
wind and gusts, a planning DEM that is not the ground, navigation error (docs/model.md 1.4, 4.4, 5.2).

A perturbation is ``name=value`` items, comma-separated::

    wind=15            a steady 15 m/s wind from a direction drawn per scenario (its seed)
    wind=15:270        ... from 270 deg (clockwise from north)
    gusts=moderate     gusts on it (none, light, moderate, severe)
    dem=coarse:3       plan on the DEM 3 x coarser than the ground it flies over
    dem=noise:16:2000  plan on the ground plus a correlated error of RMS 16 m, correlation 2 km
    nav=gnss           navigation error: GNSS 5 m per horizontal axis, baro 15 m (or nav=H:V in metres)
    margin=40          the clearance margin kept for the DEM's error (default: from the error's size)
"""

from __future__ import annotations

from typing import Any

NAV_PRESETS = {"gnss": (5.0, 15.0)}  # GNSS horizontal RMS per axis, barometric altitude RMS (m)
KEYS = ("wind", "gusts", "dem", "nav", "margin")


def parse_perturbation(text: str) -> dict[str, Any]:
    """``text`` as {wind: (speed, from or None), gusts, dem, nav: (h, v), margin}; ValueError naming a bad item."""
    out: dict[str, Any] = {}
    for item in (p.strip() for p in str(text).split(",")):
        if not item:
            continue
        key, sep, value = item.partition("=")
        if not sep or key not in KEYS:
            raise ValueError(f"perturbation item {item!r}: expected one of {', '.join(k + '=...' for k in KEYS)}")
        if key in out:
            raise ValueError(f"perturbation {key!r} given twice")
        try:
            if key == "wind":
                parts = [float(v) for v in value.split(":")]
                if len(parts) not in (1, 2):
                    raise ValueError
                out[key] = (parts[0], parts[1] if len(parts) == 2 else None)
            elif key == "gusts":
                if value not in ("none", "light", "moderate", "severe"):
                    raise ValueError
                out[key] = value
            elif key == "dem":
                kind, _, rest = value.partition(":")
                numbers = [float(v) for v in rest.split(":")] if rest else []
                if not ((kind == "coarse" and len(numbers) == 1) or (kind == "noise" and len(numbers) == 2)):
                    raise ValueError
                out[key] = f"{kind}:" + ",".join(f"{v:g}" for v in numbers)
            elif key == "nav":
                if value in NAV_PRESETS:
                    out[key] = NAV_PRESETS[value]
                else:
                    h, v = (float(x) for x in value.split(":"))
                    out[key] = (h, v)
            else:
                out[key] = float(value)
        except ValueError:
            raise ValueError(f"perturbation item {item!r} is not valid (see rfppo.robustness)") from None
    return out


def perturbed(scenario, spec: dict[str, Any]):
    """``scenario`` with the perturbation ``spec`` (parse_perturbation) applied. The clearance
    margin: ``margin`` when given, else the DEM error's default (Scenario.with_dem_error) plus
    3 x the navigation error's vertical RMS (an altimeter that reads high by 3 sigma)."""
    if "wind" in spec or "gusts" in spec:
        speed, from_deg = spec.get("wind", (0.0, 0.0))
        scenario = scenario.with_wind_from(speed, from_deg, spec.get("gusts"))
    if "dem" in spec:
        scenario = scenario.with_dem_error(spec["dem"], spec.get("margin"))
    if "nav" in spec:
        scenario = scenario.with_nav_error(*spec["nav"])
        if "margin" not in spec:
            scenario = scenario.with_terrain_margin(scenario.native.terrain_margin_m + 3.0 * spec["nav"][1])
    if "margin" in spec:  # a margin given is the margin, whatever else is perturbed
        scenario = scenario.with_terrain_margin(spec["margin"])
    return scenario


def describe(spec: dict[str, Any]) -> str:
    """A short human label of a perturbation ("still air, true DEM, no navigation error" for none)."""
    parts = []
    if "wind" in spec:
        speed, from_deg = spec["wind"]
        parts.append(f"wind {speed:g} m/s " + ("from a direction per route" if from_deg is None else f"from {from_deg:g} deg"))
    if "gusts" in spec:
        parts.append(f"{spec['gusts']} gusts")
    if "dem" in spec:
        parts.append(f"planning DEM {spec['dem']}" + (f" (margin {spec['margin']:g} m)" if "margin" in spec else ""))
    if "nav" in spec:
        parts.append(f"navigation error {spec['nav'][0]:g} m / {spec['nav'][1]:g} m")
    return ", ".join(parts) if parts else "still air, true DEM, no navigation error"
