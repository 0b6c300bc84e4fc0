#pragma once
// Python dicts <-> C++ configs through the config's SettingTable (rfppo/config_table.hpp):
// wrong types, unknown keys and values out of range raise ValueError naming the key; the
// table itself goes to Python, where the config dataclasses are made from it.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "rfppo/config_table.hpp"

namespace rfppo::bindings {

namespace py = pybind11;

/// A Python value as a value of the setting's kind (ints for integer settings, an integral
/// float accepted too, as YAML and JSON write 1e6).
template <class Config>
SettingValue settingValue(const Setting<Config>& s, py::handle value, const std::string& what) {
  const std::string name = what + " '" + s.name + "'";
  try {
    switch (s.kind) {
      case SettingKind::Bool:
        if (!py::isinstance<py::bool_>(value) && std::string(py::str(value.get_type().attr("__name__"))) != "bool_")
          throw std::invalid_argument(name + " must be true or false, got " + std::string(py::repr(value)));
        return value.cast<bool>();
      case SettingKind::Integer: {
        if (py::isinstance<py::bool_>(value)) throw py::cast_error();
        const std::string range = settings::range(s.min, s.max);
        if (py::isinstance<py::float_>(value)) {
          const double v = value.cast<double>();
          if (!std::isfinite(v) || v != std::floor(v))
            throw std::invalid_argument(name + " must be an integer, got " + std::string(py::repr(value)));
          if (std::abs(v) > 9.0e15)  // (beyond, the double -> int64 cast is inexact or undefined)
            throw std::invalid_argument(name + " must lie in " + range + ", got " + std::string(py::repr(value)));
          return static_cast<std::int64_t>(v);
        }
        if (py::isinstance<py::int_>(value)) {  // a Python int beyond int64: out of range, not "the wrong type"
          const py::int_ i = py::reinterpret_borrow<py::int_>(value);
          const bool fits = i >= py::int_(std::numeric_limits<std::int64_t>::min()) &&
                            i <= py::int_(std::numeric_limits<std::int64_t>::max());
          if (!fits) throw std::invalid_argument(name + " must lie in " + range + ", got " + std::string(py::repr(value)));
        }
        return value.cast<std::int64_t>();
      }
      case SettingKind::Real:
        if (py::isinstance<py::bool_>(value)) throw py::cast_error();
        return value.cast<double>();
      case SettingKind::RealList:
        return value.cast<std::vector<double>>();
      case SettingKind::Text:
        if (!py::isinstance<py::str>(value)) throw py::cast_error();
        return value.cast<std::string>();
    }
  } catch (const py::cast_error&) {
  } catch (const py::error_already_set&) {
  }
  throw std::invalid_argument(name + " has the wrong type (" + std::string(py::str(value.get_type().attr("__name__"))) +
                              "; expected " + settings::kindName(s.kind) + ")");
}

/// `base` with the settings of `d` applied, then validated (Config::validate()).
template <class Config>
Config configFromDict(const SettingTable<Config>& table, const py::dict& d, const std::string& what, Config base = {}) {
  for (const auto& item : d) {
    const std::string key = py::str(item.first);
    const Setting<Config>& s = findSetting(table, key, what);
    setSetting(table, base, key, settingValue(s, item.second, what), what);
  }
  base.validate();
  return base;
}

/// The earlier Python names of a table's settings (Setting::earlier_name): {earlier name, name}.
using SettingAliases = std::vector<std::pair<std::string, std::string>>;
template <class Config>
SettingAliases earlierNames(const SettingTable<Config>& table) {
  SettingAliases out;
  for (const Setting<Config>& s : table)
    if (!s.earlier_name.empty()) out.emplace_back(s.earlier_name, s.name);
  return out;
}

/// `base` with the keyword settings `kwargs` (table names, or the earlier names of `aliases`) put
/// in unchecked, then validated by Config::validate() (its ranges and messages). An unknown name,
/// a setting given twice or values of the wrong type raise ValueError naming them.
template <class Config>
Config configFromKeywords(const SettingTable<Config>& table, const py::dict& kwargs, const std::string& type,
                          const SettingAliases& aliases, Config base = {}) {
  struct Given {
    const Setting<Config>* setting;
    py::handle value;
    std::string key;  ///< as given (a name or an earlier name)
  };
  std::vector<Given> given;
  std::string unknown, wrong;
  for (const auto& item : kwargs) {
    const std::string as_given = py::str(item.first);
    std::string key = as_given;
    for (const auto& [old_name, name] : aliases)
      if (key == old_name) key = name;
    const Setting<Config>* s = nullptr;
    for (const Setting<Config>& candidate : table)
      if (candidate.name == key) s = &candidate;
    if (!s) {
      unknown += (unknown.empty() ? "'" : ", '") + as_given + "'";
      continue;
    }
    for (const Given& earlier : given)
      if (earlier.setting == s)
        throw std::invalid_argument(type + " setting '" + key + "' is given twice (once by its earlier name)");
    given.push_back({s, item.second, as_given});
  }
  if (!unknown.empty()) {
    std::string names;
    for (const Setting<Config>& s : table) names += (names.empty() ? "" : ", ") + s.name;
    throw std::invalid_argument("unknown " + type + " setting " + unknown + " (one of " + names + ")");
  }
  std::vector<SettingValue> values;
  for (const Given& g : given) {
    try {
      values.push_back(settingValue(*g.setting, g.value, type + " setting"));
    } catch (const std::invalid_argument&) {
      wrong += " " + g.key + "=" + std::string(py::repr(g.value));
    }
  }
  if (!wrong.empty()) throw std::invalid_argument(type + " settings of the wrong type:" + wrong);
  for (std::size_t k = 0; k < given.size(); ++k) {
    // an integer out of range before it is stored (a negative one would wrap in an unsigned field)
    if (given[k].setting->kind == SettingKind::Integer) checkSetting(*given[k].setting, values[k], type + " setting");
    given[k].setting->put(base, values[k]);
  }
  base.validate();
  return base;
}

inline py::object toPython(const SettingValue& v) {
  if (const auto* b = std::get_if<bool>(&v)) return py::bool_(*b);
  if (const auto* i = std::get_if<std::int64_t>(&v)) return py::int_(*i);
  if (const auto* d = std::get_if<double>(&v)) return py::float_(*d);
  if (const auto* text = std::get_if<std::string>(&v)) return py::str(*text);
  return py::cast(std::get<std::vector<double>>(v));
}

/// The table for Python: [{name, kind, unit, default, min, max, max_entries, doc}, ...].
template <class Config>
py::list settingsInfo(const SettingTable<Config>& table) {
  const Config defaults{};
  py::list out;
  for (const Setting<Config>& s : table) {
    py::dict d;
    d["name"] = s.name;
    d["kind"] = settings::kindName(s.kind);
    d["unit"] = s.unit;
    d["default"] = toPython(s.get(defaults));
    d["min"] = s.min;
    d["max"] = s.max;
    d["max_entries"] = s.max_entries;
    d["doc"] = s.doc;
    d["choices"] = s.choices;
    d["earlier_name"] = s.earlier_name;
    out.append(d);
  }
  return out;
}

/// A read-only property for every setting of `table` (its name, and each earlier name of
/// `aliases`), as the config holds it.
template <class Config, class Class>
void addSettingProperties(Class& cls, const SettingTable<Config>& table, const SettingAliases& aliases) {
  for (const Setting<Config>& s : table)
    cls.def_property_readonly(s.name.c_str(), [get = s.get](const Config& c) { return toPython(get(c)); }, s.doc.c_str());
  for (const auto& [old_name, name] : aliases) {
    const Setting<Config>& s = findSetting(table, name, "setting");
    cls.def_property_readonly(old_name.c_str(), [get = s.get](const Config& c) { return toPython(get(c)); },
                              ("Earlier name of " + name + ".").c_str());
  }
}

/// The keyword constructor's docstring: every setting with its unit, default and meaning.
template <class Config>
std::string settingsDoc(const SettingTable<Config>& table, const std::string& summary, const SettingAliases& aliases) {
  const Config defaults{};
  std::string out = summary + "\n\nSettings (by name):\n";
  for (const Setting<Config>& s : table)
    out += "  " + s.name + (s.unit.empty() ? "" : " [" + s.unit + "]") + " = " + settings::show(s.get(defaults)) + ": " +
           s.doc + "\n";
  if (!aliases.empty()) {
    out += "Earlier names, still accepted:";
    for (const auto& [old_name, name] : aliases) out += " " + old_name + " (" + name + ")";
  }
  return out;
}

/// Every setting of `config` by name.
template <class Config>
py::dict settingsDict(const SettingTable<Config>& table, const Config& config) {
  py::dict out;
  for (const Setting<Config>& s : table) out[py::str(s.name)] = toPython(s.get(config));
  return out;
}

}  // namespace rfppo::bindings
