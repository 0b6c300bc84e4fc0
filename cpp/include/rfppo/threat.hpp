#pragma once
// Threats: super-ellipsoids (Eq 1) with a fire-control radius R_obs, a warning radius
// R_threaten and an analytic motion model (static, straight, circular, sine, tangent).
#include <Eigen/Core>
#include <limits>
#include <optional>
#include <string>

namespace rfppo {

enum class MotionKind { Static, Straight, Circular, Sine, Tangent };

/// How a threat's centre moves: position(t) = start + offset(t), with offset(0) = 0 except
/// for circular motion, which runs on a given circle. All analytic (position and velocity).
struct Motion {
  MotionKind kind = MotionKind::Static;
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();  ///< straight
  Eigen::Vector2d circle_center_m = Eigen::Vector2d::Zero();  ///< circular
  double radius_m = 0.0;             ///< circular
  double angular_speed_rad_s = 0.0;  ///< circular (counter-clockwise when > 0)
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();  ///< sine/tangent: unit, horizontal
  double amplitude_m = 0.0;  ///< sine/tangent: lateral amplitude
  double period_s = 1.0;     ///< sine/tangent: period of the lateral oscillation
  double speed_m_s = 0.0;    ///< sine/tangent: speed along `direction`
  double max_angle_rad = 1.2;  ///< tangent: phase limit of tan() (< pi/2)

  static Motion still();
  static Motion straight(const Eigen::Vector3d& velocity_m_s);
  static Motion circular(const Eigen::Vector2d& center_m, double radius_m, double angular_speed_rad_s);
  static Motion sine(const Eigen::Vector2d& direction, double amplitude_m, double period_s,
                     double speed_m_s);
  static Motion tangent(const Eigen::Vector2d& direction, double amplitude_m, double period_s,
                        double speed_m_s, double max_angle_rad = 1.2);

  /// Throws std::invalid_argument naming a non-finite or out-of-range parameter.
  void validate() const;
  const char* name() const;
  /// An upper bound of the speed (m/s) over all times.
  double maxSpeed() const;
};

struct Threat {
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();  ///< centre at t = 0
  Eigen::Vector3d semi_axes_m = Eigen::Vector3d::Ones();  ///< a, b, c of Eq 1
  Eigen::Vector3d exponents = Eigen::Vector3d::Ones();    ///< d, e, f of Eq 1 (>= 1)
  double r_obs_m = 1.0;       ///< fire-control radius: closer than this is a hit
  double r_threaten_m = 0.0;  ///< warning band beyond R_obs (Eq 12)
  /// Detection range of the radar at the centre (ours, docs/model.md 2.1): it sees the aircraft
  /// within this distance when the line of sight clears the terrain; 0: no radar.
  double radar_range_m = 0.0;
  /// Where the radar's antenna is: NaN at the centre; else this high (m) above the ground
  /// under the centre (a ground radar's mast), following the terrain as the threat moves.
  double radar_height_m = std::numeric_limits<double>::quiet_NaN();
  Motion motion;

  /// Throws std::invalid_argument naming a non-finite value, non-positive semi-axis or radius.
  void validate() const;
  /// A validated threat; R_obs defaults to the largest semi-axis and R_threat to R_obs.
  static Threat make(const Eigen::Vector3d& center_m, const Eigen::Vector3d& semi_axes_m,
                     const Eigen::Vector3d& exponents, std::optional<double> r_obs_m = std::nullopt,
                     std::optional<double> r_threaten_m = std::nullopt, const Motion& motion = Motion{},
                     double radar_range_m = 0.0,
                     double radar_height_m = std::numeric_limits<double>::quiet_NaN());

  Eigen::Vector3d centerAt(double t_s) const;
  Eigen::Vector3d velocityAt(double t_s) const;
  /// Centre and velocity at t in one evaluation (shares the trigonometry).
  void stateAt(double t_s, Eigen::Vector3d& center, Eigen::Vector3d& velocity) const;
};

}  // namespace rfppo
