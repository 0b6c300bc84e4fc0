#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

#include "rfppo/batch_env.hpp"
#include "rfppo/dense_network.hpp"
#include "rfppo/rollout.hpp"
#include "test_terrains.hpp"

using namespace rfppo;
using rfppo::test_terrains::hills;

namespace {

std::vector<float> randomValues(std::size_t n, std::mt19937& rng, float scale) {
  std::normal_distribution<float> g(0.0f, scale);
  std::vector<float> v(n);
  for (float& x : v) x = g(rng);
  return v;
}

/// A random network with the given layer widths, and its layers as Eigen matrices.
DenseNetwork randomNetwork(const std::vector<std::size_t>& widths, std::mt19937& rng,
                           std::vector<std::pair<Eigen::MatrixXf, Eigen::RowVectorXf>>* reference = nullptr) {
  DenseNetwork net;
  for (std::size_t k = 0; k + 1 < widths.size(); ++k) {
    auto w = randomValues(widths[k] * widths[k + 1], rng, 1.0f / std::sqrt(static_cast<float>(widths[k])));
    auto b = randomValues(widths[k + 1], rng, 0.1f);
    if (reference) {
      Eigen::MatrixXf W(widths[k], widths[k + 1]);
      for (std::size_t i = 0; i < widths[k]; ++i)
        for (std::size_t j = 0; j < widths[k + 1]; ++j) W(i, j) = w[i * widths[k + 1] + j];
      reference->emplace_back(W, Eigen::Map<Eigen::RowVectorXf>(b.data(), b.size()));
    }
    net.addLayer(w, b, widths[k], widths[k + 1]);
  }
  return net;
}
}  // namespace

TEST(DenseNetwork, ForwardMatchesMatrixProductsWithReluBetweenLayers) {
  std::mt19937 rng(4);
  std::vector<std::pair<Eigen::MatrixXf, Eigen::RowVectorXf>> ref;
  // odd widths: the vectorised loops' remainders are exercised too
  const DenseNetwork net = randomNetwork({13, 37, 64, 5}, rng, &ref);
  const std::size_t batch = 7;
  const std::vector<float> x = randomValues(batch * 13, rng, 1.0f);
  std::vector<float> out(batch * 5), scratch;
  net.forward(x.data(), batch, out.data(), scratch);
  Eigen::MatrixXf a = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(x.data(), batch, 13);
  for (std::size_t k = 0; k < ref.size(); ++k) {
    a = (a * ref[k].first).rowwise() + ref[k].second;
    if (k + 1 < ref.size()) a = a.cwiseMax(0.0f);
  }
  int negatives = 0;
  for (std::size_t n = 0; n < batch; ++n)
    for (std::size_t j = 0; j < 5; ++j) {
      EXPECT_NEAR(out[n * 5 + j], a(n, j), 1e-4f * (1.0f + std::abs(a(n, j))));
      negatives += out[n * 5 + j] < 0;
    }
  EXPECT_GT(negatives, 0);  // no ReLU after the last layer
}

TEST(DenseNetwork, RefusesLayersThatDoNotChainOrHoldNonFiniteValues) {
  DenseNetwork net;
  EXPECT_THROW(net.inputSize(), std::logic_error);
  EXPECT_THROW(net.addLayer(std::vector<float>(6, 0.f), std::vector<float>(3, 0.f), 2, 2), std::invalid_argument);
  EXPECT_THROW(net.addLayer(std::vector<float>(6, 0.f), std::vector<float>(2, 0.f), 2, 3), std::invalid_argument);
  net.addLayer(std::vector<float>(6, 0.f), std::vector<float>(3, 0.f), 2, 3);
  EXPECT_THROW(net.addLayer(std::vector<float>(8, 0.f), std::vector<float>(2, 0.f), 4, 2), std::invalid_argument);
  std::vector<float> bad(6, 0.f);
  bad[4] = std::nanf("");
  EXPECT_THROW(net.addLayer(bad, std::vector<float>(2, 0.f), 3, 2), std::invalid_argument);
  EXPECT_EQ(net.layerCount(), 1u);
}

