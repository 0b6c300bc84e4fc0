#pragma once
// The RL environment (paper II.A state, II.B action, II.E reward Eq 10-13) as a batch of N
// environments stepped in one call, sharing one terrain. Each environment flies a
// FlightSimulator: the same physics as rfppo.simulate.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "rfppo/flight.hpp"
#include "rfppo/reward.hpp"
#include "rfppo/scenario.hpp"

namespace rfppo {

/// Maps a in [-1, 1]^4 to (beta, rho, sigma, theta); a = 0 gives the centre (the IFDS
/// baseline's parameters). beta, rho, sigma: centre * exp(a * log_span); theta: centre + a * span.
struct ActionMap {
  double beta = FieldAction{}.beta, rho = FieldAction{}.rho, sigma = FieldAction{}.sigma, theta = FieldAction{}.theta;
  double beta_log_span = 1.0986122886681098;   ///< ln 3: beta in [1/3, 3]
  double rho_log_span = 1.6094379124341003;    ///< ln 5: rho in [0.12, 3]
  double sigma_log_span = 1.6094379124341003;  ///< ln 5: sigma in [0.16, 4]
  double theta_span = 3.141592653589793;       ///< theta in [1.1 - pi, 1.1 + pi]
  /// Clips each component to [-1, 1]; throws std::invalid_argument on NaN/inf.
  FieldAction map(const float* a) const;
  /// The inverse of map: the action in [-1, 1]^4 that maps to `field` (each component clipped
  /// to [-1, 1] when `field` lies outside the mapped ranges); throws std::invalid_argument for a
  /// non-finite or non-positive beta/rho/sigma, or a non-finite theta.
  void unmap(const FieldAction& field, float out[4]) const;
};

struct EnvConfig {
  RewardConfig reward;
  ActionMap action;
  int threat_slots = 4;                  ///< nearest perceived threats in the observation
  double threat_scale_m = 10000.0;       ///< normalisation of threat vectors
  double distance_scale_m = 100000.0;    ///< normalisation of start/goal vectors
  double height_scale_m = 1000.0;        ///< normalisation of heights
  std::vector<double> profile_ahead_m = {500.0, 1000.0, 2000.0, 4000.0, 8000.0};
  bool key_points = true;                ///< Alg 2 reachability checks (when a judge is set)
  std::vector<double> key_distances_m = {90e3, 75e3, 60e3, 45e3, 30e3, 15e3};
  // Applied to generated scenarios:
  std::string aircraft = "paper";        ///< aircraft preset (aircraftPreset)
  std::string ground_field = "paper";    ///< the scenarios' ground field (parseGroundField)
  /// The look-ahead ground field's constants for the env's scenarios (docs/model.md 3.2; IFDS's
  /// FieldConfig defaults are 500 m and 1: these smoother ones were measured for the policy)
  double lookahead_slope_baseline_m = 750.0;
  double lookahead_ground_gain = 2.0;
  /// The map-edge deflection of the env's scenarios' field (FluidFieldConfig::edge_margin_m; 0: off)
  double edge_margin_m = 0.0;
  double sensor_range_m = 10000.0;
  double dropout_probability = 0.05;
  double goal_radius_m = 1500.0;
  std::size_t max_steps = 0;             ///< 0: the scenario's default limit
  PaperScenarioConfig generator;
  /// Generated scenarios use seeds drawn uniformly from [low, high): by default the training
  /// seeds (validation: 900 000 - 999 999; test: from 1 000 000).
  std::uint64_t scenario_seed_low = 0, scenario_seed_high = 900'000;
  /// false: each episode draws a scenario (from the list, or a seed from the range) at random;
  /// true: environment i's j-th episode takes number (i + j * num_envs) mod count of the list, or
  /// seed low + that mod (high - low) (for evaluation: one env per scenario, in order).
  bool sequential_scenarios = false;
  /// Hard-scenario replay (docs/model.md 6.7): the probability that a generated episode takes
  /// its seed from the list set by BatchEnv::setHardScenarioSeeds (the trainer's recent
  /// hard episodes) instead of the uniform draw; 0: off (and no extra draw: flights as before).
  /// Ignored with sequential_scenarios or a scenario list.
  double hard_replay_probability = 0.0;
  int num_threads = 1;                   ///< threads per batch step
  /// Every environment's flight behind the look-ahead safety filter (docs/model.md 5.1).
  bool safety_filter = false;
  SafetyFilterConfig safety;
  /// Three more observations: the safety filter's look-ahead margins of keeping the previous
  /// action and of breaking left / right (foresightMargins, docs/model.md 6.4), in km.
  bool foresight_observation = false;
  /// Three more observations: how far the map (the DEM the aircraft carries) reaches ahead, to
  /// the left and to the right of the track, in units of 10 km (docs/model.md 6.6).
  bool edge_observation = false;
  /// Throws std::invalid_argument naming a setting outside its range (envConfigSettings()),
  /// or seeds with low >= high.
  void validate() const;
  std::size_t observationSize() const;
};

/// `field` with the ground field and its look-ahead constants of the env a policy was trained in:
/// a policy flies the field it learned (the env's scenarios, rfppo-plan, simulate).
FluidFieldConfig trainedField(const EnvConfig& config, FluidFieldConfig field);

/// The schema of EnvConfig: every setting's name (as Python spells it), unit, range and meaning.
const SettingTable<EnvConfig>& envConfigSettings();

/// The observation of paper II.A (layout in docs/model.md section 6) for a flight in progress:
/// the one code path of the environment and of policy controllers flying rfppo.simulate.
/// `out` holds config.observationSize() floats.
void buildObservation(const FlightSimulator& sim, const EnvConfig& config, double initial_distance,
                      const float previous_action[4], float* out);

/// Key-point reachability check (Alg 2): from the state, can the goal be reached? When not,
/// `fail_step` is the predicted number of steps until failure (the reward is -fail_step).
struct ReachabilityQuery {
  AircraftState state;
  double time_s;
  const Scenario* scenario;
};
struct ReachabilityAnswer {
  bool reachable = true;
  double fail_step = 0.0;
};
using ReachabilityJudge = std::function<ReachabilityAnswer(const ReachabilityQuery&)>;

/// What resumes one environment's episode in progress exactly, for training checkpoints: the
/// environment's scenario generator state before the episode's scenario was drawn, the number
/// of episodes begun before it, and the actions flown since. A flight is a deterministic
/// function of its scenario and actions, so replaying them rebuilds every state.
struct EpisodeReplay {
  std::string rng_state;        ///< std::mt19937_64 in its standard text form
  std::uint64_t episodes_before = 0;
  std::vector<float> actions;   ///< steps x 4, as the environment received them (clamped)
  /// The episode's scenario seed (BatchEnv::scenarioSeeds), taken over the draw on restore: with
  /// hard-scenario replay the draw depends on the replay list, which has changed since.
  std::optional<std::uint64_t> scenario_seed;
};

/// Episode outcome codes (FlightStatus values, plus one for Alg 2).
constexpr int kStatusUnreachable = 100;

class BatchEnv {
 public:
  static constexpr int kRewardTerms = 10;  ///< r_h, r_obs, r_p, r_rrt, r_terminal, r_shaping, r_band, r_exposure, r_margin, r_shield
  /// N environments on one terrain. Episodes come from the paper generator, or, when
  /// `scenarios` is not empty, from that list (drawn at random per episode).
  BatchEnv(std::shared_ptr<const Terrain> terrain, std::size_t num_envs, EnvConfig config,
           std::vector<Scenario> scenarios = {});

