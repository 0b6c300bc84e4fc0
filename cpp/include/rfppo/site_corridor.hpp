#pragma once
// The corridor through the known radar sites' coverage (docs/model.md 2.4): planned once at
// take-off, like a crew's route around the air-defence sites it knows, then followed by the
// field's nominal flow; the policy and the field still fly the terrain and the threats.
#include <Eigen/Core>

#include <memory>
#include <vector>

#include "rfppo/fluid_field.hpp"
#include "rfppo/radar_coverage.hpp"
#include "rfppo/terrain.hpp"

namespace rfppo {

struct Scenario;

struct SiteCorridorConfig {
  double station_m = 1000.0;      ///< stations along the start-goal line
  double offset_m = 500.0;        ///< lateral offsets at a station
  double max_length_factor = 1.15;  ///< the corridor is no longer than this x the straight line
  double clearance_m = 500.0;     ///< the height above the ground its exposure is judged at
  /// Off the straight line, a station is this far inside the map's edge at least (the field's
  /// avoidance turns outward from a corridor along it: 3 of 100 Atacama-coast flights left the map).
  double edge_margin_m = 5000.0;
};

/// The corridor's settings a scenario asks for (its corridor_clearance_m and corridor_length_factor;
/// the rest the defaults).
SiteCorridorConfig corridorConfigOf(const Scenario& scenario);

/// The least exposed track from start to goal through stations across the start-goal line
/// (offsets within the ellipse of tracks no longer than max_length_factor x the line, on the
/// map, turning at most 45 degrees per station), exposed where a known site's coverage sees the
/// point clearance_m above the ground; found by dynamic programming, the shortest such track
/// within the length budget (a length weight by bisection). One point per station, z
/// interpolated from the start's to the goal's. Empty when no site is known.
std::vector<Eigen::Vector3d> knownSiteCorridor(const Scenario& scenario,
                                               const std::vector<std::shared_ptr<const RadarCoverage>>& known,
                                               const SiteCorridorConfig& config = {});

/// Where the field's nominal flow aims from `p`: the goal, or with a corridor the corridor's
/// point corridor_lookahead_m past the station `p` is at (the goal from the last stations on), its
/// altitude on the straight slope from p to the goal. The goal again near a threat the field flies
/// (`threats`), a near attractor beside or behind a threat pulling the flow into it (the field's
/// avoidance is made for a far goal): under corridor_threat_rule 1 when the segment from p to that
/// point passes within the threat's horizontal semi-axis + 1 km, under 0 when the threat is within
/// its semi-axis + the look-ahead + 1 km of p.
Eigen::Vector3d fieldAttractor(const Scenario& scenario, const Eigen::Vector3d& p,
                               const std::vector<ThreatSample>& threats = {});

}  // namespace rfppo
