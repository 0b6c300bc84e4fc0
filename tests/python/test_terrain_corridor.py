"""The valley corridor (docs/model.md 2.5): planned at take-off, kept in the scenario file, turned
on by a policy file's env settings, exclusive with the site corridor."""
from __future__ import annotations

import numpy as np
import pytest

import rfppo
from rfppo import _core


def _mean_lowest_profile_height(scenario: rfppo.Scenario, xy: np.ndarray) -> float:
    """Mean height above the ground of the lowest profile keeping the band's floor along a polyline."""
    d = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    s = np.arange(0.0, d[-1], 200.0)
    x, y = np.interp(s, d, xy[:, 0]), np.interp(s, d, xy[:, 1])
    ground = np.asarray(scenario.terrain.height(x, y), dtype=np.float64)
    z = np.asarray(_core.lowest_profile(ground, s, scenario.band_m[0], scenario.aircraft))
    return float(np.mean(z - ground))


@pytest.fixture(scope="module")
def transport_routes():
    return [rfppo.Scenario.generate(seed, aircraft="large-transport") for seed in range(900_100, 900_106)]


def test_the_corridor_keeps_lower_than_the_straight_line_within_its_budget(transport_routes):
    planned = 0
    for s in transport_routes:
        c = s.lowest_terrain_corridor()
        if c.shape[0] == 0:  # it buys no height here: the flight aims at the goal
            continue
        planned += 1
        line = np.array([s.start[:2], s.goal[:2]])
        assert np.allclose(c[0, :2], s.start[:2]) and np.allclose(c[-1, :2], s.goal[:2])
        length = np.sum(np.linalg.norm(np.diff(c[:, :2], axis=0), axis=1))
        assert length <= s.native.corridor_length_factor * np.linalg.norm(line[1] - line[0]) + 1.0
        assert bool(np.all(s.terrain.contains(c[:, 0], c[:, 1])))
        corridor, straight = _mean_lowest_profile_height(s, c[:, :2]), _mean_lowest_profile_height(s, line)
        assert corridor < straight - 20.0, (s.seed, corridor, straight)  # min_gain_m 25 on its own stations
    assert planned >= 4  # the Pyrenees: a valley pays on most routes


def test_the_setting_round_trips_and_is_refused_beside_the_site_corridor(transport_routes):
    s = transport_routes[0]
    flown = s.with_terrain_corridor()
    assert flown.terrain_corridor and not s.terrain_corridor
    assert rfppo.Scenario.from_json(flown.to_json()).terrain_corridor
    assert s.with_settings(terrain_corridor=True).terrain_corridor
    with pytest.raises(ValueError, match="exclusive"):
        flown.with_site_corridor()
    with pytest.raises(ValueError, match="terrain_corridor must be true or false"):
        rfppo.Scenario.from_dict({**flown.to_dict(), "terrain_corridor": "yes"})


def test_flights_with_the_corridor_fly_tracks_that_allow_a_lower_profile(transport_routes):
    """IFDS flown with and without it: along the flown tracks, the lowest profile keeping the band's
    floor lies lower on average (single routes vary: IFDS leaves the track round the threats)."""
    ifds = rfppo.IFDSController()
    plain, guided = [], []
    for s in transport_routes:
        a, b = rfppo.simulate(s, ifds), rfppo.simulate(s.with_terrain_corridor(), ifds)
        assert a.metrics()["reached_goal"] and b.metrics()["reached_goal"]
        plain.append(_mean_lowest_profile_height(s, a.positions[:, :2]))
        guided.append(_mean_lowest_profile_height(s, b.positions[:, :2]))
    assert np.mean(guided) < np.mean(plain) - 20.0, (plain, guided)  # measured 626 against 661 m


def test_the_shipped_747_class_file_flies_the_corridor_and_a_copy_can_turn_it_off(tmp_path, transport_routes):
    from rfppo import policy_file
    from rfppo.policy import shipped_policy_path

    shipped = shipped_policy_path("large-transport")
    assert _core.PolicyFile.load(str(shipped)).env_config["terrain_corridor"]
    assert not _core.PolicyFile.load(str(shipped_policy_path("medium-transport"))).env_config["terrain_corridor"]
    off = policy_file.with_env_settings(shipped, tmp_path / "off.policy.safetensors", terrain_corridor=False)
    assert not _core.PolicyFile.load(str(off)).env_config["terrain_corridor"]
    s = next(x for x in transport_routes if x.lowest_terrain_corridor().shape[0])
    flown = [rfppo.simulate(s, rfppo.PolicyController.load(p, aircraft="large-transport")) for p in (shipped, off)]
    assert not np.allclose(flown[0].positions[:300], flown[1].positions[:300])  # the field aims along it
    for bad, match in (({"no_such_setting": 1}, "no_such_setting"), ({"track_coast_steps": 500}, "track_coast_steps"),
                       ({"terrain_corridor": "yes"}, "terrain_corridor")):
        with pytest.raises(ValueError, match=match):
            policy_file.with_env_settings(shipped, tmp_path / "bad.policy.safetensors", **bad)
        assert not (tmp_path / "bad.policy.safetensors").exists()  # refused before anything is written
