#include "rfppo/policy_file.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "rfppo/errors.hpp"

namespace rfppo {

namespace {

using json = nlohmann::json;

struct TensorView {
  std::string dtype;
  std::vector<std::size_t> shape;
  const char* data = nullptr;
  std::size_t bytes = 0;
};

class SafetensorsFile {
 public:
  explicit SafetensorsFile(const std::string& path) : path_(path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FileNotFound(path);
    std::ostringstream buffer;
    buffer << in.rdbuf();
    bytes_ = buffer.str();
    if (bytes_.size() < 8) fail("is not a safetensors file (too short)");
    std::uint64_t n = 0;
    for (int k = 7; k >= 0; --k) n = (n << 8) | static_cast<unsigned char>(bytes_[static_cast<std::size_t>(k)]);
    if (n < 2 || n > bytes_.size() - 8) fail("is not a safetensors file (its header length does not fit)");
    try {
      header_ = json::parse(bytes_.begin() + 8, bytes_.begin() + 8 + static_cast<std::ptrdiff_t>(n));
    } catch (const json::exception&) {
      fail("is not a safetensors file (its header is not JSON)");
    }
    data_offset_ = 8 + n;
  }

  [[noreturn]] void fail(const std::string& what) const { throw std::invalid_argument("'" + path_ + "' " + what); }

  std::string metadata(const std::string& key) const {
    if (!header_.is_object() || !header_.contains("__metadata__")) return "";
    const json& m = header_.at("__metadata__");
    if (!m.is_object() || !m.contains(key) || !m.at(key).is_string()) return "";
    return m.at(key).get<std::string>();
  }

  TensorView tensor(const std::string& name, const char* dtype, std::size_t rank) const {
    if (!has(name)) fail("lacks the tensor '" + name + "'");
    const json& t = header_.at(name);
    if (!t.is_object()) fail("holds '" + name + "' without a tensor description");
    TensorView v;
    v.dtype = t.at("dtype").get<std::string>();
    v.shape = t.at("shape").get<std::vector<std::size_t>>();
    const auto offsets = t.at("data_offsets").get<std::vector<std::size_t>>();
    if (v.dtype != dtype) fail("holds '" + name + "' as " + v.dtype + ", expected " + dtype);
    if (v.shape.size() != rank) fail("holds '" + name + "' with " + std::to_string(v.shape.size()) + " dimensions");
    std::size_t count = 1;
    for (std::size_t d : v.shape) {
      if (d > (std::size_t{1} << 31) || count > (std::size_t{1} << 31) / std::max<std::size_t>(d, 1))
        fail("holds '" + name + "' with a shape too large for a policy");
      count *= d;
    }
    const std::size_t item = std::string(dtype) == "F64" ? 8 : 4;
    if (offsets.size() != 2 || offsets[1] < offsets[0] || offsets[1] - offsets[0] != count * item ||
        offsets[1] > bytes_.size() - data_offset_)  // (data_offset_ <= size: no overflow)
      fail("holds '" + name + "' with data that does not fit its shape");
    v.data = bytes_.data() + data_offset_ + offsets[0];
    v.bytes = offsets[1] - offsets[0];
    return v;
  }

  template <typename T>
  std::vector<T> values(const TensorView& v, const std::string& name) const {
    std::vector<T> out(v.bytes / sizeof(T));
    std::memcpy(out.data(), v.data, v.bytes);  // little-endian on every platform rfppo builds for
    for (T x : out)
      if (!std::isfinite(x)) fail("holds a non-finite value in '" + name + "'");
    return out;
  }

  bool has(const std::string& name) const { return header_.is_object() && header_.contains(name); }

 private:
  std::string path_, bytes_;
  json header_;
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
    else if (value.is_number_integer() && s.kind == SettingKind::Integer) v = value.get<std::int64_t>();
    else if (value.is_number()) v = value.get<double>();
    else if (value.is_array()) v = value.get<std::vector<double>>();
    else if (value.is_string()) v = value.get<std::string>();
    else throw std::invalid_argument(where + ": env config '" + key + "' has the wrong type");
    if (s.kind == SettingKind::Integer && std::holds_alternative<double>(v)) {
      const double d = std::get<double>(v);
      if (d != std::floor(d)) throw std::invalid_argument(where + ": env config '" + key + "' must be an integer");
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
    doc = json::parse(file.metadata("policy"));
  } catch (const json::exception& e) {
    file.fail(std::string("has an unreadable policy document: ") + e.what());
  }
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
    if (doc.at("observation_size").get<std::size_t>() != env.observationSize())
      file.fail("says observations of " + std::to_string(doc.at("observation_size").get<std::size_t>()) +
                " values, its env config gives " + std::to_string(env.observationSize()));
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
