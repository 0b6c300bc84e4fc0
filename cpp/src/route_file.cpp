#include "rfppo/route_file.hpp"

#include <ogr_api.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "gdal_scope.hpp"
#include "json_parse.hpp"
#include "rfppo/errors.hpp"
#include "rfppo/file_io.hpp"
#include "validate.hpp"

namespace rfppo {

namespace {

using json = nlohmann::json;

std::string lowercase(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string trimmed(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r\n"), b = s.find_last_not_of(" \t\r\n");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

void requireRoom(const std::vector<TurnPoint>& points, const std::string& source) {
  if (points.size() >= kMaxTurnPoints)
    throw std::invalid_argument(source + " holds more than " + std::to_string(kMaxTurnPoints) + " turn points");
}

/// MAVLink's frame of a mission item -> how its altitude is given; std::invalid_argument otherwise.
AltitudeReference mavlinkFrame(long frame, const std::string& label) {
  switch (frame) {
    case 0: case 5: return AltitudeReference::Absolute;     // MAV_FRAME_GLOBAL(_INT)
    case 3: case 6: return AltitudeReference::AboveHome;    // MAV_FRAME_GLOBAL_RELATIVE_ALT(_INT)
    case 10: case 11: return AltitudeReference::AboveGround;  // MAV_FRAME_GLOBAL_TERRAIN_ALT(_INT)
    default:
      throw std::invalid_argument(label + ": MAVLink frame " + std::to_string(frame) +
                                  " is not a global frame rfppo reads (0, 3, 5, 6, 10, 11)");
  }
}

/// MAV_CMD_NAV_* commands that fly to a position: the turn points of a mission (DO_* and
/// condition commands are not positions and are skipped).
bool isPositionCommand(long command) {
  switch (command) {
    case 16: case 17: case 18: case 19: case 21: case 22: case 31: case 82: case 84: case 85: return true;
    default: return false;
  }
}

std::vector<TurnPoint> qgcPlanPoints(const std::string& text, const std::string& source, const Terrain& terrain,
                                     const RouteFileOptions& options) {
  const json plan = detail::parseJson(text.begin(), text.end(), source);
  if (!plan.is_object() || plan.value("fileType", std::string()) != "Plan" || !plan.contains("mission") ||
      !plan["mission"].is_object())
    throw std::invalid_argument(source + " is not a QGroundControl plan (no \"fileType\": \"Plan\" with a \"mission\")");
  const json& mission = plan["mission"];
  const json home = mission.value("plannedHomePosition", json());
  if (!home.is_array() || home.size() < 3 || !home[0].is_number() || !home[1].is_number() || !home[2].is_number())
    throw std::invalid_argument(source + ": mission.plannedHomePosition is not [lat, lon, alt]");
  std::vector<TurnPoint> points;
  const double home_alt = home[2].get<double>();
  points.push_back(turnPointAt(terrain, home[1].get<double>(), home[0].get<double>(), home_alt,
                               AltitudeReference::Absolute, options, "home", source + ": the planned home position"));
  const json items = mission.value("items", json::array());
  if (!items.is_array()) throw std::invalid_argument(source + ": mission.items is not a list");
  for (std::size_t k = 0; k < items.size(); ++k) {
    const json& item = items[k];
    const std::string label = source + ": mission item " + std::to_string(k);
    if (!item.is_object()) throw std::invalid_argument(label + " is not an object");
    const std::string type = item.value("type", std::string());
    if (type == "ComplexItem")
      throw std::invalid_argument(label + " is a ComplexItem (" + item.value("complexItemType", std::string("?")) +
                                  "); rfppo reads SimpleItems: turn it into waypoints in QGroundControl first");
    if (type != "SimpleItem") throw std::invalid_argument(label + " has type '" + type + "', not SimpleItem");
    const json command = item.value("command", json()), frame = item.value("frame", json()),
               params = item.value("params", json());
    if (!command.is_number_integer() || !frame.is_number_integer())
      throw std::invalid_argument(label + " has no integer command and frame");
    if (!isPositionCommand(command.get<long>())) continue;
    if (!params.is_array() || params.size() != 7) throw std::invalid_argument(label + " has no 7 params");
    if (!params[4].is_number() || !params[5].is_number() || !params[6].is_number()) {
      if (command.get<long>() == 22) continue;  // a take-off without a position: at home
      throw std::invalid_argument(label + ": params 5-7 (lat, lon, alt) are not numbers");
    }
    requireRoom(points, source);
    points.push_back(turnPointAt(terrain, params[5].get<double>(), params[4].get<double>(), params[6].get<double>(),
                                 mavlinkFrame(frame.get<long>(), label), options,
                                 "WP " + std::to_string(item.value("doJumpId", static_cast<int>(k + 1))), label, home_alt));
  }
  return points;
}

std::vector<TurnPoint> waypointsFilePoints(const std::string& text, const std::string& source, const Terrain& terrain,
                                           const RouteFileOptions& options) {
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  if (trimmed(line).rfind("QGC WPL", 0) != 0)
    throw std::invalid_argument(source + " is not a mission file: its first line is not 'QGC WPL <version>'");
  std::vector<TurnPoint> points;
  double home_alt = 0.0;
  for (std::size_t number = 2; std::getline(in, line); ++number) {
    line = trimmed(line);
    if (line.empty() || line[0] == '#') continue;
    const std::string label = source + " line " + std::to_string(number);
    std::istringstream fields(line);
    std::vector<double> v;
    std::string field;
    while (fields >> field) {
      char* end = nullptr;
      const double x = std::strtod(field.c_str(), &end);
      if (end == field.c_str() || *end != '\0') throw std::invalid_argument(label + ": '" + field + "' is not a number");
      v.push_back(x);
    }
    if (v.size() != 12) throw std::invalid_argument(label + ": " + std::to_string(v.size()) + " fields, a mission item has 12");
    const long command = std::lround(v[3]);
    const bool home = points.empty();
    if (!home && !isPositionCommand(command)) continue;
    if (!home && command == 22 && v[8] == 0.0 && v[9] == 0.0) continue;  // a take-off at home
    requireRoom(points, source);
    const AltitudeReference ref = mavlinkFrame(std::lround(v[2]), label);
    if (home && ref != AltitudeReference::Absolute)
      throw std::invalid_argument(label + ": the home item's altitude must be absolute (frame 0)");
    points.push_back(turnPointAt(terrain, v[9], v[8], v[10], ref, options, home ? "home" : "WP " + std::to_string(std::lround(v[0])),
                                 label, home_alt));
    if (home) home_alt = v[10];
  }
  return points;
}

std::vector<TurnPoint> csvPoints(const std::string& text, const std::string& source, const Terrain& terrain,
                                 const RouteFileOptions& options) {
  std::istringstream in(text);
  std::string line;
  std::vector<TurnPoint> points;
  AltitudeReference third = options.heights_above_ground ? AltitudeReference::AboveGround : AltitudeReference::Absolute;
  bool first = true;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    line = trimmed(line);
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(trimmed(cell));
    const std::string label = source + " line " + std::to_string(number);
    char* end = nullptr;
    const bool header = first && !cells.empty() && (std::strtod(cells[0].c_str(), &end), end == cells[0].c_str());
    if (first && header) {
      first = false;
      if (cells.size() >= 3) {
        const std::string name = lowercase(cells[2]);
        if (name == "agl" || name == "agl_m" || name == "height_above_ground_m" || name == "height_agl_m")
          third = AltitudeReference::AboveGround;
        else if (name == "alt" || name == "alt_m" || name == "altitude" || name == "altitude_m" || name == "amsl" ||
                 name == "amsl_m")
          third = AltitudeReference::Absolute;
        else
          throw std::invalid_argument(label + ": the third column '" + cells[2] +
                                      "' is neither an altitude (alt_m) nor a height above ground (agl_m)");
      }
      continue;
    }
    first = false;
    if (cells.size() < 2 || cells.size() > 4)
      throw std::invalid_argument(label + ": expected lon,lat[,alt][,name], got " + std::to_string(cells.size()) + " fields");
    double v[3] = {0, 0, 0};
    for (std::size_t k = 0; k < std::min<std::size_t>(cells.size(), 3); ++k) {
      const double x = std::strtod(cells[k].c_str(), &end);
      if (cells[k].empty() || *end != '\0') throw std::invalid_argument(label + ": '" + cells[k] + "' is not a number");
      v[k] = x;
    }
    requireRoom(points, source);
    points.push_back(turnPointAt(terrain, v[0], v[1], v[2], cells.size() >= 3 ? third : AltitudeReference::None, options,
                                 cells.size() == 4 ? cells[3] : "", label));
  }
  if (points.empty()) throw std::invalid_argument(source + " holds no turn points");
  return points;
}

struct FeatureCloser {
  void operator()(OGRFeatureH f) const { OGR_F_Destroy(f); }
};

std::string fieldText(OGRFeatureH feature, const char* a, const char* b) {
  for (const char* name : {a, b}) {
    const int i = OGR_F_GetFieldIndex(feature, name);
    if (i >= 0 && OGR_F_IsFieldSetAndNotNull(feature, i)) return OGR_F_GetFieldAsString(feature, i);
  }
  return "";
}

/// KML (LIBKML's altitudeMode field) or GeoJSON (the option) -> the reference of a geometry's z.
AltitudeReference vectorReference(OGRFeatureH feature, OGRGeometryH geometry, bool kml, const RouteFileOptions& options,
                                  const std::string& label) {
  if (!OGR_G_Is3D(geometry)) return AltitudeReference::None;
  if (!kml) return options.heights_above_ground ? AltitudeReference::AboveGround : AltitudeReference::Absolute;
  const std::string mode = fieldText(feature, "altitudeMode", "altitudemode");
  if (mode.empty() || mode == "clampToGround" || mode == "clampToSeaFloor") return AltitudeReference::None;
  if (mode == "absolute") return AltitudeReference::Absolute;
  if (mode == "relativeToGround") return AltitudeReference::AboveGround;
  throw std::invalid_argument(label + ": altitudeMode '" + mode + "' (rfppo reads absolute, relativeToGround, clampToGround)");
}

std::vector<TurnPoint> vectorFilePoints(const std::string& path, bool kml, const Terrain& terrain,
                                        const RouteFileOptions& options) {
  detail::ensureGdalRegistered();
  detail::GdalErrorScope scope;
  const char* kml_drivers[] = {"LIBKML", "KML", nullptr};
  const char* json_drivers[] = {"GeoJSON", nullptr};
  detail::Dataset ds(GDALOpenEx(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, kml ? kml_drivers : json_drivers, nullptr,
                                nullptr));
  const std::string source = "'" + path + "'";
  if (!ds) throw std::invalid_argument(detail::withGdalReason(source + " cannot be read as " + (kml ? "KML" : "GeoJSON")));
  std::vector<TurnPoint> points, line;
  std::size_t lines = 0, features = 0;
  for (int l = 0; l < GDALDatasetGetLayerCount(ds.get()); ++l) {
    OGRLayerH layer = GDALDatasetGetLayer(ds.get(), l);
    OGR_L_ResetReading(layer);
    for (std::unique_ptr<void, FeatureCloser> f(OGR_L_GetNextFeature(layer)); f; f.reset(OGR_L_GetNextFeature(layer))) {
      OGRGeometryH g = OGR_F_GetGeometryRef(f.get());
      ++features;
      if (!g) continue;
      const std::string name = fieldText(f.get(), "Name", "name");
      const std::string label = source + ": " + (name.empty() ? "feature " + std::to_string(features) : "'" + name + "'");
      const OGRwkbGeometryType type = wkbFlatten(OGR_G_GetGeometryType(g));
      const AltitudeReference ref = vectorReference(f.get(), g, kml, options, label);
      if (type == wkbPoint) {
        requireRoom(points, source);
        points.push_back(turnPointAt(terrain, OGR_G_GetX(g, 0), OGR_G_GetY(g, 0), OGR_G_GetZ(g, 0), ref, options, name, label));
      } else if (type == wkbLineString) {
        if (++lines > 1) throw std::invalid_argument(source + " holds more than one LineString: keep the route's only");
        const int n = OGR_G_GetPointCount(g);
        if (static_cast<std::size_t>(n) > kMaxTurnPoints)
          throw std::invalid_argument(label + ": a LineString of " + std::to_string(n) + " vertices is more than the limit of " +
                                      std::to_string(kMaxTurnPoints) + " turn points");
        for (int k = 0; k < n; ++k)
          line.push_back(turnPointAt(terrain, OGR_G_GetX(g, k), OGR_G_GetY(g, k), OGR_G_GetZ(g, k), ref, options,
                                     name.empty() ? "" : name + " " + std::to_string(k),
                                     label + " vertex " + std::to_string(k)));
      } else {
        throw std::invalid_argument(label + " is a " + OGRGeometryTypeToName(OGR_G_GetGeometryType(g)) +
                                    "; a route is a LineString or Points");
      }
    }
  }
  if (lines > 0 && !points.empty())
    throw std::invalid_argument(source + " holds a LineString and " + std::to_string(points.size()) +
                                " points: give the route as one or the other");
  if (lines == 0 && points.empty()) throw std::invalid_argument(source + " holds no LineString and no points");
  return lines > 0 ? line : points;
}

}  // namespace

TurnPoint turnPointAt(const Terrain& terrain, double lon, double lat, double altitude_m, AltitudeReference reference,
                      const RouteFileOptions& options, const std::string& name, const std::string& label,
                      double home_altitude_m) {
  if (!std::isfinite(lon) || !std::isfinite(lat) || std::abs(lat) > 90.0 || std::abs(lon) > 360.0)
    throw std::invalid_argument(label + ": lon, lat (" + detail::str(lon) + ", " + detail::str(lat) +
                                ") are not a position in degrees");
  if (!std::isfinite(altitude_m)) throw std::invalid_argument(label + ": the altitude is not a finite number");
  if (!terrain.frame()) throw std::invalid_argument(label + ": the terrain has no geographic frame for lon, lat");
  TurnPoint p;
  p.name = name;
  terrain.frame()->toXY(&lon, &lat, &p.position.x(), &p.position.y(), 1);
  if (!terrain.contains(p.position.x(), p.position.y()))
    throw std::invalid_argument(label + " (" + detail::str(lon) + ", " + detail::str(lat) + ") lies outside the terrain");
  const double ground = terrain.height(p.position.x(), p.position.y());
  switch (reference) {
    case AltitudeReference::Absolute: p.position.z() = altitude_m; break;
    case AltitudeReference::AboveGround: p.position.z() = ground + altitude_m; break;
    case AltitudeReference::AboveHome: p.position.z() = home_altitude_m + altitude_m; break;
    case AltitudeReference::None: p.position.z() = ground + options.default_height_m; break;
  }
  return p;
}

std::vector<TurnPoint> turnPointsFromText(const std::string& text, const std::string& format, const std::string& source,
                                          const Terrain& terrain, const RouteFileOptions& options) {
  detail::requireRange(options.default_height_m, 0.0, 1e5, "default height above ground (m)");
  if (format == "plan") return qgcPlanPoints(text, source, terrain, options);
  if (format == "waypoints") return waypointsFilePoints(text, source, terrain, options);
  if (format == "csv") return csvPoints(text, source, terrain, options);
  throw std::invalid_argument(source + ": unknown route format '" + format + "' (plan, waypoints, csv)");
}

namespace {

std::vector<TurnPoint> readAnyRouteFile(const std::string& path, const Terrain& terrain, const RouteFileOptions& options) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw FileNotFound(path);
  const std::string extension = lowercase(fs::path(path).extension().string());
  const std::string source = "route file '" + path + "'";
  // (no .kmz: a zip's decompressed size is not bounded by the file's)
  if (extension == ".kml" || extension == ".geojson" || extension == ".json") {
    checkedInputSize(path, kMaxRouteFileBytes, "route file");
    detail::requireRange(options.default_height_m, 0.0, 1e5, "default height above ground (m)");
    return vectorFilePoints(path, extension == ".kml", terrain, options);
  }
  const std::string text = readBoundedFile(path, kMaxRouteFileBytes, "route file");
  if (extension == ".plan") return turnPointsFromText(text, "plan", source, terrain, options);
  if (extension == ".waypoints" || extension == ".mission" || (extension == ".txt" && text.rfind("QGC WPL", 0) == 0))
    return turnPointsFromText(text, "waypoints", source, terrain, options);
  if (extension == ".csv") return turnPointsFromText(text, "csv", source, terrain, options);
  throw std::invalid_argument(source + ": unknown extension '" + extension +
                              "' (.plan, .waypoints, .kml, .geojson, .json, .csv; a .kmz: unzip its doc.kml first)");
}

}  // namespace

std::vector<TurnPoint> readRouteFile(const std::string& path, const Terrain& terrain, const RouteFileOptions& options) {
  std::vector<TurnPoint> points = readAnyRouteFile(path, terrain, options);
  if (points.size() < 2)
    throw std::invalid_argument("route file '" + path + "' holds " + std::to_string(points.size()) +
                                " turn point(s); a route needs at least 2 (a start and a goal)");
  return points;
}

}  // namespace rfppo
