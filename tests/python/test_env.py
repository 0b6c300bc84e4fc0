"""The RL environment: gymnasium contract, determinism, autoreset, rewards, key points."""

import math
import re

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import rfppo
from rfppo.envs import ENV_ID, TFTAEnv, TFTAVectorEnv


@pytest.fixture(scope="module")
def flat():
    # 0 m everywhere, 200 km x 200 km at 500 m
    return rfppo.Terrain.from_array(np.zeros((401, 401)), resolution=500.0, origin=(-100e3, -100e3))


def short_scenario(terrain, distance=20_000.0, z=300.0, threats=(), **kw):
    return rfppo.Scenario(terrain, [0.0, 0.0, z], [distance, 0.0, 500.0], list(threats), **kw)


def test_check_env_passes(pyrenees):
    env = TFTAEnv(pyrenees)
    check_env(env, skip_render_check=True)


def test_make_and_make_vec(pyrenees):
    env = gym.make(ENV_ID, terrain=pyrenees, threat_slots=2)
    assert env.observation_space.shape == (13 + 5 + 2 * 8 + 4,)
    venv = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", terrain=pyrenees)
    assert isinstance(venv, gym.vector.VectorEnv) and isinstance(venv.unwrapped, TFTAVectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (3, 54) and obs.dtype == np.float32
    assert venv.observation_space.contains(obs)


def test_reset_with_a_seed_is_deterministic(pyrenees):
    def run(seed):
        env = TFTAEnv(pyrenees)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(0)
        out = [obs]
        rewards = []
        for _ in range(60):
            obs, r, term, trunc, _ = env.step(rng.uniform(-1, 1, 4))
            out.append(obs)
            rewards.append(r)
            if term or trunc:
                break
        return np.array(out), np.array(rewards)

    a, ra = run(11)
    b, rb = run(11)
    c, _ = run(12)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ra, rb)
    assert not np.array_equal(a[0], c[0])


def test_vector_env_seeds_env_i_with_seed_plus_i(pyrenees):
    v = TFTAVectorEnv(3, pyrenees)
    obs, _ = v.reset(seed=40)
    single = TFTAVectorEnv(1, pyrenees)
    for i in range(3):
        o, _ = single.reset(seed=40 + i)
        np.testing.assert_array_equal(o[0], obs[i])


def test_env_flies_the_same_physics_as_simulate(pyrenees):
    scenario = rfppo.Scenario.paper(3, pyrenees)
    flight = rfppo.simulate(scenario, rfppo.IFDSController())
    env = TFTAVectorEnv(1, pyrenees, scenarios=[scenario])
    env.reset(seed=0)
    for k in range(1, 200):
        env.step(np.zeros((1, 4)))  # a = 0 is the IFDS baseline
        position = np.asarray(env.native.state(0)[0])
        np.testing.assert_array_equal(position, flight.positions[k])


def test_same_step_autoreset_with_final_observation(flat):
    scenario = short_scenario(flat, max_steps=5)
    env = TFTAVectorEnv(2, flat, scenarios=[scenario], key_points=False)
    first, _ = env.reset(seed=0)
    for step in range(1, 6):
        obs, rew, term, trunc, info = env.step(np.zeros((2, 4)))
        if step < 5:
            assert not trunc.any() and not term.any() and "final_obs" not in info
    assert trunc.all() and not term.any()
    assert info["_final_obs"].all()
    assert info["episode"]["l"].tolist() == [5, 5]
    # The returned observation starts the next episode (same scenario: same as the first one);
    # the final observation is the end of the old one.
    np.testing.assert_allclose(obs, first)
    assert not np.allclose(info["final_obs"], first)
    # progress feature: distance to goal / initial distance, after 5 steps of 150 m toward it
    assert info["final_obs"][0, 6] == pytest.approx(1.0 - 5 * 150.0 / 20000.0, abs=0.01)


def test_terminated_and_truncated_are_kept_apart(flat):
    reach = short_scenario(flat, distance=3000.0, z=500.0)
    env = TFTAEnv(flat, scenarios=[reach], key_points=False)
    env.reset(seed=0)
    for _ in range(100):
        _, r, term, trunc, info = env.step(np.zeros(4))
        if term or trunc:
            break
    assert term and not trunc and info["status"] == "reached_goal"
    assert info["r_terminal"] == 100.0
    trunc_env = TFTAEnv(flat, scenarios=[short_scenario(flat, max_steps=3)], key_points=False)
    trunc_env.reset(seed=0)
    results = [trunc_env.step(np.zeros(4)) for _ in range(3)]
    assert results[-1][3] and not results[-1][2] and results[-1][4]["status"] == "step_limit"


