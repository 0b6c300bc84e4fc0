#pragma once
// Collecting a PPO rollout from the batch environment in one C++ call: observation
// normalisation, the actor and critic forward, Gaussian sampling from given noise, the env
// step, bootstrapping of truncated episodes. Python calls it once per update instead of
// once per step (docs/model.md section 8).
#include <cstddef>
#include <vector>

#include "rfppo/batch_env.hpp"
#include "rfppo/dense_network.hpp"
#include "rfppo/gaussian_policy.hpp"

namespace rfppo {

/// Running mean and variance of observations (the parallel algorithm of Chan et al.), in
/// double; the same statistics as the trainer's Python RunningMeanStd.
struct RunningMeanStd {
  std::vector<double> mean, var;
  double count = 1e-4;
  /// Adds a batch of `rows` observations of mean.size() floats each.
  void update(const float* x, std::size_t rows);
  /// out = clip((x - mean) / sqrt(var + 1e-8), -clip, clip) for `rows` observations.
  void normalize(const float* x, std::size_t rows, double clip, float* out) const;
};

struct RolloutSettings {
  std::size_t steps = 64;      ///< steps per environment and rollout
  double gamma = 0.99;         ///< discount, for bootstrapping truncated episodes
  double reward_scale = 1.0;   ///< rewards are multiplied by this before they are stored
  bool normalize = true;       ///< normalise observations (else they pass through)
  double obs_clip = 10.0;      ///< normalised observations are clipped to [-clip, clip]
  void validate() const;
};

/// One finished episode: its return (unscaled, as the env reports it), length, status, scenario
/// seed (BatchEnv::scenarioSeeds) and the steps the safety filter replaced.
struct EpisodeRecord {
  double episode_return;
  int length;
  int status;
  std::uint64_t scenario_seed;
  int filtered_steps;
};

/// Runs the actor (tanh mean, state-independent log std) and the critic on the batch env for
/// settings.steps steps and fills the buffers (T = steps, N = env.size(), D = observation size,
/// A = 4), like a Python PPO loop over steps would:
///   observations [T, N, D] normalised inputs;  actions [T, N, A] Gaussian samples (the env
///   receives them clipped to [-1, 1]);  log_probs, values, rewards, dones [T, N];
///   next_values [N] = V(observation after the last step); teacher_actions [T, N, A] and
///   teacher_mask [T, N]: the env's teacherActions() / teacherMask() after each step (filter
///   distillation, docs/model.md 6.6).
/// A truncated (not terminated) episode's reward gets gamma * V(final observation) added.
/// `stats` is updated with every observation after the env produced it (before it is used).
class RolloutCollector {
 public:
  RolloutCollector(BatchEnv& env, RolloutSettings settings);
  /// Sets the networks for the next collect(); actor: observation -> A pre-tanh means,
  /// critic: observation -> 1 value; log_std has A entries.
  void setPolicy(DenseNetwork actor, DenseNetwork critic, std::vector<float> log_std);
  /// noise: T x N x A standard normal samples (drawn by the caller, so one seed covers them).
  std::vector<EpisodeRecord> collect(const float* noise, RunningMeanStd& stats);

  const RolloutSettings& settings() const { return settings_; }
  const std::vector<float>& observations() const { return observations_; }
  const std::vector<float>& actions() const { return actions_; }
  const std::vector<float>& logProbs() const { return log_probs_; }
  const std::vector<float>& values() const { return values_; }
  const std::vector<float>& rewards() const { return rewards_; }
  const std::vector<float>& dones() const { return dones_; }
  const std::vector<float>& nextValues() const { return next_values_; }
  const std::vector<float>& teacherActions() const { return teacher_actions_; }
  const std::vector<float>& teacherMask() const { return teacher_mask_; }

 private:
  BatchEnv& env_;
  RolloutSettings settings_;
  GaussianPolicy policy_;
  bool has_policy_ = false;
  std::vector<float> observations_, actions_, log_probs_, values_, rewards_, dones_, next_values_, teacher_actions_,
      teacher_mask_;
  std::vector<float> scratch_, env_actions_, final_rows_, final_normalized_;
};

}  // namespace rfppo
