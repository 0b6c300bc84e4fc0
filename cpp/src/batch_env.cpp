#include "rfppo/batch_env.hpp"

#include "rfppo/wind.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "rfppo/parallel.hpp"
#include "validate.hpp"

namespace rfppo {

namespace {
constexpr int kTermCount = BatchEnv::kRewardTerms;
}  // namespace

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
    scenario.perception.track_coast_steps = config_.track_coast_steps;
    scenario.goal_radius_m = config_.goal_radius_m;
    scenario.max_steps = config_.max_steps;
    drawTrainingWind(scenario, config_.wind_max_m_s, config_.wind_gust_sigma_m_s, s.scenario_seed);
  }
  ++s.episodes;
  scenario.site_corridor = scenario.site_corridor || config_.site_corridor;
  scenario.terrain_corridor = (scenario.terrain_corridor || config_.terrain_corridor) && !scenario.site_corridor;
  s.sim = std::make_unique<FlightSimulator>(std::move(scenario), /*record=*/false);
  if (config_.safety_filter) s.sim->setSafetyFilter(config_.safety);
  s.reward = RewardMemory::atStart(*s.sim);
  s.next_key = 0;
  while (s.next_key < config_.key_distances_m.size() && config_.key_distances_m[s.next_key] >= s.reward.initial_distance)
    ++s.next_key;
  std::fill_n(s.previous_action, 4, 0.0f);
  s.ret = 0.0;
  s.length = 0;
  s.filtered_steps = 0;
}

void BatchEnv::observe(std::size_t i, float* out) const {
  const Slot& s = slots_[i];
  buildObservation(*s.sim, config_, s.reward.initial_distance, s.previous_action, out);
}

Reachability BatchEnv::judgeKeyPoints(Slot& s, const AircraftState& st, const FlightSimulator& sim, double d_now,
                                      FlightStatus status) {
  if (status != FlightStatus::Flying || !config_.key_points || !(judge_ || replaying_)) return {};
  while (s.next_key < config_.key_distances_m.size() && d_now <= config_.key_distances_m[s.next_key]) {
    ++s.next_key;
    if (replaying_) continue;  // judged reachable when first flown: the episode went on
    key_checks_.fetch_add(1, std::memory_order_relaxed);
    const Reachability answer = judge_({st, sim.time(), &sim.scenario()});
    if (!answer.reachable) return answer;
  }
  return {};
}

void BatchEnv::stepOne(std::size_t i, const float* action) {
  Slot& s = slots_[i];
  FlightSimulator& sim = *s.sim;
  const Scenario& sc = sim.scenario();
  const RewardConfig& rw = config_.reward;
  // The low-pass of the action (action_smoothing < 1), from the second step on; an episode replay
  // steps with the recorded actions, which are the flown (already smoothed) ones.
  float smoothed[4];
  const bool smooth = config_.action.smoothing < 1.0 && sim.steps() > 0 && !replaying_;
  if (smooth) config_.action.smoothed(s.previous_action, action, smoothed);
  const float* flown = smooth ? smoothed : action;
  const FieldAction fa = config_.action.map(flown);
  // Foresight: the proposal judged by the safety filter's look-ahead before it is flown (only when weighted).
  const double margin = rw.margin_weight > 0.0 ? sim.proposalMargin(fa, config_.safety) : INFINITY;
  const FlightStatus status = sim.step(fa);
  recordAction(i, flown);
  const Reachability key = judgeKeyPoints(s, sim.state(), sim, (sc.goal - sim.state().position).norm(), status);
  RewardTerms t = stepRewardTerms(sim, status, margin, rw, s.reward);
  t.r_rrt = key.reachable ? 0.0 : -std::max(0.0, key.fail_step);  // Alg 2
  const double reward = totalReward(t, rw);  // Eq 10
  float* terms = &terms_[i * kTermCount];
  for (int k = 0; k < kTermCount; ++k) terms[k] = static_cast<float>(t.*kRewardTermTable[k].member);
  endStep(i, status, !key.reachable, reward);
}

void BatchEnv::recordAction(std::size_t i, const float* action) {
  Slot& s = slots_[i];
  const FlightSimulator& sim = *s.sim;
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
}

void BatchEnv::endStep(std::size_t i, FlightStatus status, bool unreachable, double reward) {
  Slot& s = slots_[i];
  const FlightSimulator& sim = *s.sim;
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
