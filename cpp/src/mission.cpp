#include "rfppo/mission.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "rfppo/geo_frame.hpp"
#include "rfppo/segment.hpp"
#include "validate.hpp"

namespace rfppo {

const char* missionAltitudeFrameName(MissionAltitudeFrame frame) {
  return frame == MissionAltitudeFrame::Terrain ? "terrain" : "absolute";
}

void MissionOptions::validate() const {
  detail::requirePositive(cross_track_tolerance_m, "cross-track tolerance");
  detail::requirePositive(vertical_tolerance_m, "vertical tolerance");
  detail::requireNonNegative(min_clearance_m, "mission min clearance");
}

namespace {

struct Deviation {
  double horizontal = 0, vertical = 0;
  std::size_t worst = 0;     ///< index of the point farthest out (relative to the tolerances)
  double worst_ratio = 0;
};

/// How far the flown points strictly between i and j lie from the straight leg i -> j:
/// horizontally from the leg's ground track, vertically from the leg at their along-track position.
Deviation deviation(const std::vector<Eigen::Vector3d>& p, std::size_t i, std::size_t j, const MissionOptions& o) {
  Deviation d;
  const Eigen::Vector2d a = p[i].head<2>(), b = p[j].head<2>();
  for (std::size_t k = i + 1; k < j; ++k) {
    const Eigen::Vector2d q = p[k].head<2>();
    const double s = segmentParameter(a, b, q);
    const double h = (a + s * (b - a) - q).norm();
    const double v = std::abs(p[i].z() + s * (p[j].z() - p[i].z()) - p[k].z());
    d.horizontal = std::max(d.horizontal, h);
    d.vertical = std::max(d.vertical, v);
    const double ratio = std::max(h / o.cross_track_tolerance_m, v / o.vertical_tolerance_m);
    if (ratio > d.worst_ratio) d.worst_ratio = ratio, d.worst = k;
  }
  return d;
}

double legClimb(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(b.z() - a.z(), (b - a).head<2>().norm());
}

bool climbFeasible(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const AircraftConfig& ac) {
  const double climb = legClimb(a, b);
  const double top = std::max(a.z(), b.z());  // the limits only shrink with altitude
  return climb <= ac.climbAngleLimit(top) + 1e-9 && climb >= -ac.diveAngleLimit(top) - 1e-9;
}

/// Terrain frame: the profile a vehicle following terrain flies on leg a -> b (the DEM plus the
/// height interpolated along the leg) at the flown points between them; true when every step of
/// it climbs and dives within the aircraft's limits. Widens `max_climb` / `max_dive` (rad).
bool impliedProfileFeasible(const std::vector<Eigen::Vector3d>& route, const std::vector<Eigen::Vector3d>& framed,
                            std::size_t a, std::size_t b, const AircraftConfig& ac, double& max_climb, double& max_dive) {
  const Eigen::Vector2d from = route[a].head<2>(), to = route[b].head<2>();
  auto implied = [&](std::size_t j) {
    const double s = segmentParameter(from, to, Eigen::Vector2d(route[j].head<2>()));
    const double ground = route[j].z() - framed[j].z();
    return Eigen::Vector3d(route[j].x(), route[j].y(), ground + framed[a].z() + s * (framed[b].z() - framed[a].z()));
  };
  bool feasible = true;
  Eigen::Vector3d u = implied(a);
  for (std::size_t j = a; j < b; ++j) {
    const Eigen::Vector3d v = implied(j + 1);
    const double climb = legClimb(u, v);
    max_climb = std::max(max_climb, climb);
    max_dive = std::max(max_dive, -climb);
    feasible = feasible && climbFeasible(u, v, ac);
    u = v;
  }
  return feasible;
}

class Thinner {
 public:
  /// `framed`: the route with z in the mission's frame (altitudes, or heights above the DEM).
  Thinner(const std::vector<Eigen::Vector3d>& route, const std::vector<Eigen::Vector3d>& framed, const Terrain& t,
          const AircraftConfig& ac, const MissionOptions& o)
      : p_(route), q_(framed), terrain_(t), ac_(ac), o_(o), keep_(route.size(), 0) {
    keep_.front() = keep_.back() = 1;
  }

