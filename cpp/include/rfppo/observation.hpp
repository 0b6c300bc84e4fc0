#pragma once
// The observation of the RL environment (paper II.A; docs/model.md section 6): its layout, one
// table of blocks (observationLayout; the bindings publish it, Python and the docs name its blocks),
// and one builder for the env and for policy controllers flying rfppo.simulate, which writes the
// blocks of that same table.
#include <cstddef>
#include <string>
#include <vector>

#include "rfppo/env_config.hpp"
#include "rfppo/flight.hpp"

namespace rfppo {

/// Every observation component is clipped to [-kObservationLimit, kObservationLimit].
constexpr float kObservationLimit = 10.0f;

/// One block of the observation: `size` consecutive floats from index `start`.
struct ObservationBlock {
  std::string name;   ///< as docs/model.md and rfppo.envs.observation_layout() name it
  std::size_t start;  ///< index of its first float
  std::size_t size;   ///< 0: the config's observation has none of it
  std::string scale;  ///< what its values are divided by (a setting's name, or "1": as they are)
  std::string doc;
};

/// The observation's blocks for `config`, in order, every block listed (size 0 where `config` has
/// none of it); their sizes add up to config.observationSize().
std::vector<ObservationBlock> observationLayout(const EnvConfig& config);

/// The observation of paper II.A (observationLayout; docs/model.md section 6) for a flight in progress:
/// the one code path of the environment and of policy controllers flying rfppo.simulate.
/// `out` holds config.observationSize() floats.
void buildObservation(const FlightSimulator& sim, const EnvConfig& config, double initial_distance,
                      const float previous_action[4], float* out);

}  // namespace rfppo
