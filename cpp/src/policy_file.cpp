#include "rfppo/policy_file.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <tuple>
#include <stdexcept>

#include "json_parse.hpp"
#include "rfppo/errors.hpp"
#include "rfppo/file_io.hpp"
#include "validate.hpp"

namespace rfppo {

namespace {

using json = nlohmann::json;

struct TensorView {
  std::string dtype;
  std::vector<std::size_t> shape;
  const char* data = nullptr;
  std::size_t bytes = 0;
};

constexpr std::size_t kMaxHeaderBytes = std::size_t{1} << 20;  ///< a policy's header is a few kB (the shipped: 3 kB)

/// A JSON value as a non-negative integer, or the message `what` (negative, fractional, huge: refused).
std::size_t nonNegativeInteger(const json& j, const std::string& what) {
  if (!j.is_number_unsigned() && !(j.is_number_integer() && j.get<std::int64_t>() >= 0))
    throw std::invalid_argument(what + " must be a non-negative integer, got " + j.dump());
  return j.get<std::size_t>();
}

std::size_t itemSize(const std::string& dtype) {
  static const std::map<std::string, std::size_t> sizes = {
      {"BOOL", 1}, {"U8", 1}, {"I8", 1}, {"F8_E5M2", 1}, {"F8_E4M3", 1}, {"I16", 2}, {"U16", 2}, {"F16", 2},
      {"BF16", 2}, {"I32", 4}, {"U32", 4}, {"F32", 4}, {"I64", 8}, {"U64", 8}, {"F64", 8}};
  const auto it = sizes.find(dtype);
  return it == sizes.end() ? 0 : it->second;
}

/// A safetensors file read within bounds and checked as the format requires (and as the Python
/// reader checks): a header of at most 1 MB, every tensor's bytes = its dtype x shape, the
/// tensors' byte ranges ordered, disjoint and covering the data exactly; the file's size is the
/// header's plus the data's (a device, a pipe or a file over kMaxPolicyFileBytes is refused first).
class SafetensorsFile {
 public:
  explicit SafetensorsFile(const std::string& path) : path_(path) {
    const std::size_t size = checkedInputSize(path, kMaxPolicyFileBytes, "policy file");
    if (size < 8) fail("is not a safetensors file (too short)");
    const std::string prefix = readFileRange(path, 0, 8);
    std::uint64_t n = 0;
    for (int k = 7; k >= 0; --k) n = (n << 8) | static_cast<unsigned char>(prefix[static_cast<std::size_t>(k)]);
    if (n < 2 || n > size - 8) fail("is not a safetensors file (its header length does not fit)");
    if (n > kMaxHeaderBytes) fail("is not a policy file (a header of " + std::to_string(n) + " bytes, over 1 MB)");
    const std::string header = readFileRange(path, 8, n);
    try {
      header_ = detail::parseJson(header, "its header");
    } catch (const std::invalid_argument& e) {
      fail(std::string("is not a safetensors file (") + e.what() + ")");
    }
    if (!header_.is_object()) fail("is not a safetensors file (its header is not a JSON object)");
    data_offset_ = 8 + n;
    checkLayout(size - data_offset_);
    data_ = readFileRange(path, data_offset_, size - data_offset_);
  }

  [[noreturn]] void fail(const std::string& what) const { throw std::invalid_argument("'" + path_ + "' " + what); }

  std::string metadata(const std::string& key) const {
    if (!header_.contains("__metadata__")) return "";
    const json& m = header_.at("__metadata__");
    if (!m.is_object() || !m.contains(key) || !m.at(key).is_string()) return "";
    return m.at(key).get<std::string>();
  }

  TensorView tensor(const std::string& name, const char* dtype, std::size_t rank) const {
    if (!has(name)) fail("lacks the tensor '" + name + "'");
    const auto& [v, begin] = tensors_.at(name);
    if (v.dtype != dtype) fail("holds '" + name + "' as " + v.dtype + ", expected " + dtype);
    if (v.shape.size() != rank) fail("holds '" + name + "' with " + std::to_string(v.shape.size()) + " dimensions");
    TensorView out = v;
    out.data = data_.data() + begin;
    return out;
  }

  template <typename T>
  std::vector<T> values(const TensorView& v, const std::string& name) const {
    std::vector<T> out(v.bytes / sizeof(T));
    std::memcpy(out.data(), v.data, v.bytes);  // little-endian on every platform rfppo builds for
    for (T x : out)
      if (!std::isfinite(x)) fail("holds a non-finite value in '" + name + "'");
    return out;
  }

  bool has(const std::string& name) const { return tensors_.count(name) > 0; }

