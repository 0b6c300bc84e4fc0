#include "rfppo/batch_env.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "rfppo/angles.hpp"
#include "rfppo/parallel.hpp"
#include "validate.hpp"

namespace rfppo {

namespace {
constexpr int kTermCount = BatchEnv::kRewardTerms;
constexpr int kThreatFeatures = 8;
constexpr int kBaseFeatures = 13;  // goal(3) start(3) progress(1) height(1) bearing(2) climb(1) track(2)
constexpr int kForesightFeatures = 3;       // foresight margins: keep, left, right
constexpr double kForesightScaleM = 1000.0;  // ... in km
constexpr int kEdgeFeatures = 3;             // the map's edge: ahead, left, right
constexpr double kEdgeScaleM = 10000.0;      // ... in units of 10 km
constexpr float kObsLimit = 10.0f;


Eigen::Vector3d flightDirection(const AircraftState& st) {
  return {std::cos(st.climb_rad) * std::cos(st.track_rad), std::cos(st.climb_rad) * std::sin(st.track_rad),
          std::sin(st.climb_rad)};
}
}  // namespace

FieldAction ActionMap::map(const float* a) const {
  double c[4];
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(a[i]))
      throw std::invalid_argument("action component " + std::to_string(i) + " is not finite (" +
                                  detail::str(a[i]) + ")");
    c[i] = std::clamp(static_cast<double>(a[i]), -1.0, 1.0);
  }
  return {beta * std::exp(c[0] * beta_log_span), rho * std::exp(c[1] * rho_log_span),
          sigma * std::exp(c[2] * sigma_log_span), theta + c[3] * theta_span};
}

void ActionMap::unmap(const FieldAction& field, float out[4]) const {
  field.validate();
  const double c[4] = {std::log(field.beta / beta) / beta_log_span, std::log(field.rho / rho) / rho_log_span,
                       std::log(field.sigma / sigma) / sigma_log_span, wrapAngle(field.theta - theta) / theta_span};
  for (int i = 0; i < 4; ++i) out[i] = static_cast<float>(std::clamp(c[i], -1.0, 1.0));
}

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
    t.push_back(st::real<C>("edge_margin_m", "m", 0, 1e6, "the field turns along the map's edge within this distance "
                            "of it (0: off; docs/model.md 3.3)", [](C& c) -> double& { return c.edge_margin_m; }));
    t.push_back(st::real<C>("sensor_range_m", "m", 0, 1e9, "threats are perceived within this range",
                            [](C& c) -> double& { return c.sensor_range_m; }));
    t.push_back(st::real<C>("dropout", "", 0, 1, "probability that a perceived threat is lost for a step",
                            [](C& c) -> double& { return c.dropout_probability; }));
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
  field.edge_margin_m = config.edge_margin_m;
  field.validate();
  return field;
}

std::size_t EnvConfig::observationSize() const {
  return kBaseFeatures + profile_ahead_m.size() + static_cast<std::size_t>(threat_slots) * kThreatFeatures + 4 +
         (foresight_observation ? kForesightFeatures : 0) + (edge_observation ? kEdgeFeatures : 0);
}

