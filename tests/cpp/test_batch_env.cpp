#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "rfppo/batch_env.hpp"
#include "test_terrains.hpp"

using namespace rfppo;
using rfppo::test_terrains::hills;

TEST(BatchEnv, StepsManyEpisodesWithAutoresetAndFiniteOutputs) {
  EnvConfig config;
  config.generator.route_length_m = 40000;
  config.num_threads = 2;
  BatchEnv env(hills(), 16, config);
  env.reset(3);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f);  // out of range too: clipped
  std::vector<float> actions(16 * 4);
  int ended = 0;
  for (int step = 0; step < 1500; ++step) {
    for (float& a : actions) a = u(rng);
    env.step(actions.data());
    for (std::size_t i = 0; i < env.size(); ++i) {
      ASSERT_TRUE(std::isfinite(env.rewards()[i]));
      ASSERT_FALSE(env.terminated()[i] && env.truncated()[i]);
      if (env.finalMask()[i]) {
        ++ended;
        EXPECT_NE(env.endStatus()[i], 0);
        EXPECT_GT(env.episodeLengths()[i], 0);
      }
    }
    for (float v : env.observations()) ASSERT_TRUE(std::isfinite(v) && std::abs(v) <= 10.0f);
  }
  EXPECT_GT(ended, 16);  // every environment went through several episodes
}

TEST(BatchEnv, SameSeedSameObservationsAndBadInputIsRefused) {
  EnvConfig config;
  config.generator.route_length_m = 40000;
  BatchEnv a(hills(), 4, config), b(hills(), 4, config);
  a.reset(9);
  b.reset(9);
  std::vector<float> actions(16, 0.3f);
  for (int k = 0; k < 50; ++k) {
    a.step(actions.data());
    b.step(actions.data());
  }
  EXPECT_EQ(a.observations(), b.observations());
  actions[5] = NAN;
  EXPECT_THROW(a.step(actions.data()), std::invalid_argument);
  EnvConfig bad = config;
  bad.dropout_probability = 2.0;
  EXPECT_THROW(BatchEnv(hills(), 2, bad), std::invalid_argument);
  EXPECT_THROW(BatchEnv(hills(), 0, config), std::invalid_argument);
  EXPECT_THROW(BatchEnv(nullptr, 2, config), std::invalid_argument);
}

TEST(BatchEnv, KeyPointJudgeEndsEpisodes) {
  EnvConfig config;
  config.generator.route_length_m = 40000;
  config.key_distances_m = {39000.0};
  BatchEnv env(hills(), 2, config);
  env.setJudge([](const ReachabilityQuery&) { return Reachability{false, 12.0}; });
  env.reset(1);
  std::vector<float> actions(8, 0.0f);
  bool seen = false;
  for (int step = 0; step < 40 && !seen; ++step) {
    env.step(actions.data());
    for (std::size_t i = 0; i < 2; ++i)
      if (env.terminated()[i] && env.endStatus()[i] == kStatusUnreachable) {
        seen = true;
        EXPECT_FLOAT_EQ(env.rewardTerms()[i * BatchEnv::kRewardTerms + 3], -12.0f);
      }
  }
  EXPECT_TRUE(seen);
  EXPECT_GE(env.keyPointChecks(), 1u);
}

TEST(BatchEnv, EpisodeReplaysRebuildTheRunningEpisodesAndTheStepsAfter) {
  EnvConfig config;
  config.generator.route_length_m = 40000;
  config.key_distances_m = {39500.0, 20000.0};
  BatchEnv original(hills(), 6, config), rebuilt(hills(), 6, config);
  int judged = 0;
  original.setJudge([&](const ReachabilityQuery&) { ++judged; return Reachability{true, 0.0}; });
  rebuilt.setJudge([](const ReachabilityQuery&) { return Reachability{false, 5.0}; });  // must not be asked
  original.reset(21);
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-1.2f, 1.2f);
  std::vector<float> actions(6 * 4);
  auto random_actions = [&] {
    for (float& a : actions) a = u(rng);
  };
  int ended = 0;
  for (int step = 0; step < 400; ++step) {  // several episodes end: replays start mid-sequence
    random_actions();
    original.step(actions.data());
    for (std::size_t i = 0; i < 6; ++i) ended += original.finalMask()[i];
  }
  ASSERT_GT(ended, 0);
  ASSERT_GT(judged, 0);
  rebuilt.restoreEpisodeReplays(original.episodeReplays());
  EXPECT_EQ(rebuilt.observations(), original.observations());
  EXPECT_EQ(rebuilt.keyPointChecks(), 0u);
  // the next steps, episode ends and new episodes included, are the same
  rebuilt.setJudge([](const ReachabilityQuery&) { return Reachability{true, 0.0}; });
  for (int step = 0; step < 300; ++step) {
    random_actions();
    original.step(actions.data());
    rebuilt.step(actions.data());
    ASSERT_EQ(rebuilt.observations(), original.observations()) << "step " << step;
    ASSERT_EQ(rebuilt.rewards(), original.rewards()) << "step " << step;
    ASSERT_EQ(rebuilt.finalMask(), original.finalMask()) << "step " << step;
  }
}