 private:
  /// Every tensor's description, and their byte ranges ordered, disjoint and covering `data_bytes`.
  void checkLayout(std::size_t data_bytes) {
    std::vector<std::tuple<std::size_t, std::size_t, std::string>> ranges;
    for (const auto& [name, t] : header_.items()) {
      if (name == "__metadata__") continue;
      const std::string what = "tensor '" + name + "'";
      if (!t.is_object() || !t.contains("dtype") || !t.contains("shape") || !t.contains("data_offsets") ||
          !t.at("dtype").is_string() || !t.at("shape").is_array() || !t.at("data_offsets").is_array() ||
          t.at("data_offsets").size() != 2 || t.at("shape").size() > 8)
        fail("holds the " + what + " without a valid description (dtype, shape, data_offsets)");
      TensorView v;
      v.dtype = t.at("dtype").get<std::string>();
      const std::size_t item = itemSize(v.dtype);
      if (item == 0) fail("holds the " + what + " of the unknown dtype '" + v.dtype + "'");
      std::size_t count = 1;
      for (const json& d : t.at("shape")) {
        const std::size_t extent = nonNegativeInteger(d, "the shape of " + what);
        if (extent != 0 && count > data_bytes / extent) fail("holds the " + what + " with a shape larger than the file");
        count *= extent;
        v.shape.push_back(extent);
      }
      const std::size_t begin = nonNegativeInteger(t.at("data_offsets")[0], "the data_offsets of " + what);
      const std::size_t end = nonNegativeInteger(t.at("data_offsets")[1], "the data_offsets of " + what);
      if (end < begin || end > data_bytes || end - begin != count * item)
        fail("holds '" + name + "' with data that does not fit its shape");
      v.bytes = end - begin;
      ranges.emplace_back(begin, end, name);
      tensors_[name] = {v, begin};
    }
    std::sort(ranges.begin(), ranges.end());
    for (std::size_t k = 1; k < ranges.size(); ++k)  // overlaps first: a tensor read from another's bytes
      if (std::get<0>(ranges[k]) < std::get<1>(ranges[k - 1]))
        fail("holds '" + std::get<2>(ranges[k]) + "' with data overlapping that of '" + std::get<2>(ranges[k - 1]) +
             "' (data_offsets)");
    std::size_t covered = 0;
    for (const auto& [begin, end, name] : ranges) {
      if (begin > covered) fail("has " + std::to_string(begin - covered) + " bytes before '" + name + "' that no tensor holds");
      covered = end;
    }
    if (covered != data_bytes)
      fail("has " + std::to_string(data_bytes - covered) + " bytes after its last tensor that no tensor holds");
  }