  /// Splits i..j until every leg is within the tolerances, clears the terrain and climbs within the limits.
  void refine(std::size_t i, std::size_t j) {
    std::vector<std::pair<std::size_t, std::size_t>> stack{{i, j}};
    while (!stack.empty()) {
      const auto [a, b] = stack.back();
      stack.pop_back();
      if (b - a <= 1) continue;  // a flown step: as good as it gets
      const Deviation d = deviation(q_, a, b, o_);
      // terrain frame: the vehicle holds the interpolated height, at least the lower end's
      const bool terrain_frame = o_.altitude_frame == MissionAltitudeFrame::Terrain;
      double climb = 0, dive = 0;
      const bool ok = d.worst_ratio <= 1.0 &&
                      (terrain_frame ? std::min(q_[a].z(), q_[b].z()) >= o_.min_clearance_m &&
                                           impliedProfileFeasible(p_, q_, a, b, ac_, climb, dive)
                                     : terrain_.clears(p_[a], p_[b], o_.min_clearance_m) && climbFeasible(p_[a], p_[b], ac_));
      if (ok) continue;
      const std::size_t m = d.worst_ratio > 1.0 ? d.worst : (a + b) / 2;
      keep_[m] = 1;
      stack.push_back({a, m});
      stack.push_back({m, b});
    }
  }

  std::vector<std::size_t> kept() const {
    std::vector<std::size_t> out;
    for (std::size_t k = 0; k < keep_.size(); ++k)
      if (keep_[k]) out.push_back(k);
    return out;
  }

  /// Fly-by turns: at an interior waypoint turning by d, the aircraft starts turning
  /// R_min tan(d / 2) before it and ends as far after it; two turns must fit on the leg between
  /// them (2 % slack for the chord of a flown arc). Legs too short get their middle flown point.
  /// Returns the number of legs that are single flown steps and still do not fit.
  std::size_t densifyForTurns() {
    const double radius = ac_.minTurnRadius();
    for (std::size_t round = 0; round < p_.size(); ++round) {
      const std::vector<std::size_t> w = kept();
      std::vector<double> anticipation(w.size(), 0.0);
      for (std::size_t k = 1; k + 1 < w.size(); ++k) {
        const Eigen::Vector2d in = (p_[w[k]] - p_[w[k - 1]]).head<2>(), out = (p_[w[k + 1]] - p_[w[k]]).head<2>();
        const double turn = std::atan2(std::abs(in.x() * out.y() - in.y() * out.x()), in.dot(out));
        anticipation[k] = radius * std::tan(0.5 * std::min(turn, 3.0));
      }
      bool changed = false;
      std::size_t stuck = 0;
      for (std::size_t k = 0; k + 1 < w.size(); ++k) {
        const double length = (p_[w[k + 1]] - p_[w[k]]).head<2>().norm();
        if (anticipation[k] + anticipation[k + 1] <= 1.02 * length + 1e-6) continue;
        if (w[k + 1] - w[k] <= 1) {
          ++stuck;
          continue;
        }
        const std::size_t m = (w[k] + w[k + 1]) / 2;
        keep_[m] = 1;
        refine(w[k], m);
        refine(m, w[k + 1]);
        changed = true;
      }
      if (!changed) return stuck;
    }
    return 0;
  }