TEST(RunningMeanStd, TwoBatchesGiveTheStatisticsOfTheirUnion) {
  std::mt19937 rng(2);
  const std::size_t dim = 3, n1 = 5, n2 = 11;
  std::vector<float> x = randomValues((n1 + n2) * dim, rng, 4.0f);
  for (std::size_t r = 0; r < n1 + n2; ++r) x[r * dim + 1] += 100.0f;  // a large offset in one column
  RunningMeanStd stats{std::vector<double>(dim, 0.0), std::vector<double>(dim, 1.0), 0.0};
  stats.update(x.data(), n1);
  stats.update(x.data() + n1 * dim, n2);
  for (std::size_t d = 0; d < dim; ++d) {
    double mean = 0.0, var = 0.0;
    for (std::size_t r = 0; r < n1 + n2; ++r) mean += x[r * dim + d];
    mean /= (n1 + n2);
    for (std::size_t r = 0; r < n1 + n2; ++r) var += (x[r * dim + d] - mean) * (x[r * dim + d] - mean);
    var /= (n1 + n2);
    EXPECT_NEAR(stats.mean[d], mean, 1e-9 * (1 + std::abs(mean)));
    EXPECT_NEAR(stats.var[d], var, 1e-9 * (1 + var));
  }
  EXPECT_DOUBLE_EQ(stats.count, static_cast<double>(n1 + n2));
  std::vector<float> z(dim);
  stats.normalize(x.data(), 1, 0.5, z.data());
  for (float v : z) EXPECT_LE(std::abs(v), 0.5f);  // clipped
}

// The collector against the same loop written out step by step on an identical env.
TEST(RolloutCollector, MatchesAStepByStepLoopOnATwinEnvIncludingTruncationBootstrap) {
  EnvConfig config;
  config.generator.route_length_m = 30000;
  config.max_steps = 7;  // episodes truncate inside the rollout
  const std::size_t n_envs = 3, steps = 20;
  BatchEnv env(hills(201), n_envs, config), twin(hills(201), n_envs, config);
  env.reset(5);
  twin.reset(5);
  const std::size_t dim = env.observationSize();
  std::mt19937 rng(8);
  std::vector<std::pair<Eigen::MatrixXf, Eigen::RowVectorXf>> actor_ref, critic_ref;
  RolloutSettings settings{steps, 0.9, 0.5, true, 5.0};
  RolloutCollector collector(env, settings);
  const std::vector<float> log_std = {-0.5f, -1.0f, 0.0f, -2.0f};
  collector.setPolicy(randomNetwork({dim, 16, 4}, rng, &actor_ref), randomNetwork({dim, 16, 1}, rng, &critic_ref), log_std);
  const std::vector<float> noise = randomValues(steps * n_envs * 4, rng, 1.0f);
  RunningMeanStd stats{std::vector<double>(dim, 0.0), std::vector<double>(dim, 1.0), 1e-4};
  stats.update(env.observations().data(), n_envs);
  RunningMeanStd twin_stats = stats;
  const std::vector<EpisodeRecord> episodes = collector.collect(noise.data(), stats);

  auto forward = [&](const std::vector<std::pair<Eigen::MatrixXf, Eigen::RowVectorXf>>& ref, const float* x) {
    Eigen::RowVectorXf a = Eigen::Map<const Eigen::RowVectorXf>(x, dim);
    for (std::size_t k = 0; k < ref.size(); ++k) {
      a = a * ref[k].first + ref[k].second;
      if (k + 1 < ref.size()) a = a.cwiseMax(0.0f);
    }
    return a;
  };
  std::vector<float> obs(n_envs * dim), actions(n_envs * 4), final_norm(dim);
  twin_stats.normalize(twin.observations().data(), n_envs, 5.0, obs.data());
  std::size_t truncations = 0, ended = 0;
  for (std::size_t t = 0; t < steps; ++t) {
    for (std::size_t i = 0; i < n_envs; ++i) {
      for (std::size_t d = 0; d < dim; ++d)
        ASSERT_NEAR(collector.observations()[(t * n_envs + i) * dim + d], obs[i * dim + d], 1e-5) << t;
      const Eigen::RowVectorXf mean = forward(actor_ref, &obs[i * dim]).array().tanh();
      ASSERT_NEAR(collector.values()[t * n_envs + i], forward(critic_ref, &obs[i * dim])(0), 1e-4);
      double log_prob = 0.0;
      for (int a = 0; a < 4; ++a) {
        const float z = noise[(t * n_envs + i) * 4 + a];
        const float raw = mean(a) + std::exp(log_std[a]) * z;
        ASSERT_NEAR(collector.actions()[(t * n_envs + i) * 4 + a], raw, 1e-5);
        actions[i * 4 + a] = collector.actions()[(t * n_envs + i) * 4 + a];  // the twin flies the same actions
        log_prob += -0.5 * z * z - log_std[a] - 0.5 * std::log(2 * M_PI);
      }
      ASSERT_NEAR(collector.logProbs()[t * n_envs + i], log_prob, 1e-4);
    }
    twin.step(actions.data());  // clamps to [-1, 1] as the collector does
    for (std::size_t i = 0; i < n_envs; ++i) {
      double reward = twin.rewards()[i] * 0.5;
      if (twin.truncated()[i] && !twin.terminated()[i]) {
        twin_stats.normalize(&twin.finalObservations()[i * dim], 1, 5.0, final_norm.data());
        reward += 0.9 * forward(critic_ref, final_norm.data())(0);
        ++truncations;
      }
      const bool done = twin.terminated()[i] || twin.truncated()[i];
      ended += done;
      ASSERT_NEAR(collector.rewards()[t * n_envs + i], reward, 1e-4 * (1 + std::abs(reward))) << t << " " << i;
      ASSERT_EQ(collector.dones()[t * n_envs + i], done ? 1.0f : 0.0f);
    }
    twin_stats.update(twin.observations().data(), n_envs);
    twin_stats.normalize(twin.observations().data(), n_envs, 5.0, obs.data());
  }
  for (std::size_t i = 0; i < n_envs; ++i)
    EXPECT_NEAR(collector.nextValues()[i], forward(critic_ref, &obs[i * dim])(0), 1e-4);
  EXPECT_GT(truncations, 0u);
  EXPECT_EQ(episodes.size(), ended);
  for (const EpisodeRecord& e : episodes) EXPECT_EQ(e.length, 7);
  for (std::size_t d = 0; d < dim; ++d) EXPECT_NEAR(stats.mean[d], twin_stats.mean[d], 1e-9);
  EXPECT_DOUBLE_EQ(stats.count, twin_stats.count);
}

