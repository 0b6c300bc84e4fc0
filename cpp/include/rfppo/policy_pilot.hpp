#pragma once
// Flying a trained policy in C++: each step the env's observation of the flight (perceived
// threats only), the frozen normalisation, the actor's mean, the action map, then the field,
// the kinematic correction and (when on) the safety filter. The one implementation behind
// rfppo.PolicyController, rfppo-plan --planner rfppo and the C++ API.
#include <array>
#include <cstddef>
#include <optional>
#include <vector>

#include "rfppo/flight.hpp"
#include "rfppo/policy_file.hpp"

namespace rfppo {

class PolicyPilot {
 public:
  explicit PolicyPilot(PolicyFile policy);
  const PolicyFile& policy() const { return policy_; }
  /// Forgets the previous action (a new flight).
  void reset();
  /// The field action for the flight's next step; remembers the policy's action for the next
  /// observation.
  FieldAction act(const FlightSimulator& sim);
  const std::array<float, 4>& previousAction() const { return previous_; }

 private:
  PolicyFile policy_;
  std::array<float, 4> previous_{};
  std::vector<float> raw_, normalized_, scratch_;
};

struct PolicyFlightOptions {
  std::optional<SafetyFilterConfig> safety_filter;  ///< none: the bare policy
  std::size_t max_steps = 0;                        ///< 0: the scenario's step limit
  bool continue_flight = false;  ///< keep the pilot's previous action (the next leg of a route)
};

/// The closed loop of rfppo.simulate(scenario, PolicyController): the flight's record, each
/// step's decision time including the policy's own.
Flight flyPolicy(const Scenario& scenario, PolicyPilot& pilot, const PolicyFlightOptions& options = {});

}  // namespace rfppo
