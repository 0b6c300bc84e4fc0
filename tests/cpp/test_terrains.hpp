#pragma once
// Synthetic terrains shared by the C++ tests.
#include <cmath>
#include <memory>
#include <vector>

#include "rfppo/terrain.hpp"

namespace rfppo::test_terrains {

/// Rolling hills 200-1000 m high on an n x n grid of 500 m cells centred on the origin.
inline std::shared_ptr<Terrain> hills(std::size_t n = 301) {
  std::vector<float> h(n * n);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c)
      h[r * n + c] = static_cast<float>(600.0 + 400.0 * std::sin(r * 0.05) * std::cos(c * 0.04));
  const double half = 0.5 * static_cast<double>(n - 1) * 500.0;
  return std::make_shared<Terrain>(GridSpec{-half, -half, 500.0, n, n}, h, nullptr);
}

/// Flat ground at `height` on a square of side `size` (m) centred on the origin, cells of `res`.
inline std::shared_ptr<Terrain> flat(double height = 0.0, double size = 200000.0, double res = 500.0) {
  const auto n = static_cast<std::size_t>(size / res) + 1;
  return std::make_shared<Terrain>(GridSpec{-size / 2, -size / 2, res, n, n},
                                   std::vector<float>(n * n, static_cast<float>(height)), nullptr);
}

}  // namespace rfppo::test_terrains
