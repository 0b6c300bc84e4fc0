#pragma once
// The aircraft: limits and the kinematic correction of Eq 8-9, which turns the field's
// unrestricted next point into a flyable one, plus a ground-safety rule.
#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "rfppo/config_table.hpp"
#include "rfppo/performance.hpp"
#include "rfppo/terrain.hpp"

namespace rfppo {

struct ThreatSample;  // fluid_field.hpp: a threat's super-ellipsoid at one time

constexpr double kGravity = 9.80665;  // m/s^2

/// The climb-angle limits at one altitude (one evaluation of the forces under the performance
/// model; the paper's constants otherwise).
struct AltitudeLimits {
  double dive_rad;             ///< steepest dive (positive)
  double pull_up_load_factor;  ///< n_z,max of Eq 9 (with the wing's lift limit)
  double push_over_load_factor;  ///< n_z,min of Eq 9
  double max_climb_rad;        ///< the cap (max_climb_rad)
  bool performance = false;
  double excess_sin = 0.0, induced_sin = 0.0, margin = 1.0;  ///< performance model only
  /// The largest climb angle at this load factor (1 / cos bank in a turn).
  double climbRad(double load_factor = 1.0) const;
  /// Eq 9's climb-angle rate bounds at climb angle gamma.
  double climbRateUp(double gamma, double speed_m_s) const;
  double climbRateDown(double gamma, double speed_m_s) const;
};

struct AircraftConfig {
  std::string preset = "paper";  ///< the preset it was made from (aircraftPreset), or "custom"
  double cruise_speed_m_s = 150.0;
  double max_bank_rad = 0.7853981633974483;      ///< 45 deg -> R_min = v^2 / (g tan(phi))
  double max_climb_rad = 0.4363323129985824;     ///< +25 deg (paper)
  double max_dive_rad = 0.4363323129985824;      ///< -25 deg (paper)
  double max_load_factor = 2.5;  ///< n_z upper bound in Eq 9: climb-angle rate g (n_z - cos) / V
  double min_load_factor = 0.0;  ///< n_z lower bound (push-over)
  double min_clearance_m = 100.0;  ///< ground-safety rule keeps at least this above ground
  double safety_horizon_s = 30.0;  ///< how far ahead the ground-safety rule looks
  /// Bank-angle rate limit (rad/s) between consecutive steps of a flight; 0: none (the paper).
  double max_roll_rate_rad_s = 0.0;
  /// The ground-safety rule also keeps a turning escape (climbing at the limit, turning at the
  /// largest bank left or right) and steers into it when no straight escape is left
  /// (docs/model.md 4); off: the straight escape only (the paper preset).
  bool turning_escape = false;
  /// Thrust, drag and lift (docs/model.md 2b); disabled: the paper's kinematic limits above.
  PerformanceModel performance;
  /// The wind the aircraft flies in (m/s, local frame x east, y north, z up): not a setting of
  /// the aircraft but of the air mass, set from the scenario's wind (wind.hpp) each step. The
  /// track and climb angles of AircraftState are then air-relative (heading and air-path angle),
  /// every limit is the air-relative one, and each step drifts wind x dt (flyStep). Zero: still
  /// air, exactly the model without wind.
  Eigen::Vector3d wind_m_s = Eigen::Vector3d::Zero();

  /// Throws std::invalid_argument naming a non-finite or out-of-range value.
  void validate() const;
  /// The climb limits at this altitude, computed once.
  AltitudeLimits limitsAt(double altitude_m) const;
  /// The largest climb angle at this altitude and load factor: max_climb_rad, and with the
  /// performance model also the planned share of the sustained climb at cruise speed.
  double climbAngleLimit(double altitude_m, double load_factor = 1.0) const;
  /// The steepest dive angle (positive) at this altitude: max_dive_rad, and with the
  /// performance model also the planned share of the steepest descent (idle, speed brakes).
  double diveAngleLimit(double altitude_m) const;
  /// Minimum turn radius R = v^2 / (g tan(phi_max)).
  double minTurnRadius() const;
  /// Largest heading rate, v / R_min (rad/s).
  double maxTurnRate() const;
  /// Bounds of the climb-angle rate at climb angle gamma (Eq 9: g (n_z - cos gamma) / V); with
  /// the performance model n_z,max is also held below the wing's lift limit at that altitude.
  double maxClimbRateUp(double gamma, double altitude_m = 0.0) const;
  double maxClimbRateDown(double gamma, double altitude_m = 0.0) const;
};

/// The named aircraft: "paper" (the paper's kinematic model, Eq 8-9), "large-transport"
/// (Boeing 747 class) and "medium-transport" (C-130 class), numbers in docs/model.md 2b.
/// Throws std::invalid_argument naming an unknown preset and listing the known ones.
AircraftConfig aircraftPreset(const std::string& name);
const std::vector<std::string>& aircraftPresetNames();

/// The schema of the limits an aircraft is built from by name (Python's Aircraft(...)): each
/// name with its unit (degrees where it says so), range (the one AircraftConfig::validate()
/// checks; a test keeps them equal) and meaning. The presets set the rest.
const SettingTable<AircraftConfig>& aircraftSettings();
/// The preset name of an aircraft built from aircraftSettings(): "paper" when every one of them
/// holds the paper's value (AircraftConfig{}), else "custom".
std::string presetNameOf(const AircraftConfig& aircraft);
/// The level-turn radius v^2 / (g tan bank) (m); throws std::invalid_argument unless speed > 0
/// and 0 < bank < 90 deg.
double levelTurnRadius(double speed_m_s, double bank_rad);

/// Kinematic state: position, track angle chi (rad, from +x toward +y) and climb angle gamma.
struct AircraftState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double track_rad = 0.0;
  double climb_rad = 0.0;
};

