#include "rfppo/threat.hpp"

#include <cmath>
#include <stdexcept>

#include "validate.hpp"

namespace rfppo {

using detail::requireFinite;
using detail::requireNonNegative;
using detail::requirePositive;

Motion Motion::still() { return Motion{}; }

Motion Motion::straight(const Eigen::Vector3d& velocity_m_s) {
  Motion m;
  m.kind = MotionKind::Straight;
  m.velocity_m_s = velocity_m_s;
  m.validate();
  return m;
}

Motion Motion::circular(const Eigen::Vector2d& center_m, double radius_m, double angular_speed) {
  Motion m;
  m.kind = MotionKind::Circular;
  m.circle_center_m = center_m;
  m.radius_m = radius_m;
  m.angular_speed_rad_s = angular_speed;
  m.validate();
  return m;
}

namespace {
Motion oscillating(MotionKind kind, const Eigen::Vector2d& direction, double amplitude_m,
                   double period_s, double speed_m_s) {
  Motion m;
  m.kind = kind;
  m.direction = direction;
  m.amplitude_m = amplitude_m;
  m.period_s = period_s;
  m.speed_m_s = speed_m_s;
  return m;
}
}  // namespace

Motion Motion::sine(const Eigen::Vector2d& direction, double amplitude_m, double period_s,
                    double speed_m_s) {
  Motion m = oscillating(MotionKind::Sine, direction, amplitude_m, period_s, speed_m_s);
  m.validate();
  m.direction.normalize();
  return m;
}

Motion Motion::tangent(const Eigen::Vector2d& direction, double amplitude_m, double period_s,
                       double speed_m_s, double max_angle_rad) {
  Motion m = oscillating(MotionKind::Tangent, direction, amplitude_m, period_s, speed_m_s);
  m.max_angle_rad = max_angle_rad;
  m.validate();
  m.direction.normalize();
  return m;
}

const char* Motion::name() const {
  switch (kind) {
    case MotionKind::Static: return "static";
    case MotionKind::Straight: return "straight";
    case MotionKind::Circular: return "circular";
    case MotionKind::Sine: return "sine";
    case MotionKind::Tangent: return "tangent";
  }
  return "?";
}

double Motion::maxSpeed() const {
  switch (kind) {
    case MotionKind::Static: return 0.0;
    case MotionKind::Straight: return velocity_m_s.norm();
    case MotionKind::Circular: return std::abs(radius_m * angular_speed_rad_s);
    case MotionKind::Sine:
    case MotionKind::Tangent: {
      const double omega = 2.0 * M_PI / period_s;
      double lateral = amplitude_m * omega;  // sine: A w
      if (kind == MotionKind::Tangent) {
        const double c = std::cos(max_angle_rad);
        lateral = amplitude_m / std::tan(max_angle_rad) * max_angle_rad * omega / (c * c);
      }
      return std::hypot(speed_m_s, lateral);
    }
  }
  return 0.0;
}

void Motion::validate() const {
  switch (kind) {
    case MotionKind::Static: return;
    case MotionKind::Straight: requireFinite(velocity_m_s, "straight motion velocity"); return;
    case MotionKind::Circular:
      requireFinite(circle_center_m.x(), "circular motion centre x");
      requireFinite(circle_center_m.y(), "circular motion centre y");
      requirePositive(radius_m, "circular motion radius");
      requireFinite(angular_speed_rad_s, "circular motion angular speed");
      return;
    case MotionKind::Sine:
    case MotionKind::Tangent: {
      const std::string what = std::string(name()) + " motion ";
      if (!direction.allFinite() || direction.norm() < 1e-12)
        throw std::invalid_argument(what + "direction must be a finite non-zero vector");
      requireNonNegative(amplitude_m, what + "amplitude");
      requirePositive(period_s, what + "period");
      requireNonNegative(speed_m_s, what + "speed");
      if (kind == MotionKind::Tangent && !(max_angle_rad > 0 && max_angle_rad < 1.5))
        throw std::invalid_argument(what + "max_angle must lie in (0, 1.5) rad, got " +
                                    detail::str(max_angle_rad));
      return;
    }
  }
}

Threat Threat::make(const Eigen::Vector3d& center_m, const Eigen::Vector3d& semi_axes_m, const Eigen::Vector3d& exponents,
                    std::optional<double> r_obs_m, std::optional<double> r_threaten_m, const Motion& motion, double radar_range_m,
                    double radar_height_m) {
  Threat t;
  t.center_m = center_m;
  t.semi_axes_m = semi_axes_m;
  t.exponents = exponents;
  t.r_obs_m = r_obs_m.value_or(semi_axes_m.maxCoeff());
  t.r_threaten_m = r_threaten_m.value_or(t.r_obs_m);
  t.motion = motion;
  t.radar_range_m = radar_range_m;
  t.radar_height_m = radar_height_m;
  t.validate();
  return t;
}

void Threat::validate() const {
  requireFinite(center_m, "threat centre");
  for (int i = 0; i < 3; ++i) {
    requirePositive(semi_axes_m[i], std::string("threat semi-axis ") + "abc"[i]);
    if (!(exponents[i] >= 1.0) || !std::isfinite(exponents[i]) || exponents[i] > 50.0)
      throw std::invalid_argument(std::string("threat exponent ") + "def"[i] +
                                  " must lie in [1, 50], got " + detail::str(exponents[i]));
  }
  requirePositive(r_obs_m, "threat r_obs");
  requireNonNegative(r_threaten_m, "threat r_threat");
  requireNonNegative(radar_range_m, "threat radar_range");
  if (radar_range_m > 1e6) throw std::invalid_argument("threat radar_range " + detail::str(radar_range_m) + " m exceeds 1000 km");
  if (!std::isnan(radar_height_m) && !(radar_height_m >= 0.0 && radar_height_m <= 1e5))
    throw std::invalid_argument("threat radar_height must be NaN (at the centre) or lie in [0, 100000] m, got " +
                                detail::str(radar_height_m));
  motion.validate();
}

void Threat::stateAt(double t, Eigen::Vector3d& center, Eigen::Vector3d& velocity) const {
  const Motion& m = motion;
  switch (m.kind) {
    case MotionKind::Static:
      center = center_m;
      velocity.setZero();
      return;
    case MotionKind::Straight:
      center = center_m + m.velocity_m_s * t;
      velocity = m.velocity_m_s;
      return;
    case MotionKind::Circular: {
      // phase = phase0 + w t with phase0 the angle of the start around the circle's centre:
      // cos/sin by the angle-sum formulas (no atan2).
      const Eigen::Vector2d rel = center_m.head<2>() - m.circle_center_m;
      const double r = rel.norm();
      const double c0 = r > 0 ? rel.x() / r : 1.0, s0 = r > 0 ? rel.y() / r : 0.0;
      const double cw = std::cos(m.angular_speed_rad_s * t), sw = std::sin(m.angular_speed_rad_s * t);
      const double c = c0 * cw - s0 * sw, s = s0 * cw + c0 * sw;
      center = {m.circle_center_m.x() + m.radius_m * c, m.circle_center_m.y() + m.radius_m * s, center_m.z()};
      const double speed = m.radius_m * m.angular_speed_rad_s;
      velocity = {-speed * s, speed * c, 0.0};
      return;
    }
    case MotionKind::Sine:
    case MotionKind::Tangent: {
      const Eigen::Vector2d along = m.direction;
      const Eigen::Vector2d lateral(-along.y(), along.x());
      const double omega = 2.0 * M_PI / m.period_s;
      const double sp = std::sin(omega * t), cp = std::cos(omega * t);
      double offset, rate;
      if (m.kind == MotionKind::Sine) {
        offset = m.amplitude_m * sp;
        rate = m.amplitude_m * omega * cp;
      } else {
        const double scale = m.amplitude_m / std::tan(m.max_angle_rad);
        const double phi = m.max_angle_rad * sp;
        const double c = std::cos(phi);
        offset = scale * std::sin(phi) / c;
        rate = scale * m.max_angle_rad * omega * cp / (c * c);
      }
      const Eigen::Vector2d xy = center_m.head<2>() + along * (m.speed_m_s * t) + lateral * offset;
      const Eigen::Vector2d v = along * m.speed_m_s + lateral * rate;
      center = {xy.x(), xy.y(), center_m.z()};
      velocity = {v.x(), v.y(), 0.0};
      return;
    }
  }
}

Eigen::Vector3d Threat::centerAt(double t) const {
  Eigen::Vector3d c, v;
  stateAt(t, c, v);
  return c;
}

Eigen::Vector3d Threat::velocityAt(double t) const {
  Eigen::Vector3d c, v;
  stateAt(t, c, v);
  return v;
}

}  // namespace rfppo
