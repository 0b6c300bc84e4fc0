"""The aircraft classes' scenarios (issue 30): Scenario.generate, and the env drawing them."""

import numpy as np
import pytest

import rfppo
from rfppo.envs import TFTAEnv


def test_generate_is_the_paper_scenario_for_the_paper_preset(pyrenees):
    for seed in (3, 1_000_000):
        assert rfppo.Scenario.generate(seed, pyrenees).to_json() == rfppo.Scenario.paper(seed, pyrenees).to_json()


@pytest.mark.parametrize("preset", ["large-transport", "medium-transport"])
def test_a_transport_scenario_is_reproducible_and_round_trips(pyrenees, preset):
    a, b = rfppo.Scenario.generate(7, pyrenees, preset), rfppo.Scenario.generate(7, pyrenees, preset)
    assert a.to_json() == b.to_json() and a.aircraft.name == preset and a.sensor_range_m == 25000.0
    assert rfppo.Scenario.from_json(a.to_json(), pyrenees).to_json() == a.to_json()
    kinds = {t.motion.kind for s in range(20) for t in rfppo.Scenario.generate(s, pyrenees, preset).threats}
    assert kinds == {"static", "circular"}
    settings = rfppo.Scenario.class_settings(preset)
    assert settings["threat_set"] == "air-defence"
    assert settings["site_turn_radius_m"] == pytest.approx(rfppo.Aircraft.preset(preset).min_turn_radius)


@pytest.mark.parametrize("preset", ["medium-transport"])
def test_the_env_draws_the_class_scenario_of_its_seed(pyrenees, preset):
    settings = rfppo.Scenario.class_settings(preset)
    generator = {k: settings[k] for k in ("threat_set", "site_turn_radius_m")}
    env = TFTAEnv(pyrenees, aircraft=preset, sensor_range_m=25000.0, scenario_seed_low=41, scenario_seed_high=42,
                  **generator)
    _, info = env.reset(seed=0)
    expected = rfppo.Scenario.generate(41, pyrenees, preset)
    flown = info["scenario"]
    np.testing.assert_array_equal(flown.start, expected.start)
    assert [t.center.tolist() for t in flown.threats] == [t.center.tolist() for t in expected.threats]
    assert flown.sensor_range_m == expected.sensor_range_m and flown.aircraft.name == preset


@pytest.mark.parametrize("preset", ["large-transport", "medium-transport"])
def test_the_transport_training_presets_train_on_the_class_scenarios(preset):
    from rfppo import train

    cfg = train.make_config(f"terrain-following-{preset}")
    settings = rfppo.Scenario.class_settings(preset)
    assert cfg.env_config["aircraft"] == preset and cfg.env_config["threat_set"] == "air-defence"
    assert cfg.env_config["site_turn_radius_m"] == settings["site_turn_radius_m"]
    assert cfg.env_config["sensor_range_m"] == settings["site_sensor_range_m"]
    assert cfg.init_from.endswith("policy.safetensors")  # fine-tuned from the paper preset's policy


def test_bad_input_to_the_class_generator_and_the_bound_is_refused_by_name(pyrenees):
    with pytest.raises(ValueError, match="seed must be >= 0"):
        rfppo.Scenario.generate(-1, pyrenees, "medium-transport")
    with pytest.raises(ValueError, match="b52"):
        rfppo.Scenario.generate(1, pyrenees, "b52")
    with pytest.raises(ValueError, match="site_engagement_max_m"):
        rfppo.Scenario.paper(1, pyrenees, threat_set="air-defence", site_engagement_min_m=3000.0,
                             site_engagement_max_m=2000.0)
    with pytest.raises(ValueError, match="threat_set"):
        rfppo.Scenario.paper(1, pyrenees, threat_set="sam")
    with pytest.raises(ValueError, match="distances must not decrease"):
        rfppo._core.lowest_profile([0.0, 0.0], [10.0, 0.0], 500.0, rfppo.Aircraft())
