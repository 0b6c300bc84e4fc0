#include "rfppo/key_point_judge.hpp"

#include <stdexcept>

#include "validate.hpp"

namespace rfppo {

ReachabilityJudge mdRrtStarJudge(std::shared_ptr<const Terrain> terrain, const MdRrtStarConfig& config,
                                 std::size_t max_iterations, double time_limit_s) {
  if (!terrain) throw std::invalid_argument("the key-point judge needs a terrain");
  config.validate();
  if (max_iterations == 0) throw std::invalid_argument("max_iterations must be > 0");
  detail::requirePositive(time_limit_s, "time_limit");
  return [terrain, config, max_iterations, time_limit_s](const ReachabilityQuery& q) {
    try {
      return checkReachability(terrain, q.scenario->aircraft, config, q.state, q.time_s, q.scenario->goal,
                               q.scenario->threats, max_iterations, time_limit_s);
    } catch (const std::invalid_argument&) {
      return Reachability{};  // reachable: no evidence against it
    }
  };
}

}  // namespace rfppo
