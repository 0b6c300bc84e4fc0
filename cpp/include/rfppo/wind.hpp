#pragma once
// The air mass a flight flies through (docs/model.md 4.4): a steady wind plus gusts, a random
// process per axis after Dryden's turbulence model (a first-order Gauss-Markov process of the
// given RMS with the correlation time L / V: the aircraft flies through frozen turbulence of
// scale length L). Still air (the default) leaves every flight exactly as without wind.
#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "rfppo/random_process.hpp"

namespace rfppo {

struct Scenario;

/// The gusts' RMS (m/s per axis) of a severity: "none" 0, "light" 1.5, "moderate" 3.0, "severe"
/// 6.4 (read from MIL-F-8785C's exceedance chart near 2000 ft: probabilities 1e-2, 1e-3, 1e-5).
/// Throws std::invalid_argument naming an unknown severity.
double gustSigmaOfSeverity(const std::string& severity);

/// A training episode's wind (EnvConfig wind_max_m_s, wind_gust_sigma_m_s): a steady wind of a speed
/// uniform in [0, max_speed] from a uniform direction, drawn from `seed` alone (the scenario's
/// other draws stay the same), with gusts of RMS `gust_sigma_m_s`. Nothing when both are 0.
void drawTrainingWind(Scenario& scenario, double max_speed_m_s, double gust_sigma_m_s, std::uint64_t seed);

class WindModel {
 public:
  WindModel() = default;
  /// The scenario's wind (wind_east_m_s, wind_north_m_s, gust_sigma_m_s, gust_length_m), its
  /// gusts drawn from a stream of their own (the scenario's seed): the same every flight of it.
  explicit WindModel(const Scenario& scenario);
  /// The wind now (mean + gust; m/s, local frame), kept below 0.85 x the cruise speed.
  const Eigen::Vector3d& now() const { return now_; }
  const Eigen::Vector3d& mean() const { return mean_; }
  bool calm() const { return calm_; }
  /// The gusts dt seconds later.
  void advance(double dt_s);

 private:
  void update();
  Eigen::Vector3d mean_ = Eigen::Vector3d::Zero(), now_ = Eigen::Vector3d::Zero();
  GaussMarkovProcess gust_;
  double cap_ = 0.0;
  bool calm_ = true;
};

}  // namespace rfppo
