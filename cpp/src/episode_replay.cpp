// BatchEnv's episode replays (episode_replay.hpp): taking and restoring the episodes in progress.
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "rfppo/batch_env.hpp"
#include "validate.hpp"

namespace rfppo {

namespace {
constexpr int kTermCount = BatchEnv::kRewardTerms;
}  // namespace

std::vector<EpisodeReplay> BatchEnv::episodeReplays() const {
  std::vector<EpisodeReplay> out(slots_.size());
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    const Slot& s = slots_[i];
    std::ostringstream rng;
    rng << s.rng_at_episode_start;
    out[i] = {rng.str(), s.episodes - 1, s.actions_flown, s.scenario_seed};
  }
  return out;
}

void BatchEnv::restoreEpisodeReplays(const std::vector<EpisodeReplay>& replays) {
  if (replays.size() != slots_.size())
    throw std::invalid_argument("episode replays for " + std::to_string(replays.size()) + " environments, this env has " +
                                std::to_string(slots_.size()));
  std::vector<std::mt19937_64> generators(replays.size());
  for (std::size_t i = 0; i < replays.size(); ++i) {  // validate everything before changing anything
    std::istringstream in(replays[i].rng_state);
    in >> generators[i];
    if (in.fail()) throw std::invalid_argument("episode replay " + std::to_string(i) + " has no valid generator state");
    if (replays[i].scenario_seed && scenarios_.empty() &&
        (*replays[i].scenario_seed < config_.scenario_seed_low || *replays[i].scenario_seed >= config_.scenario_seed_high))
      throw std::invalid_argument("episode replay " + std::to_string(i) + " has scenario seed " +
                                  std::to_string(*replays[i].scenario_seed) + ", outside the env's seeds");
    if (replays[i].actions.size() % 4 != 0)
      throw std::invalid_argument("episode replay " + std::to_string(i) + " holds " +
                                  std::to_string(replays[i].actions.size()) + " action values, not a multiple of 4");
    for (float a : replays[i].actions)
      if (!std::isfinite(a))
        throw std::invalid_argument("episode replay " + std::to_string(i) + " holds a non-finite action (" +
                                    detail::str(a) + ")");
  }
  replaying_ = true;
  try {
    for (std::size_t i = 0; i < replays.size(); ++i) {
      Slot& s = slots_[i];
      s.rng = generators[i];
      s.episodes = replays[i].episodes_before;
      forced_seed_ = replays[i].scenario_seed;
      beginEpisode(i);
      forced_seed_.reset();
      const std::vector<float>& actions = replays[i].actions;
      for (std::size_t k = 0; k < actions.size(); k += 4) {
        stepOne(i, &actions[k]);
        if (final_mask_[i])
          throw std::invalid_argument("episode replay " + std::to_string(i) + " ended its episode at step " +
                                      std::to_string(k / 4 + 1) + " of " + std::to_string(actions.size() / 4) +
                                      ": it was taken from an env with another terrain or configuration");
      }
      scenario_seeds_[i] = s.scenario_seed;
      final_mask_[i] = terminated_[i] = truncated_[i] = 0;
      rewards_[i] = 0.0f;
      end_status_[i] = 0;
      std::fill_n(&terms_[i * kTermCount], kTermCount, 0.0f);
    }
  } catch (...) {
    replaying_ = false;
    forced_seed_.reset();
    reset(0);  // a consistent env rather than a half-restored one
    throw;
  }
  replaying_ = false;
}

}  // namespace rfppo