def hand_reward_terms(env, cfg):
    """Eq 11-13 by hand from the state after the step."""
    position, track, climb, t, _ = env.native.state(0)
    scenario = env.native.scenario(0)
    goal, start = np.asarray(scenario.goal), np.asarray(scenario.start)
    h = position[2] - 0.0  # flat terrain at 0 m
    low, high = scenario.band_m
    hs = max(h, 1.0)
    r_h = -cfg.chi * max(0.0, (low - h) / hs) - cfg.delta * max(0.0, (h - high) / hs) \
        - cfg.progress_weight * np.linalg.norm(goal - position) / np.linalg.norm(goal - start)
    pen = 0.0
    for th in scenario.threats:
        d = np.linalg.norm(np.asarray(th.center_at(t)) - position)
        warn = th.r_obs + th.r_threat
        pen = max(pen, cfg.alpha * max(0.0, (th.r_obs - d) / th.r_obs) + cfg.beta_obs * max(0.0, (warn - d) / warn))
    gc, gt = math.radians(cfg.good_climb_deg), math.radians(cfg.good_track_deg)
    bearing = math.atan2(goal[1] - position[1], goal[0] - position[0])
    dev = abs(math.remainder(bearing - track, 2 * math.pi))
    r_p = -cfg.k * math.log1p(max(0.0, abs(climb) - gc) / gc) - cfg.phi * math.log1p(max(0.0, dev - gt) / gt)
    return r_h, -pen, r_p


def test_reward_terms_match_hand_computation(flat):
    # Start low (300 m, below the band), a threat whose warning zone the aircraft is in, and a
    # goal behind the aircraft's left so the track deviation exceeds phi_good.
    threat = rfppo.Threat([1500.0, 1500.0, 300.0], [4000.0] * 3, r_obs=1000.0, r_threat=3000.0)
    scenario = rfppo.Scenario(flat, [0.0, 0.0, 300.0], [-20000.0, 15000.0, 500.0], [threat])
    kwargs = dict(chi=2.0, delta=3.0, progress_weight=0.5, alpha=1.5, beta_obs=0.7, k=1.2, phi=0.8,
                  w_h=0.9, w_o=1.1, w_p=0.6, good_climb_deg=2.0, key_points=False)
    env = TFTAEnv(flat, scenarios=[scenario], **kwargs)
    cfg = rfppo.EnvConfig.from_kwargs(**kwargs)
    env.reset(seed=0)
    env.native.set_judge(None)
    for _ in range(8):
        _, reward, term, trunc, info = env.step(np.array([0.5, -0.3, 0.2, 0.1]))
        assert not (term or trunc)
        r_h, r_obs, r_p = hand_reward_terms(env, cfg)
        assert info["r_h"] == pytest.approx(r_h, rel=1e-5)
        assert info["r_obs"] == pytest.approx(r_obs, rel=1e-5)
        assert info["r_p"] == pytest.approx(r_p, rel=1e-5, abs=1e-7)
        assert info["r_rrt"] == 0.0 and info["r_terminal"] == 0.0
        assert reward == pytest.approx(cfg.w_h * r_h + cfg.w_o * r_obs + cfg.w_p * r_p, rel=1e-5)
    assert info["r_h"] < -0.5 and info["r_obs"] < 0 and info["r_p"] < 0  # every term was exercised


def test_a_hand_computed_reward_value(flat):
    # Level flight at 700 m over flat ground toward a goal straight ahead: only Eq 11 acts.
    scenario = rfppo.Scenario(flat, [0.0, 0.0, 700.0], [30000.0, 0.0, 700.0], band_m=(450.0, 550.0))
    env = TFTAEnv(flat, scenarios=[scenario], key_points=False, delta=2.0, progress_weight=1.0,
                  action_beta=1.4)  # beta = 1.4: ground equilibrium at 700 m, so it stays level
    env.reset(seed=0)
    _, reward, *_ , info = env.step(np.zeros(4))
    # After one step at 150 m/s: h = 700 m, d_now = 29850 m of d_all = 30000 m.
    expected = -2.0 * (700.0 - 550.0) / 700.0 - 29850.0 / 30000.0
    assert reward == pytest.approx(expected, abs=1e-4)
    assert info["r_obs"] == 0.0 and info["r_p"] == 0.0


