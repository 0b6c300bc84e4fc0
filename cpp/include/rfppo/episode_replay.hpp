#pragma once
// What resumes an environment's episode in progress exactly (training checkpoints).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace rfppo {

/// What resumes one environment's episode in progress exactly, for training checkpoints: the
/// environment's scenario generator state before the episode's scenario was drawn, the number
/// of episodes begun before it, and the actions flown since. A flight is a deterministic
/// function of its scenario and actions, so replaying them rebuilds every state.
struct EpisodeReplay {
  std::string rng_state;        ///< std::mt19937_64 in its standard text form
  std::uint64_t episodes_before = 0;
  std::vector<float> actions;   ///< steps x 4, as the environment received them (clamped)
  /// The episode's scenario seed (BatchEnv::scenarioSeeds), taken over the draw on restore: with
  /// hard-scenario replay the draw depends on the replay list, which has changed since.
  std::optional<std::uint64_t> scenario_seed;
};

}  // namespace rfppo
