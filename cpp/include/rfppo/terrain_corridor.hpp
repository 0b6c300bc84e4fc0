#pragma once
// The valley corridor (docs/model.md 2.5): planned once at take-off, like a crew's low-level route
// through the valleys, the horizontal track whose lowest flyable profile stays nearest the band;
// the field's nominal flow then follows it (fieldAttractor), the policy and the field still fly
// the terrain and the threats.
#include <Eigen/Core>

#include <vector>

namespace rfppo {

struct Scenario;

struct TerrainCorridorConfig {
  double station_m = 1000.0;        ///< stations along the start-goal line
  double offset_m = 500.0;          ///< lateral offsets at a station (at most one a station: 26.6 degrees)
  double max_length_factor = 1.15;  ///< the corridor is no longer than this x the straight line
  double altitude_step_m = 20.0;    ///< the profile's altitude grid
  /// Each offset moved costs as much as flying this high above the floor for one station: of
  /// tracks about as low, the straighter.
  double shift_cost_m = 20.0;
  /// Each change of move (the corridor turning) costs as much as this for one station: its roughness.
  double turn_cost_m = 100.0;
  /// Off the straight line, a station is this far inside the map's edge at least (as the site corridor's).
  double edge_margin_m = 5000.0;
  /// The corridor leaves the line only where its lowest profile lies this much lower on average
  /// (a quarter of the band's 100 m): else it is empty and the flight aims at the goal.
  double min_gain_m = 25.0;
  std::size_t smoothing_stations = 2;  ///< the offsets are averaged over +- this many stations
};

/// The corridor's settings a scenario asks for (its corridor_length_factor; the rest the defaults).
TerrainCorridorConfig terrainCorridorConfigOf(const Scenario& scenario);

/// The track from start to goal, one point per station across the start-goal line (offsets within
/// the ellipse of tracks no longer than max_length_factor x the line, on the map), whose lowest
/// profile keeping the band's floor above the ground (the highest of the station's point and its
/// four neighbours half an offset away) under the aircraft's own climb and dive limits at each
/// altitude is the least high above that floor, summed over the stations: dynamic programming over
/// (station, offset, altitude). The offsets are then smoothed over the neighbouring stations, z
/// interpolated from the start's to the goal's. Empty for a line shorter than three stations;
/// std::invalid_argument for a grid too large to plan (stations x offsets x 9 beyond 3e7).
std::vector<Eigen::Vector3d> lowestTerrainCorridor(const Scenario& scenario, const TerrainCorridorConfig& config = {});

}  // namespace rfppo