 private:
  const std::vector<Eigen::Vector3d>& p_;
  const std::vector<Eigen::Vector3d>& q_;
  const Terrain& terrain_;
  const AircraftConfig& ac_;
  const MissionOptions& o_;
  std::vector<char> keep_;
};

std::string fixed(double v, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

struct LonLatAlt {
  double lon, lat, alt;
};

std::vector<LonLatAlt> geographic(const std::vector<Eigen::Vector3d>& points, const Terrain& terrain) {
  if (!terrain.frame()) throw std::invalid_argument("mission files need a terrain with a geographic frame");
  std::vector<double> xs, ys, lons(points.size()), lats(points.size());
  for (const auto& p : points) xs.push_back(p.x()), ys.push_back(p.y());
  terrain.frame()->toLonLat(xs.data(), ys.data(), lons.data(), lats.data(), points.size());
  std::vector<LonLatAlt> out;
  for (std::size_t k = 0; k < points.size(); ++k) out.push_back({lons[k], lats[k], points[k].z()});
  return out;
}

}  // namespace

Mission thinRoute(const std::vector<Eigen::Vector3d>& route, const Terrain& terrain, const AircraftConfig& aircraft,
                  const MissionOptions& options) {
  options.validate();
  aircraft.validate();
  if (route.size() < 2) throw std::invalid_argument("a mission needs a route of at least 2 points");
  for (const auto& p : route) detail::requireFinite(p, "route point");
  const bool terrain_frame = options.altitude_frame == MissionAltitudeFrame::Terrain;
  std::vector<Eigen::Vector3d> framed = route;
  if (terrain_frame)
    for (auto& q : framed) q.z() -= terrain.heightClamped(q.x(), q.y());
  Thinner thinner(route, framed, terrain, aircraft, options);
  thinner.refine(0, route.size() - 1);
  Mission m;
  m.altitude_frame = options.altitude_frame;
  m.check.turn_infeasible_waypoints = thinner.densifyForTurns();
  m.indices = thinner.kept();
  m.check.min_clearance_m = INFINITY;
  for (std::size_t k = 0; k < m.indices.size(); ++k) {
    const std::size_t i = m.indices[k];
    m.waypoints.push_back(route[i]);
    m.heights_above_ground_m.push_back(route[i].z() - terrain.heightClamped(route[i].x(), route[i].y()));
    if (k == 0) continue;
    const std::size_t a = m.indices[k - 1], b = i;
    const Deviation d = deviation(framed, a, b, options);
    m.check.max_cross_track_m = std::max(m.check.max_cross_track_m, d.horizontal);
    m.check.max_vertical_m = std::max(m.check.max_vertical_m, d.vertical);
    if (!terrain_frame) {
      const double clearance = terrain.clearance(route[a], route[b]).min_clearance_m;
      m.check.min_clearance_m = std::min(m.check.min_clearance_m, clearance);
      m.check.clearance_failures += clearance < options.min_clearance_m;
      const double climb = legClimb(route[a], route[b]);
      m.check.max_climb_rad = std::max(m.check.max_climb_rad, climb);
      m.check.max_dive_rad = std::max(m.check.max_dive_rad, -climb);
      m.check.climb_failures += !climbFeasible(route[a], route[b], aircraft);
      continue;
    }
    const double lowest = std::min(framed[a].z(), framed[b].z());
    m.check.min_clearance_m = std::min(m.check.min_clearance_m, lowest);
    m.check.clearance_failures += lowest < options.min_clearance_m;
    const bool feasible =
        impliedProfileFeasible(route, framed, a, b, aircraft, m.check.max_climb_rad, m.check.max_dive_rad);
    m.check.climb_failures += !feasible;
  }
  return m;
}

std::string qgcPlanJson(const Mission& mission, const Terrain& terrain, double cruise_speed, const MissionDatum& datum) {
  using json = nlohmann::json;
  const std::vector<LonLatAlt> g = geographic(mission.waypoints, terrain);
  json items = json::array();
  // MAV_CMD_NAV_WAYPOINT (16) in MAV_FRAME_GLOBAL (0), altitude above mean sea level, QGC's
  // AltitudeMode 2 (absolute); or in MAV_FRAME_GLOBAL_TERRAIN_ALT (10), the height above the
  // terrain, AltitudeMode 4 (TerrainFrame)
  const bool terrain_frame = mission.altitude_frame == MissionAltitudeFrame::Terrain;
  const int frame = terrain_frame ? 10 : 0, mode = terrain_frame ? 4 : 2;
  for (std::size_t k = 1; k < g.size(); ++k) {
    const double alt = terrain_frame ? mission.heights_above_ground_m[k] : g[k].alt;
    items.push_back({{"AMSLAltAboveTerrain", nullptr}, {"Altitude", alt}, {"AltitudeMode", mode},
                     {"autoContinue", true}, {"command", 16}, {"doJumpId", static_cast<int>(k)}, {"frame", frame},
                     {"params", {0, 0, 0, nullptr, g[k].lat, g[k].lon, alt}}, {"type", "SimpleItem"}});
  }
  const std::string altitudes = terrain_frame ? "heights above the terrain, MAV_FRAME_GLOBAL_TERRAIN_ALT (10): the DEM's heights plus these"
                                              : "absolute, MAV_FRAME_GLOBAL (above mean sea level)";
  const json plan = {
      {"fileType", "Plan"},
      {"version", 1},
      {"groundStation", "rfppo"},
      {"geoFence", {{"circles", json::array()}, {"polygons", json::array()}, {"version", 2}}},
      {"rallyPoints", {{"points", json::array()}, {"version", 2}}},
      {"mission",
       {{"cruiseSpeed", cruise_speed}, {"hoverSpeed", cruise_speed}, {"firmwareType", 3}, {"vehicleType", 1},
        {"globalPlanAltitudeMode", mode}, {"version", 2}, {"items", items},
        {"plannedHomePosition", {g[0].lat, g[0].lon, g[0].alt}}}},
      {"rfppo", {{"altitudes", altitudes}, {"altitude_frame", missionAltitudeFrameName(mission.altitude_frame)},
                 {"vertical_datum", datum.vertical_datum},
                 {"cross_track_tolerance_note", "waypoints thinned from the flown 1 s route, see rfppo-plan --help"}}}};
  return plan.dump(2) + "\n";
}

std::string ardupilotWaypoints(const Mission& mission, const Terrain& terrain) {
  const std::vector<LonLatAlt> g = geographic(mission.waypoints, terrain);
  const bool terrain_frame = mission.altitude_frame == MissionAltitudeFrame::Terrain;
  std::ostringstream out;
  out << "QGC WPL 110\n";
  if (terrain_frame)
    out << "# rfppo: MAV_CMD_NAV_WAYPOINT in MAV_FRAME_GLOBAL_TERRAIN_ALT (10), altitudes above the terrain (the DEM's "
           "heights plus these); item 0 is home, in MAV_FRAME_GLOBAL above mean sea level\n";
  else
    out << "# rfppo: MAV_CMD_NAV_WAYPOINT in MAV_FRAME_GLOBAL, altitudes above mean sea level in the DEM's vertical datum "
           "(SRTM: EGM96 geoid); item 0 is home\n";
  // item 0 is home (MAV_FRAME_GLOBAL, above MSL); every item MAV_CMD_NAV_WAYPOINT (16) in frame 0 or 10
  for (std::size_t k = 0; k < g.size(); ++k) {
    const bool above_terrain = terrain_frame && k > 0;
    out << k << '\t' << (k == 0 ? 1 : 0) << '\t' << (above_terrain ? 10 : 0) << "\t16\t0\t0\t0\t0\t" << fixed(g[k].lat, 8)
        << '\t' << fixed(g[k].lon, 8) << '\t' << fixed(above_terrain ? mission.heights_above_ground_m[k] : g[k].alt, 2)
        << "\t1\n";
  }
  return out.str();
}

namespace {

std::string xmlEscaped(const std::string& text) {
  std::string out;
  for (char ch : text) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      default: out += ch;
    }
  }
  return out;
}

}  // namespace