TEST(RolloutCollector, RefusesNetworksThatDoNotFitTheEnvAndCollectBeforeAPolicy) {
  EnvConfig config;
  config.generator.route_length_m = 30000;
  BatchEnv env(hills(201), 2, config);
  env.reset(1);
  const std::size_t dim = env.observationSize();
  std::mt19937 rng(1);
  EXPECT_THROW(RolloutCollector(env, RolloutSettings{0, 0.9, 1.0, true, 5.0}), std::invalid_argument);
  EXPECT_THROW(RolloutCollector(env, RolloutSettings{4, 1.5, 1.0, true, 5.0}), std::invalid_argument);
  RolloutCollector c(env, RolloutSettings{4, 0.9, 1.0, true, 5.0});
  RunningMeanStd stats{std::vector<double>(dim, 0.0), std::vector<double>(dim, 1.0), 1.0};
  std::vector<float> noise(4 * 2 * 4, 0.0f);
  EXPECT_THROW(c.collect(noise.data(), stats), std::logic_error);
  EXPECT_THROW(c.setPolicy(randomNetwork({dim + 1, 8, 4}, rng), randomNetwork({dim, 8, 1}, rng), {0, 0, 0, 0}),
               std::invalid_argument);
  EXPECT_THROW(c.setPolicy(randomNetwork({dim, 8, 3}, rng), randomNetwork({dim, 8, 1}, rng), {0, 0, 0, 0}),
               std::invalid_argument);
  EXPECT_THROW(c.setPolicy(randomNetwork({dim, 8, 4}, rng), randomNetwork({dim, 8, 2}, rng), {0, 0, 0, 0}),
               std::invalid_argument);
  EXPECT_THROW(c.setPolicy(randomNetwork({dim, 8, 4}, rng), randomNetwork({dim, 8, 1}, rng), {0, 0, NAN, 0}),
               std::invalid_argument);
  c.setPolicy(randomNetwork({dim, 8, 4}, rng), randomNetwork({dim, 8, 1}, rng), {0, 0, 0, 0});
  RunningMeanStd wrong{std::vector<double>(dim - 1, 0.0), std::vector<double>(dim - 1, 1.0), 1.0};
  EXPECT_THROW(c.collect(noise.data(), wrong), std::invalid_argument);
  EXPECT_NO_THROW(c.collect(noise.data(), stats));
}
