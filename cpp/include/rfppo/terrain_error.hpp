#pragma once
// The DEM an aircraft plans with when it is not the ground (docs/model.md 1.4): a coarser
// resampling of the truth (ridge tops cut as a coarser DEM cuts them) or the truth plus a random
// correlated error of given RMS and correlation length (a DEM's vertical error). A scenario
// flies the planning DEM and is judged on the truth (Scenario::truth_terrain).
#include <cstdint>
#include <memory>

#include "rfppo/terrain.hpp"

namespace rfppo {

/// The truth resampled `factor` times coarser (Terrain::resampled: each post the mean of the
/// truth's posts within half a new cell). Throws std::invalid_argument unless 1 <= factor <= 100.
Terrain coarserTerrain(const Terrain& truth, double factor);

/// The truth plus a stationary Gaussian error field of RMS `sigma_m` and covariance
/// sigma^2 exp(-d^2 / (2 L^2)), L = `correlation_m` (random Fourier features, 256 waves drawn
/// from `seed`, evaluated every L / 8 and interpolated bilinearly to the posts). Throws
/// std::invalid_argument for sigma < 0 or > 1000 m, L outside [10 m, 1000 km].
Terrain perturbedTerrain(const Terrain& truth, double sigma_m, double correlation_m, std::uint64_t seed);

}  // namespace rfppo
