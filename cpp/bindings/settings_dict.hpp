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
    out.append(d);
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
