#include "rfppo/terrain_error.hpp"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "rfppo/parallel.hpp"
#include "validate.hpp"

namespace rfppo {

Terrain coarserTerrain(const Terrain& truth, double factor) {
  detail::requireRange(factor, 1.0, 100.0, "DEM coarsening factor");
  return truth.resampled(truth.resolution() * factor);
}

Terrain perturbedTerrain(const Terrain& truth, double sigma_m, double correlation_m, std::uint64_t seed) {
  detail::requireRange(sigma_m, 0.0, 1000.0, "DEM error RMS (m)");
  detail::requireRange(correlation_m, 10.0, 1e6, "DEM error correlation length (m)");
  const GridSpec& g = truth.grid();
  // random Fourier features of the Gaussian covariance: wave vectors ~ N(0, I / L^2), phases uniform
  constexpr int kWaves = 256;
  std::mt19937_64 rng(seed ^ 0xA0761D6478BD642FULL);
  std::normal_distribution<double> normal(0.0, 1.0 / correlation_m);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
  std::vector<double> kx(kWaves), ky(kWaves), ph(kWaves);
  for (int k = 0; k < kWaves; ++k) kx[k] = normal(rng), ky[k] = normal(rng), ph[k] = phase(rng);
  const double amplitude = sigma_m * std::sqrt(2.0 / kWaves);
  // the field on a coarse lattice (spacing L / 8, at most the posts'), then bilinear to the posts
  const double spacing = std::max(g.resolution_m, correlation_m / 8.0);
  const double width = (g.cols - 1) * g.resolution_m, height = (g.rows - 1) * g.resolution_m;
  const auto nx = static_cast<std::size_t>(std::ceil(width / spacing)) + 2, ny = static_cast<std::size_t>(std::ceil(height / spacing)) + 2;
  std::vector<double> lattice(nx * ny);
  parallelFor(ny, [&](std::size_t begin, std::size_t end) {
    for (std::size_t r = begin; r < end; ++r)
      for (std::size_t c = 0; c < nx; ++c) {
        const double x = c * spacing, y = r * spacing;
        double e = 0.0;
        for (int k = 0; k < kWaves; ++k) e += std::cos(kx[k] * x + ky[k] * y + ph[k]);
        lattice[r * nx + c] = amplitude * e;
      }
  });
  std::vector<float> h = truth.heights();
  parallelFor(g.rows, [&](std::size_t begin, std::size_t end) {
    for (std::size_t r = begin; r < end; ++r) {
      const double v = r * g.resolution_m / spacing;
      const auto r0 = static_cast<std::size_t>(v);
      const double fy = v - r0;
      for (std::size_t c = 0; c < g.cols; ++c) {
        const double u = c * g.resolution_m / spacing;
        const auto c0 = static_cast<std::size_t>(u);
        const double fx = u - c0;
        const double* a = &lattice[r0 * nx + c0];
        const double e = (1 - fy) * ((1 - fx) * a[0] + fx * a[1]) + fy * ((1 - fx) * a[nx] + fx * a[nx + 1]);
        h[r * g.cols + c] = static_cast<float>(h[r * g.cols + c] + e);
      }
    }
  });
  return Terrain(g, std::move(h), truth.frame());
}

}  // namespace rfppo