def test_key_point_hook_ends_the_episode_with_minus_T(flat):
    calls = []

    def unreachable(position, track, climb, time, scenario):
        calls.append(np.linalg.norm(np.asarray(scenario.goal) - position))
        return False, 7.0

    scenario = short_scenario(flat, distance=20000.0, z=500.0)
    env = TFTAEnv(flat, scenarios=[scenario], key_distances_m=(19000.0, 10000.0), w_r=2.0)
    env.set_key_point_judge(unreachable)
    env.reset(seed=0)
    for step in range(1, 100):
        _, reward, term, trunc, info = env.step(np.zeros(4))
        if term or trunc:
            break
    assert term and not trunc and info["status"] == "unreachable"
    assert info["r_rrt"] == -7.0
    assert reward == pytest.approx(2.0 * -7.0 + info["r_h"], abs=1e-5)
    assert len(calls) == 1 and calls[0] <= 19000.0 and calls[0] > 18000.0
    assert env.native.key_point_checks == 1

    reachable = TFTAEnv(flat, scenarios=[scenario], key_distances_m=(19000.0, 10000.0))
    reachable.set_key_point_judge(lambda *args: (True, 0.0))
    reachable.reset(seed=0)
    for _ in range(300):
        *_, term, trunc, info = reachable.step(np.zeros(4))
        assert info["r_rrt"] == 0.0
        if term or trunc:
            break
    assert info["status"] == "reached_goal" and reachable.native.key_point_checks == 2

    off = TFTAEnv(flat, scenarios=[scenario], key_distances_m=(19000.0,), key_points=False)
    off.set_key_point_judge(unreachable)
    off.reset(seed=0)
    for _ in range(20):
        off.step(np.zeros(4))
    assert off.native.key_point_checks == 0


def test_a_failing_judge_raises(flat):
    env = TFTAEnv(flat, scenarios=[short_scenario(flat)], key_distances_m=(19900.0,))
    env.set_key_point_judge(lambda *a: 1 / 0)
    env.reset(seed=0)
    with pytest.raises(RuntimeError, match="judge"):
        for _ in range(5):
            env.step(np.zeros(4))


def test_perception_range_and_dropout(flat):
    near = rfppo.Threat([6000.0, 0.0, 500.0], [1000.0] * 3)
    far = rfppo.Threat([0.0, 30000.0, 500.0], [1000.0] * 3)
    scenario = short_scenario(flat, threats=[near, far], z=500.0)
    env = TFTAEnv(flat, scenarios=[scenario], key_points=False)
    obs, _ = env.reset(seed=0)
    slots = obs[18:50].reshape(4, 8)
    assert slots[:, 7].tolist() == [1.0, 0.0, 0.0, 0.0]  # only the near one is seen
    # vector to its surface: 5 km straight ahead (heading frame x), scaled by 10 km
    np.testing.assert_allclose(slots[0, :3], [0.5, 0.0, 0.0], atol=1e-6)
    blind = rfppo.Scenario(flat, scenario.start, scenario.goal, [near, far], dropout=1.0)
    env2 = TFTAEnv(flat, scenarios=[blind], key_points=False)
    obs2, _ = env2.reset(seed=0)
    assert obs2[18:50].reshape(4, 8)[:, 7].sum() == 0.0


