#include "rfppo/gaussian_policy.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "validate.hpp"

namespace rfppo {

GaussianPolicy::GaussianPolicy(DenseNetwork actor, DenseNetwork critic, std::vector<float> log_std, std::size_t dim)
    : actor_(std::move(actor)), critic_(std::move(critic)), log_std_(std::move(log_std)) {
  if (actor_.layerCount() == 0) throw std::invalid_argument("the actor needs layers");
  if (actor_.inputSize() != dim || (hasCritic() && critic_.inputSize() != dim))
    throw std::invalid_argument("the networks take " + std::to_string(actor_.inputSize()) + " / " +
                                std::to_string(hasCritic() ? critic_.inputSize() : dim) + " inputs, the env observes " +
                                std::to_string(dim));
  if (actor_.outputSize() != log_std_.size())
    throw std::invalid_argument("the actor gives " + std::to_string(actor_.outputSize()) + " outputs for " +
                                std::to_string(log_std_.size()) + " log std values");
  if (hasCritic() && critic_.outputSize() != 1)
    throw std::invalid_argument("the critic gives " + std::to_string(critic_.outputSize()) + " outputs, expected 1");
  const double kLogSqrt2Pi = 0.5 * std::log(2.0 * M_PI);
  double log_std_sum = 0.0;
  for (float v : log_std_) {
    if (!std::isfinite(v)) throw std::invalid_argument("log_std holds a non-finite value (" + detail::str(v) + ")");
    log_std_sum += v;
    std_dev_.push_back(std::exp(v));
  }
  log_prob_const_ = -log_std_sum - static_cast<double>(log_std_.size()) * kLogSqrt2Pi;
}

void GaussianPolicy::mean(const float* normalized, std::size_t rows, float* means, std::vector<float>& scratch) const {
  actor_.forward(normalized, rows, means, scratch);
  for (std::size_t k = 0; k < rows * actionSize(); ++k) means[k] = std::tanh(means[k]);
}

void GaussianPolicy::value(const float* normalized, std::size_t rows, float* values, std::vector<float>& scratch) const {
  if (!hasCritic()) throw std::logic_error("GaussianPolicy::value without a critic");
  critic_.forward(normalized, rows, values, scratch);
}

void GaussianPolicy::sample(const float* normalized, std::size_t rows, const float* noise, float* raw, float* log_probs,
                            float* values, std::vector<float>& scratch) const {
  mean(normalized, rows, raw, scratch);
  value(normalized, rows, values, scratch);
  const std::size_t A = actionSize();
  for (std::size_t i = 0; i < rows; ++i) {
    double squares = 0.0;
    for (std::size_t a = 0; a < A; ++a) {
      const float z = noise[i * A + a];
      raw[i * A + a] = raw[i * A + a] + std_dev_[a] * z;
      squares += static_cast<double>(z) * z;
    }
    log_probs[i] = static_cast<float>(log_prob_const_ - 0.5 * squares);
  }
}

}  // namespace rfppo
