#pragma once
// A look-ahead safety filter (ours, not in the paper; docs/model.md section 5): before a step,
// fly the proposed field action for a short horizon against the perceived threats moving at
// their current velocity; when that flight would come within R_obs + margin of one (or reach
// the ground), fly instead the first of a fixed list of more evasive manoeuvres whose look-ahead
// stays clear (stronger fields first, then constant headings), or, if none does, the one that
// stays farthest out.
#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <vector>

#include "rfppo/aircraft.hpp"
#include "rfppo/config_table.hpp"
#include "rfppo/fluid_field.hpp"
#include "rfppo/scenario.hpp"

namespace rfppo {

struct SafetyFilterConfig {
  std::size_t horizon_steps = 30;  ///< look-ahead length (steps of the scenario's dt)
  double margin_m = 300.0;         ///< keep this much beyond R_obs from every predicted centre
  /// How far a threat may leave its straight line: 0.5 a t^2 after t seconds is added to the
  /// keep-out radius (0: trust the straight line; 2 m/s^2 chosen on training seeds 0-3999).
  double threat_acceleration_m_s2 = 2.0;
  /// 1: the look-ahead also runs, with no threat near, whenever the map's edge is within its
  /// reach (horizon x speed), so that a flight heading off the map turns back (a geofence);
  /// 0: only near threats (the paper preset's flights as before).
  std::size_t map_edge_guard = 0;
  /// Throws std::invalid_argument for a setting outside its range (safetyFilterSettings()).
  void validate() const;
};

/// The schema of SafetyFilterConfig (names, units, ranges, meanings).
const SettingTable<SafetyFilterConfig>& safetyFilterSettings();

/// A perceived threat as the filter predicts it: straight on at its current velocity.
struct PredictedThreat {
  ThreatSample now;
  double r_obs_m;
};

/// What to fly for one step: the field with some parameters, or straight toward a heading.
struct Manoeuvre {
  enum class Kind { Field, Heading };
  Kind kind = Kind::Field;
  FieldAction action;                                   ///< for Kind::Field
  Eigen::Vector3d heading = Eigen::Vector3d::UnitX();  ///< unit vector, for Kind::Heading
};

struct SafetyDecision {
  Manoeuvre manoeuvre;            ///< the proposal when it is safe
  bool intervened = false;        ///< the proposal was replaced
  double predicted_margin_m = 0;  ///< smallest (distance - R_obs - margin) on its look-ahead
};

/// Smallest predicted (distance to a centre - R_obs - margin) while flying `manoeuvre` for the
/// horizon from `state` (the same field, kinematic correction and ground-safety rule as a
/// step); -infinity when the look-ahead goes into the ground or off the map; it stops early
/// at the goal. `turn_rate_rad_s` is the aircraft's last step's (the roll-rate limit starts
/// from its bank, then from each look-ahead step's; NaN: unknown, no roll limit on the first
/// step, as kinematicCorrection).
double predictedThreatMargin(const Scenario& scenario, const AircraftState& state,
                             const std::vector<PredictedThreat>& threats, const Manoeuvre& manoeuvre,
                             const SafetyFilterConfig& config,
                             double turn_rate_rad_s = std::numeric_limits<double>::quiet_NaN());

/// The states the look-ahead of predictedThreatMargin flies (without the threats), from the
/// state after the first step to the last: to test and show it.
std::vector<AircraftState> lookAheadPath(const Scenario& scenario, const AircraftState& state,
                                         const std::vector<PredictedThreat>& threats, const Manoeuvre& manoeuvre,
                                         const SafetyFilterConfig& config,
                                         double turn_rate_rad_s = std::numeric_limits<double>::quiet_NaN());

/// The proposal's margin as the filter judges it: +infinity when no threat is perceived or
/// none can be reached within the horizon (and, with map_edge_guard, the map's edge is out of
/// reach too), else predictedThreatMargin of the field action.
double proposalMargin(const Scenario& scenario, const AircraftState& state, const std::vector<PredictedThreat>& threats,
                      const FieldAction& proposed, const SafetyFilterConfig& config,
                      double turn_rate_rad_s = std::numeric_limits<double>::quiet_NaN());

/// The foresight observation (docs/model.md 6.4): the filter's look-ahead margin of three probe
/// manoeuvres from `state` — keep flying the field with the `previous` action, break left and
/// break right (constant headings at the track +/- 90 degrees, level, through the same
/// correction) — each +infinity when no perceived threat can be reached within the horizon.
struct ForesightMargins {
  double keep_m, left_m, right_m;
};
ForesightMargins foresightMargins(const Scenario& scenario, const AircraftState& state,
                                  const std::vector<PredictedThreat>& threats, const FieldAction& previous,
                                  const SafetyFilterConfig& config,
                                  double turn_rate_rad_s = std::numeric_limits<double>::quiet_NaN());

/// The filter (see the file comment). Candidates after the proposal: repulsion and tangential
/// strengths raised to at least 1, 2, 4 times the IFDS values, each with the proposed, the IFDS
/// and the two lateral tangent angles; then 16 horizontal headings x 3 climb angles (level,
/// the climb limit, half the dive limit), nearest to the aircraft's track first.
/// `turn_rate_rad_s`: the last step's, for the look-aheads' roll-rate limit (NaN: unknown).
SafetyDecision filterAction(const Scenario& scenario, const AircraftState& state,
                            const std::vector<PredictedThreat>& threats, const FieldAction& proposed,
                            const SafetyFilterConfig& config,
                            double turn_rate_rad_s = std::numeric_limits<double>::quiet_NaN());

}  // namespace rfppo
