#pragma once
// Point-mass performance of a real aircraft (not in the paper): full and idle thrust, drag and
// lift in the ISA atmosphere, and what they allow at a held speed: the sustained climb angle
// (specific excess power), the steepest descent (idle thrust, speed brakes out) and the load
// factor the wing can pull with a margin to the stall. docs/model.md §2b.

namespace rfppo {

/// ISA troposphere (and the isothermal layer above 11 km).
struct Atmosphere {
  double density_kg_m3;
  double speed_of_sound_m_s;
};
Atmosphere isaAtmosphere(double altitude_m);

/// What the forces give at one speed and altitude (one ISA evaluation), per unit weight.
struct PerformancePoint {
  double excess_sin;     ///< (T_full - D(n = 1)) / W: the sine of the sustained climb
  double induced_sin;    ///< extra drag / W per unit of n^2 - 1 (a turn's or a pull's cost)
  double descent_sin;    ///< (D_brakes(n = 1) - T_idle) / W: the sine of the steepest descent
  double lift_load_factor;  ///< CL_max / stall_lift_margin x q S / W
};

struct PerformanceModel {
  bool enabled = false;               ///< false: the paper's kinematic limits only (Eq 8-9)
  double mass_kg = 1.0;
  double wing_area_m2 = 1.0;
  double zero_lift_drag = 0.02;       ///< CD0 of the drag polar CD = CD0 + K CL^2
  double induced_drag_factor = 0.05;  ///< K
  double speedbrake_drag = 0.0;       ///< extra CD with the speed brakes out
  double max_lift_coefficient = 1.2;  ///< CL_max, clean wing
  double stall_lift_margin = 1.3;     ///< pulls keep CL <= CL_max / margin
  double thrust_sea_level_n = 0.0;    ///< T0 of full thrust T = sigma^m (T0 + T1 M)
  double thrust_mach_slope_n = 0.0;   ///< T1
  double thrust_density_exponent = 1.0;  ///< m
  double idle_thrust_fraction = 0.0;     ///< idle thrust / full thrust
  /// Planned climbs and descents use this share of the excess power (and of the descent's
  /// deficit), so that a real aircraft has authority left to correct errors.
  double planning_margin = 1.0;

  /// Throws std::invalid_argument naming a non-finite or out-of-range value (when enabled).
  void validate() const;
  double weight_n() const;
  /// The forces at this speed and altitude, once (the limits below all come from it).
  PerformancePoint at(double speed_m_s, double altitude_m) const;
  /// Full thrust (N) at this speed and altitude.
  double fullThrust(double speed_m_s, double altitude_m) const;
  /// Drag (N) at this speed, altitude and load factor (lift / weight), speed brakes in or out.
  double drag(double speed_m_s, double altitude_m, double load_factor, bool speedbrakes) const;
  /// Sustained climb angle at the held speed: sin gamma = (T_full - D) / W, clamped to [-1, 1].
  double sustainedClimbAngle(double speed_m_s, double altitude_m, double load_factor = 1.0) const;
  /// Steepest descent at the held speed, as a positive angle: sin = (D_brakes - T_idle) / W.
  double steepestDescentAngle(double speed_m_s, double altitude_m) const;
  /// The load factor the wing gives at CL_max / stall_lift_margin.
  double liftLimitedLoadFactor(double speed_m_s, double altitude_m) const;
};

}  // namespace rfppo
