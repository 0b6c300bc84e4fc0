#pragma once
// The observation of the RL environment (paper II.A; docs/model.md section 6): one builder for
// the env and for policy controllers flying rfppo.simulate.
#include "rfppo/env_config.hpp"
#include "rfppo/flight.hpp"

namespace rfppo {

/// The observation of paper II.A (layout in docs/model.md section 6) for a flight in progress:
/// the one code path of the environment and of policy controllers flying rfppo.simulate.
/// `out` holds config.observationSize() floats.
void buildObservation(const FlightSimulator& sim, const EnvConfig& config, double initial_distance,
                      const float previous_action[4], float* out);

}  // namespace rfppo