struct CorrectionResult {
  AircraftState next;
  double turn_rad = 0.0;       ///< heading change applied this step
  bool climb_limited = false;  ///< the desired climb exceeded a limit
  bool turn_limited = false;   ///< the desired turn exceeded the turn-rate limit
  bool ground_safety = false;  ///< the ground-safety rule raised the climb angle (or steered)
};

/// Eq 8 inverted: the track and climb angles that would take the aircraft from `state` straight
/// to `unrestricted_next` (the current ones where the point is the aircraft's own).
struct DesiredAngles {
  double track_rad, climb_rad;
};
DesiredAngles desiredAngles(const AircraftState& state, const Eigen::Vector3d& unrestricted_next);

/// Eq 8's turn limit: the heading change toward `desired_track_rad`, clamped to
/// |d chi| <= (v / R_min) dt with R_min = v^2 / (g tan(phi_max)); `limited` when it was clamped.
struct LimitedAngle {
  double value_rad;
  bool limited;
};
/// The heading changes one step may make: within the turn-rate limit and, with
/// `previous_turn_rate_rad_s` (the last step's; NaN: unknown) and a max_roll_rate, a bank within
/// max_roll_rate x dt of the last step's (tan(bank) = V chi_dot / g). Every manoeuvre of a step
/// takes its turn from here (the correction, the obstacle guard).
struct TurnRange {
  double lo_rad, hi_rad;
};
TurnRange turnRange(double dt_s, const AircraftConfig& aircraft,
                    double previous_turn_rate_rad_s = std::numeric_limits<double>::quiet_NaN());

/// With `previous_turn_rate_rad_s` (the last step's) and a max_roll_rate, the bank of the turn
/// moves at most max_roll_rate x dt from the last step's bank (tan(bank) = V chi_dot / g).
LimitedAngle limitTurn(const AircraftState& state, double desired_track_rad, double dt_s, const AircraftConfig& aircraft,
                       double previous_turn_rate_rad_s = std::numeric_limits<double>::quiet_NaN());

/// Eq 9's climb limits over one step: the largest climb angle reachable from `state`, within
/// +max_climb and the climb-angle rate g (n_z,max - cos gamma) / V (and the smallest, with
/// -max_dive and n_z,min).
/// `load_factor` is the turn's (1 / cos bank), which costs climb under the performance model.
double climbCeiling(const AircraftState& state, double dt_s, const AircraftConfig& aircraft, double load_factor = 1.0);
double climbFloor(const AircraftState& state, double dt_s, const AircraftConfig& aircraft);

/// Eq 8-9 forward over one step: constant turn rate, the climb angle moving linearly from the
/// current to `new_climb_rad` (the segment's flight-path angle is their mean), at `speed_m_s`.
AircraftState integrateStep(const AircraftState& state, double turn_rad, double new_climb_rad, double dt_s,
                            double speed_m_s);

/// True for still air: every component exactly 0 (the model without wind, bit for bit).
inline bool stillAir(const Eigen::Vector3d& wind_m_s) {
  return wind_m_s.x() == 0.0 && wind_m_s.y() == 0.0 && wind_m_s.z() == 0.0;
}

/// One step through the air mass: integrateStep at cruise speed (air-relative), then the drift
/// aircraft.wind_m_s x dt. Every manoeuvre flies its steps with this (the correction, the
/// ground-safety escapes, the obstacle guard, MD-RRT*'s edges, the safety filter's look-ahead).
AircraftState flyStep(const AircraftState& state, double turn_rad, double new_climb_rad, double dt_s,
                      const AircraftConfig& aircraft);

