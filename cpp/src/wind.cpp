#include "rfppo/wind.hpp"

#include <cmath>
#include <random>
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

void drawTrainingWind(Scenario& scenario, double max_speed, double gust_sigma, std::uint64_t seed) {
  if (!(max_speed > 0.0) && !(gust_sigma > 0.0)) return;
  std::mt19937_64 rng(seed ^ 0xC2B2AE3D27D4EB4FULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double speed = max_speed * unit(rng), toward = 2.0 * M_PI * unit(rng);
  scenario.wind_east_m_s = speed * std::cos(toward);
  scenario.wind_north_m_s = speed * std::sin(toward);
  scenario.gust_sigma_m_s = gust_sigma;
}

WindModel::WindModel(const Scenario& s)
    : mean_(s.wind_east_m_s, s.wind_north_m_s, 0.0),
      gust_(Eigen::Vector3d::Constant(s.gust_sigma_m_s), s.gust_length_m / s.aircraft.cruise_speed_m_s,
            s.seed ^ 0x5851F42D4C957F2DULL),
      cap_(0.85 * s.aircraft.cruise_speed_m_s),
      calm_(s.wind_east_m_s == 0.0 && s.wind_north_m_s == 0.0 && s.gust_sigma_m_s == 0.0) {
  update();
}

void WindModel::advance(double dt) {
  if (gust_.off()) return;
  gust_.advance(dt);  // RMS gust_sigma per axis, autocorrelation exp(-|t| / T), T = L / V
  update();
}

void WindModel::update() {
  now_ = mean_ + gust_.value();
  const double speed = now_.norm();
  if (speed > cap_) now_ *= cap_ / speed;
}

}  // namespace rfppo
