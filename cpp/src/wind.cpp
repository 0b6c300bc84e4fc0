#include "rfppo/wind.hpp"

#include <cmath>
#include <stdexcept>

#include "rfppo/scenario.hpp"

namespace rfppo {

double gustSigmaOfSeverity(const std::string& severity) {
  if (severity == "none") return 0.0;
  if (severity == "light") return 1.5;
  if (severity == "moderate") return 3.0;
  if (severity == "severe") return 6.4;
  throw std::invalid_argument("unknown gust severity '" + severity + "' (none, light, moderate, severe)");
}

WindModel::WindModel(const Scenario& s)
    : mean_(s.wind_east_m_s, s.wind_north_m_s, 0.0),
      sigma_(s.gust_sigma_m_s),
      correlation_time_s_(s.gust_length_m / s.aircraft.cruise_speed_m_s),
      cap_(0.85 * s.aircraft.cruise_speed_m_s),
      calm_(s.wind_east_m_s == 0.0 && s.wind_north_m_s == 0.0 && s.gust_sigma_m_s == 0.0),
      rng_(s.seed ^ 0x5851F42D4C957F2DULL) {
  if (sigma_ > 0.0)
    for (int a = 0; a < 3; ++a) gust_[a] = sigma_ * normal_(rng_);  // the stationary distribution
  update();
}

void WindModel::advance(double dt) {
  if (!(sigma_ > 0.0)) return;
  // x' = a x + sigma sqrt(1 - a^2) n: RMS sigma, autocorrelation exp(-|t| / T), T = L / V
  const double a = std::exp(-dt / correlation_time_s_), b = sigma_ * std::sqrt(1.0 - a * a);
  for (int k = 0; k < 3; ++k) gust_[k] = a * gust_[k] + b * normal_(rng_);
  update();
}

void WindModel::update() {
  now_ = mean_ + gust_;
  const double speed = now_.norm();
  if (speed > cap_) now_ *= cap_ / speed;
}

}  // namespace rfppo
