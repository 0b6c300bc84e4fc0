#pragma once
// The decision-step benchmark, timed in C++ (tools/bench/bench_step.py): threat sampling, the
// Eq 1-7 field and the Eq 8-9 correction with the ground-safety rule, as one flight step does.
#include <Eigen/Core>
#include <vector>

#include "rfppo/aircraft.hpp"
#include "rfppo/fluid_field.hpp"
#include "rfppo/policy_pilot.hpp"

namespace rfppo {

/// Median over `samples` of the mean seconds of `repeats` decision steps from `state` at time
/// `t_s`. Throws std::invalid_argument for samples or repeats < 1, std::runtime_error when a step
/// gives a non-finite position.
double timeDecisionStep(const AircraftState& state, const Eigen::Vector3d& goal, const std::vector<Threat>& threats,
                        double t_s, const Terrain& terrain, const FieldAction& action, const AircraftConfig& aircraft,
                        const FluidFieldConfig& field, double dt_s, bool ground_safety, int samples, int repeats);

/// Median over `samples` of the mean seconds of `repeats` policy decisions (observation,
/// normalisation, actor, action map) of `pilot` on the flight `sim` (rfppo-plan's policy step).
double timePolicyStep(PolicyPilot& pilot, const FlightSimulator& sim, int samples, int repeats);

}  // namespace rfppo
