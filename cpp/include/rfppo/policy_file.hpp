#pragma once
// A trained policy as a file C++ reads with no Python (format rfppo-policy/1): a safetensors
// file (an 8-byte little-endian header length, a JSON header, raw little-endian tensors) with
//   actor/layer_K/weight  float32 [inputs, outputs] (y = x W + b), actor/layer_K/bias float32,
//   actor/log_std float32 [4], observation/mean and observation/var float64 [D],
// and in the header's __metadata__ "format": "rfppo-policy/1" and "policy": a JSON document with
// rfppo_version, observation_size, action_size, normalize, obs_clip, aircraft (preset name) and
// env_config (every EnvConfig setting by its table name: the env the policy was trained in).
// rfppo-train writes one next to every checkpoint; PolicyController and rfppo-plan read it.
#include <string>

#include "rfppo/batch_env.hpp"
#include "rfppo/gaussian_policy.hpp"
#include "rfppo/rollout.hpp"

namespace rfppo {

constexpr const char* kPolicyFileFormat = "rfppo-policy/1";
/// The largest raw observation a policy without normalisation is checked for (docs/robustness.md).
constexpr double kRawObservationBound = 1e6;
/// The largest activation a policy's actor may reach over its inputs (float32 ends at 3.4e38).
constexpr double kMaxActorActivation = 1e30;

struct PolicyFile {
  std::string source;         ///< where it was read from (for messages)
  std::string rfppo_version;  ///< of the rfppo that wrote it
  std::string aircraft;       ///< aircraft preset the policy was trained for
  EnvConfig env;              ///< the env settings it was trained with (observation, action map, filter)
  GaussianPolicy policy;      ///< the actor (no critic)
  RunningMeanStd statistics;  ///< frozen observation statistics
  bool normalize = true;
  double obs_clip = 10.0;
};

/// Reads and checks a policy file. Throws std::invalid_argument naming the file and the problem:
/// not a safetensors file, another format or version, a missing or misshapen tensor, weights that
/// do not fit the observation size of its env config, a non-finite value.
PolicyFile loadPolicyFile(const std::string& path);

/// The deterministic actions (in [-1, 1]^4) for `rows` raw observations: the frozen
/// normalisation, then the actor's mean. `normalized` and `scratch` are the caller's buffers.
void meanActions(const PolicyFile& policy, const float* raw, std::size_t rows, float* actions,
                 std::vector<float>& normalized, std::vector<float>& scratch);

/// A policy from its parts (what loadPolicyFile builds, for callers that hold the arrays).
PolicyFile makePolicyFile(DenseNetwork actor, std::vector<float> log_std,
                          std::vector<double> obs_mean, std::vector<double> obs_var, bool normalize, double obs_clip,
                          EnvConfig env, std::string aircraft, std::string source);

}  // namespace rfppo
