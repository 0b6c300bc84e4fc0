#pragma once
// Alg 2's key-point question and its one answer: from a state, can the goal still be reached?
// MD-RRT* answers it (checkReachability), the env asks it through a judge (BatchEnv::setJudge).
#include <cstddef>
#include <functional>

#include "rfppo/scenario.hpp"

namespace rfppo {

/// The answer. When the goal is not reachable, `fail_step` is the predicted number of steps that
/// cannot be flown (the key-point reward is -fail_step); `iterations` and `planning_time_s` tell
/// what the planner spent on it (0 for an answer not planned).
struct Reachability {
  bool reachable = true;
  double fail_step = 0.0;
  std::size_t iterations = 0;
  double planning_time_s = 0.0;
};

/// The question: the flight's state and time in its scenario (goal, threats, aircraft).
struct ReachabilityQuery {
  AircraftState state;
  double time_s;
  const Scenario* scenario;
};

using ReachabilityJudge = std::function<Reachability(const ReachabilityQuery&)>;

}  // namespace rfppo
