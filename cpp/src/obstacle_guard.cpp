#include "rfppo/obstacle_guard.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rfppo {

namespace {
constexpr double kOutside = 1.0 + 1e-6;  // F above this: outside the obstacle
}

double obstacleFunctionAlongStep(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                 const std::vector<ThreatSample>& obstacles) {
  double lowest = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d middle = 0.5 * (from + to);
  for (const ThreatSample& o : obstacles)
    lowest = std::min({lowest, threatFunction(o, to), threatFunction(o, middle)});
  return lowest;
}

GuardedStep keepOutOfObstacles(const AircraftState& from, const AircraftState& corrected,
                               const std::vector<ThreatSample>& obstacles, double dt,
                               const AircraftConfig& ac, const Terrain* terrain) {
  if (obstacles.empty() || obstacleFunctionAlongStep(from.position, corrected.position, obstacles) > kOutside)
    return {corrected, false};
  const double max_turn = ac.maxTurnRate() * dt;
  const double floor = climbFloor(from, dt, ac);
  const double ceiling = std::max(floor, climbCeiling(from, dt, ac));
  struct Best {
    int rank = -1;  // 2: outside with a terrain escape, 1: outside, 0: inside
    double score = -std::numeric_limits<double>::infinity();
    AircraftState state;
  } best;
  constexpr int kTurns = 9, kClimbs = 5;
  for (int i = 0; i < kTurns; ++i) {
    const double turn = max_turn * (2.0 * i / (kTurns - 1) - 1.0);
    for (int j = 0; j < kClimbs; ++j) {
      const double climb = floor + (ceiling - floor) * j / (kClimbs - 1);
      const AircraftState next = integrateStep(from, turn, climb, dt, ac.cruise_speed_m_s);
      const double f = obstacleFunctionAlongStep(from.position, next.position, obstacles);
      int rank = 0;
      double score = f;
      if (f > kOutside) {
        const bool terrain_safe = !terrain || (terrain->clears(from.position, next.position, 0.0) &&
                                               escapeClearsTerrain(next, ac, *terrain));
        rank = terrain_safe ? 2 : 1;
        score = -(next.position - corrected.position).norm();
      }
      if (rank > best.rank || (rank == best.rank && score > best.score)) best = {rank, score, next};
    }
  }
  return {best.state, true};
}

}  // namespace rfppo
