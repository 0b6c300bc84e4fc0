#pragma once
// The achievable bound of terrain following (docs/model.md 9.2): the lowest altitude profile along
// a horizontal track that keeps a clearance above the ground everywhere and climbs and descends
// within the aircraft's own limits at each altitude. No planner flying that track can hold a band
// around that clearance longer; the benchmark reads the fraction of the track it holds.
#include <vector>

#include "rfppo/aircraft.hpp"

namespace rfppo {

/// z_i >= ground_i + clearance, climbs z_{i+1} - z_i <= ds tan(climb limit at z_{i+1}), descents
/// z_i - z_{i+1} <= ds tan(dive limit at z_i), lowest such z: a backward pass for the climbs, then
/// a forward pass for the descents (it only raises points into descents, so the climbs stay
/// within their limits). Limits taken at the higher end of each segment: they only shrink with
/// altitude, so the profile is flyable. `distance_m` must increase; throws std::invalid_argument
/// for sizes that differ, a non-finite value or a distance that decreases.
std::vector<double> lowestProfile(const std::vector<double>& ground_m, const std::vector<double>& distance_m,
                                  double clearance_m, const AircraftConfig& aircraft);

}  // namespace rfppo