def test_action_mapping_clips_and_centres(pyrenees):
    env = TFTAEnv(pyrenees)
    assert env.native.map_action([0, 0, 0, 0]) == pytest.approx((1.0, 0.6, 0.8, 1.1))
    assert env.native.map_action([5, 5, 5, 5]) == pytest.approx(env.native.map_action([1, 1, 1, 1]))
    lo = env.native.map_action([-1, -1, -1, -1])
    assert lo == pytest.approx((1 / 3, 0.12, 0.16, 1.1 - math.pi))
    native = rfppo._core.NativeEnvConfig(env.config.to_native())  # unmap: the inverse, clipped
    assert native.unmap_action(*env.native.map_action([0.3, -0.2, 0.9, -0.5])) == pytest.approx((0.3, -0.2, 0.9, -0.5))
    assert native.unmap_action(100.0, 0.6, 0.8, 1.1) == pytest.approx((1.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="rho"):
        native.unmap_action(1.0, -0.6, 0.8, 1.1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not finite"):
        env.step(np.array([np.nan, 0, 0, 0]))
    v = TFTAVectorEnv(2, pyrenees)
    v.reset(seed=0)
    with pytest.raises(ValueError, match="not finite"):
        v.step(np.array([[0, 0, 0, 0], [0, np.inf, 0, 0]]))
    with pytest.raises(ValueError, match="shape"):
        v.step(np.zeros((3, 4)))


@pytest.mark.parametrize("kwargs, word", [
    (dict(goal_radius_m=-5.0), "'goal_radius_m' must lie in .*got -5"),
    (dict(sensor_range_m=-1.0), "'sensor_range_m' must lie in"),
    (dict(dropout=1.5), "'dropout' must lie in \\[0, 1\\], got 1.5"),
    (dict(chi=-1.0), "'chi' must lie in"),
    (dict(threat_slots=-1), "'threat_slots' must lie in"),
    (dict(key_distances_m=(10e3, -5.0)), "'key_distances_m' must lie in .*got -5"),
    (dict(num_threads=0), "'num_threads' must lie in"),
    (dict(max_steps=-3), "'max_steps' must lie in"),
    (dict(margin_weight=-1.0), "'margin_weight' must lie in"),
    (dict(margin_scale_m=0.0), "'margin_scale_m' must lie in"),
    (dict(in_band_weight=-1.0), "'in_band_weight' must lie in"),
    (dict(lookahead_ground_gain=-2.0), "'lookahead_ground_gain' must lie in"),
    (dict(lookahead_climb_share=1.5), "'lookahead_climb_share' must lie in"),
    (dict(lookahead_slope_baseline_m=0.5), "'lookahead_slope_baseline_m' must lie in"),
    (dict(not_a_setting=1), "unknown env config key\\(s\\): not_a_setting"),
    (dict(route_length_m=0.0), "'route_length_m' must lie in"),
    (dict(min_threats_per_group=3, max_threats_per_group=2), "max_threats_per_group \\(2\\) is below"),
    (dict(scenario_seed_low=5, scenario_seed_high=5), "low < high"),
])
def test_bad_config(pyrenees, kwargs, word):
    with pytest.raises(ValueError, match=word):
        TFTAEnv(pyrenees, **kwargs)


def test_sb3_ppo_runs_on_the_single_and_the_vector_env(pyrenees):
    from stable_baselines3 import PPO

    env = TFTAEnv(pyrenees)
    model = PPO("MlpPolicy", env, n_steps=512, batch_size=128, n_epochs=2, seed=0, device="cpu")
    model.learn(total_timesteps=2048)
    venv = rfppo.envs.to_sb3_vec_env(TFTAVectorEnv(8, pyrenees))
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=256, n_epochs=2, seed=0, device="cpu")
    model.learn(total_timesteps=4096)
    assert model.num_timesteps >= 4096


def test_shaping_terms_by_hand(flat):
    # Potential-based progress, a step cost and the squared turn between flown directions.
    scenario = rfppo.Scenario(flat, [0.0, 0.0, 500.0], [20000.0, 15000.0, 500.0], band_m=(400.0, 600.0))
    kwargs = dict(progress_gain=100.0, step_cost=0.05, turn_weight=30.0, key_points=False)
    env = TFTAEnv(flat, scenarios=[scenario], **kwargs)
    env.reset(seed=0)
    goal = np.asarray(scenario.goal)
    d_all = np.linalg.norm(goal - np.asarray(scenario.start))
    position, track, climb, *_ = env.native.state(0)
    d_prev = np.linalg.norm(goal - np.asarray(position))

    def direction(track, climb):
        return np.array([math.cos(climb) * math.cos(track), math.cos(climb) * math.sin(track), math.sin(climb)])

    prev_dir = direction(track, climb)
    turned = False
    for k in range(6):
        # beta far from 1 drives the ground term: the aircraft climbs, then dives (turns in pitch)
        _, reward, *_, info = env.step(np.array([1.0 if k < 3 else -1.0, 0.0, 0.0, 0.0]))
        position, track, climb, *_ = env.native.state(0)
        d_now = np.linalg.norm(goal - np.asarray(position))
        new_dir = direction(track, climb)
        turn = math.atan2(np.linalg.norm(np.cross(prev_dir, new_dir)), float(prev_dir @ new_dir))
        expected = 100.0 * (d_prev - d_now) / d_all - 0.05 - 30.0 * turn ** 2
        assert info["r_shaping"] == pytest.approx(expected, rel=1e-4, abs=1e-6)
        assert reward == pytest.approx(info["r_h"] + info["r_obs"] + info["r_p"] + info["r_shaping"], rel=1e-5)
        turned |= turn > 1e-3
        d_prev, prev_dir = d_now, new_dir
    assert turned  # the pitch changes exercised the turn term


def test_shaping_weights_must_be_non_negative(flat):
    with pytest.raises(ValueError, match="step_cost"):
        TFTAEnv(flat, key_points=False, step_cost=-1.0)


def test_generated_seeds_come_from_the_configured_range_and_match_scenario_paper(pyrenees):
    env = TFTAVectorEnv(3, pyrenees, key_points=False, scenario_seed_low=900_000, scenario_seed_high=900_003,
                        sequential_scenarios=True)
    env.reset(seed=0)
    for i in range(3):
        native = env._env.scenario(i)
        paper = rfppo.Scenario.paper(900_000 + i, pyrenees)
        assert native.seed == 900_000 + i
        np.testing.assert_array_equal(np.asarray(native.start), paper.start)
        np.testing.assert_array_equal(np.asarray(native.goal), paper.goal)
    # random draws stay inside the training range by default
    train_env = TFTAVectorEnv(8, pyrenees, key_points=False)
    train_env.reset(seed=5)
    assert all(0 <= train_env._env.scenario(i).seed < 900_000 for i in range(8))
    with pytest.raises(ValueError, match="low < high"):
        TFTAVectorEnv(1, pyrenees, key_points=False, scenario_seed_low=5, scenario_seed_high=5)


def test_env_safety_filter_setting(pyrenees):
    # a = 0 is the IFDS baseline, which hits a threat on paper seed 28; the env with the
    # safety filter on flies the same scenario to the goal.
    scenario = rfppo.Scenario.paper(28, pyrenees)
    outcome = {}
    for on in (False, True):
        env = TFTAEnv(pyrenees, scenarios=[scenario], key_points=False, safety_filter=on)
        env.reset(seed=0)
        for _ in range(scenario.step_limit):
            _, _, term, trunc, info = env.step(np.zeros(4, np.float32))
            if term or trunc:
                break
        outcome[on] = info["status"]
    assert outcome == {False: "threat_collision", True: "reached_goal"}
    with pytest.raises(ValueError, match="horizon_steps"):
        TFTAEnv(pyrenees, scenarios=[scenario], safety_filter=True, safety_horizon_steps=0)


def _model_md() -> str:
    from pathlib import Path
    return (Path(__file__).resolve().parents[2] / "docs" / "model.md").read_text(encoding="utf-8")


def test_the_reward_terms_are_cores_and_model_md_names_each(flat):
    from rfppo import _core
    from rfppo.envs import REWARD_TERMS

    assert REWARD_TERMS == tuple(t["name"] for t in _core.reward_terms())
    assert "r_shield" in REWARD_TERMS and len(set(REWARD_TERMS)) == len(REWARD_TERMS)
    env = TFTAEnv(flat, scenarios=[short_scenario(flat)], key_points=False)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(4, np.float32))
    assert env.native.reward_terms().shape == (1, len(REWARD_TERMS))
    assert set(REWARD_TERMS) <= set(info)
    model = _model_md()
    assert [name for name in REWARD_TERMS if f"`{name}`" not in model] == []