  std::string path_, data_;
  json header_;
  std::map<std::string, std::pair<TensorView, std::size_t>> tensors_;  ///< name -> (description, first byte)
  std::size_t data_offset_ = 0;
};

/// The env settings of the file's JSON, through the env's setting table.
EnvConfig envFromJson(const json& j, const std::string& where) {
  if (!j.is_object()) throw std::invalid_argument(where + ": env_config must be an object");
  EnvConfig c;
  const SettingTable<EnvConfig>& table = envConfigSettings();
  for (const auto& [key, value] : j.items()) {
    const Setting<EnvConfig>& s = findSetting(table, key, "env config");
    SettingValue v;
    if (value.is_boolean()) v = value.get<bool>();
    else if (value.is_number_unsigned() && value.get<std::uint64_t>() > std::uint64_t{1} << 53)
      throw std::invalid_argument(where + ": env config '" + key + "' is out of range (" + value.dump() + ")");
    else if (value.is_number_integer() && s.kind == SettingKind::Integer) v = value.get<std::int64_t>();
    else if (value.is_number()) v = value.get<double>();
    else if (value.is_array()) v = value.get<std::vector<double>>();
    else if (value.is_string()) v = value.get<std::string>();
    else throw std::invalid_argument(where + ": env config '" + key + "' has the wrong type");
    if (s.kind == SettingKind::Integer && std::holds_alternative<double>(v)) {
      const double d = std::get<double>(v);
      if (d != std::floor(d)) throw std::invalid_argument(where + ": env config '" + key + "' must be an integer");
      if (std::abs(d) > 9.0e15)  // (beyond, the double -> int64 cast is undefined or inexact)
        throw std::invalid_argument(where + ": env config '" + key + "' is out of range (" + value.dump() + ")");
      v = static_cast<std::int64_t>(d);
    }
    setSetting(table, c, key, v, "env config");
  }
  c.validate();
  return c;
}

}  // namespace

PolicyFile makePolicyFile(DenseNetwork actor, std::vector<float> log_std, std::vector<double> obs_mean,
                          std::vector<double> obs_var, bool normalize, double obs_clip, EnvConfig env,
                          std::string aircraft, std::string source) {
  env.validate();
  const std::size_t dim = env.observationSize();
  if (obs_mean.size() != dim || obs_var.size() != dim)
    throw std::invalid_argument("'" + source + "': observation statistics have " + std::to_string(obs_mean.size()) +
                                " entries, its env config observes " + std::to_string(dim));
  for (std::size_t k = 0; k < dim; ++k)
    if (!std::isfinite(obs_mean[k]) || !(obs_var[k] >= 0.0) || !std::isfinite(obs_var[k]))
      throw std::invalid_argument("'" + source + "': observation statistics hold a non-finite or negative value");
  if (!(obs_clip > 0.0) || !std::isfinite(obs_clip)) throw std::invalid_argument("'" + source + "': obs_clip must be > 0");
  if (aircraft != env.aircraft)
    throw std::invalid_argument("'" + source + "': trained for aircraft '" + aircraft + "' but its env config flies '" +
                                env.aircraft + "'");
  PolicyFile f;
  f.source = std::move(source);
  f.aircraft = std::move(aircraft);
  try {
    f.policy = GaussianPolicy(std::move(actor), DenseNetwork{}, std::move(log_std), dim);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("'" + f.source + "': " + e.what());
  }
  // Finite but huge weights overflow float32 in flight (inf - inf = NaN actions): refused here, naming
  // the policy, not mid-flight. The inputs are the clipped normalised observations, or for a policy
  // without normalisation raw observations, bounded by kRawObservationBound (docs/robustness.md).
  const double input_bound = normalize ? obs_clip : kRawObservationBound;
  const double bound = f.policy.actor().outputBound(input_bound);
  if (!(bound <= kMaxActorActivation))
    throw std::invalid_argument("'" + f.source + "': the actor's weights are too large to evaluate in float32 (its " +
                                "activations can reach " + detail::str(bound) + " for observations within +-" +
                                detail::str(input_bound) + "; limit " + detail::str(kMaxActorActivation) + ")");
  if (f.policy.actionSize() != 4)
    throw std::invalid_argument("'" + f.source + "': the actor gives " + std::to_string(f.policy.actionSize()) +
                                " actions, the env takes 4");
  f.env = std::move(env);
  f.statistics = {std::move(obs_mean), std::move(obs_var), 0.0};
  f.normalize = normalize;
  f.obs_clip = obs_clip;
  return f;
}

void meanActions(const PolicyFile& f, const float* raw, std::size_t rows, float* actions, std::vector<float>& normalized,
                 std::vector<float>& scratch) {
  const std::size_t n = rows * f.env.observationSize();
  normalized.resize(n);
  if (f.normalize)
    f.statistics.normalize(raw, rows, f.obs_clip, normalized.data());
  else
    std::copy(raw, raw + n, normalized.begin());
  f.policy.mean(normalized.data(), rows, actions, scratch);
}

PolicyFile loadPolicyFile(const std::string& path) {
  const SafetensorsFile file(path);
  const std::string format = file.metadata("format");
  if (format != kPolicyFileFormat)
    file.fail("is not an rfppo policy file (format '" + format + "', expected '" + kPolicyFileFormat +
              "'; a training checkpoint? rfppo-train writes NAME.policy.safetensors next to it)");
  json doc;
  try {
    doc = detail::parseJson(file.metadata("policy"), "its policy document");
  } catch (const std::invalid_argument& e) {
    file.fail(std::string("has an unreadable policy document: ") + e.what());
  }
  if (!doc.is_object()) file.fail("has a policy document that is not a JSON object");
  try {
    DenseNetwork actor;
    for (std::size_t k = 0; file.has("actor/layer_" + std::to_string(k) + "/weight"); ++k) {
      const std::string w = "actor/layer_" + std::to_string(k) + "/weight", b = "actor/layer_" + std::to_string(k) + "/bias";
      const TensorView wv = file.tensor(w, "F32", 2), bv = file.tensor(b, "F32", 1);
      actor.addLayer(file.values<float>(wv, w), file.values<float>(bv, b), wv.shape[0], wv.shape[1]);
    }
    if (actor.layerCount() == 0) file.fail("holds no actor layers");
    const TensorView ls = file.tensor("actor/log_std", "F32", 1);
    const TensorView mean = file.tensor("observation/mean", "F64", 1), var = file.tensor("observation/var", "F64", 1);
    EnvConfig env = envFromJson(doc.at("env_config"), "'" + path + "'");
    const std::size_t observation_size = nonNegativeInteger(doc.at("observation_size"), "observation_size");
    if (observation_size != env.observationSize())
      file.fail("says observations of " + std::to_string(observation_size) + " values, its env config gives " +
                std::to_string(env.observationSize()));
    PolicyFile f = makePolicyFile(std::move(actor), file.values<float>(ls, "actor/log_std"),
                                  file.values<double>(mean, "observation/mean"),
                                  file.values<double>(var, "observation/var"), doc.at("normalize").get<bool>(),
                                  doc.at("obs_clip").get<double>(), std::move(env), doc.value("aircraft", "paper"), path);
    f.rfppo_version = doc.value("rfppo_version", "");
    return f;
  } catch (const json::exception& e) {
    file.fail(std::string("has a bad policy document: ") + e.what());
  } catch (const std::invalid_argument& e) {  // a bad setting or weight: say which file holds it
    const std::string message = e.what();
    if (message.find(path) != std::string::npos) throw;
    file.fail("holds a bad policy: " + message);
  }
}

}  // namespace rfppo