  std::size_t size() const { return slots_.size(); }
  std::size_t observationSize() const { return obs_dim_; }
  const EnvConfig& config() const { return config_; }

  /// Resets every environment; environment i draws its episodes from seed + i.
  void reset(std::uint64_t seed);
  /// Resets environment i with its own seed.
  void resetOne(std::size_t i, std::uint64_t seed);
  /// One step of every environment with actions (N x 4, row-major, in [-1, 1]). Environments
  /// whose episode ends are reset in the same step (autoreset "same-step"): their final
  /// observation is in finalObservations() and finalMask() is set.
  void step(const float* actions);

  void setJudge(ReachabilityJudge judge) { judge_ = std::move(judge); }

  /// Every environment's episode in progress (see EpisodeReplay).
  std::vector<EpisodeReplay> episodeReplays() const;
  /// Rebuilds every environment's episode in progress from episodeReplays() of an env with the
  /// same terrain, configuration and size: the same observations, rewards and later steps as the
  /// env they were taken from. Key points passed during the replay are not judged again (the
  /// episode went on, so they were reachable). Throws std::invalid_argument on a size mismatch,
  /// a bad generator state or a non-finite action (nothing changed), or when a replay ends its
  /// episode early (the env is then reset with seed 0).
  void restoreEpisodeReplays(const std::vector<EpisodeReplay>& replays);

