#include "rfppo/performance.hpp"

#include <algorithm>
#include <cmath>

#include "validate.hpp"

namespace rfppo {

namespace {
constexpr double kSeaLevelDensity = 1.225;        // kg/m^3
constexpr double kSeaLevelTemperature = 288.15;   // K
constexpr double kLapseRate = 0.0065;             // K/m
constexpr double kTropopause = 11000.0;           // m
constexpr double kGasConstant = 287.05287;        // J/(kg K)
constexpr double kHeatRatio = 1.4;
constexpr double kDensityExponent = 4.2558797;    // g / (R L) - 1
constexpr double kGravityAcceleration = 9.80665;  // m/s^2
}  // namespace

Atmosphere isaAtmosphere(double altitude_m) {
  const double h = std::clamp(altitude_m, -2000.0, 20000.0);
  const double troposphere = std::min(h, kTropopause);
  const double temperature = kSeaLevelTemperature - kLapseRate * troposphere;
  double density = kSeaLevelDensity * std::pow(temperature / kSeaLevelTemperature, kDensityExponent);
  if (h > kTropopause)  // isothermal layer
    density *= std::exp(-kGravityAcceleration * (h - kTropopause) / (kGasConstant * temperature));
  return {density, std::sqrt(kHeatRatio * kGasConstant * temperature)};
}

void PerformanceModel::validate() const {
  if (!enabled) return;
  detail::requireRange(mass_kg, 100.0, 2e6, "performance mass (kg)");
  detail::requireRange(wing_area_m2, 1.0, 5000.0, "performance wing area (m^2)");
  detail::requireRange(zero_lift_drag, 1e-4, 1.0, "performance zero-lift drag CD0");
  detail::requireRange(induced_drag_factor, 0.0, 1.0, "performance induced-drag factor K");
  detail::requireRange(speedbrake_drag, 0.0, 1.0, "performance speed-brake drag");
  detail::requireRange(max_lift_coefficient, 0.1, 5.0, "performance CL_max");
  detail::requireRange(stall_lift_margin, 1.0, 3.0, "performance stall lift margin");
  detail::requireRange(thrust_sea_level_n, 0.0, 1e8, "performance sea-level thrust (N)");
  detail::requireRange(thrust_mach_slope_n, -1e8, 1e8, "performance thrust Mach slope (N)");
  detail::requireRange(thrust_density_exponent, 0.0, 3.0, "performance thrust density exponent");
  detail::requireRange(idle_thrust_fraction, 0.0, 0.5, "performance idle thrust fraction");
  detail::requireRange(planning_margin, 0.1, 1.0, "performance planning margin");
}

double PerformanceModel::weight_n() const { return mass_kg * kGravityAcceleration; }

PerformancePoint PerformanceModel::at(double speed, double altitude) const {
  // ISA and the thrust lapse from one logarithm of the temperature ratio (the troposphere; the
  // general path above it): rho / rho_0 = theta^4.2559, sigma^m = theta^(4.2559 m).
  double sigma, sigma_m, speed_of_sound;
  const double h = std::clamp(altitude, -2000.0, 20000.0);
  if (h <= kTropopause) {
    const double temperature = kSeaLevelTemperature - kLapseRate * h;
    const double log_theta = std::log(temperature / kSeaLevelTemperature);
    sigma = std::exp(kDensityExponent * log_theta);
    sigma_m = std::exp(kDensityExponent * thrust_density_exponent * log_theta);
    speed_of_sound = std::sqrt(kHeatRatio * kGasConstant * temperature);
  } else {
    const Atmosphere air = isaAtmosphere(h);
    sigma = air.density_kg_m3 / kSeaLevelDensity;
    sigma_m = std::pow(sigma, thrust_density_exponent);
    speed_of_sound = air.speed_of_sound_m_s;
  }
  const double thrust = std::max(0.0, sigma_m * (thrust_sea_level_n + thrust_mach_slope_n * speed / speed_of_sound));
  const double weight = weight_n();
  const double q_s = 0.5 * kSeaLevelDensity * sigma * speed * speed * wing_area_m2;
  const double induced = induced_drag_factor * weight / q_s;  // induced drag / W at n = 1
  PerformancePoint p;
  p.excess_sin = (thrust - q_s * zero_lift_drag) / weight - induced;
  p.induced_sin = induced;
  p.descent_sin = (q_s * (zero_lift_drag + speedbrake_drag) - idle_thrust_fraction * thrust) / weight + induced;
  p.lift_load_factor = max_lift_coefficient / stall_lift_margin * q_s / weight;
  return p;
}

double PerformanceModel::fullThrust(double speed, double altitude) const {
  const Atmosphere air = isaAtmosphere(altitude);
  const double sigma = air.density_kg_m3 / kSeaLevelDensity;
  const double mach = speed / air.speed_of_sound_m_s;
  return std::max(0.0, std::pow(sigma, thrust_density_exponent) * (thrust_sea_level_n + thrust_mach_slope_n * mach));
}

double PerformanceModel::drag(double speed, double altitude, double load_factor, bool speedbrakes) const {
  const double q_s = 0.5 * isaAtmosphere(altitude).density_kg_m3 * speed * speed * wing_area_m2;
  const double lift = load_factor * weight_n();
  return q_s * (zero_lift_drag + (speedbrakes ? speedbrake_drag : 0.0)) + induced_drag_factor * lift * lift / q_s;
}

double PerformanceModel::sustainedClimbAngle(double speed, double altitude, double load_factor) const {
  const double excess = (fullThrust(speed, altitude) - drag(speed, altitude, load_factor, false)) / weight_n();
  return std::asin(std::clamp(excess, -1.0, 1.0));
}

double PerformanceModel::steepestDescentAngle(double speed, double altitude) const {
  const double idle = idle_thrust_fraction * fullThrust(speed, altitude);
  return std::asin(std::clamp((drag(speed, altitude, 1.0, true) - idle) / weight_n(), -1.0, 1.0));
}

double PerformanceModel::liftLimitedLoadFactor(double speed, double altitude) const {
  const double q_s = 0.5 * isaAtmosphere(altitude).density_kg_m3 * speed * speed * wing_area_m2;
  return max_lift_coefficient / stall_lift_margin * q_s / weight_n();
}

}  // namespace rfppo
