#pragma once
// Terrain masking (not in the paper; docs/model.md 2.1): a threat's radar sees the aircraft when
// it is within the radar's range and the straight line of sight clears the terrain.
#include <Eigen/Core>

#include <vector>

#include "rfppo/terrain.hpp"
#include "rfppo/threat.hpp"

namespace rfppo {

/// True when the radar at `radar` (range `range_m`, 0 = no radar) sees `target`: the distance is
/// at most the range and the segment between them stays above the terrain everywhere (the exact
/// clearance test of Terrain::clears). A radar under the ground, or either end off the map (no
/// terrain known there), sees nothing.
bool radarSees(const Terrain& terrain, const Eigen::Vector3d& radar, double range_m, const Eigen::Vector3d& target);

/// Where a threat's radar is when its centre is at `center`: the centre itself (radar height
/// NaN), or `radar_height_m` above the terrain under it (clamped to the map).
Eigen::Vector3d radarPosition(const Terrain& terrain, const Eigen::Vector3d& center, double radar_height_m);

/// How many of the threats' radars see `target` at time `t_s` (each radar where its threat's
/// centre is then): the quantity a flight's per-step detections record.
int radarsSeeing(const Terrain& terrain, const std::vector<Threat>& threats, double t_s, const Eigen::Vector3d& target);

}  // namespace rfppo
