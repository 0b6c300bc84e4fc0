#pragma once
// The IFDS promise kept by the flown path (not in the paper): the field's streamlines never
// enter a static threat's obstacle (Eq 1's F < 1), but the aircraft lags them where its turn and climb
// limits bind. When the corrected step would end inside an obstacle the aircraft perceives, or
// cross one, the guard picks another step within the same limits. docs/model.md 2c.
#include <limits>
#include <vector>

#include "rfppo/aircraft.hpp"
#include "rfppo/fluid_field.hpp"

namespace rfppo {

/// Eq 1's F above this is outside an obstacle (0.5 % of a sphere's radius).
inline constexpr double kObstacleOutside = 1.01;

/// True when the path through `points` (n of them) stays outside every obstacle (F >
/// kObstacleOutside at each segment's end and midpoint; a segment provably far from them all is
/// skipped); `entered` (when given) is set to the index of the first segment's start that does not.
bool pathAvoidsObstacles(const Eigen::Vector3d* points, int n, const std::vector<ThreatSample>& obstacles,
                         int* entered = nullptr);

struct GuardedStep {
  AircraftState next;
  bool intervened = false;
};

/// The smallest value of Eq 1's F over the obstacles at the step's end and its midpoint
/// (F <= 1: inside).
double obstacleFunctionAlongStep(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                 const std::vector<ThreatSample>& obstacles);

/// The climb angle of an escape's next step: the nearest to level flight the limits allow.
double levelOffClimb(const AircraftState& state, double dt_s, const AircraftConfig& aircraft);

/// True when one of the escape manoeuvres from `state` (turn hard left, hard right or fly
/// straight, levelling off, for one full turning circle; rolling from the bank of `turn_rate_rad_s`
/// at the roll rate, NaN: unknown) keeps out of every obstacle.
bool escapeAvoidsObstacles(const AircraftState& state, const std::vector<ThreatSample>& obstacles, double dt_s,
                           const AircraftConfig& aircraft,
                           double turn_rate_rad_s = std::numeric_limits<double>::quiet_NaN());

/// `corrected` when it keeps out of every obstacle (`obstacles`: the perceived static threats)
/// and keeps an escape (escapeAvoidsObstacles) — with turning_escape also a terrain escape that
/// keeps out of them; else, of `corrected` and the steps within the turn and climb limits (a grid,
/// and the escapes' own first steps), the best ranked, terrain safety before obstacle safety
/// (outside with both escapes, joint first; outside with a terrain escape; inside with one, the
/// largest F; outside with an obstacle escape; outside; inside), closest to `corrected` within a
/// rank. The candidates' turns lie in turnRange (the roll rate from `previous_turn_rate_rad_s`,
/// the last step's; NaN: unknown). `intervened`: the step differs from `corrected`.
GuardedStep keepOutOfObstacles(const AircraftState& from, const AircraftState& corrected,
                               const std::vector<ThreatSample>& obstacles, double dt_s,
                               const AircraftConfig& aircraft, const Terrain* terrain,
                               double previous_turn_rate_rad_s = std::numeric_limits<double>::quiet_NaN());

}  // namespace rfppo
