#pragma once
// The PPO policy as it runs outside autograd (paper II.A.2): a Gaussian over the actions whose
// mean is tanh(actor(x)) and whose log std is state-independent, and the critic's value; x is a
// normalised observation. One implementation for the rollouts (rollout.hpp, native and Python)
// and for flying a trained policy (PolicyController; the mean action).
#include <cstddef>
#include <vector>

#include "rfppo/dense_network.hpp"

namespace rfppo {

class GaussianPolicy {
 public:
  /// Throws std::invalid_argument when the networks do not fit `observation_size` inputs, one
  /// log std per actor output and 1 value, or a log std is not finite. The critic may be empty
  /// (acting only).
  GaussianPolicy(DenseNetwork actor, DenseNetwork critic, std::vector<float> log_std, std::size_t observation_size);
  GaussianPolicy() = default;

  std::size_t observationSize() const { return actor_.inputSize(); }
  std::size_t actionSize() const { return log_std_.size(); }
  bool hasCritic() const { return critic_.layerCount() > 0; }
  const DenseNetwork& actor() const { return actor_; }
  /// means[rows, actionSize()] = tanh(actor(x)): the deterministic action.
  void mean(const float* normalized, std::size_t rows, float* means, std::vector<float>& scratch) const;
  /// values[rows] = critic(x).
  void value(const float* normalized, std::size_t rows, float* values, std::vector<float>& scratch) const;
  /// Samples: raw[rows, actionSize()] = mean + std * noise (noise standard normal, given), their log
  /// probabilities, and the values.
  void sample(const float* normalized, std::size_t rows, const float* noise, float* raw, float* log_probs,
              float* values, std::vector<float>& scratch) const;

 private:
  DenseNetwork actor_, critic_;
  std::vector<float> log_std_, std_dev_;
  double log_prob_const_ = 0.0;  ///< -sum(log std) - 4 ln sqrt(2 pi)
};

}  // namespace rfppo
