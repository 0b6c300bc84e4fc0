#pragma once
// One table per configuration struct: every setting's name, kind, unit, allowed range and
// meaning, with its default read off a default-constructed struct. The one schema of a config:
// the Python bindings read dicts through it, the Python dataclasses are made from it, MD-RRT*
// declares its OMPL parameters from it, and the structs' validate() checks ranges through it.
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace rfppo {

using SettingValue = std::variant<bool, std::int64_t, double, std::vector<double>, std::string>;
enum class SettingKind { Bool, Integer, Real, RealList, Text };

template <class Config>
struct Setting {
  std::string name;
  SettingKind kind = SettingKind::Real;
  std::string unit;  ///< "" for a pure number; the value is in this unit (degrees where it says so)
  std::string doc;
  double min = -std::numeric_limits<double>::infinity();  ///< allowed range (each entry of a list)
  double max = std::numeric_limits<double>::infinity();
  std::size_t max_entries = 0;  ///< lists only: at most this many entries
  std::function<SettingValue(const Config&)> get;
  std::function<void(Config&, const SettingValue&)> put;  ///< unchecked; use setSetting()
  std::vector<std::string> choices;  ///< text settings: the allowed values
  std::string earlier_name;          ///< the name Python used before (without the unit), still read; "" if none
};

template <class Config>
using SettingTable = std::vector<Setting<Config>>;

namespace settings {

inline std::string show(double v, int digits = 10) {
  std::ostringstream out;
  out.precision(digits);
  out << v;
  return out.str();
}

/// The value as OMPL's ParamSet takes it: exact (17 digits), bools as 0/1.
inline std::string paramString(const SettingValue& value) {
  if (const auto* b = std::get_if<bool>(&value)) return *b ? "1" : "0";
  if (const auto* i = std::get_if<std::int64_t>(&value)) return std::to_string(*i);
  if (const auto* d = std::get_if<double>(&value)) return show(*d, 17);
  if (const auto* text = std::get_if<std::string>(&value)) return *text;
  throw std::invalid_argument("a list is not an OMPL parameter value");
}

inline std::string show(const SettingValue& value) {
  if (const auto* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  if (const auto* i = std::get_if<std::int64_t>(&value)) return std::to_string(*i);
  if (const auto* d = std::get_if<double>(&value)) return show(*d);
  if (const auto* text = std::get_if<std::string>(&value)) return "'" + *text + "'";
  std::string out = "[";
  for (double v : std::get<std::vector<double>>(value)) out += (out.size() > 1 ? ", " : "") + show(v);
  return out + "]";
}

inline const char* kindName(SettingKind kind) {
  switch (kind) {
    case SettingKind::Bool: return "bool";
    case SettingKind::Integer: return "int";
    case SettingKind::Real: return "float";
    case SettingKind::RealList: return "list";
    case SettingKind::Text: return "str";
  }
  return "?";
}

inline std::string range(double lo, double hi) { return "[" + show(lo) + ", " + show(hi) + "]"; }

/// A real setting stored in `ref(config)`, scaled: stored = value * to_stored (degrees -> rad).
template <class Config, class Ref>
Setting<Config> real(std::string name, std::string unit, double lo, double hi, std::string doc, Ref ref,
                     double to_stored = 1.0) {
  Setting<Config> s{std::move(name), SettingKind::Real, std::move(unit), std::move(doc), lo, hi, 0, {}, {}};
  s.get = [ref, to_stored](const Config& c) { return SettingValue(ref(const_cast<Config&>(c)) / to_stored); };
  s.put = [ref, to_stored](Config& c, const SettingValue& v) { ref(c) = std::get<double>(v) * to_stored; };
  return s;
}

/// An integer setting (any integral field type).
template <class Config, class Ref>
Setting<Config> integer(std::string name, std::string unit, double lo, double hi, std::string doc, Ref ref) {
  Setting<Config> s{std::move(name), SettingKind::Integer, std::move(unit), std::move(doc), lo, hi, 0, {}, {}};
  s.get = [ref](const Config& c) { return SettingValue(static_cast<std::int64_t>(ref(const_cast<Config&>(c)))); };
  s.put = [ref](Config& c, const SettingValue& v) {
    using Field = std::remove_reference_t<decltype(ref(c))>;
    ref(c) = static_cast<Field>(std::get<std::int64_t>(v));
  };
  return s;
}

template <class Config, class Ref>
Setting<Config> boolean(std::string name, std::string doc, Ref ref) {
  Setting<Config> s{std::move(name), SettingKind::Bool, "", std::move(doc), 0, 1, 0, {}, {}};
  s.get = [ref](const Config& c) { return SettingValue(static_cast<bool>(ref(const_cast<Config&>(c)))); };
  s.put = [ref](Config& c, const SettingValue& v) { ref(c) = std::get<bool>(v); };
  return s;
}

template <class Config, class Ref>
Setting<Config> realList(std::string name, std::string unit, double lo, double hi, std::size_t max_entries,
                         std::string doc, Ref ref) {
  Setting<Config> s{std::move(name), SettingKind::RealList, std::move(unit), std::move(doc), lo, hi, max_entries,
                    {}, {}};
  s.get = [ref](const Config& c) { return SettingValue(ref(const_cast<Config&>(c))); };
  s.put = [ref](Config& c, const SettingValue& v) { ref(c) = std::get<std::vector<double>>(v); };
  return s;
}

/// A text setting, one of `choices`.
template <class Config, class Ref>
Setting<Config> text(std::string name, std::string doc, std::vector<std::string> choices, Ref ref) {
  Setting<Config> s{std::move(name), SettingKind::Text, "", std::move(doc), 0, 0, 0, {}, {}, std::move(choices)};
  s.get = [ref](const Config& c) { return SettingValue(ref(const_cast<Config&>(c))); };
  s.put = [ref](Config& c, const SettingValue& v) { ref(c) = std::get<std::string>(v); };
  return s;
}

/// `s`, also read under the name Python gave it before it carried its unit.
template <class Config>
Setting<Config> earlierName(Setting<Config> s, std::string name) {
  s.earlier_name = std::move(name);
  return s;
}

/// The settings of `inner` (a part of Outer reached by `part`), named with `prefix`.
template <class Outer, class Inner, class Part>
void appendNested(SettingTable<Outer>& out, const SettingTable<Inner>& inner, const std::string& prefix, Part part) {
  for (const Setting<Inner>& s : inner) {
    Setting<Outer> o{prefix + s.name, s.kind, s.unit, s.doc, s.min, s.max, s.max_entries, {}, {}, s.choices};
    o.get = [get = s.get, part](const Outer& c) { return get(part(const_cast<Outer&>(c))); };
    o.put = [put = s.put, part](Outer& c, const SettingValue& v) { put(part(c), v); };
    out.push_back(std::move(o));
  }
}

}  // namespace settings

/// Throws std::invalid_argument naming `what`, the setting and the value when `value` is not of
/// the setting's kind, not finite, or outside its range.
template <class Config>
void checkSetting(const Setting<Config>& s, const SettingValue& value, const std::string& what) {
  const std::string name = what + " '" + s.name + "'";
  auto inRange = [&](double v) {
    if (!std::isfinite(v) || v < s.min || v > s.max)
      throw std::invalid_argument(name + " must lie in " + settings::range(s.min, s.max) + ", got " + settings::show(v));
  };
  switch (s.kind) {
    case SettingKind::Bool:
      if (!std::holds_alternative<bool>(value)) throw std::invalid_argument(name + " must be true or false");
      return;
    case SettingKind::Integer:
      if (!std::holds_alternative<std::int64_t>(value)) throw std::invalid_argument(name + " must be an integer");
      inRange(static_cast<double>(std::get<std::int64_t>(value)));
      return;
    case SettingKind::Real:
      if (!std::holds_alternative<double>(value)) throw std::invalid_argument(name + " must be a number");
      inRange(std::get<double>(value));
      return;
    case SettingKind::RealList: {
      if (!std::holds_alternative<std::vector<double>>(value))
        throw std::invalid_argument(name + " must be a list of numbers");
      const auto& list = std::get<std::vector<double>>(value);
      if (s.max_entries > 0 && list.size() > s.max_entries)
        throw std::invalid_argument(name + " holds " + std::to_string(list.size()) + " entries, at most " +
                                    std::to_string(s.max_entries) + " are allowed");
      for (double v : list) inRange(v);
      return;
    }
    case SettingKind::Text: {
      const auto* text = std::get_if<std::string>(&value);
      if (!text) throw std::invalid_argument(name + " must be a string");
      std::string known;
      for (const std::string& c : s.choices) {
        if (c == *text) return;
        known += (known.empty() ? "" : ", ") + c;
      }
      throw std::invalid_argument(name + " must be one of " + known + ", got '" + *text + "'");
    }
  }
}

/// The setting called `name`; an unknown name throws std::invalid_argument naming it.
template <class Config>
const Setting<Config>& findSetting(const SettingTable<Config>& table, const std::string& name, const std::string& what) {
  for (const Setting<Config>& s : table)
    if (s.name == name) return s;
  throw std::invalid_argument("unknown " + what + " '" + name + "'");
}

/// Checks `value` (checkSetting) and stores it.
template <class Config>
void setSetting(const SettingTable<Config>& table, Config& config, const std::string& name, const SettingValue& value,
                const std::string& what) {
  const Setting<Config>& s = findSetting(table, name, what);
  checkSetting(s, value, what);
  s.put(config, value);
}

/// Checks every setting of `config` against its range (what validate() does for each field).
template <class Config>
void checkSettings(const SettingTable<Config>& table, const Config& config, const std::string& what) {
  for (const Setting<Config>& s : table) checkSetting(s, s.get(config), what);
}

}  // namespace rfppo