TEST(BatchEnv, BadEpisodeReplaysAreRefusedByName) {
  EnvConfig config;
  config.generator.route_length_m = 40000;
  BatchEnv env(hills(), 2, config);
  env.reset(1);
  std::vector<float> actions(8, 0.1f);
  env.step(actions.data());
  const std::vector<float> before = env.observations();
  std::vector<EpisodeReplay> replays = env.episodeReplays();
  EXPECT_THROW(env.restoreEpisodeReplays({replays[0]}), std::invalid_argument);  // one for two envs
  std::vector<EpisodeReplay> bad = replays;
  bad[1].rng_state = "not a generator";
  EXPECT_THROW(env.restoreEpisodeReplays(bad), std::invalid_argument);
  bad = replays;
  bad[0].actions.push_back(0.0f);  // not a multiple of 4
  EXPECT_THROW(env.restoreEpisodeReplays(bad), std::invalid_argument);
  bad = replays;
  bad[0].actions[2] = NAN;
  EXPECT_THROW(env.restoreEpisodeReplays(bad), std::invalid_argument);
  EXPECT_EQ(env.observations(), before);  // refused before anything changed
  bad = replays;
  bad[0].actions.assign(4 * 100000, 0.0f);  // longer than any episode: it ends during the replay
  try {
    env.restoreEpisodeReplays(bad);
    FAIL() << "a replay that ends its episode was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ended its episode"), std::string::npos) << e.what();
  }
}

TEST(BatchEnv, HardScenarioReplayDrawsTheListedSeedsAndResumesWithTheEpisodesOwnSeed) {
  EnvConfig config;
  config.generator.route_length_m = 40000;
  config.max_steps = 15;  // every episode ends quickly
  config.hard_replay_probability = 1.0;
  BatchEnv env(hills(), 4, config);
  env.reset(3);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_LT(env.scenarioSeeds()[i], config.scenario_seed_high);  // empty list: fresh seeds
  const std::vector<std::uint64_t> listed = {11, 500, 77777};
  env.setHardScenarioSeeds(listed);
  std::vector<float> actions(4 * 4, 0.0f);
  std::vector<std::uint64_t> seen;
  for (int step = 0; step < 60; ++step) {
    env.step(actions.data());
    for (std::size_t i = 0; i < 4; ++i)
      if (env.finalMask()[i] && step >= 15) seen.push_back(env.scenarioSeeds()[i]);
  }
  ASSERT_GE(seen.size(), 8u);
  for (std::uint64_t s : seen)
    EXPECT_TRUE(std::find(listed.begin(), listed.end(), s) != listed.end()) << "seed " << s << " is not listed";
  // the listed seed's scenario is the generator's for that seed (a step on which no episode ends:
  // scenarioSeeds() is the running episode's)
  env.step(actions.data());
  ASSERT_EQ(env.finalMask()[0], 0);
  EnvConfig one = config;
  one.hard_replay_probability = 0.0;
  one.scenario_seed_low = env.scenarioSeeds()[0];
  one.scenario_seed_high = one.scenario_seed_low + 1;
  BatchEnv single(hills(), 1, one);
  EXPECT_EQ(single.simulator(0).scenario().start, env.simulator(0).scenario().start);
  EXPECT_EQ(single.simulator(0).scenario().goal, env.simulator(0).scenario().goal);
  // resumed with another list, the running episodes keep their own seeds and the next steps agree
  BatchEnv rebuilt(hills(), 4, config);
  rebuilt.setHardScenarioSeeds({11, 500, 77777});
  const std::vector<EpisodeReplay> replays = env.episodeReplays();
  BatchEnv other_list(hills(), 4, config);
  other_list.setHardScenarioSeeds({9});
  other_list.restoreEpisodeReplays(replays);
  EXPECT_EQ(other_list.scenarioSeeds(), env.scenarioSeeds());
  EXPECT_EQ(other_list.observations(), env.observations());
  rebuilt.restoreEpisodeReplays(replays);
  for (int step = 0; step < 40; ++step) {
    env.step(actions.data());
    rebuilt.step(actions.data());
    ASSERT_EQ(rebuilt.observations(), env.observations()) << "step " << step;
    ASSERT_EQ(rebuilt.scenarioSeeds(), env.scenarioSeeds()) << "step " << step;
  }
  // bad input: a seed outside the env's range, named; nothing changed
  try {
    env.setHardScenarioSeeds({5, 900000});
    FAIL() << "a seed outside the range was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("900000"), std::string::npos) << e.what();
  }
  EXPECT_EQ(env.hardScenarioSeeds(), listed);
  std::vector<EpisodeReplay> bad = env.episodeReplays();
  bad[2].scenario_seed = 950000;
  EXPECT_THROW(env.restoreEpisodeReplays(bad), std::invalid_argument);
  EnvConfig wrong = config;
  wrong.hard_replay_probability = 1.5;
  EXPECT_THROW(BatchEnv(hills(), 1, wrong), std::invalid_argument);
}

TEST(ActionMap, UnmapInvertsMapAndClipsOutsideTheRanges) {
  const ActionMap m;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int k = 0; k < 200; ++k) {
    const float a[4] = {u(rng), u(rng), u(rng), u(rng)};
    float back[4];
    m.unmap(m.map(a), back);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(back[i], a[i], 1e-5) << "component " << i;
  }
  // theta one turn away is the same angle; fields beyond the ranges come back at the ends
  float out[4];
  m.unmap(FieldAction{30.0, 0.001, 40.0, m.theta + 2.0 * 3.141592653589793 + 0.5}, out);
  EXPECT_FLOAT_EQ(out[0], 1.0f);
  EXPECT_FLOAT_EQ(out[1], -1.0f);
  EXPECT_FLOAT_EQ(out[2], 1.0f);
  EXPECT_NEAR(out[3], 0.5 / m.theta_span, 1e-6);
  EXPECT_THROW(m.unmap(FieldAction{1.0, -0.6, 0.8, 1.1}, out), std::invalid_argument);
  EXPECT_THROW(m.unmap(FieldAction{1.0, 0.6, 0.8, NAN}, out), std::invalid_argument);
}