/// In wind, the point the air velocity must aim at for the ground track to head for
/// `unrestricted_next` (the wind triangle: ground velocity g d = air velocity a + wind with
/// |a| = the cruise speed); `unrestricted_next` itself in still air, or where no air velocity of
/// that speed makes good that direction (a wind as fast as the aircraft).
Eigen::Vector3d airTarget(const AircraftState& state, const Eigen::Vector3d& unrestricted_next, double dt_s,
                          const AircraftConfig& aircraft);

/// Eq 8-9: from the current state and the unrestricted next point P + u_bar dt, recover the
/// desired track and climb angles (desiredAngles), clamp them to the turn, climb and climb-rate
/// limits (limitTurn, climbCeiling / climbFloor), and integrate forward at cruise speed
/// (integrateStep): the restricted next point. The ground-safety rule (docs/model.md) then
/// raises the climb angle, within the limits, when the escape manoeuvre from the new state
/// would not clear the terrain ahead.
/// `static_obstacles` (the obstacle guard's, docs/model.md 4.3; null or empty: none): an escape
/// counts only when it also keeps out of every one of them, so the rule never keeps a way out
/// over the terrain that the guard must then refuse.
CorrectionResult kinematicCorrection(const AircraftState& state,
                                     const Eigen::Vector3d& unrestricted_next, double dt_s,
                                     const AircraftConfig& aircraft, const Terrain* terrain,
                                     double previous_turn_rate_rad_s = std::numeric_limits<double>::quiet_NaN(),
                                     const std::vector<ThreatSample>* static_obstacles = nullptr);

/// Eq 8 forward: the horizontal arc flown at horizontal speed v_h with heading change dchi.
Eigen::Vector2d horizontalArcStep(double track_rad, double turn_rad, double horizontal_distance_m);

/// True when the escape manoeuvre from `state` (straight along its track, pulling up at the
/// largest climb-angle rate to the climb limit) keeps `min_clearance_m` over the horizon.
bool escapeClearsTerrain(const AircraftState& state, const AircraftConfig& aircraft,
                         const Terrain& terrain);
/// The same with the escape's climb limits given (escapeLimits of an altitude near the state's).
bool escapeClearsTerrain(const AircraftState& state, const AircraftConfig& aircraft, const Terrain& terrain,
                         const AltitudeLimits& escape_limits);
/// The limits an escape from `altitude_m` climbs with: those at the top of its horizon.
AltitudeLimits escapeLimits(double altitude_m, const AircraftConfig& aircraft);

/// The bank of a coordinated turn at this heading rate: tan(bank) = V chi_dot / g.
double bankOfTurnRate(double turn_rate_rad_s, double speed_m_s);

/// The turning escape's climb-angle rate at bank phi: Eq 9 with the lift's vertical share,
/// g (n_z,max cos(phi) - cos(gamma)) / V, within Eq 9's push-over and pull-up rates.
double climbRateUpInBank(const AltitudeLimits& limits, double gamma, double bank_rad, double speed_m_s);

/// One step of an escape from `state`, banked `bank_rad` now (NaN: unknown, rolls at once):
/// the bank moves toward `target_bank_rad` (0: the straight escape rolling wings level; +/- max
/// bank: a turning escape, + left) by at most max_roll_rate x dt (at once without a roll-rate
/// limit), the turn is g tan(bank) / V x dt, and the climb angle moves at climbRateUpInBank
/// toward the climb limit at the turn's load factor 1 / cos(bank) (limits: `escape_limits`).
struct EscapeStep {
  AircraftState next;
  double turn_rad, bank_rad;
};
EscapeStep escapeStep(const AircraftState& state, double bank_rad, double target_bank_rad, double dt_s,
                      const AircraftConfig& aircraft, const AltitudeLimits& escape_limits);

/// True when the turning escape from `state`, banked `bank_rad` now, toward `side` (+1 left,
/// -1 right) keeps `min_clearance_m` over the horizon: escapeStep toward side x max bank every
/// dt, the roll-in and then the steady climbing turn at max bank (R = V^2 / (g tan(phi_max))).
bool turningEscapeClearsTerrain(const AircraftState& state, double bank_rad, int side, double dt_s,
                                const AircraftConfig& aircraft, const Terrain& terrain,
                                const AltitudeLimits& escape_limits);

/// The ground-safety rule's test: the straight escape clears, or (with turning_escape) a
/// turning one does; `bank_rad` is the state's bank (the step's turn that led to it). With
/// turning_escape the straight escape first rolls wings level at the roll rate (escapeStep).
/// With `static_obstacles` the escape must keep out of them too (kinematicCorrection's).
bool terrainEscapeAvailable(const AircraftState& state, double bank_rad, double dt_s, const AircraftConfig& aircraft,
                            const Terrain& terrain, const AltitudeLimits& escape_limits,
                            const std::vector<ThreatSample>* static_obstacles = nullptr);

}  // namespace rfppo
