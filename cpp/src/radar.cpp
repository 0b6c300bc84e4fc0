#include "rfppo/radar.hpp"

#include <cmath>

namespace rfppo {

bool radarSees(const Terrain& terrain, const Eigen::Vector3d& radar, double range_m, const Eigen::Vector3d& target) {
  if (!(range_m > 0.0) || (target - radar).squaredNorm() > range_m * range_m) return false;
  // Off the map nothing is known of the terrain between: such a radar counts as blind.
  if (!terrain.contains(radar.x(), radar.y()) || !terrain.contains(target.x(), target.y())) return false;
  return terrain.clears(radar, target, 0.0);
}

Eigen::Vector3d radarPosition(const Terrain& terrain, const Eigen::Vector3d& center, double radar_height_m) {
  if (std::isnan(radar_height_m)) return center;
  return {center.x(), center.y(), terrain.heightClamped(center.x(), center.y()) + radar_height_m};
}

int radarsSeeing(const Terrain& terrain, const std::vector<Threat>& threats, double t_s, const Eigen::Vector3d& target) {
  int seen = 0;
  for (const Threat& threat : threats)
    if (threat.radar_range_m > 0.0 &&
        radarSees(terrain, radarPosition(terrain, threat.centerAt(t_s), threat.radar_height_m), threat.radar_range_m,
                  target))
      ++seen;
  return seen;
}

}  // namespace rfppo
