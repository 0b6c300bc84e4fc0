"""The tracker's coasting through dropouts (docs/model.md 5.3): a scenario setting kept in its
file, an env setting a policy file carries into its flights; off, the paper's perception."""
from __future__ import annotations

import numpy as np
import pytest

import rfppo
from rfppo import _core


def test_the_setting_round_trips_through_the_scenario_file_and_bad_values_are_refused():
    s = rfppo.Scenario.generate(900_100, aircraft="medium-transport").with_settings(track_coast_steps=3)
    back = rfppo.Scenario.from_json(s.to_json())
    assert back.native.track_coast_steps == 3
    assert rfppo.Scenario.from_json(rfppo.Scenario.paper(1).to_json()).native.track_coast_steps == 0
    for bad in (-1, 101, 2.5, "3", True):
        with pytest.raises(ValueError, match="track_coast_steps"):
            rfppo.Scenario.from_dict({**s.to_dict(), "track_coast_steps": bad})
    with pytest.raises(ValueError, match=r"track_coast_steps' must lie in \[0, 100\], got -1"):
        s.with_settings(track_coast_steps=-1)  # refused as given, not wrapped round in an unsigned field
    with pytest.raises(ValueError, match="track_coast_steps"):
        _core.NativeEnvConfig(rfppo.EnvConfig(track_coast_steps=500).to_native())


def test_the_shipped_c130_class_file_coasts_its_tracks_in_every_flight(tmp_path):
    """Its env settings carry the coasting into a scenario without it: the same flight as the
    same weights without it on a scenario that asks for it, and not the flight without any."""
    from rfppo import policy_file
    from rfppo.policy import shipped_policy_path

    shipped = shipped_policy_path("medium-transport")
    assert _core.PolicyFile.load(str(shipped)).env_config["track_coast_steps"] == 3
    assert _core.PolicyFile.load(str(shipped_policy_path("paper"))).env_config["track_coast_steps"] == 0
    without = policy_file.with_env_settings(shipped, tmp_path / "without.policy.safetensors", track_coast_steps=0)
    s = rfppo.Scenario.generate(900_103, aircraft="medium-transport")
    flown = rfppo.simulate(s, rfppo.PolicyController.load(shipped, aircraft="medium-transport"))
    asked = rfppo.simulate(s.with_settings(track_coast_steps=3), rfppo.PolicyController.load(without, aircraft="medium-transport"))
    plain = rfppo.simulate(s, rfppo.PolicyController.load(without, aircraft="medium-transport"))
    assert np.array_equal(flown.positions, asked.positions)
    assert not np.array_equal(flown.positions, plain.positions)  # a dropout near a site: the track kept
