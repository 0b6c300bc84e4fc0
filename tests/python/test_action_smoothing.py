"""The action low-pass (EnvConfig action_smoothing, docs/model.md 6.9) as a policy flies it: the
policy file's env config carries it, and PolicyController flies it as the env trained it."""
import json
import os

import numpy as np
import pytest
from safetensors import safe_open
from safetensors.numpy import save_file

import rfppo

SHIPPED = os.path.join(os.path.dirname(rfppo.__file__), "data", "policy.safetensors")


def _with_env_settings(path, **settings):
    """A copy of the shipped paper policy whose env config has `settings`."""
    f = safe_open(SHIPPED, "np")
    meta = f.metadata()
    policy = json.loads(meta["policy"])
    policy["env_config"].update(settings)
    meta["policy"] = json.dumps(policy)
    save_file({k: f.get_tensor(k) for k in f.keys()}, str(path), metadata=meta)
    return path


def _unmapped(actions, env_config):
    """The flown field actions back in [-1, 1]^4 (the action map's inverse)."""
    c = rfppo.EnvConfig.from_kwargs(**env_config)
    a = np.asarray(actions, dtype=np.float64)
    return np.column_stack([np.log(a[:, 0] / c.action_beta) / c.action_beta_log_span,
                            np.log(a[:, 1] / c.action_rho) / c.action_rho_log_span,
                            np.log(a[:, 2] / c.action_sigma) / c.action_sigma_log_span,
                            (a[:, 3] - c.action_theta) / c.action_theta_span])


@pytest.mark.parametrize("kappa", [0.05, 0.3])
def test_a_smoothed_policy_moves_its_action_at_most_its_share_of_the_range_per_step(tmp_path, pyrenees, kappa):
    controller = rfppo.PolicyController.load(_with_env_settings(tmp_path / "p.policy.safetensors",
                                                                action_smoothing=kappa), safety_filter=False)
    flight = rfppo.simulate(rfppo.Scenario.paper(11, pyrenees), controller, max_steps=300, safety_filter=False)
    a = _unmapped(flight.actions, controller.policy.env_config)
    steps = np.abs(np.diff(a, axis=0))
    assert len(steps) > 100
    # each step moves kappa of the way to a clipped proposal: at most kappa x 2 (the range)
    assert steps.max() <= 2.0 * kappa + 1e-5
    # and it does move: the policy's proposals are not constant
    assert steps.max() > 0.1 * kappa


def test_the_unsmoothed_policy_jumps_further_than_a_smoothed_one(tmp_path, pyrenees):
    scenario = rfppo.Scenario.paper(11, pyrenees)
    plain = rfppo.PolicyController.load(SHIPPED, safety_filter=False)
    a = _unmapped(rfppo.simulate(scenario, plain, max_steps=300, safety_filter=False).actions, plain.policy.env_config)
    assert np.abs(np.diff(a, axis=0)).max() > 2.0 * 0.05 + 1e-3  # so the bound above is not vacuous


@pytest.mark.parametrize("bad", [0.0, -0.5, 1.5, float("nan")])
def test_a_smoothing_outside_its_range_is_refused_by_name(pyrenees, bad):
    from rfppo.envs import TFTAEnv

    with pytest.raises(ValueError, match="'action_smoothing' must lie in"):
        TFTAEnv(pyrenees, action_smoothing=bad)


def test_the_c130_recipe_flies_the_low_pass_and_the_edge_guard_and_the_paper_recipe_does_not():
    from rfppo import _core, train

    for preset, smoothing, guard in (("terrain-following-medium-transport", 0.12, 1), ("terrain-following", 1.0, 0),
                                     ("terrain-following-large-transport", 1.0, 0)):
        env = rfppo.EnvConfig.from_kwargs(**train.make_config(preset).env_config)
        _core.NativeEnvConfig(env.to_native())  # every setting known and in its range
        assert (env.action_smoothing, env.safety_map_edge_guard) == (smoothing, guard), preset
    # the shipped C-130 policy flies what its recipe says
    shipped = rfppo.PolicyController.load(aircraft="medium-transport")
    assert shipped.policy.env_config["action_smoothing"] == 0.12
    assert shipped.safety_filter["map_edge_guard"] == 1


def test_the_shipped_747_policy_flies_its_field_and_action_map_centred_on_ifds():
    """The 747 class's file (data/README.md): the low-pass, the map-edge guard, an action map centred on IFDS's
    parameters with a narrow beta, and a look-ahead floor at 0.9 of the climb limit — all from its env config, and
    that field is the one it flies."""
    shipped = rfppo.PolicyController.load(aircraft="large-transport")
    env = shipped.policy.env_config
    assert (env["action_smoothing"], shipped.safety_filter["map_edge_guard"]) == (0.2, 1)
    assert (env["action_beta"], env["action_rho"], env["action_sigma"], env["action_theta"]) == tuple(rfppo.flight.PAPER_IFDS)
    assert env["action_beta_log_span"] == pytest.approx(np.log(1.1))
    assert shipped.trained_field(rfppo.FieldConfig()).lookahead_climb_share == 0.9
