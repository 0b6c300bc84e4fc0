#include "rfppo/air_defence_sites.hpp"

#include <algorithm>
#include <cmath>

#include "uniform_draw.hpp"

namespace rfppo {

namespace {

using detail::uniform;

/// The site's mean position: its patrol circle's centre, or where it stands.
Eigen::Vector2d siteCentre(const Threat& site) {
  return site.motion.kind == MotionKind::Circular ? site.motion.circle_center_m : Eigen::Vector2d(site.center_m.head<2>());
}

}  // namespace

double siteReach(const Threat& site) {
  const double patrol = site.motion.kind == MotionKind::Circular ? site.motion.radius_m : 0.0;
  return site.r_obs_m + site.r_threaten_m + patrol;
}

std::vector<Threat> airDefenceSites(const Terrain& terrain, const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                                    const AirDefenceSiteConfig& c, std::mt19937_64& rng, std::mt19937_64& radar_rng) {
  const Bounds b = terrain.bounds();
  const Eigen::Vector2d route = (goal - start).head<2>();
  const Eigen::Vector2d along = route.normalized(), normal(-along.y(), along.x());
  const double gap = 2.0 * c.turn_radius_m;  // room to turn away and back between any two zones
  std::vector<Threat> sites;
  for (int k = 0; k < c.sites; ++k) {
    // Each site draws the same number of values whether it is kept or not (reproducible per seed).
    Threat th;
    th.r_obs_m = uniform(rng, c.engagement_min_m, c.engagement_max_m);
    th.r_threaten_m = c.warning_m;
    th.semi_axes_m = Eigen::Vector3d(th.r_obs_m + th.r_threaten_m, th.r_obs_m + th.r_threaten_m, c.column_height_m);
    th.exponents = Eigen::Vector3d(1.0, 1.0, 2.0);
    const bool patrols = uniform(rng, 0.0, 1.0) < c.patrol_fraction;
    const double patrol_radius = uniform(rng, 500.0, std::max(500.0, c.patrol_radius_max_m));
    const double patrol_speed = uniform(rng, 2.0, std::max(2.0, c.patrol_speed_max_m_s));
    const double patrol_phase = uniform(rng, -M_PI, M_PI), sense = (rng() & 1) ? 1.0 : -1.0;
    th.radar_range_m = uniform(radar_rng, c.radar_range_min_m, c.radar_range_max_m);
    th.radar_height_m = c.radar_mast_m;
    const double reach = th.r_obs_m + th.r_threaten_m + (patrols ? patrol_radius : 0.0);
    bool placed = false;
    for (int attempt = 0; attempt < 40 && !placed; ++attempt) {
      const Eigen::Vector2d centre = start.head<2>() + route * uniform(rng, 0.12, 0.92) +
                                     normal * uniform(rng, -c.lateral_spread_m, c.lateral_spread_m);
      const double room = reach + gap;  // to turn away on the side of the map's edge too
      bool ok = (centre - start.head<2>()).norm() >= room && (centre - goal.head<2>()).norm() >= room &&
                centre.x() - room >= b.xmin && centre.x() + room <= b.xmax && centre.y() - room >= b.ymin &&
                centre.y() + room <= b.ymax;
      for (const Threat& other : sites)
        ok = ok && (centre - siteCentre(other)).norm() >= reach + siteReach(other) + gap;
      if (!ok) continue;
      placed = true;
      if (patrols) {
        const Eigen::Vector2d on_circle = centre + patrol_radius * Eigen::Vector2d(std::cos(patrol_phase), std::sin(patrol_phase));
        th.motion = Motion::circular(centre, patrol_radius, sense * patrol_speed / patrol_radius);
        th.center_m = Eigen::Vector3d(on_circle.x(), on_circle.y(), terrain.height(on_circle.x(), on_circle.y()));
      } else {
        th.motion = Motion::still();
        th.center_m = Eigen::Vector3d(centre.x(), centre.y(), terrain.height(centre.x(), centre.y()));
      }
    }
    if (placed) sites.push_back(th);
  }
  return sites;
}

}  // namespace rfppo
