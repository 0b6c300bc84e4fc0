#include "rfppo/rollout.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "validate.hpp"

namespace rfppo {

namespace {
constexpr std::size_t kActionSize = 4;
}

void RunningMeanStd::update(const float* x, std::size_t rows) {
  if (rows == 0) return;
  const std::size_t dim = mean.size();
  const double n = static_cast<double>(rows);
  const double total = count + n;
  for (std::size_t d = 0; d < dim; ++d) {
    double sum = 0.0;
    for (std::size_t r = 0; r < rows; ++r) sum += x[r * dim + d];
    const double batch_mean = sum / n;
    double squares = 0.0;
    for (std::size_t r = 0; r < rows; ++r) {
      const double e = x[r * dim + d] - batch_mean;
      squares += e * e;
    }
    const double batch_var = squares / n;
    const double delta = batch_mean - mean[d];
    mean[d] += delta * n / total;
    var[d] = (var[d] * count + batch_var * n + delta * delta * count * n / total) / total;
  }
  count = total;
}

void RunningMeanStd::normalize(const float* x, std::size_t rows, double clip, float* out) const {
  const std::size_t dim = mean.size();
  for (std::size_t d = 0; d < dim; ++d) {
    const double inv = 1.0 / std::sqrt(var[d] + 1e-8);
    for (std::size_t r = 0; r < rows; ++r)
      out[r * dim + d] = static_cast<float>(std::clamp((x[r * dim + d] - mean[d]) * inv, -clip, clip));
  }
}

void RolloutSettings::validate() const {
  if (steps == 0 || steps > 1'000'000) throw std::invalid_argument("rollout steps must be in [1, 1e6], got " + std::to_string(steps));
  if (!(gamma >= 0.0 && gamma <= 1.0)) throw std::invalid_argument("gamma must be in [0, 1], got " + detail::str(gamma));
  if (!std::isfinite(reward_scale)) throw std::invalid_argument("reward_scale must be finite, got " + detail::str(reward_scale));
  if (!(obs_clip > 0.0) || !std::isfinite(obs_clip))
    throw std::invalid_argument("obs_clip must be > 0 and finite, got " + detail::str(obs_clip));
}

RolloutCollector::RolloutCollector(BatchEnv& env, RolloutSettings settings) : env_(env), settings_(settings) {
  settings_.validate();
  const std::size_t tn = settings_.steps * env_.size();
  observations_.assign(tn * env_.observationSize(), 0.0f);
  actions_.assign(tn * kActionSize, 0.0f);
  log_probs_.assign(tn, 0.0f);
  values_.assign(tn, 0.0f);
  rewards_.assign(tn, 0.0f);
  dones_.assign(tn, 0.0f);
  next_values_.assign(env_.size(), 0.0f);
  teacher_actions_.assign(tn * kActionSize, 0.0f);
  teacher_mask_.assign(tn, 0.0f);
}

void RolloutCollector::setPolicy(DenseNetwork actor, DenseNetwork critic, std::vector<float> log_std) {
  if (critic.layerCount() == 0) throw std::invalid_argument("the actor and the critic need layers");
  GaussianPolicy policy(std::move(actor), std::move(critic), std::move(log_std), env_.observationSize());
  if (policy.actionSize() != kActionSize)
    throw std::invalid_argument("the actor gives " + std::to_string(policy.actionSize()) + " outputs, the env takes 4");
  policy_ = std::move(policy);
  has_policy_ = true;
}

std::vector<EpisodeRecord> RolloutCollector::collect(const float* noise, RunningMeanStd& stats) {
  if (!has_policy_) throw std::logic_error("RolloutCollector::collect before setPolicy");
  const std::size_t n_envs = env_.size(), dim = env_.observationSize(), A = kActionSize;
  if (settings_.normalize && (stats.mean.size() != dim || stats.var.size() != dim))
    throw std::invalid_argument("observation statistics have " + std::to_string(stats.mean.size()) +
                                " entries, the env observes " + std::to_string(dim));
  auto normalize = [&](const float* raw, std::size_t rows, float* out) {
    if (settings_.normalize)
      stats.normalize(raw, rows, settings_.obs_clip, out);
    else
      std::copy(raw, raw + rows * dim, out);
  };
  env_actions_.resize(n_envs * A);
  std::vector<EpisodeRecord> episodes;

  // The observation the first step acts on: the env's current one, normalised with the
  // statistics as they stand (they already include it).
  normalize(env_.observations().data(), n_envs, observations_.data());
  for (std::size_t t = 0; t < settings_.steps; ++t) {
    float* obs_t = observations_.data() + t * n_envs * dim;
    float* act_t = actions_.data() + t * n_envs * A;
    const float* noise_t = noise + t * n_envs * A;
    policy_.sample(obs_t, n_envs, noise_t, act_t, log_probs_.data() + t * n_envs, values_.data() + t * n_envs, scratch_);
    for (std::size_t k = 0; k < n_envs * A; ++k) env_actions_[k] = std::clamp(act_t[k], -1.0f, 1.0f);
    env_.step(env_actions_.data());
    std::copy(env_.teacherActions().begin(), env_.teacherActions().end(), teacher_actions_.begin() + t * n_envs * A);
    std::copy(env_.teacherMask().begin(), env_.teacherMask().end(), teacher_mask_.begin() + t * n_envs);

    const std::vector<std::uint8_t>& term = env_.terminated();
    const std::vector<std::uint8_t>& trunc = env_.truncated();
    const std::vector<float>& final_obs = env_.finalObservations();
    // Truncated episodes: V(final observation), normalised with the statistics before this step's update
    final_rows_.clear();
    std::vector<std::size_t> truncated;
    for (std::size_t i = 0; i < n_envs; ++i)
      if (trunc[i] && !term[i]) {
        truncated.push_back(i);
        final_rows_.insert(final_rows_.end(), final_obs.begin() + i * dim, final_obs.begin() + (i + 1) * dim);
      }
    std::vector<float> bootstrap(truncated.size(), 0.0f);
    if (!truncated.empty()) {
      final_normalized_.resize(final_rows_.size());
      normalize(final_rows_.data(), truncated.size(), final_normalized_.data());
      policy_.value(final_normalized_.data(), truncated.size(), bootstrap.data(), scratch_);
    }
    std::size_t next_truncated = 0;
    for (std::size_t i = 0; i < n_envs; ++i) {
      double reward = static_cast<double>(env_.rewards()[i]) * settings_.reward_scale;
      if (next_truncated < truncated.size() && truncated[next_truncated] == i)
        reward += settings_.gamma * bootstrap[next_truncated++];
      const bool done = term[i] || trunc[i];
      rewards_[t * n_envs + i] = static_cast<float>(reward);
      dones_[t * n_envs + i] = done ? 1.0f : 0.0f;
      if (done) episodes.push_back({env_.episodeReturns()[i], env_.episodeLengths()[i], env_.endStatus()[i],
                                      env_.scenarioSeeds()[i], env_.episodeFilteredSteps()[i]});
    }
    if (settings_.normalize) stats.update(env_.observations().data(), n_envs);
    if (t + 1 < settings_.steps) {
      normalize(env_.observations().data(), n_envs, obs_t + n_envs * dim);
    } else {
      final_normalized_.resize(n_envs * dim);
      normalize(env_.observations().data(), n_envs, final_normalized_.data());
      policy_.value(final_normalized_.data(), n_envs, next_values_.data(), scratch_);
    }
  }
  return episodes;
}

}  // namespace rfppo