  // Buffers of the last reset/step (rows per environment).
  const std::vector<float>& observations() const { return obs_; }
  const std::vector<float>& finalObservations() const { return final_obs_; }
  const std::vector<std::uint8_t>& finalMask() const { return final_mask_; }
  const std::vector<float>& rewards() const { return rewards_; }
  const std::vector<std::uint8_t>& terminated() const { return terminated_; }
  const std::vector<std::uint8_t>& truncated() const { return truncated_; }
  /// Unweighted terms per environment: r_h, r_obs, r_p, r_rrt, r_terminal, r_shaping, r_band, r_exposure,
  /// r_margin, r_shield.
  const std::vector<float>& rewardTerms() const { return terms_; }
  /// Status of the episode that ended this step (FlightStatus / kStatusUnreachable; 0 if none).
  const std::vector<int>& endStatus() const { return end_status_; }
  /// Per environment: the seed of the generated scenario of the episode that ended this step
  /// (where endStatus() is set), else of the running episode; for a scenario list, its index.
  const std::vector<std::uint64_t>& scenarioSeeds() const { return scenario_seeds_; }
  /// Hard-scenario replay (EnvConfig::hard_replay_probability): the seeds a generated episode
  /// draws from with that probability. Throws std::invalid_argument naming a seed outside
  /// [scenario_seed_low, scenario_seed_high) (nothing changed).
  void setHardScenarioSeeds(std::vector<std::uint64_t> seeds);
  const std::vector<std::uint64_t>& hardScenarioSeeds() const { return hard_seeds_; }
  /// Filter distillation (docs/model.md 6.6): per environment, 4 values, the action in [-1, 1]^4
  /// whose field the safety filter flew this step instead of the proposal (ActionMap::unmap),
  /// and 1 in teacherMask(); the proposal (clipped) and 0 when the filter kept it, was off, or
  /// flew a constant heading (no action expresses it).
  const std::vector<float>& teacherActions() const { return teacher_actions_; }
  const std::vector<float>& teacherMask() const { return teacher_mask_; }
  const std::vector<double>& episodeReturns() const { return episode_return_; }
  const std::vector<int>& episodeLengths() const { return episode_length_; }
  /// How many steps of the episode that ended this step the safety filter replaced (0 without it).
  const std::vector<int>& episodeFilteredSteps() const { return episode_filtered_; }
  /// The running episode's scenario and state (for inspection and evaluation).
  const FlightSimulator& simulator(std::size_t i) const { return *slots_.at(i).sim; }
  std::size_t keyPointChecks() const { return key_checks_; }

 private:
  struct Slot {
    std::unique_ptr<FlightSimulator> sim;
    std::mt19937_64 rng;
    std::mt19937_64 rng_at_episode_start;  ///< rng before the running episode's draw
    std::vector<float> actions_flown;      ///< the running episode's actions (4 per step)
    double initial_distance = 1.0;
    double previous_distance = 0.0;
    Eigen::Vector3d previous_direction = Eigen::Vector3d::UnitX();
    double previous_track = 0.0, previous_climb = 0.0;
    std::size_t next_key = 0;
    std::size_t episodes = 0;  ///< episodes begun since the last reset
    std::uint64_t scenario_seed = 0;  ///< the running episode's (scenarioSeeds())
    float previous_action[4] = {0, 0, 0, 0};
    double ret = 0.0;
    int length = 0;
    int filtered_steps = 0;  ///< steps of the running episode the safety filter replaced
  };
  void beginEpisode(std::size_t i);
  void observe(std::size_t i, float* out) const;
  void stepOne(std::size_t i, const float* action);
  struct KeyPointVerdict {
    bool unreachable = false;
    double r_rrt = 0.0;  ///< -fail_step when unreachable
  };
  /// Alg 2: asks the judge at every key distance passed this step (none once the episode ended).
  KeyPointVerdict judgeKeyPoints(Slot& slot, const AircraftState& state, const FlightSimulator& sim, double d_now,
                                 FlightStatus status);

  std::shared_ptr<const Terrain> terrain_;
  EnvConfig config_;
  std::unique_ptr<PaperScenarioGenerator> generator_;
  AircraftConfig aircraft_;  ///< config_.aircraft's preset, flown by generated scenarios
  std::vector<Scenario> scenarios_;
  std::vector<Slot> slots_;
  std::size_t obs_dim_;
  std::vector<float> obs_, final_obs_, rewards_, terms_, teacher_actions_, teacher_mask_;
  std::vector<std::uint8_t> final_mask_, terminated_, truncated_;
  std::vector<int> end_status_;
  std::vector<std::uint64_t> scenario_seeds_, hard_seeds_;
  std::optional<std::uint64_t> forced_seed_;  ///< restoreEpisodeReplays: the replayed episode's seed
  std::vector<double> episode_return_;
  std::vector<int> episode_length_, episode_filtered_;
  ReachabilityJudge judge_;
  bool replaying_ = false;  ///< restoreEpisodeReplays() in progress: key points are not judged
  std::atomic<std::size_t> key_checks_{0};
};

}  // namespace rfppo
