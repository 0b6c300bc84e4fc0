#pragma once
// A first-order Gauss-Markov process per axis (internal to the wind's gusts and the navigation
// error): x' = a x + sigma sqrt(1 - a^2) n with a = exp(-dt / T): stationary, RMS sigma per
// axis, autocorrelation exp(-|t| / T). Started from its stationary distribution.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>

namespace rfppo {

class GaussMarkovProcess {
 public:
  GaussMarkovProcess() = default;
  GaussMarkovProcess(const Eigen::Vector3d& sigma, double correlation_time_s, std::uint64_t seed)
      : sigma_(sigma), correlation_time_s_(correlation_time_s), rng_(seed) {
    for (int a = 0; a < 3; ++a) value_[a] = sigma_[a] > 0.0 ? sigma_[a] * normal_(rng_) : 0.0;
  }
  const Eigen::Vector3d& value() const { return value_; }
  bool off() const { return !(sigma_.maxCoeff() > 0.0); }
  void advance(double dt_s) {
    if (off()) return;
    const double a = std::exp(-dt_s / correlation_time_s_), b = std::sqrt(1.0 - a * a);
    for (int k = 0; k < 3; ++k) value_[k] = a * value_[k] + sigma_[k] * b * normal_(rng_);
  }

 private:
  Eigen::Vector3d sigma_ = Eigen::Vector3d::Zero(), value_ = Eigen::Vector3d::Zero();
  double correlation_time_s_ = 1.0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
};

}  // namespace rfppo