BatchEnv::BatchEnv(std::shared_ptr<const Terrain> terrain, std::size_t num_envs, EnvConfig config,
                   std::vector<Scenario> scenarios)
    : terrain_(std::move(terrain)), config_(std::move(config)), scenarios_(std::move(scenarios)) {
  if (!terrain_) throw std::invalid_argument("the environment needs a terrain");
  if (num_envs == 0 || num_envs > 1'000'000)
    throw std::invalid_argument("num_envs must lie in [1, 1000000], got " + std::to_string(num_envs));
  config_.validate();
  for (std::size_t k = 0; k < scenarios_.size(); ++k) {
    if (scenarios_[k].terrain != terrain_)
      throw std::invalid_argument("scenario " + std::to_string(k) + " is on another terrain than the environment");
    scenarios_[k].validate();
  }
  std::sort(config_.key_distances_m.begin(), config_.key_distances_m.end(), std::greater<double>());
  if (scenarios_.empty()) generator_ = std::make_unique<PaperScenarioGenerator>(terrain_, config_.generator);
  aircraft_ = aircraftPreset(config_.aircraft);
  obs_dim_ = config_.observationSize();
  slots_.resize(num_envs);
  obs_.assign(num_envs * obs_dim_, 0.0f);
  final_obs_.assign(num_envs * obs_dim_, 0.0f);
  rewards_.assign(num_envs, 0.0f);
  terms_.assign(num_envs * kTermCount, 0.0f);
  teacher_actions_.assign(num_envs * 4, 0.0f);
  teacher_mask_.assign(num_envs, 0.0f);
  final_mask_.assign(num_envs, 0);
  terminated_.assign(num_envs, 0);
  truncated_.assign(num_envs, 0);
  end_status_.assign(num_envs, 0);
  scenario_seeds_.assign(num_envs, 0);
  episode_return_.assign(num_envs, 0.0);
  episode_length_.assign(num_envs, 0);
  episode_filtered_.assign(num_envs, 0);
  reset(0);
}

void BatchEnv::reset(std::uint64_t seed) {
  for (std::size_t i = 0; i < slots_.size(); ++i) resetOne(i, seed + i);
}

void BatchEnv::resetOne(std::size_t i, std::uint64_t seed) {
  Slot& s = slots_.at(i);
  s.rng.seed(seed ^ 0xA0761D6478BD642FULL);
  s.episodes = 0;
  beginEpisode(i);
  final_mask_[i] = 0;
  terminated_[i] = truncated_[i] = 0;
  rewards_[i] = 0.0f;
  end_status_[i] = 0;
  std::fill_n(&terms_[i * kTermCount], kTermCount, 0.0f);
  std::fill_n(&teacher_actions_[i * 4], 4, 0.0f);
  teacher_mask_[i] = 0.0f;
  scenario_seeds_[i] = s.scenario_seed;
  observe(i, &obs_[i * obs_dim_]);
}

void BatchEnv::setHardScenarioSeeds(std::vector<std::uint64_t> seeds) {
  for (std::uint64_t seed : seeds)
    if (seed < config_.scenario_seed_low || seed >= config_.scenario_seed_high)
      throw std::invalid_argument("hard-scenario seed " + std::to_string(seed) + " lies outside the env's seeds [" +
                                  std::to_string(config_.scenario_seed_low) + ", " +
                                  std::to_string(config_.scenario_seed_high) + ")");
  hard_seeds_ = std::move(seeds);
}

void BatchEnv::beginEpisode(std::size_t i) {
  Slot& s = slots_[i];
  s.rng_at_episode_start = s.rng;
  s.actions_flown.clear();
  Scenario scenario;
  // Number `k` of `count` choices: in order (env i's j-th episode: i + j * num_envs) or at random.
  auto pick = [&](std::uint64_t count) -> std::uint64_t {
    return config_.sequential_scenarios ? (i + s.episodes * slots_.size()) % count : s.rng() % count;
  };
  if (!scenarios_.empty()) {
    s.scenario_seed = pick(scenarios_.size());
    scenario = scenarios_[s.scenario_seed];
  } else {
    const std::uint64_t range = config_.scenario_seed_high - config_.scenario_seed_low;
    if (config_.hard_replay_probability > 0.0 && !config_.sequential_scenarios) {
      // Hard-scenario replay: two draws whatever the outcome, so that a restored episode
      // (its seed forced) leaves the generator where the original left it.
      const double u = static_cast<double>(s.rng() >> 11) * 0x1.0p-53;
      const std::uint64_t draw = s.rng();
      s.scenario_seed = u < config_.hard_replay_probability && !hard_seeds_.empty()
                            ? hard_seeds_[draw % hard_seeds_.size()]
                            : config_.scenario_seed_low + draw % range;
    } else {
      s.scenario_seed = config_.scenario_seed_low + pick(range);
    }
    if (forced_seed_) s.scenario_seed = *forced_seed_;
    scenario = generator_->sample(s.scenario_seed);
    scenario.aircraft = aircraft_;
    scenario.field = trainedField(config_, scenario.field);
    scenario.perception.sensor_range_m = config_.sensor_range_m;
    scenario.perception.dropout_probability = config_.dropout_probability;
    scenario.goal_radius_m = config_.goal_radius_m;
    scenario.max_steps = config_.max_steps;
  }
  ++s.episodes;
  s.sim = std::make_unique<FlightSimulator>(std::move(scenario), /*record=*/false);
  if (config_.safety_filter) s.sim->setSafetyFilter(config_.safety);
  const Scenario& sc = s.sim->scenario();
  s.initial_distance = std::max(1.0, (sc.goal - sc.start).norm());
  s.previous_distance = s.initial_distance;
  s.previous_direction = flightDirection(s.sim->state());
  s.previous_track = s.sim->state().track_rad;
  s.previous_climb = s.sim->state().climb_rad;
  s.next_key = 0;
  while (s.next_key < config_.key_distances_m.size() && config_.key_distances_m[s.next_key] >= s.initial_distance)
    ++s.next_key;
  std::fill_n(s.previous_action, 4, 0.0f);
  s.ret = 0.0;
  s.length = 0;
  s.filtered_steps = 0;
}