std::string missionKml(const Mission& mission, const std::vector<Eigen::Vector3d>& route, const Terrain& terrain,
                       const MissionDatum& datum) {
  const std::vector<LonLatAlt> r = geographic(route, terrain), w = geographic(mission.waypoints, terrain);
  std::ostringstream out;
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n"
      << "<name>rfppo route</name>\n<description>Altitudes absolute: " << datum.vertical_datum << "."
      << (mission.altitude_frame == MissionAltitudeFrame::Terrain
              ? " The waypoints' altitudes are heights above the terrain (relativeToGround): the mission's terrain frame."
              : "")
      << (datum.remarks.empty() ? "" : " " + xmlEscaped(datum.remarks)) << "</description>\n<Placemark>\n<name>flown route</name>\n<LineString>\n<altitudeMode>absolute</altitudeMode>\n"
      << "<coordinates>\n";
  for (const auto& p : r) out << fixed(p.lon, 8) << ',' << fixed(p.lat, 8) << ',' << fixed(p.alt, 2) << '\n';
  out << "</coordinates>\n</LineString>\n</Placemark>\n";
  const bool terrain_frame = mission.altitude_frame == MissionAltitudeFrame::Terrain;
  for (std::size_t k = 0; k < w.size(); ++k)
    out << "<Placemark>\n<name>WP " << k << "</name>\n<Point>\n<altitudeMode>"
        << (terrain_frame ? "relativeToGround" : "absolute") << "</altitudeMode>\n<coordinates>" << fixed(w[k].lon, 8) << ','
        << fixed(w[k].lat, 8) << ',' << fixed(terrain_frame ? mission.heights_above_ground_m[k] : w[k].alt, 2)
        << "</coordinates>\n</Point>\n</Placemark>\n";
  out << "</Document>\n</kml>\n";
  return out.str();
}

}  // namespace rfppo
