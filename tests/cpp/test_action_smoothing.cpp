// The action low-pass (EnvConfig action_smoothing, docs/model.md 6.9): a step flies the given
// share of the way from the last flown action to the proposal; 1 is the proposal itself.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "rfppo/batch_env.hpp"
#include "test_terrains.hpp"

using namespace rfppo;

TEST(ActionMap, SmoothedMovesTheSmoothingShareOfTheWayFromTheLastFlownAction) {
  ActionMap m;
  m.smoothing = 0.25;
  const float previous[4] = {0.0f, 0.5f, -1.0f, 1.0f};
  const float proposed[4] = {1.0f, 0.5f, 3.0f, -1.0f};  // 3 is clipped to 1 first
  float out[4];
  m.smoothed(previous, proposed, out);
  EXPECT_FLOAT_EQ(out[0], 0.25f);
  EXPECT_FLOAT_EQ(out[1], 0.5f);
  EXPECT_FLOAT_EQ(out[2], -0.5f);
  EXPECT_FLOAT_EQ(out[3], 0.5f);
  m.smoothing = 1.0;  // the proposal itself, clipped
  m.smoothed(previous, proposed, out);
  EXPECT_FLOAT_EQ(out[2], 1.0f);
  EXPECT_FLOAT_EQ(out[3], -1.0f);
  const float bad[4] = {0.0f, NAN, 0.0f, 0.0f};  // NaN stays NaN, and map refuses it
  m.smoothing = 0.5;
  m.smoothed(previous, bad, out);
  EXPECT_TRUE(std::isnan(out[1]));
  EXPECT_THROW(m.map(out), std::invalid_argument);
}

namespace {

/// The field action the env's first environment flew on its last step.
FieldAction flown(const BatchEnv& env) { return env.simulator(0).lastFlownAction(); }

void stepAll(BatchEnv& env, float a) {
  std::vector<float> actions(env.size() * 4, a);
  env.step(actions.data());
}

}  // namespace

TEST(BatchEnv, ActionSmoothingLowPassesTheFlownActionFromTheSecondStep) {
  EnvConfig config;
  config.generator.route_length_m = 40000;
  config.action.smoothing = 0.5;
  BatchEnv env(test_terrains::hills(), 2, config);
  env.reset(5);
  const float up[4] = {0.8f, 0.8f, 0.8f, 0.8f}, centre[4] = {0, 0, 0, 0}, half[4] = {0.4f, 0.4f, 0.4f, 0.4f};
  stepAll(env, 0.8f);  // the first step flies the proposal
  EXPECT_DOUBLE_EQ(flown(env).rho, config.action.map(up).rho);
  stepAll(env, -0.8f);  // halfway back: the centre
  EXPECT_NEAR(flown(env).rho, config.action.map(centre).rho, 1e-9);
  EXPECT_NEAR(flown(env).theta, config.action.map(centre).theta, 1e-9);
  stepAll(env, 0.8f);  // halfway up again
  EXPECT_NEAR(flown(env).sigma, config.action.map(half).sigma, 1e-6);

  // Without smoothing (the default) every step flies its proposal.
  EnvConfig plain_config;
  plain_config.generator.route_length_m = 40000;
  BatchEnv plain(test_terrains::hills(), 2, plain_config);
  plain.reset(5);
  stepAll(plain, 0.8f);
  stepAll(plain, -0.8f);
  const float down[4] = {-0.8f, -0.8f, -0.8f, -0.8f};
  EXPECT_DOUBLE_EQ(flown(plain).rho, config.action.map(down).rho);
}

TEST(BatchEnv, AnEpisodeReplayOfASmoothedEpisodeRebuildsItExactly) {
  EnvConfig config;
  config.generator.route_length_m = 40000;
  config.action.smoothing = 0.3;
  BatchEnv env(test_terrains::hills(), 2, config);
  env.reset(9);
  for (int k = 0; k < 40; ++k) stepAll(env, k % 2 ? 0.9f : -0.7f);
  const std::vector<EpisodeReplay> replays = env.episodeReplays();
  const std::vector<float> observations = env.observations();
  BatchEnv rebuilt(test_terrains::hills(), 2, config);
  rebuilt.reset(123);
  rebuilt.restoreEpisodeReplays(replays);
  EXPECT_EQ(rebuilt.observations(), observations);
  stepAll(env, 0.5f);
  stepAll(rebuilt, 0.5f);
  EXPECT_EQ(rebuilt.observations(), env.observations());
  EXPECT_DOUBLE_EQ(flown(rebuilt).rho, flown(env).rho);
}
