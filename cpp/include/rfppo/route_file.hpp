#pragma once
// Routes from the tools crews draw them in (rfppo-plan --route FILE): the turn points of a
// QGroundControl .plan, an ArduPilot / QGC .waypoints (WPL 110), a KML or GeoJSON LineString or
// points (read with GDAL/OGR), or a CSV of lon, lat[, alt] rows; converted to the terrain's local
// frame with altitudes above the DEM's datum.
#include <cstddef>
#include <string>
#include <vector>

#include "rfppo/route_plan.hpp"
#include "rfppo/terrain.hpp"

namespace rfppo {

constexpr std::size_t kMaxRouteFileBytes = std::size_t{8} << 20;

/// How a turn point's altitude is given.
enum class AltitudeReference {
  Absolute,     ///< above mean sea level (the DEM's datum); MAVLink frame 0 / 5, KML absolute
  AboveGround,  ///< above the DEM under it; MAVLink frame 10 / 11, KML relativeToGround
  AboveHome,    ///< above the first turn point's altitude; MAVLink frame 3 / 6
  None,         ///< not given (KML clampToGround, 2-column CSV): RouteFileOptions::default_height_m above the ground
};

struct RouteFileOptions {
  /// Altitudes the file does not say the frame of (a CSV without a header naming its third
  /// column, GeoJSON coordinates, --via): heights above the ground instead of above sea level.
  bool heights_above_ground = false;
  /// A turn point without an altitude flies this high above the ground (default: the middle of
  /// the paper's 450-550 m band).
  double default_height_m = 500.0;
};

/// One turn point from lon, lat (degrees) and an altitude of the given reference (`home_altitude_m`
/// for AboveHome). Throws std::invalid_argument with `label`: not a position in degrees, off the map.
TurnPoint turnPointAt(const Terrain& terrain, double lon_deg, double lat_deg, double altitude_m,
                      AltitudeReference reference, const RouteFileOptions& options, const std::string& name,
                      const std::string& label, double home_altitude_m = 0.0);

/// The turn points of `text`, a file of the format `format` ("plan", "waypoints", "csv"); `source`
/// names it in errors. Throws std::invalid_argument naming the file and the item or line.
std::vector<TurnPoint> turnPointsFromText(const std::string& text, const std::string& format, const std::string& source,
                                          const Terrain& terrain, const RouteFileOptions& options = {});

/// The turn points of a route file, its format chosen by the extension: .plan, .waypoints (or a
/// .txt starting "QGC WPL"), .kml, .geojson / .json, .csv (no .kmz: its unzipped size is unbounded). A KML or GeoJSON gives either one
/// LineString (its vertices) or points (in file order), not both. FileNotFound when missing;
/// std::invalid_argument naming the file and the bad item: unreadable, an unknown format or
/// altitude frame, a point off the map, more than kMaxTurnPoints.
std::vector<TurnPoint> readRouteFile(const std::string& path, const Terrain& terrain, const RouteFileOptions& options = {});

}  // namespace rfppo
