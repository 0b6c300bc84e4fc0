#include "rfppo/obstacle_guard.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "rfppo/angles.hpp"

namespace rfppo {

namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr double kLongestEscape_s = 400.0;

/// The obstacles that a flight of `reach` metres from `p` could touch.
bool anyWithin(const Eigen::Vector3d& p, double reach, const std::vector<ThreatSample>& obstacles) {
  for (const ThreatSample& o : obstacles)
    if ((o.center - p).norm() - o.semi_axes.maxCoeff() < reach) return true;
  return false;
}

}  // namespace

double levelOffClimb(const AircraftState& state, double dt, const AircraftConfig& ac) {
  const double floor = climbFloor(state, dt, ac);
  return std::clamp(0.0, floor, std::max(floor, climbCeiling(state, dt, ac)));
}

double obstacleFunctionAlongStep(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                 const std::vector<ThreatSample>& obstacles) {
  double lowest = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d middle = 0.5 * (from + to);
  for (const ThreatSample& o : obstacles)
    lowest = std::min({lowest, threatFunction(o, to), threatFunction(o, middle)});
  return lowest;
}

bool pathAvoidsObstacles(const Eigen::Vector3d* points, int n, const std::vector<ThreatSample>& obstacles, int* entered) {
  if (n < 2 || obstacles.empty()) return true;
  // the path's bounding sphere: obstacles beyond it are out of reach
  Eigen::Vector3d lo = points[0], hi = points[0];
  for (int k = 1; k < n; ++k) lo = lo.cwiseMin(points[k]), hi = hi.cwiseMax(points[k]);
  if (!anyWithin(0.5 * (lo + hi), 0.5 * (hi - lo).norm(), obstacles)) return true;
  for (int k = 1; k < n; ++k)
    if (obstacleFunctionAlongStep(points[k - 1], points[k], obstacles) <= kObstacleOutside) {
      if (entered) *entered = k - 1;
      return false;
    }
  return true;
}

bool escapeAvoidsObstacles(const AircraftState& state, const std::vector<ThreatSample>& obstacles, double dt,
                           const AircraftConfig& ac, double turn_rate) {
  const double horizon = std::min(kLongestEscape_s, kTwoPi / ac.maxTurnRate());  // one full circle
  const int steps = static_cast<int>(std::ceil(horizon / dt));
  if (!anyWithin(state.position, ac.cruise_speed_m_s * horizon, obstacles)) return true;
  for (double side : {1.0, -1.0, 0.0}) {  // hard left, hard right, straight; levelling off
    AircraftState s = state;
    double rate = turn_rate;  // rolling into the turn (or out of it) at the roll rate
    bool clear = true;
    for (int k = 0; k < steps && clear; ++k) {
      const TurnRange range = turnRange(dt, ac, rate);
      const double turn = side > 0 ? range.hi_rad : side < 0 ? range.lo_rad : std::clamp(0.0, range.lo_rad, range.hi_rad);
      const AircraftState next = flyStep(s, turn, levelOffClimb(s, dt, ac), dt, ac);
      clear = obstacleFunctionAlongStep(s.position, next.position, obstacles) > kObstacleOutside;
      s = next;
      rate = turn / dt;
    }
    if (clear) return true;
  }
  return false;
}