def test_the_observation_layout_is_cores_fits_the_builder_and_model_md_names_each_block(flat):
    from rfppo.envs import EnvConfig, observation_layout

    full = EnvConfig(foresight_observation=True, edge_observation=True, site_observation=True, wind_observation=True,
                     threat_slots=3)
    for cfg in (EnvConfig(), full, EnvConfig(threat_slots=0, profile_ahead_m=())):
        layout = observation_layout(cfg)
        starts = np.cumsum([0] + [b["size"] for b in layout])
        assert [b["start"] for b in layout] == list(starts[:-1])
        env = TFTAEnv(flat, scenarios=[short_scenario(flat)], key_points=False, **{
            k: v for k, v in cfg.to_native().items() if k in ("foresight_observation", "edge_observation",
                                                               "site_observation", "wind_observation", "threat_slots",
                                                               "profile_ahead_m")})
        assert env.observation_space.shape == (starts[-1],)
        # the blocks hold what their names say: the track's sin and cos, the action just flown
        action = np.array([0.5, -2.0, 0.25, 0.1], np.float32)
        env.reset(seed=0)
        obs, *_ = env.step(action)
        block = {b["name"]: obs[b["start"]:b["start"] + b["size"]] for b in layout}
        track = env.native.state(0)[1]
        np.testing.assert_allclose(block["track"], [math.sin(track), math.cos(track)], atol=1e-6)
        np.testing.assert_array_equal(block["previous_action"], np.clip(action, -1, 1))
        assert env.observation_space.high[0] == rfppo.envs.OBSERVATION_LIMIT
    names = [b["name"] for b in observation_layout(full)]
    assert all(b["size"] > 0 for b in observation_layout(full))
    table = _model_md().split("**Observation (paper II.A)**")[1].split("**Action (paper II.B)**")[0]
    documented = [n for row in table.splitlines() if row.startswith("| `") for n in re.findall(r"`(\w+)`", row.split("|")[1])]
    assert documented == names
