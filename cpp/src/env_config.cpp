#include "rfppo/env_config.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rfppo {

const SettingTable<EnvConfig>& envConfigSettings() {
  using C = EnvConfig;
  namespace st = settings;
  constexpr double kWeight = 1e6;  // bounded so no weighted term can overflow the float32 reward (fuzzing: 3.4e38)
  constexpr double kBig = 1e12, kTiny = 1e-12, kDeg = M_PI / 180.0;
  static const SettingTable<C> table = [] {
    SettingTable<C> t;
    auto weight = [&](const char* name, const char* doc, double& (*ref)(C&)) {
      t.push_back(st::real<C>(name, "", 0, kWeight, doc, ref));
    };
    weight("w_h", "Eq 10: weight of the terrain-following term r_h", [](C& c) -> double& { return c.reward.w_h; });
    weight("w_o", "Eq 10: weight of the threat term r_obs", [](C& c) -> double& { return c.reward.w_o; });
    weight("w_p", "Eq 10: weight of the attitude term r_p", [](C& c) -> double& { return c.reward.w_p; });
    weight("w_r", "Eq 10: weight of the key-point term r_rrt", [](C& c) -> double& { return c.reward.w_r; });
    weight("chi", "Eq 11: weight below the band", [](C& c) -> double& { return c.reward.chi; });
    weight("delta", "Eq 11: weight above the band", [](C& c) -> double& { return c.reward.delta; });
    weight("progress_weight", "Eq 11: weight of d_now / d_all", [](C& c) -> double& { return c.reward.progress_weight; });
    weight("alpha", "Eq 12: weight inside R_obs (kill zone)", [](C& c) -> double& { return c.reward.alpha; });
    weight("beta_obs", "Eq 12: weight inside R_obs + R_threat (warning zone)",
           [](C& c) -> double& { return c.reward.beta_obs; });
    weight("k", "Eq 13: weight of the climb-angle excess", [](C& c) -> double& { return c.reward.k; });
    weight("phi", "Eq 13: weight of the goal-bearing deviation excess", [](C& c) -> double& { return c.reward.phi; });
    t.push_back(st::real<C>("good_climb_deg", "deg", 0.06, 85.0, "Eq 13: climb angle below which r_p is zero",
                            [](C& c) -> double& { return c.reward.good_climb_rad; }, kDeg));
    t.push_back(st::real<C>("good_track_deg", "deg", 0.06, 180.0, "Eq 13: goal-bearing deviation below which r_p is zero",
                            [](C& c) -> double& { return c.reward.good_track_rad; }, kDeg));
    t.push_back(st::real<C>("goal_reward", "", -1e9, 1e9, "added on reaching the goal (ours)",
                            [](C& c) -> double& { return c.reward.goal_reward; }));
    t.push_back(st::real<C>("crash_reward", "", -1e9, 1e9, "added on a collision or on leaving the map (ours)",
                            [](C& c) -> double& { return c.reward.crash_reward; }));
    weight("progress_gain", "shaping (ours): gain x (d_prev - d_now) / d_all", [](C& c) -> double& { return c.reward.progress_gain; });
    weight("step_cost", "shaping (ours): subtracted every step", [](C& c) -> double& { return c.reward.step_cost; });
    weight("turn_weight", "shaping (ours): times the squared angle between consecutive flown directions (rad^2)",
           [](C& c) -> double& { return c.reward.turn_weight; });
    weight("band_weight", "terrain following (ours): times minus the distance outside the band, in band widths",
           [](C& c) -> double& { return c.reward.band_weight; });
    weight("band_cap", "terrain following (ours): r_band saturates at this many band widths (0: no cap)",
           [](C& c) -> double& { return c.reward.band_cap; });
    weight("in_band_weight", "terrain following (ours): added on a step inside the band (part of r_shaping)",
           [](C& c) -> double& { return c.reward.in_band_weight; });
    weight("exposure_weight", "terrain masking (ours): subtracted every step some radar sees the aircraft",
           [](C& c) -> double& { return c.reward.exposure_weight; });
    weight("site_exposure_weight", "radar sites (ours): times minus how deep the aircraft is in the known sites' "
           "coverage, 0 when 50 m below it, 1 from 50 m inside (siteExposurePenalty)",
           [](C& c) -> double& { return c.reward.site_exposure_weight; });
    weight("track_turn_weight", "shaping (ours): times the squared track-angle change (rad^2)",
           [](C& c) -> double& { return c.reward.track_turn_weight; });
    weight("climb_turn_weight", "shaping (ours): times the squared climb-angle change (rad^2)",
           [](C& c) -> double& { return c.reward.climb_turn_weight; });
    weight("margin_weight", "foresight (ours): times minus the proposed action's predicted shortfall of the safety "
           "filter's margin, in margin_scale_m (at most 1)", [](C& c) -> double& { return c.reward.margin_weight; });
    weight("shield_weight", "shielded training (ours): times -1 on a step the safety filter replaced (with "
           "safety_filter on)", [](C& c) -> double& { return c.reward.shield_weight; });
    t.push_back(st::real<C>("margin_scale_m", "m", kTiny, kBig, "foresight (ours): a predicted shortfall this large gives "
                            "r_margin = -1", [](C& c) -> double& { return c.reward.margin_scale_m; }));
    t.push_back(st::boolean<C>("threat_on_volume", "Eq 12 on the distance scaled from Eq 1's F (ours) instead of the "
                               "distance to the centre", [](C& c) -> bool& { return c.reward.threat_on_volume; }));
    t.push_back(st::real<C>("action_beta", "", kTiny, kBig, "beta at a = 0 (the IFDS baseline's)",
                            [](C& c) -> double& { return c.action.beta; }));
    t.push_back(st::real<C>("action_rho", "", kTiny, kBig, "rho at a = 0", [](C& c) -> double& { return c.action.rho; }));
    t.push_back(st::real<C>("action_sigma", "", kTiny, kBig, "sigma at a = 0", [](C& c) -> double& { return c.action.sigma; }));
    t.push_back(st::real<C>("action_theta", "rad", -1e6, 1e6, "theta at a = 0", [](C& c) -> double& { return c.action.theta; }));
    t.push_back(st::real<C>("action_beta_log_span", "", 0, 5, "beta = centre x exp(a0 x span)",
                            [](C& c) -> double& { return c.action.beta_log_span; }));
    t.push_back(st::real<C>("action_rho_log_span", "", 0, 5, "rho = centre x exp(a1 x span)",
                            [](C& c) -> double& { return c.action.rho_log_span; }));
    t.push_back(st::real<C>("action_sigma_log_span", "", 0, 5, "sigma = centre x exp(a2 x span)",
                            [](C& c) -> double& { return c.action.sigma_log_span; }));
    t.push_back(st::real<C>("action_theta_span", "rad", 0, 2 * M_PI, "theta = centre + a3 x span",
                            [](C& c) -> double& { return c.action.theta_span; }));
    t.push_back(st::real<C>("action_smoothing", "", 0.01, 1, "ours: a step flies this share of the way from the last "
                            "flown action to the proposed one (a first-order low-pass); 1: the proposal",
                            [](C& c) -> double& { return c.action.smoothing; }));
    t.push_back(st::integer<C>("threat_slots", "", 0, 64, "nearest perceived threats in the observation",
                               [](C& c) -> int& { return c.threat_slots; }));
    t.push_back(st::real<C>("threat_scale_m", "m", kTiny, kBig, "normalisation of threat vectors",
                            [](C& c) -> double& { return c.threat_scale_m; }));
    t.push_back(st::real<C>("distance_scale_m", "m", kTiny, kBig, "normalisation of start and goal vectors",
                            [](C& c) -> double& { return c.distance_scale_m; }));
    t.push_back(st::real<C>("height_scale_m", "m", kTiny, kBig, "normalisation of heights",
                            [](C& c) -> double& { return c.height_scale_m; }));
    t.push_back(st::realList<C>("profile_ahead_m", "m", 0, 1e7, 64, "terrain profile samples ahead along the track",
                                [](C& c) -> std::vector<double>& { return c.profile_ahead_m; }));
    t.push_back(st::boolean<C>("key_points", "Alg 2 reachability checks (when a judge is set)",
                               [](C& c) -> bool& { return c.key_points; }));
    t.push_back(st::realList<C>("key_distances_m", "m", kTiny, 1e9, 1000, "distances to the goal of the key points",
                                [](C& c) -> std::vector<double>& { return c.key_distances_m; }));
    t.push_back(st::text<C>("aircraft", "aircraft preset of the generated scenarios", aircraftPresetNames(),
                            [](C& c) -> std::string& { return c.aircraft; }));
    t.push_back(st::text<C>("ground_field", "generated scenarios' ground field: paper (Eq 3) or look-ahead "
                            "(docs/model.md 3.2)", {groundFieldName(GroundField::Paper), groundFieldName(GroundField::LookAhead)},
                            [](C& c) -> std::string& { return c.ground_field; }));
    t.push_back(st::real<C>("lookahead_slope_baseline_m", "m", 1, 1e5, "look-ahead ground field: the floor's slope "
                            "is taken over this (docs/model.md 3.2)", [](C& c) -> double& { return c.lookahead_slope_baseline_m; }));
    t.push_back(st::real<C>("lookahead_ground_gain", "", 0, 1e3, "look-ahead ground field: Eq 3's part times this",
                            [](C& c) -> double& { return c.lookahead_ground_gain; }));
    t.push_back(st::real<C>("lookahead_climb_share", "", 1e-3, 1.0, "look-ahead ground field: the floor assumes this "
                            "share of the climb-angle limit (docs/model.md 3.2)",
                            [](C& c) -> double& { return c.lookahead_climb_share; }));
    t.push_back(st::real<C>("edge_margin_m", "m", 0, 1e6, "the field turns along the map's edge within this distance "
                            "of it (0: off; docs/model.md 3.3)", [](C& c) -> double& { return c.edge_margin_m; }));
    t.push_back(st::real<C>("sensor_range_m", "m", 0, 1e9, "threats are perceived within this range",
                            [](C& c) -> double& { return c.sensor_range_m; }));
    t.push_back(st::real<C>("dropout", "", 0, 1, "probability that a perceived threat is lost for a step",
                            [](C& c) -> double& { return c.dropout_probability; }));
    t.push_back(st::integer<C>("track_coast_steps", "steps", 0, 100, "the tracker keeps a perceived threat through up to "
                               "this many consecutive dropouts (docs/model.md 5.3; a flight of a policy file keeps the "
                               "larger of its scenario's and this)", [](C& c) -> std::size_t& { return c.track_coast_steps; }));
    t.push_back(st::real<C>("goal_radius_m", "m", kTiny, 1e9, "the goal is reached within this distance",
                            [](C& c) -> double& { return c.goal_radius_m; }));
    t.push_back(st::integer<C>("max_steps", "steps", 0, 1e7, "episode step limit (0: the scenario's default)",
                               [](C& c) -> std::size_t& { return c.max_steps; }));
    settings::appendNested(t, paperScenarioSettings(), "", [](C& c) -> PaperScenarioConfig& { return c.generator; });
    t.push_back(st::integer<C>("scenario_seed_low", "", 0, 9.2e18, "generated scenarios: seeds from here (training: 0)",
                               [](C& c) -> std::uint64_t& { return c.scenario_seed_low; }));
    t.push_back(st::integer<C>("scenario_seed_high", "", 0, 9.2e18,
                               "... to here, exclusive (training: 900000; validation 900000-999999; test from 1000000)",
                               [](C& c) -> std::uint64_t& { return c.scenario_seed_high; }));
    t.push_back(st::boolean<C>("sequential_scenarios",
                               "env i's j-th episode takes scenario number i + j x num_envs instead of a random draw",
                               [](C& c) -> bool& { return c.sequential_scenarios; }));
    t.push_back(st::real<C>("hard_replay_probability", "", 0, 1, "probability that a generated episode replays a "
                            "seed of the hard-scenario list (the trainer's recent hard episodes; docs/model.md 6.7; 0: off)",
                            [](C& c) -> double& { return c.hard_replay_probability; }));
    t.push_back(st::integer<C>("num_threads", "", 1, 256, "threads per batch step",
                               [](C& c) -> int& { return c.num_threads; }));
    t.push_back(st::boolean<C>("safety_filter", "every flight behind the look-ahead safety filter (docs/model.md 5.1)",
                               [](C& c) -> bool& { return c.safety_filter; }));
    settings::appendNested(t, safetyFilterSettings(), "safety_", [](C& c) -> SafetyFilterConfig& { return c.safety; });
    t.push_back(st::boolean<C>("foresight_observation", "three more observations: the safety filter's look-ahead "
                               "margins of keeping the previous action and of breaking left / right (docs/model.md 6.4)",
                               [](C& c) -> bool& { return c.foresight_observation; }));
    t.push_back(st::boolean<C>("edge_observation", "three more observations: how far the map reaches ahead, to the "
                               "left and to the right of the track, in 10 km (docs/model.md 6.6)",
                               [](C& c) -> bool& { return c.edge_observation; }));
    t.push_back(st::boolean<C>("site_observation", "17 more observations of the known radar sites: the margin below "
                               "their coverage now and at 9 probes ahead, and the nearest two (docs/model.md 6.10)",
                               [](C& c) -> bool& { return c.site_observation; }));
    t.push_back(st::boolean<C>("site_corridor", "every flight flies the corridor through the known radar sites' "
                               "coverage, planned at take-off (docs/model.md 2.4)",
                               [](C& c) -> bool& { return c.site_corridor; }));
    t.push_back(st::boolean<C>("terrain_corridor", "every flight flies the valley corridor, planned at take-off "
                               "(docs/model.md 2.5; a flight with the site corridor keeps that one)",
                               [](C& c) -> bool& { return c.terrain_corridor; }));
    t.push_back(st::boolean<C>("wind_observation", "three more observations: the wind the aircraft flies in (its air "
                               "data) in the heading frame, / the cruise speed (docs/model.md 4.4)",
                               [](C& c) -> bool& { return c.wind_observation; }));
    t.push_back(st::real<C>("wind_max_m_s", "m/s", 0.0, 60.0, "each generated episode in a steady wind of up to this "
                            "speed from any direction, drawn from its seed (0: still air; docs/model.md 4.4)",
                            [](C& c) -> double& { return c.wind_max_m_s; }));
    t.push_back(st::real<C>("wind_gust_sigma_m_s", "m/s", 0.0, 20.0, "the generated episodes' gust RMS (0: none)",
                            [](C& c) -> double& { return c.wind_gust_sigma_m_s; }));
    return t;
  }();
  return table;
}

void EnvConfig::validate() const {
  checkSettings(envConfigSettings(), *this, "env config");
  generator.validate();  // its cross-setting check
  if (!(scenario_seed_low < scenario_seed_high))
    throw std::invalid_argument("scenario seeds need low < high, got [" + std::to_string(scenario_seed_low) + ", " +
                                std::to_string(scenario_seed_high) + ")");
}

FluidFieldConfig trainedField(const EnvConfig& config, FluidFieldConfig field) {
  field.ground_field = parseGroundField(config.ground_field);
  field.lookahead_slope_baseline_m = config.lookahead_slope_baseline_m;
  field.lookahead_ground_gain = config.lookahead_ground_gain;
  field.lookahead_climb_share = config.lookahead_climb_share;
  field.edge_margin_m = config.edge_margin_m;
  field.validate();
  return field;
}

}  // namespace rfppo