void BatchEnv::observe(std::size_t i, float* out) const {
  const Slot& s = slots_[i];
  buildObservation(*s.sim, config_, s.initial_distance, s.previous_action, out);
}

void buildObservation(const FlightSimulator& sim, const EnvConfig& config_, double initial_distance,
                      const float previous_action[4], float* out) {
  const Scenario& sc = sim.scenario();
  const Terrain& t = *sc.terrain;
  const AircraftState& st = sim.state();
  const Eigen::Vector3d& p = st.position;
  const double c = std::cos(st.track_rad), sn = std::sin(st.track_rad);
  // World -> heading frame (x along the track, y to the left, z up).
  auto toBody = [&](const Eigen::Vector3d& v) {
    return Eigen::Vector3d(c * v.x() + sn * v.y(), -sn * v.x() + c * v.y(), v.z());
  };
  std::size_t k = 0;
  auto put = [&](double v) {
    out[k++] = static_cast<float>(std::clamp(v, -static_cast<double>(kObsLimit), static_cast<double>(kObsLimit)));
  };
  const Eigen::Vector3d to_goal = toBody(sc.goal - p), to_start = toBody(sc.start - p);
  for (int a = 0; a < 3; ++a) put(to_goal[a] / config_.distance_scale_m);
  for (int a = 0; a < 3; ++a) put(to_start[a] / config_.distance_scale_m);
  put((sc.goal - p).norm() / initial_distance);
  const double ground = t.heightClamped(p.x(), p.y());
  put((p.z() - ground) / config_.height_scale_m);
  const double bearing = std::atan2(sc.goal.y() - p.y(), sc.goal.x() - p.x());
  put(std::sin(wrapAngle(bearing - st.track_rad)));
  put(std::cos(wrapAngle(bearing - st.track_rad)));
  put(st.climb_rad / sc.aircraft.max_climb_rad);
  put(sn);
  put(c);
  // Terrain profile ahead along the track: altitude above the terrain there.
  for (double d : config_.profile_ahead_m)
    put((p.z() - t.heightClamped(p.x() + c * d, p.y() + sn * d)) / config_.height_scale_m);
  // The nearest perceived threats (by Eq 1's F), nearest first.
  const int slots = config_.threat_slots;
  if (slots > 0) {
    struct Seen {
      double F;
      int index;
    };
    Seen nearest[64];
    int count = 0;
    const std::vector<ThreatSample>& now = sim.threatStates();
    for (int idx : sim.perceivedThreats()) {
      const double F = threatFunction(now[static_cast<std::size_t>(idx)], p);
      int pos = std::min(count, slots);
      while (pos > 0 && nearest[pos - 1].F > F) {
        if (pos < slots) nearest[pos] = nearest[pos - 1];
        --pos;
      }
      if (pos < slots) {
        nearest[pos] = {F, idx};
        count = std::min(count + 1, slots);
      }
    }
    for (int j = 0; j < slots; ++j) {
      if (j < count) {
        const Threat& th = sc.threats[static_cast<std::size_t>(nearest[j].index)];
        const ThreatSample& ks = now[static_cast<std::size_t>(nearest[j].index)];
        // Vector to the nearest point of the threat's surface (exact for spheres).
        const double F = std::max(nearest[j].F, 1e-12);
        const Eigen::Vector3d v = toBody((ks.center - p) * (1.0 - 1.0 / std::sqrt(F)));
        const Eigen::Vector3d rel = toBody(ks.velocity) / sc.aircraft.cruise_speed_m_s;
        for (int a = 0; a < 3; ++a) put(v[a] / config_.threat_scale_m);
        for (int a = 0; a < 3; ++a) put(rel[a]);
        put(th.r_obs_m / config_.threat_scale_m);
        put(1.0);
      } else {
        for (int a = 0; a < kThreatFeatures; ++a) put(0.0);
      }
    }
  }
  for (int a = 0; a < 4; ++a) put(previous_action[a]);
  if (config_.foresight_observation) {  // only the perceived threats, as the filter sees them
    std::vector<PredictedThreat> seen;
    sim.predictThreats(seen);
    const ForesightMargins m =
        foresightMargins(sc, st, seen, config_.action.map(previous_action), config_.safety, sim.lastTurnRate());
    put(m.keep_m / kForesightScaleM);  // +-infinity: clipped to the observation limit
    put(m.left_m / kForesightScaleM);
    put(m.right_m / kForesightScaleM);
  }
  if (config_.edge_observation) {  // the aircraft's own map: where it ends, along the track and across it
    const Bounds box = t.bounds();
    put(distanceToEdge(box, p.x(), p.y(), c, sn) / kEdgeScaleM);
    put(distanceToEdge(box, p.x(), p.y(), -sn, c) / kEdgeScaleM);  // left: the track + 90 degrees
    put(distanceToEdge(box, p.x(), p.y(), sn, -c) / kEdgeScaleM);
  }
}

