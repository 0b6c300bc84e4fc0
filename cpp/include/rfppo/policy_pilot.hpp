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
  /// Starts from `previous` instead of a reset (the next leg of a route).
  void setPreviousAction(const std::array<float, 4>& previous) { previous_ = previous; }

 private:
  PolicyFile policy_;
  std::array<float, 4> previous_{};
  std::vector<float> raw_, normalized_, scratch_;
};

struct PolicyFlightOptions {
  std::optional<SafetyFilterConfig> safety_filter;  ///< none: the bare policy
  std::size_t max_steps = 0;                        ///< 0: the scenario's step limit
  /// The previous action the pilot starts from (a route's next leg: the last leg's last); none:
  /// a new flight (reset).
  std::optional<std::array<float, 4>> previous_action;
};

/// The closed loop of rfppo.simulate(scenario, PolicyController): the flight's record, each
/// step's decision time including the policy's own.
Flight flyPolicy(const Scenario& scenario, PolicyPilot& pilot, const PolicyFlightOptions& options = {});

}  // namespace rfppo