namespace {

/// A candidate step's rank, terrain safety before obstacle safety — 6: outside, with an obstacle
/// escape and a terrain escape that keeps out of the obstacles too; 5: outside, with an obstacle
/// escape and a terrain escape; 4: outside with a terrain escape; 3: inside with a terrain escape;
/// 2: outside with an obstacle escape; 1: outside; 0: inside — and its score within the rank
/// (outside: closeness to the corrected step; inside: the largest F). A terrain escape: the step
/// keeps min_clearance (with turning_escape; else clears the ground) and an escape from its end
/// keeps it (the straight one, or with turning_escape a turning one from the step's bank).
std::pair<int, double> rankCandidate(const AircraftState& from, const AircraftState& next, double turn,
                                     const AircraftState& corrected, const std::vector<ThreatSample>& obstacles,
                                     double dt, const AircraftConfig& ac, const Terrain* terrain) {
  const double f = obstacleFunctionAlongStep(from.position, next.position, obstacles);
  const bool outside = f > kObstacleOutside;
  const double bank = bankOfTurnRate(turn / dt, ac.cruise_speed_m_s);
  const AltitudeLimits top = escapeLimits(next.position.z(), ac);
  // a step that leaves the map ends the flight there (left_map): nothing to clear beyond it
  const bool on_map = terrain && terrain->contains(from.position.x(), from.position.y()) &&
                      terrain->contains(next.position.x(), next.position.y());
  const bool terrain_safe =
      !on_map || (terrain->clears(from.position, next.position, ac.turning_escape ? ac.min_clearance_m : 0.0) &&
                  terrainEscapeAvailable(next, bank, dt, ac, *terrain, top, nullptr));
  if (!outside) return {terrain_safe ? 3 : 0, f};
  const double closeness = -(next.position - corrected.position).norm();
  const bool obstacle_escape = escapeAvoidsObstacles(next, obstacles, dt, ac, turn / dt);
  if (!terrain_safe) return {obstacle_escape ? 2 : 1, closeness};
  if (!obstacle_escape) return {4, closeness};
  const bool joint = !terrain || terrainEscapeAvailable(next, bank, dt, ac, *terrain, top, &obstacles);
  return {joint ? 6 : 5, closeness};
}

}  // namespace

GuardedStep keepOutOfObstacles(const AircraftState& from, const AircraftState& corrected,
                               const std::vector<ThreatSample>& obstacles, double dt,
                               const AircraftConfig& ac, const Terrain* terrain, double previous_turn_rate) {
  if (obstacles.empty()) return {corrected, false};
  const double corrected_turn = wrapAngle(corrected.track_rad - from.track_rad);
  if (obstacleFunctionAlongStep(from.position, corrected.position, obstacles) > kObstacleOutside &&
      escapeAvoidsObstacles(corrected, obstacles, dt, ac, corrected_turn / dt) &&
      (!terrain || !ac.turning_escape ||
       terrainEscapeAvailable(corrected, bankOfTurnRate(corrected_turn / dt, ac.cruise_speed_m_s), dt, ac, *terrain,
                              escapeLimits(corrected.position.z(), ac), &obstacles)))
    return {corrected, false};
  // the turns of this step: within the turn-rate limit and the roll rate from the last step's bank
  const TurnRange turns = turnRange(dt, ac, previous_turn_rate);
  const double mid = 0.5 * (turns.lo_rad + turns.hi_rad), half = 0.5 * (turns.hi_rad - turns.lo_rad);
  const double floor = climbFloor(from, dt, ac);
  const double ceiling = std::max(floor, climbCeiling(from, dt, ac));
  // Candidates: a grid of turns and climbs, plus the escape manoeuvres' own first steps (turn
  // hard or fly straight, levelling off), which keep an escape whenever `from` had one.
  constexpr int kTurns = 9, kClimbs = 5;
  std::array<std::pair<double, double>, kTurns * kClimbs + 3> candidates;
  std::size_t n = 0;
  const double level_off = levelOffClimb(from, dt, ac);
  for (double turn : {turns.hi_rad, turns.lo_rad, std::clamp(0.0, turns.lo_rad, turns.hi_rad)})
    candidates[n++] = {turn, level_off};
  for (int i = 0; i < kTurns; ++i)
    for (int j = 0; j < kClimbs; ++j)
      candidates[n++] = {mid + half * (2.0 * i / (kTurns - 1) - 1.0), floor + (ceiling - floor) * j / (kClimbs - 1)};
  struct Best {
    int rank = -1;
    double score = -std::numeric_limits<double>::infinity();
    AircraftState state;
  } best;
  // the corrected step itself first: a turning_escape preset's step that lost the joint escape
  // (terrain and obstacles) keeps it when no candidate has one either
  const auto [corrected_rank, corrected_score] =
      rankCandidate(from, corrected, corrected_turn, corrected, obstacles, dt, ac, terrain);
  best = {corrected_rank, corrected_score, corrected};
  for (const auto& [turn, climb] : candidates) {
    const AircraftState next = flyStep(from, turn, climb, dt, ac);
    const auto [rank, score] = rankCandidate(from, next, turn, corrected, obstacles, dt, ac, terrain);
    if (rank > best.rank || (rank == best.rank && score > best.score)) best = {rank, score, next};
  }
  const bool changed = best.state.position != corrected.position || best.state.track_rad != corrected.track_rad;
  return {best.state, changed};
}

}  // namespace rfppo
