#pragma once
// The planner benchmark's peer: OMPL's own InformedRRTstar on positions over the terrain
// (straight-line edges, path-length objective), checked with the same exact terrain clearance
// as MD-RRT*'s steps, in the same state space.
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>

#include "rfppo/terrain.hpp"

namespace rfppo {

struct OmplBaselinePlan {
  bool found = false;                            ///< an exact solution (within the goal radius)
  std::optional<double> first_solution_time_s;  ///< when the first solution was reported
  std::vector<Eigen::Vector3d> positions;       ///< the best path found (exact or approximate)
};

/// Plans with ompl::geometric::InformedRRTstar for `time_limit_s` seconds; `range_m` is its
/// extension range. Throws std::invalid_argument for a missing terrain or non-finite input.
OmplBaselinePlan planOmplInformedRrtStar(std::shared_ptr<const Terrain> terrain, const Eigen::Vector3d& start,
                                         const Eigen::Vector3d& goal, double min_clearance_m, double goal_radius_m,
                                         double range_m, double time_limit_s);

}  // namespace rfppo
