#pragma once
// The RL environment (paper II.A state, II.B action, II.E reward Eq 10-13) as a batch of N
// environments stepped in one call, sharing one terrain. Each environment flies a
// FlightSimulator: the same physics as rfppo.simulate.
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "rfppo/env_config.hpp"
#include "rfppo/episode_replay.hpp"
#include "rfppo/flight.hpp"
#include "rfppo/observation.hpp"
#include "rfppo/reachability.hpp"
#include "rfppo/reward.hpp"
#include "rfppo/reward_assembly.hpp"
#include "rfppo/scenario.hpp"

namespace rfppo {

/// Episode outcome codes (FlightStatus values, plus one for Alg 2).
constexpr int kStatusUnreachable = 100;

class BatchEnv {
 public:
  static constexpr int kRewardTerms = kRewardTermCount;  ///< the terms of kRewardTermTable (reward_terms.hpp)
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
  /// Unweighted terms per environment, in the order of kRewardTermTable (reward_terms.hpp).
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
    RewardMemory reward;                   ///< the reward terms' memory of the start and the last step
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
  /// stepOne's parts: the action flown (previous action, replay, filter-distillation teacher), and
  /// the step's reward, ending and autoreset.
  void recordAction(std::size_t i, const float* action);
  void endStep(std::size_t i, FlightStatus status, bool unreachable, double reward);
  /// Alg 2: asks the judge at every key distance passed this step (none once the episode ended);
  /// the first answer that the goal is unreachable, else reachable.
  Reachability judgeKeyPoints(Slot& slot, const AircraftState& state, const FlightSimulator& sim, double d_now,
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
