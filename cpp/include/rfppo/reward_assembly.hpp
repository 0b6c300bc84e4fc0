#pragma once
// One step's reward terms assembled from the flight after the step (Eq 11-13 and ours, one pure
// function per term in reward.hpp), with what the env remembers of the episode's previous step.
#include <Eigen/Core>

#include "rfppo/flight.hpp"
#include "rfppo/reward.hpp"

namespace rfppo {

/// What the reward terms need of the episode's start and of its previous step.
struct RewardMemory {
  double initial_distance = 1.0;  ///< the start's distance to the goal (at least 1 m)
  double previous_distance = 0.0;
  Eigen::Vector3d previous_direction = Eigen::Vector3d::UnitX();  ///< (updated only when turn_weight > 0)
  double previous_track = 0.0, previous_climb = 0.0;
  /// The memory at the start of the flight `sim`.
  static RewardMemory atStart(const FlightSimulator& sim);
};

/// The unweighted terms of the step `sim` has just flown (ended with `status`): every term but
/// r_rrt (Alg 2's, the env's key-point verdict); `proposal_margin_m` is the proposal's look-ahead
/// margin (r_margin; +infinity when not judged). Advances `memory` to this step.
RewardTerms stepRewardTerms(const FlightSimulator& sim, FlightStatus status, double proposal_margin_m,
                            const RewardConfig& config, RewardMemory& memory);

}  // namespace rfppo