BatchEnv::KeyPointVerdict BatchEnv::judgeKeyPoints(Slot& s, const AircraftState& st, const FlightSimulator& sim,
                                                   double d_now, FlightStatus status) {
  KeyPointVerdict out;
  if (status != FlightStatus::Flying || !config_.key_points || !(judge_ || replaying_)) return out;
  while (s.next_key < config_.key_distances_m.size() && d_now <= config_.key_distances_m[s.next_key]) {
    ++s.next_key;
    if (replaying_) continue;  // judged reachable when first flown: the episode went on
    key_checks_.fetch_add(1, std::memory_order_relaxed);
    const ReachabilityAnswer answer = judge_({st, sim.time(), &sim.scenario()});
    if (!answer.reachable) {
      out.unreachable = true;
      out.r_rrt = -std::max(0.0, answer.fail_step);
      break;
    }
  }
  return out;
}

void BatchEnv::stepOne(std::size_t i, const float* action) {
  Slot& s = slots_[i];
  FlightSimulator& sim = *s.sim;
  const Scenario& sc = sim.scenario();
  const RewardConfig& rw = config_.reward;
  const FieldAction fa = config_.action.map(action);
  // Foresight: the proposal judged by the safety filter's look-ahead before it is flown (only when weighted).
  const double margin = rw.margin_weight > 0.0 ? sim.proposalMargin(fa, config_.safety) : INFINITY;
  const FlightStatus status = sim.step(fa);
  for (int a = 0; a < 4; ++a) {
    s.previous_action[a] = std::clamp(action[a], -1.0f, 1.0f);
    s.actions_flown.push_back(s.previous_action[a]);
  }
  // Filter distillation: the filter's field, as an action, where it replaced the proposal.
  float* teacher = &teacher_actions_[i * 4];
  const bool taught = sim.lastStepFiltered() && std::isfinite(sim.lastFlownAction().beta);
  if (taught)
    config_.action.unmap(sim.lastFlownAction(), teacher);
  else
    std::copy(s.previous_action, s.previous_action + 4, teacher);
  teacher_mask_[i] = taught ? 1.0f : 0.0f;

  const AircraftState& st = sim.state();
  const Eigen::Vector3d& p = st.position;
  const double h = p.z() - terrain_->heightClamped(p.x(), p.y());
  const double d_now = (sc.goal - p).norm();
  RewardTerms t;
  t.r_h = terrainFollowingReward(h, sc.band_low_m, sc.band_high_m, d_now, s.initial_distance, rw);  // Eq 11
  double obs_penalty = 0.0;  // Eq 12: the nearest threat by its own radii
  const std::vector<ThreatSample>& now = sim.threatStates();
  for (std::size_t j = 0; j < sc.threats.size(); ++j) {
    if (!sim.threatActive(j)) continue;  // provably outside its warning zone
    const Threat& th = sc.threats[j];
    const double d = rw.threat_on_volume ? threatVolumeDistance(threatFunction(now[j], p), th.r_obs_m, th.r_threaten_m)
                                         : (now[j].center - p).norm();
    obs_penalty = std::max(obs_penalty, threatPenalty(d, th.r_obs_m, th.r_threaten_m, rw));
  }
  t.r_obs = -obs_penalty;
  const double bearing = std::atan2(sc.goal.y() - p.y(), sc.goal.x() - p.x());
  t.r_p = attitudeReward(st.climb_rad, std::abs(wrapAngle(bearing - st.track_rad)), rw);  // Eq 13
  const KeyPointVerdict key = judgeKeyPoints(s, st, sim, d_now, status);  // Alg 2
  t.r_rrt = key.r_rrt;
  const bool unreachable = key.unreachable;
  t.r_shaping = progressShaping(s.previous_distance, d_now, s.initial_distance, rw);
  if (rw.turn_weight > 0.0) {  // (the turn is only computed when it is weighted)
    const Eigen::Vector3d direction = flightDirection(st);
    t.r_shaping -= turnPenalty(s.previous_direction, direction, rw);
    s.previous_direction = direction;
  }
  t.r_shaping -= splitTurnPenalty(s.previous_track, st.track_rad, s.previous_climb, st.climb_rad, rw);
  s.previous_track = st.track_rad;
  s.previous_climb = st.climb_rad;
  t.r_band = bandDeviationPenalty(h, sc.band_low_m, sc.band_high_m, config_.reward.band_cap);
  t.r_shaping += rw.in_band_weight * inBandBonus(h, sc.band_low_m, sc.band_high_m);
  t.r_exposure = exposurePenalty(sim.detections());
  t.r_margin = predictedMarginPenalty(margin, rw.margin_scale_m);
  t.r_shield = shieldPenalty(sim.lastStepFiltered());
  s.previous_distance = d_now;
  t.r_terminal = terminalReward(status, rw);
  const double reward = totalReward(t, rw);  // Eq 10

  float* terms = &terms_[i * kTermCount];
  terms[0] = static_cast<float>(t.r_h);
  terms[1] = static_cast<float>(t.r_obs);
  terms[2] = static_cast<float>(t.r_p);
  terms[3] = static_cast<float>(t.r_rrt);
  terms[4] = static_cast<float>(t.r_terminal);
  terms[5] = static_cast<float>(t.r_shaping);
  terms[6] = static_cast<float>(t.r_band);
  terms[7] = static_cast<float>(t.r_exposure);
  terms[8] = static_cast<float>(t.r_margin);
  terms[9] = static_cast<float>(t.r_shield);
  rewards_[i] = static_cast<float>(reward);
  s.ret += reward;
  s.length += 1;
  s.filtered_steps += sim.lastStepFiltered() ? 1 : 0;
  const bool term = unreachable || (status != FlightStatus::Flying && status != FlightStatus::StepLimit);
  const bool trunc = !term && status == FlightStatus::StepLimit;
  terminated_[i] = term;
  truncated_[i] = trunc;
  final_mask_[i] = term || trunc;
  end_status_[i] = 0;
  scenario_seeds_[i] = s.scenario_seed;  // the ended episode's, when it ends
  if (term || trunc) {
    end_status_[i] = unreachable ? kStatusUnreachable : static_cast<int>(status);
    episode_return_[i] = s.ret;
    episode_length_[i] = s.length;
    episode_filtered_[i] = s.filtered_steps;
    observe(i, &final_obs_[i * obs_dim_]);
    beginEpisode(i);
  }
  observe(i, &obs_[i * obs_dim_]);
}

