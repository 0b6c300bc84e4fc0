#pragma once
// The IFDS promise kept by the flown path (not in the paper): the field's streamlines never
// enter a static threat's obstacle (Eq 1's F < 1), but the aircraft lags them where its turn and climb
// limits bind. When the corrected step would end inside an obstacle the aircraft perceives, or
// cross one, the guard picks another step within the same limits. docs/model.md 2c.
#include <vector>

#include "rfppo/aircraft.hpp"
#include "rfppo/fluid_field.hpp"

namespace rfppo {

struct GuardedStep {
  AircraftState next;
  bool intervened = false;
};

/// The smallest value of Eq 1's F over the obstacles at the step's end and its midpoint
/// (F <= 1: inside).
double obstacleFunctionAlongStep(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                 const std::vector<ThreatSample>& obstacles);

/// `corrected` when it keeps out of every obstacle (`obstacles`: the perceived static threats); else, of the steps within the turn and climb limits (a grid of turns and
/// climbs), the one outside every obstacle, keeping an escape from the terrain when one exists,
/// closest to `corrected`; when none is outside, the one farthest out (largest F).
GuardedStep keepOutOfObstacles(const AircraftState& from, const AircraftState& corrected,
                               const std::vector<ThreatSample>& obstacles, double dt_s,
                               const AircraftConfig& aircraft, const Terrain* terrain);

}  // namespace rfppo
