#include "rfppo/policy_pilot.hpp"

#include <algorithm>
#include <chrono>

namespace rfppo {

PolicyPilot::PolicyPilot(PolicyFile policy) : policy_(std::move(policy)) {
  const std::size_t dim = policy_.env.observationSize();
  raw_.resize(dim);
}

void PolicyPilot::reset() { previous_.fill(0.0f); }

FieldAction PolicyPilot::act(const FlightSimulator& sim) {
  const Scenario& sc = sim.scenario();
  buildObservation(sim, policy_.env, std::max(1.0, (sc.goal - sc.start).norm()), previous_.data(), raw_.data());
  const std::array<float, 4> before = previous_;
  meanActions(policy_, raw_.data(), 1, previous_.data(), normalized_, scratch_);
  const ActionMap& map = policy_.env.action;
  if (map.smoothing < 1.0 && sim.steps() > 0) {  // the env's low-pass (action_smoothing), as trained
    map.smoothed(before.data(), previous_.data(), previous_.data());
    for (float& a : previous_) a = std::clamp(a, -1.0f, 1.0f);
  }
  return map.map(previous_.data());
}

Flight flyPolicy(const Scenario& given, PolicyPilot& pilot, const PolicyFlightOptions& options) {
  Scenario scenario = given;
  scenario.site_corridor = scenario.site_corridor || pilot.policy().env.site_corridor;  // as it was trained
  scenario.terrain_corridor = (scenario.terrain_corridor || pilot.policy().env.terrain_corridor) && !scenario.site_corridor;
  scenario.perception.track_coast_steps = std::max(scenario.perception.track_coast_steps, pilot.policy().env.track_coast_steps);
  FlightSimulator sim(scenario);
  sim.setSafetyFilter(options.safety_filter);
  if (options.previous_action) pilot.setPreviousAction(*options.previous_action);
  else pilot.reset();
  const std::size_t limit = options.max_steps > 0 ? options.max_steps : scenario.stepLimit();
  for (std::size_t k = 0; k < limit && !sim.done(); ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const FieldAction action = pilot.act(sim);
    sim.step(action, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return sim.flight();
}

}  // namespace rfppo
