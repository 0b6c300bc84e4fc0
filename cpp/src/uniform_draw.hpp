#pragma once
// The scenario generators' one random draw (internal).
#include <random>

namespace rfppo::detail {

/// Uniform double in [lo, hi) from 53 random bits (the same on every standard library).
inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

}  // namespace rfppo::detail
