#pragma once
// The transports' threat set (docs/model.md 2.2): air-defence sites, static or patrolling a small
// circle, whose engagement zones rise from the ground (columns the field cannot climb over), with
// radars on masts; placed along the route so that every zone can be flown around by an aircraft
// turning on `turn_radius_m`: the clear gap between any two zones, and between a zone and the
// start, the goal and the map's edge, is at least two turn radii (plus the patrol circles).
#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

#include "rfppo/terrain.hpp"
#include "rfppo/threat.hpp"

namespace rfppo {

struct AirDefenceSiteConfig {
  int sites = 6;                        ///< sites drawn (fewer when the spacing rule leaves no room)
  double engagement_min_m = 2000.0;     ///< R_obs, the kill zone's radius, drawn in [min, max]
  double engagement_max_m = 3500.0;
  double warning_m = 1000.0;            ///< R_threaten: the warning band around the kill zone
  double turn_radius_m = 4919.0;        ///< the class's turn radius (747 class: 150 m/s, 25 deg bank)
  double lateral_spread_m = 8000.0;     ///< site centres within this distance of the start-goal line
  double patrol_fraction = 0.3;         ///< share of sites patrolling a circle (the rest static)
  double patrol_radius_max_m = 1500.0;  ///< patrol circle radius in [500 m, max]
  double patrol_speed_max_m_s = 8.0;    ///< patrol speed in [2 m/s, max]
  double column_height_m = 8000.0;      ///< the zone's vertical semi-axis (Eq 1, vertical exponent 2)
  double radar_range_min_m = 30000.0, radar_range_max_m = 40000.0;
  double radar_mast_m = 15.0;           ///< antenna height above the ground at the site
};

/// The zone's outer radius (R_obs + R_threaten) plus its patrol circle's diameter: how far from
/// the site's mean position the zone can reach.
double siteReach(const Threat& site);

/// Sites for the route start -> goal on `terrain`, drawn from `rng` (threat placement) and
/// `radar_rng` (radar ranges, a stream of their own). Deterministic in the generators' states.
std::vector<Threat> airDefenceSites(const Terrain& terrain, const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                                    const AirDefenceSiteConfig& config, std::mt19937_64& rng,
                                    std::mt19937_64& radar_rng);

}  // namespace rfppo
