#pragma once
// Missions a ground station loads, from a flown route (every dt step): waypoints thinned with a
// stated tolerance, each leg re-checked against the terrain's exact clearance and the aircraft's
// climb and turn limits and densified where it fails; written as QGroundControl .plan, ArduPilot
// .waypoints (QGC WPL 110) and KML, with absolute altitudes in the DEM's vertical datum.
#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "rfppo/aircraft.hpp"
#include "rfppo/terrain.hpp"

namespace rfppo {

/// The altitudes of a mission's items: absolute (MAVLink frame 0, above the DEM's datum) or
/// terrain (frame 10, MAV_FRAME_GLOBAL_TERRAIN_ALT: the planned height above the DEM; a vehicle
/// following terrain flies the DEM plus the height interpolated along each leg, so the legs are
/// thinned until that implied profile stays within the vertical tolerance of the planned one).
enum class MissionAltitudeFrame { Absolute, Terrain };
const char* missionAltitudeFrameName(MissionAltitudeFrame frame);  ///< "absolute", "terrain"

struct MissionOptions {
  double cross_track_tolerance_m = 50.0;  ///< horizontal distance of every flown point from its leg
  double vertical_tolerance_m = 30.0;     ///< vertical distance of every flown point from its leg
  double min_clearance_m = 100.0;         ///< every leg keeps at least this above the terrain (exact)
  MissionAltitudeFrame altitude_frame = MissionAltitudeFrame::Absolute;
  void validate() const;
};

struct MissionLegCheck {
  double max_cross_track_m = 0, max_vertical_m = 0;  ///< of the flown points from the legs
  /// Lowest clearance of any leg: absolute frame, the exact clearance of the straight leg; terrain
  /// frame, the lowest height the vehicle is told to hold (the least of the two ends' heights)
  double min_clearance_m = 0;
  /// Steepest leg up / down: absolute frame, the straight legs; terrain frame, the implied profile
  /// (the DEM plus the interpolated height) between flown points
  double max_climb_rad = 0, max_dive_rad = 0;
  std::size_t turn_infeasible_waypoints = 0;          ///< fly-by turns that do not fit their legs
  std::size_t clearance_failures = 0, climb_failures = 0;  ///< legs that fail (even at one step)
};

struct Mission {
  std::vector<std::size_t> indices;        ///< the waypoints: indices into the flown route
  std::vector<Eigen::Vector3d> waypoints;  ///< their positions (local frame, z = altitude)
  /// Each waypoint's planned height above the DEM (the item altitudes of a terrain-frame mission).
  std::vector<double> heights_above_ground_m;
  MissionAltitudeFrame altitude_frame = MissionAltitudeFrame::Absolute;
  MissionLegCheck check;
};

/// Thins `route` (the flown positions, one per dt step) to waypoints: recursive splitting (as
/// Douglas-Peucker) until every leg is within the tolerances of the points it replaces, clears
/// the terrain by min_clearance_m, and climbs and dives within the aircraft's limits; then
/// densifies legs too short for the fly-by turn (anticipation R_min tan(turn / 2) at each end).
/// Throws std::invalid_argument for fewer than 2 points or bad options.
Mission thinRoute(const std::vector<Eigen::Vector3d>& route, const Terrain& terrain, const AircraftConfig& aircraft,
                  const MissionOptions& options);

/// What the mission files say of their altitudes.
struct MissionDatum {
  std::string vertical_datum = "the DEM's heights (SRTM: EGM96 geoid, i.e. above mean sea level)";
  std::string remarks;  ///< more for the KML's description (e.g. the planned radar exposure); empty: none
};

/// Mission files of `mission` (waypoint lon/lat from the terrain's geographic frame; throws
/// std::invalid_argument when the terrain has none). `cruise_speed_m_s` goes into the .plan.
std::string qgcPlanJson(const Mission& mission, const Terrain& terrain, double cruise_speed_m_s, const MissionDatum& datum = {});
std::string ardupilotWaypoints(const Mission& mission, const Terrain& terrain);
/// KML: the flown route as a LineString and the waypoints as Placemarks, altitudeMode absolute.
std::string missionKml(const Mission& mission, const std::vector<Eigen::Vector3d>& route, const Terrain& terrain,
                       const MissionDatum& datum = {});

}  // namespace rfppo