std::vector<EpisodeReplay> BatchEnv::episodeReplays() const {
  std::vector<EpisodeReplay> out(slots_.size());
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    const Slot& s = slots_[i];
    std::ostringstream rng;
    rng << s.rng_at_episode_start;
    out[i] = {rng.str(), s.episodes - 1, s.actions_flown, s.scenario_seed};
  }
  return out;
}

void BatchEnv::restoreEpisodeReplays(const std::vector<EpisodeReplay>& replays) {
  if (replays.size() != slots_.size())
    throw std::invalid_argument("episode replays for " + std::to_string(replays.size()) + " environments, this env has " +
                                std::to_string(slots_.size()));
  std::vector<std::mt19937_64> generators(replays.size());
  for (std::size_t i = 0; i < replays.size(); ++i) {  // validate everything before changing anything
    std::istringstream in(replays[i].rng_state);
    in >> generators[i];
    if (in.fail()) throw std::invalid_argument("episode replay " + std::to_string(i) + " has no valid generator state");
    if (replays[i].scenario_seed && scenarios_.empty() &&
        (*replays[i].scenario_seed < config_.scenario_seed_low || *replays[i].scenario_seed >= config_.scenario_seed_high))
      throw std::invalid_argument("episode replay " + std::to_string(i) + " has scenario seed " +
                                  std::to_string(*replays[i].scenario_seed) + ", outside the env's seeds");
    if (replays[i].actions.size() % 4 != 0)
      throw std::invalid_argument("episode replay " + std::to_string(i) + " holds " +
                                  std::to_string(replays[i].actions.size()) + " action values, not a multiple of 4");
    for (float a : replays[i].actions)
      if (!std::isfinite(a))
        throw std::invalid_argument("episode replay " + std::to_string(i) + " holds a non-finite action (" +
                                    detail::str(a) + ")");
  }
  replaying_ = true;
  try {
    for (std::size_t i = 0; i < replays.size(); ++i) {
      Slot& s = slots_[i];
      s.rng = generators[i];
      s.episodes = replays[i].episodes_before;
      forced_seed_ = replays[i].scenario_seed;
      beginEpisode(i);
      forced_seed_.reset();
      const std::vector<float>& actions = replays[i].actions;
      for (std::size_t k = 0; k < actions.size(); k += 4) {
        stepOne(i, &actions[k]);
        if (final_mask_[i])
          throw std::invalid_argument("episode replay " + std::to_string(i) + " ended its episode at step " +
                                      std::to_string(k / 4 + 1) + " of " + std::to_string(actions.size() / 4) +
                                      ": it was taken from an env with another terrain or configuration");
      }
      scenario_seeds_[i] = s.scenario_seed;
      final_mask_[i] = terminated_[i] = truncated_[i] = 0;
      rewards_[i] = 0.0f;
      end_status_[i] = 0;
      std::fill_n(&terms_[i * kTermCount], kTermCount, 0.0f);
    }
  } catch (...) {
    replaying_ = false;
    forced_seed_.reset();
    reset(0);  // a consistent env rather than a half-restored one
    throw;
  }
  replaying_ = false;
}

void BatchEnv::step(const float* actions) {
  // Validate every action first, so a bad one changes nothing.
  for (std::size_t i = 0; i < slots_.size(); ++i)
    for (int a = 0; a < 4; ++a)
      if (!std::isfinite(actions[i * 4 + a]))
        throw std::invalid_argument("action of environment " + std::to_string(i) + ", component " +
                                    std::to_string(a) + " is not finite (" + detail::str(actions[i * 4 + a]) + ")");
  parallelFor(
      slots_.size(), [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) stepOne(i, actions + 4 * i);
      },
      16, static_cast<std::size_t>(config_.num_threads));
}

}  // namespace rfppo
