#pragma once
// Reads settings from a Python dict into C++ config fields by name: wrong types and unknown
// keys raise ValueError naming the key (shared by the env and planner bindings).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <set>
#include <stdexcept>
#include <string>

namespace rfppo::bindings {

class DictReader {
 public:
  DictReader(const pybind11::dict& d, std::string what) : d_(d), what_(std::move(what)) {}

  /// Sets `target` from d[key] when present.
  template <typename T>
  void get(const char* key, T& target) {
    if (!d_.contains(key)) return;
    try {
      target = d_[key].cast<T>();
    } catch (const pybind11::cast_error&) {
      throw std::invalid_argument(what_ + " '" + key + "' has the wrong type");
    }
    used_.insert(key);
  }

  /// Throws for the first key that no get() asked for.
  void rejectUnknown() const {
    for (const auto& item : d_) {
      const std::string key = pybind11::str(item.first);
      if (!used_.count(key)) throw std::invalid_argument("unknown " + what_ + " '" + key + "'");
    }
  }

 private:
  const pybind11::dict& d_;
  std::string what_;
  std::set<std::string> used_;
};

}  // namespace rfppo::bindings
