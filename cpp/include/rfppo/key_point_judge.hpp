#pragma once
// Alg 2's key-point judge for the batch env, answered by MD-RRT* (checkReachability).
#include <cstddef>
#include <memory>

#include "rfppo/batch_env.hpp"
#include "rfppo/md_rrt_star.hpp"

namespace rfppo {

/// A judge asking MD-RRT* (`max_iterations`, `time_limit_s` as a safety cap) whether the goal is
/// still reachable. A state the planner cannot represent (e.g. above its ceiling) is no evidence
/// that the goal is unreachable: it is judged reachable (no key-point penalty).
ReachabilityJudge mdRrtStarJudge(std::shared_ptr<const Terrain> terrain, const MdRrtStarConfig& config,
                                 std::size_t max_iterations, double time_limit_s);

}  // namespace rfppo
