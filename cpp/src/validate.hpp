#pragma once
// Helpers for argument checks that name the bad value (internal to cpp/src).
#include <Eigen/Core>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace rfppo::detail {

inline std::string str(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

inline std::string str(const Eigen::Vector3d& v) {
  return "(" + str(v.x()) + ", " + str(v.y()) + ", " + str(v.z()) + ")";
}

inline void requireFinite(double v, const std::string& name) {
  if (!std::isfinite(v)) throw std::invalid_argument(name + " must be finite, got " + str(v));
}

inline void requireFinite(const Eigen::Vector3d& v, const std::string& name) {
  if (!v.allFinite()) throw std::invalid_argument(name + " must be finite, got " + str(v));
}

inline void requirePositive(double v, const std::string& name) {
  if (!(v > 0) || !std::isfinite(v))
    throw std::invalid_argument(name + " must be positive and finite, got " + str(v));
}

inline void requireNonNegative(double v, const std::string& name) {
  if (!(v >= 0) || !std::isfinite(v))
    throw std::invalid_argument(name + " must be >= 0 and finite, got " + str(v));
}

inline void requireRange(double v, double lo, double hi, const std::string& name) {
  if (!(v >= lo && v <= hi))
    throw std::invalid_argument(name + " must lie in [" + str(lo) + ", " + str(hi) + "], got " +
                                str(v));
}

}  // namespace rfppo::detail
