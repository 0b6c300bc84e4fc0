// rfppo-plan: routes over any DEM from the command line, no Python: the global MD-RRT* baseline
// (default), the learned RFPPO policy flown in closed loop (--planner rfppo), or the IFDS
// baseline (--planner ifds); the route as CSV / GeoJSON and as missions a ground station loads.
//   rfppo-plan DEM [DEM ...] --start LON,LAT,ALT --goal LON,LAT,ALT [options]
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <ompl/util/Console.h>

#include "rfppo/acmi.hpp"
#include "rfppo/dem.hpp"
#include "rfppo/errors.hpp"
#include "rfppo/file_io.hpp"
#include "rfppo/flight_metric_table.hpp"
#include "rfppo/md_rrt_star.hpp"
#include "rfppo/mission.hpp"
#include "rfppo/policy_pilot.hpp"
#include "rfppo/radar_coverage.hpp"
#include "rfppo/radar_site_file.hpp"
#include "rfppo/route_file.hpp"
#include "rfppo/route_plan.hpp"
#include "rfppo/threat_json.hpp"
#include "rfppo/wind.hpp"

using json = nlohmann::json;
using namespace rfppo;

namespace {

constexpr double kDeg = M_PI / 180.0;

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

const char* kHelp =
    "usage: rfppo-plan DEM [DEM ...] (--start A,B,C [--via A,B[,C] ...] --goal A,B,C | --route FILE) [options]\n"
    "\n"
    "Plans a flyable terrain-following route over one or more DEM files (SRTM .hgt, GeoTIFF,\n"
    "netCDF, ...; several tiles are mosaicked): with MD-RRT* (the global RRT* baseline, default),\n"
    "with the learned RFPPO policy flown step by step among the threats (--planner rfppo), or with\n"
    "the fixed-parameter IFDS baseline (--planner ifds).\n"
    "\n"
    "positions:\n"
    "  --start LON,LAT,ALT     start, degrees and metres above sea level (see --agl, --metric)\n"
    "  --goal LON,LAT,ALT      goal\n"
    "  --via LON,LAT[,ALT]     a turn point between start and goal (repeat, in order): a multi-leg route;\n"
    "                          without ALT it flies the middle of the band above the ground\n"
    "  --route FILE            every turn point from a file instead: a QGroundControl .plan (home and its\n"
    "                          position items; frames 0, 3, 10), an ArduPilot .waypoints (QGC WPL 110), a KML\n"
    "                          or GeoJSON LineString or points (KML altitudeMode absolute / relativeToGround;\n"
    "                          clampToGround: the band's middle above the ground), or a CSV\n"
    "                          lon,lat[,alt_m or agl_m][,name]. Each leg is planned from the state the last\n"
    "                          one ended in (heading, altitude, time: moving threats stay consistent) and the\n"
    "                          legs joined into one flight, one mission, one summary (\"legs\": each leg)\n"
    "  --metric                --start/--via/--goal are x,y,z in the map's local frame (metres)\n"
    "  --agl                   ALT/z are heights above ground instead of altitudes\n"
    "planner:\n"
    "  --planner NAME          md-rrt (default), rfppo or ifds\n"
    "  --policy FILE           rfppo: a policy file (NAME.policy.safetensors, written by rfppo-train;\n"
    "                          default: $RFPPO_POLICY, else the policy shipped with the rfppo package;\n"
    "                          with --radars naming a known site and the paper preset, the one\n"
    "                          trained on known sites)\n"
    "  --no-safety-filter      rfppo / ifds: fly without the look-ahead safety filter (rfppo has it on,\n"
    "                          with the settings it was trained with; ifds has it off)\n"
    "  --sensor-range M        rfppo / ifds: threats are perceived within M metres (default: the\n"
    "                          policy's training setting; ifds 10000)\n"
    "  --dropout P             rfppo / ifds: probability a perceived threat is lost for a step (the\n"
    "                          policy's training setting; ifds 0.05)\n"
    "  --max-steps N           rfppo / ifds: step limit (default: 3 x the straight-line time)\n"
    "  --time-limit S          md-rrt: planning time in seconds (default 2)\n"
    "  --seed N                random seed: MD-RRT*'s, or the perception dropouts' (default 1)\n"
    "  --exposure-weight W     md-rrt: cost += W x length of the steps a threat's radar or a known radar\n"
    "                          site sees (line of sight over the terrain; default 0: threats only as\n"
    "                          obstacles; 2 with --radars)\n"
    "  --wind SPEED,FROM       a steady wind of SPEED m/s blowing from FROM degrees (clockwise from north,\n"
    "                          as a METAR gives it; the map's grid north): rfppo and ifds fly through the\n"
    "                          air mass (air-relative limits, drift), md-rrt's edges too (docs/model.md 4.4)\n"
    "  --gusts SEVERITY        rfppo / ifds: gusts on the wind: none, light, moderate or severe\n"
    "  --band LOW,HIGH         terrain-following clearance band in m (default 450,550)\n"
    "  --min-clearance M       minimum clearance of every edge / mission leg in m (default: the aircraft's,\n"
    "                          100 for paper, 150 for the transports)\n"
    "  --speed V               cruise speed in m/s (default: the aircraft's)\n"
    "  --aircraft NAME         paper (the paper's kinematics, default), large-transport (747 class) or\n"
    "                          medium-transport (C-130 class): climb, dive and turn limits of a real\n"
    "                          aircraft (docs/model.md 2b); --planner rfppo takes its shipped policy\n"
    "  --ground-field NAME     rfppo / ifds: paper (Eq 3) or look-ahead (docs/model.md 3.2); default:\n"
    "                          the policy's training setting, paper for ifds\n"
    "  --resolution M          terrain grid spacing in m (default: the DEM's)\n"
    "  --threats FILE.json     threats: a list (or an object with \"threats\") of\n"
    "                          {\"center_lonlat\": [lon, lat, alt] | \"center\": [x, y, z],\n"
    "                           \"semi_axes\": [a, b, c], \"r_obs\": m, \"r_threat\": m, \"radar_range\": m,\n"
    "                           \"motion\": {\"kind\": \"static|straight|circular|sine|tangent\", ...}}\n"
    "  --radars FILE           radar sites the mission knows (or not): GeoJSON points (lon, lat;\n"
    "                          properties range_m, mast_m, known) or CSV lon,lat,mast_m,range_m[,known];\n"
    "                          every planner flies past them, md-rrt and rfppo plan around the known ones\n"
    "                          (rfppo: the corridor through their coverage, docs/model.md 2.4); the\n"
    "                          summary reports the exposure\n"
    "  --compare-without-radars with --radars: plan the same query again ignoring the sites and report\n"
    "                          that route's exposure to them beside (radars.without_sites)\n"
    "output:\n"
    "  --out PREFIX            write the route and missions as PREFIX.<ext>\n"
    "  --format LIST           comma-separated from csv (every step), geojson (LineString), kml (route\n"
    "                          and waypoints), qgc (QGroundControl .plan), ardupilot (.waypoints,\n"
    "                          QGC WPL 110), acmi (Tacview ACMI 2.2: the aircraft with its attitude, the\n"
    "                          threats, the radar sites), html (the 3-D view and terrain profile of the\n"
    "                          route, drawn by the rfppo Python package installed beside rfppo-plan or\n"
    "                          $RFPPO_PYTHON); default csv,geojson\n"
    "  --altitude-frame F      mission altitudes: absolute (default; MAVLink frame 0, above mean sea level)\n"
    "                          or terrain (frame 10 / QGC TerrainFrame: the planned height above the DEM,\n"
    "                          the legs densified until a vehicle following terrain holds the planned\n"
    "                          profile within --vertical-tolerance and the climb limits)\n"
    "  --tolerance M           mission waypoints: largest cross-track distance of the flown route from\n"
    "                          a leg (default 50); every leg is re-checked against the terrain (exact\n"
    "                          clearance >= --min-clearance) and the climb and turn limits, and densified\n"
    "                          where it fails\n"
    "  --vertical-tolerance M  largest vertical distance from a leg (default 30)\n"
    "Absolute mission altitudes (MAV_FRAME_GLOBAL: above mean sea level) are in the DEM's vertical\n"
    "datum: for SRTM and GEBCO, the EGM96 geoid. A turn point that cannot be reached is named with the\n"
    "reason (\"unreached\" in the summary; the outputs go to PREFIX.incomplete.*, exit status 3).\n"
    "  -h, --help              this help\n";

const std::set<std::string> kFormats = {"csv", "geojson", "kml", "qgc", "ardupilot", "acmi", "html"};

/// The shipped policy: $RFPPO_POLICY, else rfppo/data/policy.safetensors of the Python package
/// installed beside this program (bin/ -> lib/pythonX.Y/site-packages/rfppo/data/).
std::string defaultPolicy(const std::string& aircraft, bool known_sites) {
  if (const char* env = std::getenv("RFPPO_POLICY")) return env;
  // The paper preset's missions with known radar sites fly the policy trained on them (docs/model.md 6.10).
  const std::string file = aircraft == "paper" ? (known_sites ? "policy-sites.safetensors" : "policy.safetensors")
                                               : "policy-" + aircraft + ".safetensors";
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path lib = fs::read_symlink("/proc/self/exe", ec).parent_path().parent_path() / "lib";
  if (!ec && fs::is_directory(lib, ec))
    for (const auto& entry : fs::directory_iterator(lib, ec)) {
      const fs::path candidate = entry.path() / "site-packages" / "rfppo" / "data" / file;
      if (fs::exists(candidate, ec)) return candidate.string();
    }
  throw std::invalid_argument("no policy given and no " + file +
                              " found beside rfppo-plan (give --policy FILE or set RFPPO_POLICY)");
}

std::vector<double> numbers(const std::string& text, std::size_t count, const std::string& flag) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      out.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw UsageError(flag + " expects " + std::to_string(count) + " comma-separated numbers, got '" + text + "'");
    }
  }
  bool finite = out.size() == count;
  for (double v : out) finite = finite && std::isfinite(v);
  if (!finite)
    throw UsageError(flag + " expects " + std::to_string(count) + " finite comma-separated numbers, got '" + text + "'");
  return out;
}

Eigen::Vector3d toMetric(const Terrain& t, const std::vector<double>& v, bool metric, bool agl, const std::string& what) {
  Eigen::Vector3d p;
  if (metric) {
    p = {v[0], v[1], v[2]};
  } else {
    double x, y;
    t.frame()->toXY(&v[0], &v[1], &x, &y, 1);
    p = {x, y, v[2]};
  }
  if (!t.contains(p.x(), p.y()))
    throw std::invalid_argument(what + " lies outside the terrain");
  if (agl) p.z() += t.height(p.x(), p.y());
  return p;
}

/// The threats file's text, read within its bound and checked as far as it can be without the
/// terrain: a bad file is refused before the DEM is loaded.
std::string readThreatsText(const std::string& path) {
  const std::string text = readBoundedFile(path, kMaxThreatsFileBytes, "threats file");
  try {
    checkThreatsJson(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("'" + path + "': " + e.what());
  }
  return text;
}

std::vector<Threat> readThreats(const std::string& path, const std::string& text, const Terrain& t) {
  try {
    return threatsFromJson(text, &t);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("'" + path + "': " + e.what());
  }
}

struct Options {
  std::vector<std::string> dems;
  std::string start_text, goal_text, threats_path, out_prefix, planner = "md-rrt", policy_path, radars_path;
  std::vector<std::string> via_texts;  ///< --via, in order
  std::string route_path;              ///< --route FILE
  MissionAltitudeFrame altitude_frame = MissionAltitudeFrame::Absolute;
  double wind_east_m_s = 0.0, wind_north_m_s = 0.0, gust_sigma_m_s = 0.0;  ///< --wind, --gusts
  bool exposure_weight_given = false, compare_without_radars = false;
  bool metric = false, agl = false, safety_filter = true, help = false;
  double time_limit = 2.0, resolution = 0.0;
  std::string aircraft = "paper";
  std::string ground_field;  ///< "" : the policy's (rfppo) or the paper's Eq 3 (ifds)
  std::optional<double> speed, min_clearance;  ///< override the preset's
  // perception: the policy's env config for --planner rfppo, else the paper's (PerceptionConfig)
  std::optional<double> sensor_range, dropout;
  std::size_t max_steps = 0;
  std::uint64_t seed = 1;
  double band_low = Scenario{}.band_low_m, band_high = Scenario{}.band_high_m;
  MdRrtStarConfig config;
  MissionOptions mission;
  std::set<std::string> formats = {"csv", "geojson"};
};

/// --wind SPEED,FROM (meteorological: the direction it blows from, clockwise from north) and --gusts SEVERITY.
void parseWind(const std::string& flag, const std::string& text, Options& o) {
  if (flag == "--gusts") {
    try {
      o.gust_sigma_m_s = gustSigmaOfSeverity(text);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--gusts: ") + e.what());
    }
    return;
  }
  const auto w = numbers(text, 2, flag);
  if (!(w[0] >= 0.0 && w[0] <= 100.0)) throw UsageError("--wind SPEED must lie in [0, 100] m/s, got " + std::to_string(w[0]));
  o.wind_east_m_s = -w[0] * std::sin(w[1] * kDeg), o.wind_north_m_s = -w[0] * std::cos(w[1] * kDeg);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    auto value = [&]() -> std::string {
      if (k + 1 >= argc) throw UsageError(a + " needs a value");
      return argv[++k];
    };
    auto number = [&](double lo, double hi) {
      const std::string v = value();
      const double x = numbers(v, 1, a)[0];
      if (!(x >= lo && x <= hi))
        throw UsageError(a + " must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + v);
      return x;
    };
    if (a == "-h" || a == "--help") o.help = true;
    else if (a == "--start") o.start_text = value();
    else if (a == "--goal") o.goal_text = value();
    else if (a == "--via") o.via_texts.push_back(value());
    else if (a == "--wind" || a == "--gusts") parseWind(a, value(), o);
    else if (a == "--route") o.route_path = value();
    else if (a == "--altitude-frame") {
      const std::string f = value();
      if (f != "absolute" && f != "terrain") throw UsageError("--altitude-frame is absolute or terrain, got '" + f + "'");
      o.altitude_frame = f == "terrain" ? MissionAltitudeFrame::Terrain : MissionAltitudeFrame::Absolute;
    }
    else if (a == "--metric") o.metric = true;
    else if (a == "--agl") o.agl = true;
    else if (a == "--threats") o.threats_path = value();
    else if (a == "--planner") o.planner = value();
    else if (a == "--policy") o.policy_path = value();
    else if (a == "--no-safety-filter") o.safety_filter = false;
    else if (a == "--sensor-range") o.sensor_range = number(0.0, 1e7);
    else if (a == "--dropout") o.dropout = number(0.0, 1.0);
    else if (a == "--max-steps") o.max_steps = static_cast<std::size_t>(number(1, 1e7));
    else if (a == "--time-limit") o.time_limit = number(1e-3, 3600.0);
    else if (a == "--exposure-weight") o.config.exposure_weight = number(0.0, 1e6), o.exposure_weight_given = true;
    else if (a == "--radars") o.radars_path = value();
    else if (a == "--compare-without-radars") o.compare_without_radars = true;
    else if (a == "--seed") o.seed = static_cast<std::uint64_t>(number(0, 4294967295.0));
    else if (a == "--band") {
      const auto b = numbers(value(), 2, a);
      if (!(b[0] >= 0 && b[0] < b[1])) throw UsageError("--band needs 0 <= LOW < HIGH");
      o.band_low = b[0], o.band_high = b[1];
    } else if (a == "--min-clearance") o.min_clearance = number(0.0, 5000.0);
    else if (a == "--speed") o.speed = number(10.0, 1000.0);
    else if (a == "--aircraft") o.aircraft = value();
    else if (a == "--ground-field") o.ground_field = value();
    else if (a == "--resolution") o.resolution = number(1.0, 100000.0);
    else if (a == "--out") o.out_prefix = value();
    else if (a == "--tolerance") o.mission.cross_track_tolerance_m = number(1.0, 1e5);
    else if (a == "--vertical-tolerance") o.mission.vertical_tolerance_m = number(1.0, 1e5);
    else if (a == "--format") {
      o.formats.clear();
      std::stringstream list(value());
      std::string f;
      while (std::getline(list, f, ','))
        if (!f.empty()) {
          if (!kFormats.count(f))
            throw UsageError("unknown format '" + f + "' (one of csv, geojson, kml, qgc, ardupilot, acmi, html)");
          o.formats.insert(f);
        }
      if (o.formats.empty()) throw UsageError("--format needs at least one format");
    } else if (a == "--dem") o.dems.push_back(value());
    else if (!a.empty() && a[0] == '-') throw UsageError("unknown option '" + a + "' (see --help)");
    else o.dems.push_back(a);
  }
  if (o.help) return o;
  if (o.planner != "md-rrt" && o.planner != "rfppo" && o.planner != "ifds")
    throw UsageError("unknown planner '" + o.planner + "' (one of md-rrt, rfppo, ifds)");
  if (!o.policy_path.empty() && o.planner != "rfppo") throw UsageError("--policy goes with --planner rfppo");
  if (o.compare_without_radars && o.radars_path.empty()) throw UsageError("--compare-without-radars goes with --radars");
  if (o.dems.empty()) throw UsageError("give at least one DEM file (see --help)");
  if (!o.route_path.empty()) {
    if (!o.start_text.empty() || !o.goal_text.empty() || !o.via_texts.empty())
      throw UsageError("--route gives every turn point: it goes without --start, --via and --goal");
  } else if (o.start_text.empty() || o.goal_text.empty()) {
    throw UsageError("--start and --goal (or --route FILE) are required (see --help)");
  }
  if (o.via_texts.size() + 2 > kMaxTurnPoints)
    throw UsageError("more than " + std::to_string(kMaxTurnPoints) + " turn points");
  try {
    aircraftPreset(o.aircraft);
    if (!o.ground_field.empty()) parseGroundField(o.ground_field);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  o.config.min_clearance_m = o.min_clearance.value_or(aircraftPreset(o.aircraft).min_clearance_m);
  o.config.band_low_m = o.band_low, o.config.band_high_m = o.band_high;
  o.config.seed = static_cast<std::uint32_t>(o.seed);
  o.mission.min_clearance_m = o.config.min_clearance_m;
  o.mission.altitude_frame = o.altitude_frame;
  return o;
}

/// The route every output is written from: the flown (or planned) states, one per dt step.
struct Route {
  std::vector<Eigen::Vector3d> positions;
  std::vector<double> times, tracks, climbs;
};

/// Every metric of the flight metric table (the keys of Flight.metrics()).
json metricsJson(const FlightMetrics& m) {
  json out = json::object();
  for (const FlightMetricField& f : flightMetricTable()) {
    const double v = f.get(m);
    switch (f.kind) {
      case FlightMetricField::Kind::Flag: out[f.key] = v != 0.0; break;
      case FlightMetricField::Kind::Count: out[f.key] = static_cast<long long>(v); break;
      case FlightMetricField::Kind::Real: out[f.key] = v; break;
      case FlightMetricField::Kind::RealOrNone: out[f.key] = std::isfinite(v) ? json(v) : json(nullptr); break;
    }
  }
  return out;
}

RoutePlanConfig routeConfig(const Options& o) {
  RoutePlanConfig c;
  c.planner = parseRoutePlanner(o.planner);
  c.safety_filter = o.planner == "rfppo" && o.safety_filter;
  c.sensor_range_m = o.sensor_range, c.dropout_probability = o.dropout;
  c.ground_field = o.ground_field;
  c.max_steps_per_leg = o.max_steps;
  c.time_limit_s = o.time_limit;
  c.md_rrt = o.config;
  if (o.exposure_weight_given) c.exposure_weight = o.config.exposure_weight;
  c.band_low_m = o.band_low, c.band_high_m = o.band_high;
  c.wind_east_m_s = o.wind_east_m_s, c.wind_north_m_s = o.wind_north_m_s, c.gust_sigma_m_s = o.gust_sigma_m_s;
  c.seed = o.seed;
  return c;
}

json lonLatJson(const Terrain& t, const Eigen::Vector3d& p) {
  double lon = NAN, lat = NAN;
  if (t.frame()) t.frame()->toLonLat(&p.x(), &p.y(), &lon, &lat, 1);
  return {{"lon", lon}, {"lat", lat}, {"x_m", p.x()}, {"y_m", p.y()}, {"alt_m", p.z()},
          {"height_above_ground_m", p.z() - t.heightClamped(p.x(), p.y())}};
}

/// The route's every leg with the chosen planner (route_plan.hpp) and its summary: the totals at
/// the top (a one-leg route's as rfppo-plan always gave them), each leg under "legs".
json planQuery(const Options& o, std::shared_ptr<Terrain> terrain, const AircraftConfig& aircraft,
               const std::vector<TurnPoint>& points, const std::vector<Threat>& threats,
               const std::vector<RadarSite>& sites, PolicyPilot* pilot, Route& route, Flight* record = nullptr) {
  const RoutePlan plan = planRoute(terrain, aircraft, points, threats, sites, routeConfig(o), pilot);
  if (record) *record = plan.flight;
  route.positions = plan.flight.positions;
  route.times = plan.flight.times, route.tracks = plan.flight.track_angles, route.climbs = plan.flight.climb_angles;
  json out = {{"planner", o.planner}, {"found", plan.complete}, {"status", statusName(plan.flight.status)},
              {"metrics", metricsJson(plan.metrics)}};
  if (pilot) out["policy"] = pilot->policy().source;
  out["safety_filter"] = o.planner == "rfppo" && o.safety_filter;
  if (o.planner == "md-rrt") {
    double planning = 0, cost = 0;
    std::size_t nodes = 0, iterations = 0;
    for (const LegPlan& leg : plan.legs) planning += leg.planning_time_s, cost += leg.cost, nodes += leg.nodes, iterations += leg.iterations;
    const double first = plan.legs.front().first_solution_time_s;
    out["planning_time_s"] = planning;
    out["first_solution_time_s"] = first >= 0 ? json(first) : json(nullptr);
    out["nodes"] = nodes, out["iterations"] = iterations;
    out["cost"] = plan.complete && std::isfinite(cost) ? json(cost) : json(nullptr);
  }
  json tps = json::array();
  for (std::size_t k = 0; k < points.size(); ++k) {
    json p = lonLatJson(*terrain, points[k].position);
    p["name"] = points[k].name;
    tps.push_back(p);
  }
  out["turn_points"] = tps;
  json legs = json::array();
  for (const LegPlan& leg : plan.legs) {
    json l = {{"from", leg.from}, {"to", leg.to}, {"from_name", points[leg.from].name}, {"to_name", points[leg.to].name},
              {"found", leg.found}, {"status", leg.status}, {"points", leg.flight.positions.size()},
              {"start", lonLatJson(*terrain, leg.flight.positions.front())},
              {"end", lonLatJson(*terrain, leg.flight.positions.back())},
              {"end_distance_to_turn_point_m", (leg.flight.positions.back() - points[leg.to].position).norm()},
              {"start_time_s", leg.flight.times.front()}, {"metrics", metricsJson(leg.metrics)}};
    l["replans"] = leg.replans;
    if (!leg.found) l["reason"] = leg.reason;
    if (o.planner == "md-rrt") l["planning_time_s"] = leg.planning_time_s, l["iterations"] = leg.iterations;
    legs.push_back(l);
  }
  out["legs"] = legs;
  if (!plan.complete) {
    const LegPlan& last = plan.legs.back();
    out["unreached"] = {{"turn_point", last.to}, {"name", points[last.to].name}, {"reason", plan.reason}};
  }
  return out;
}

/// The route's exposure to the radar sites (points after the start; the coverage rasters): every
/// planner's, the same count a flight's exposure_frac / exposure_known_frac make.
json routeExposure(const Route& r, const std::shared_ptr<Terrain>& terrain, const std::vector<RadarSite>& sites) {
  const auto coverages = sharedCoverages(terrain, sites);
  std::size_t seen = 0, seen_known = 0;
  for (std::size_t k = 1; k < r.positions.size(); ++k) {
    bool any = false, known = false;
    for (std::size_t j = 0; j < coverages.size(); ++j)
      if (coverages[j]->sees(r.positions[k])) any = true, known = known || sites[j].known;
    seen += any, seen_known += known;
  }
  const double n = r.positions.size() > 1 ? static_cast<double>(r.positions.size() - 1) : 1.0;
  std::size_t known_sites = 0;
  for (const RadarSite& s : sites) known_sites += s.known;
  return {{"sites", sites.size()}, {"known_sites", known_sites}, {"exposure_frac", seen / n},
          {"exposure_known_frac", seen_known / n}};
}

/// Where the outputs go: PREFIX.<ext> for a route that reaches the goal; PREFIX.incomplete.<ext>
/// for one that does not, so that it never replaces a good mission of the same name.
std::string outputPrefix(const Options& o, bool complete) { return o.out_prefix + (complete ? "" : ".incomplete"); }

void writeRoute(const std::string& prefix, const Options& o, const Terrain& terrain, const Route& r, json& summary,
                OutputFiles& files) {
  const std::size_t n = r.positions.size();
  std::vector<double> xs, ys, lons(n), lats(n);
  for (const auto& p : r.positions) xs.push_back(p.x()), ys.push_back(p.y());
  if (terrain.frame()) terrain.frame()->toLonLat(xs.data(), ys.data(), lons.data(), lats.data(), n);
  if (o.formats.count("csv")) {
    std::ostringstream csv;
    csv << "t_s,x_m,y_m,z_m,lon_deg,lat_deg,alt_m,track_deg,climb_deg,height_above_ground_m\n";
    csv.precision(15);
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d& p = r.positions[k];
      csv << r.times[k] << ',' << p.x() << ',' << p.y() << ',' << p.z() << ',' << lons[k] << ',' << lats[k] << ','
          << p.z() << ',' << r.tracks[k] / kDeg << ',' << r.climbs[k] / kDeg << ','
          << p.z() - terrain.heightClamped(p.x(), p.y()) << '\n';
    }
    files.add(prefix + ".csv", csv.str());
    summary["csv"] = prefix + ".csv";
  }
  if (o.formats.count("geojson")) {
    json coords = json::array();
    for (std::size_t k = 0; k < n; ++k) coords.push_back({lons[k], lats[k], r.positions[k].z()});
    summary["geojson"] = prefix + ".geojson";
    const json geo = {{"type", "FeatureCollection"},
                      {"features", json::array({{{"type", "Feature"},
                                                 {"geometry", {{"type", "LineString"}, {"coordinates", coords}}},
                                                 {"properties", summary}}})}};
    files.add(prefix + ".geojson", geo.dump(1) + "\n");
  }
}

void writeMission(const std::string& prefix, const Options& o, const Terrain& terrain, const AircraftConfig& aircraft,
                  const Route& r, json& summary, OutputFiles& files) {
  const bool wanted = o.formats.count("kml") || o.formats.count("qgc") || o.formats.count("ardupilot");
  if (!wanted || r.positions.size() < 2) return;
  const Mission m = thinRoute(r.positions, terrain, aircraft, o.mission);
  summary["mission"] = {{"waypoints", m.waypoints.size()},
                        {"cross_track_tolerance_m", o.mission.cross_track_tolerance_m},
                        {"vertical_tolerance_m", o.mission.vertical_tolerance_m},
                        {"max_cross_track_m", m.check.max_cross_track_m},
                        {"max_vertical_m", m.check.max_vertical_m},
                        {"min_leg_clearance_m", m.check.min_clearance_m},
                        {"max_leg_climb_deg", m.check.max_climb_rad / kDeg},
                        {"max_leg_dive_deg", m.check.max_dive_rad / kDeg},
                        {"clearance_failures", m.check.clearance_failures},
                        {"climb_failures", m.check.climb_failures},
                        {"turn_infeasible_waypoints", m.check.turn_infeasible_waypoints},
                        {"altitude_frame", missionAltitudeFrameName(m.altitude_frame)},
                        {"altitudes", m.altitude_frame == MissionAltitudeFrame::Terrain
                                          ? "heights above the terrain (MAV_FRAME_GLOBAL_TERRAIN_ALT, frame 10; QGC TerrainFrame)"
                                          : "absolute (MAV_FRAME_GLOBAL, above mean sea level), the DEM's vertical datum"}};
  if (o.formats.count("qgc")) {
    files.add(prefix + ".plan", qgcPlanJson(m, terrain, aircraft.cruise_speed_m_s));
    summary["qgc"] = prefix + ".plan";
  }
  if (o.formats.count("ardupilot")) {
    files.add(prefix + ".waypoints", ardupilotWaypoints(m, terrain));
    summary["ardupilot"] = prefix + ".waypoints";
  }
  if (o.formats.count("kml")) {
    MissionDatum datum;
    if (summary.contains("radars")) {
      const json& radars = summary["radars"];
      std::ostringstream note;
      note.precision(3);
      note << "Planned exposure to the " << radars.value("sites", 0) << " radar sites of " << o.radars_path << ": "
           << 100.0 * radars.value("exposure_frac", 0.0) << " % of the route (known sites: "
           << 100.0 * radars.value("exposure_known_frac", 0.0) << " %).";
      datum.remarks = note.str();
      summary["mission"]["radar_exposure_known_frac"] = radars.value("exposure_known_frac", 0.0);
    }
    files.add(prefix + ".kml", missionKml(m, r.positions, terrain, datum));
    summary["kml"] = prefix + ".kml";
  }
}

/// What the html page draws beyond the route: the flight's record, the turn points, sites, threats.
struct PageInput {
  const Flight* flight;
  const std::vector<TurnPoint>* points;
  const std::vector<RadarSite>* sites;
  const std::vector<Threat>* threats;
};

/// The Python that draws the page (rfppo.route_page): $RFPPO_PYTHON, else the python3 installed
/// beside rfppo-plan (the venv's bin/). Throws std::invalid_argument when there is none.
std::string pagePython() {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (const char* env = std::getenv("RFPPO_PYTHON")) {
    if (!fs::exists(env, ec)) throw std::invalid_argument(std::string("RFPPO_PYTHON '") + env + "' does not exist");
    return env;
  }
  const fs::path bin = fs::read_symlink("/proc/self/exe", ec).parent_path();
  for (const char* name : {"python3", "python"})
    if (!ec && fs::exists(bin / name, ec)) return (bin / name).string();
  throw std::invalid_argument("--format html draws the page with the rfppo Python package, and no python3 is installed "
                              "beside rfppo-plan (set RFPPO_PYTHON to one that imports rfppo)");
}

/// The flight's record as rfppo.Flight's arrays (bindings/flight_dicts.hpp), its first `points` points.
json flightRecordJson(const Flight& f, std::size_t points) {
  const std::size_t n = std::min(points, f.positions.size()), steps = n > 0 ? std::min(n - 1, f.actions.size()) : 0;
  auto head = [](const auto& v, std::size_t count) {
    return json(std::vector<typename std::decay_t<decltype(v)>::value_type>(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(std::min(count, v.size()))));
  };
  json positions = json::array(), actions = json::array();
  for (std::size_t k = 0; k < n; ++k) positions.push_back(f.positions[k].x()), positions.push_back(f.positions[k].y()), positions.push_back(f.positions[k].z());
  for (std::size_t k = 0; k < steps; ++k)
    for (double a : {f.actions[k].beta, f.actions[k].rho, f.actions[k].sigma, f.actions[k].theta})
      actions.push_back(std::isfinite(a) ? json(a) : json(nullptr));
  json steps_clear = json::array();
  for (std::size_t k = 0; k < steps && k < f.min_step_clearances.size(); ++k)
    steps_clear.push_back(std::isfinite(f.min_step_clearances[k]) ? json(f.min_step_clearances[k]) : json(nullptr));
  return {{"positions", positions}, {"times", head(f.times, n)}, {"heights_above_ground", head(f.heights_above_ground, n)},
          {"climb_angles", head(f.climb_angles, n)}, {"track_angles", head(f.track_angles, n)}, {"actions", actions},
          {"threat_distances", head(f.threat_distances, n * f.threat_count)}, {"decision_times", head(f.decision_times_s, steps)},
          {"step_clearances", steps_clear}, {"detections", head(f.detections, n)},
          {"known_detections", head(f.known_detections, n)}, {"status", statusName(f.status)}, {"hit_threat", f.hit_threat},
          {"turn_limited_steps", f.turn_limited_steps}, {"climb_limited_steps", f.climb_limited_steps},
          {"ground_safety_steps", f.ground_safety_steps}, {"obstacle_guard_steps", f.obstacle_guard_steps},
          {"safety_filter_steps", f.safety_filter_steps}};
}

/// --format html: the 3-D view and terrain profile of rfppo.view3d for the route, drawn by
/// `python -m rfppo.route_page` from a JSON of everything it needs (the DEM files, turn points,
/// threats, sites, the flight's record). Returns the page; throws std::runtime_error with the
/// drawing's last error line when it fails.
std::string routePage(const Options& o, const AircraftConfig& aircraft, const Route& route, const PageInput& page,
                      const json& summary) {
  json threats = json::array(), sites = json::array(), points = json::array(), dems = json::array();
  for (const Threat& t : *page.threats) threats.push_back(json::parse(threatToJson(t)));
  for (const RadarSite& r : *page.sites)
    sites.push_back({{"position", {r.position_m.x(), r.position_m.y()}}, {"mast_m", r.mast_m}, {"range_m", r.range_m},
                     {"known", r.known}});
  for (const TurnPoint& p : *page.points) points.push_back({{"name", p.name}, {"position", {p.position.x(), p.position.y(), p.position.z()}}});
  namespace fs = std::filesystem;
  for (const std::string& d : o.dems) dems.push_back(fs::absolute(d).string());
  const json spec = {{"dems", dems}, {"resolution_m", o.resolution}, {"band_m", {o.band_low, o.band_high}},
                     {"aircraft", aircraft.preset == "custom" ? o.aircraft : aircraft.preset}, {"planner", o.planner},
                     {"threats", threats}, {"radar_sites", sites}, {"turn_points", points},
                     {"flight", flightRecordJson(*page.flight, route.positions.size())}, {"metrics", summary.at("metrics")}};
  std::string dir_template = (fs::temp_directory_path() / "rfppo-page-XXXXXX").string();
  if (!mkdtemp(dir_template.data())) throw std::runtime_error("--format html: cannot make a temporary folder");
  const fs::path dir = dir_template, spec_path = dir / "route.json", html_path = dir / "route.html", log = dir / "stderr.txt";
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } cleanup{dir};
  std::ofstream(spec_path) << spec.dump();
  const std::string python = pagePython();
  std::vector<std::string> args = {python, "-m", "rfppo.route_page", spec_path.string(), html_path.string()};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, python.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) throw std::runtime_error("--format html: cannot run " + python + ": " + std::strerror(spawned));
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ifstream in(log);
    std::string line, last;
    while (std::getline(in, line))
      if (!line.empty()) last = line;
    throw std::runtime_error("--format html: drawing the page with " + python + " failed: " +
                             (last.empty() ? "exit status " + std::to_string(WEXITSTATUS(status)) : last));
  }
  std::ifstream in(html_path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// Every output of the run, rendered in memory and then written all or nothing (OutputFiles):
/// an error leaves the files of the last run as they were.
void writeOutputs(const Options& o, const Terrain& terrain, const AircraftConfig& aircraft, const Route& route,
                  const PageInput& page, json& summary) {
  const std::vector<Threat>& threats = *page.threats;
  const std::vector<RadarSite>& sites = *page.sites;
  const bool complete = summary.value("found", false);
  summary["incomplete"] = !complete;
  const std::string prefix = outputPrefix(o, complete);
  OutputFiles files;
  writeMission(prefix, o, terrain, aircraft, route, summary, files);
  if (o.formats.count("acmi") && !route.positions.empty()) {
    AcmiRoute r{route.positions, route.times, route.tracks, route.climbs, o.planner + " (" + aircraft.preset + ")", o.planner};
    files.add(prefix + ".acmi", acmiText(r, threats, sites, terrain));
    summary["acmi"] = prefix + ".acmi";
  }
  if (o.formats.count("html") && route.positions.size() >= 2) {
    summary["html"] = prefix + ".html";
    files.add(prefix + ".html", routePage(o, aircraft, route, page, summary));
  }
  writeRoute(prefix, o, terrain, route, summary, files);
  files.commit();
}

/// The route up to the map's edge (a flight that left the map ends with one point off it).
Route withinMap(const Route& r, const Terrain& terrain) {
  Route out;
  for (std::size_t k = 0; k < r.positions.size() && terrain.contains(r.positions[k].x(), r.positions[k].y()); ++k) {
    out.positions.push_back(r.positions[k]);
    out.times.push_back(r.times[k]), out.tracks.push_back(r.tracks[k]), out.climbs.push_back(r.climbs[k]);
  }
  return out;
}

double routeLength(const Route& route) {
  double length = 0;
  for (std::size_t k = 1; k < route.positions.size(); ++k) length += (route.positions[k] - route.positions[k - 1]).norm();
  return length;
}

/// The route's length, steepest segment, exact lowest clearance and points into the summary.
void addRouteGeometry(const Route& route, const Terrain& terrain, json& summary) {
  const double length = routeLength(route);
  double max_climb = 0, min_clearance = INFINITY;
  for (std::size_t k = 1; k < route.positions.size(); ++k) {
    const Eigen::Vector3d seg = route.positions[k] - route.positions[k - 1];
    max_climb = std::max(max_climb, std::abs(std::atan2(seg.z(), seg.head<2>().norm())));
    min_clearance = std::min(min_clearance, terrain.clearance(route.positions[k - 1], route.positions[k]).min_clearance_m);
  }
  summary["path_length_km"] = length / 1000.0;
  summary["max_climb_deg"] = max_climb / kDeg;
  summary["min_clearance_m"] = std::isfinite(min_clearance) ? json(min_clearance) : json(nullptr);
  summary["points"] = route.positions.size();
}

/// The summary's "radars": the route's exposure to the sites and, with --compare-without-radars,
/// the same query planned ignoring them.
json radarsSummary(const Options& o, const std::shared_ptr<Terrain>& terrain, const AircraftConfig& aircraft,
                   const std::vector<TurnPoint>& points, const std::vector<Threat>& threats,
                   const std::vector<RadarSite>& sites, PolicyPilot* pilot, const Route& route) {
  json radars = routeExposure(route, terrain, sites);
  if (o.compare_without_radars) {
    Route other;
    Options without = o;
    without.exposure_weight_given = true;  // the weight as given (default 0), no sites
    const json plain = planQuery(without, terrain, aircraft, points, threats, {}, pilot, other);
    const Route r = withinMap(other, *terrain);
    json e = routeExposure(r, terrain, sites);
    e["found"] = plain.value("found", false);
    e["path_length_km"] = routeLength(r) / 1000.0;
    radars["without_sites"] = e;
  }
  radars["file"] = o.radars_path;
  if (pilot) radars["policy_observes_sites"] = pilot->policy().env.site_observation;
  return radars;
}

/// The route's turn points: --route FILE's, or --start, each --via, --goal.
std::vector<TurnPoint> turnPoints(const Options& o, const Terrain& terrain) {
  RouteFileOptions file;
  file.heights_above_ground = o.agl;
  file.default_height_m = 0.5 * (o.band_low + o.band_high);
  if (!o.route_path.empty()) return readRouteFile(o.route_path, terrain, file);
  std::vector<TurnPoint> points;
  points.push_back({toMetric(terrain, numbers(o.start_text, 3, "--start"), o.metric, o.agl, "start"), "start"});
  for (std::size_t k = 0; k < o.via_texts.size(); ++k) {
    const std::string& text = o.via_texts[k];
    const bool has_altitude = std::count(text.begin(), text.end(), ',') == 2;
    std::vector<double> v = numbers(text, has_altitude ? 3 : 2, "--via");
    const std::string name = "via " + std::to_string(k + 1);
    if (!has_altitude) v.push_back(file.default_height_m);
    points.push_back({toMetric(terrain, v, o.metric, o.agl || !has_altitude, name), name});
  }
  points.push_back({toMetric(terrain, numbers(o.goal_text, 3, "--goal"), o.metric, o.agl, "goal"), "goal"});
  return points;
}

}  // namespace

int main(int argc, char** argv) {
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  Options o;
  try {
    o = parse(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "rfppo-plan: error: " << e.what() << "\n";
    return 2;
  }
  if (o.help) {
    std::cout << kHelp;
    return 0;
  }
  try {
    // everything that can be refused is read before anything is written
    if (o.formats.count("html") && !o.out_prefix.empty()) pagePython();  // refused before any work
    const std::string threats_text = o.threats_path.empty() ? "" : readThreatsText(o.threats_path);
    DemLoadConfig dc;
    dc.resolution_m = o.resolution;
    auto terrain = std::make_shared<Terrain>(loadDem(o.dems, dc));
    if (!o.metric && !terrain->frame()) throw std::invalid_argument("the DEM has no geographic frame; use --metric");
    if (!o.out_prefix.empty() && !terrain->frame() &&
        (o.formats.count("kml") || o.formats.count("qgc") || o.formats.count("ardupilot") || o.formats.count("geojson") ||
         o.formats.count("acmi")))
      throw std::invalid_argument("geographic outputs need a DEM with a geographic frame");
    const std::vector<Threat> threats =
        o.threats_path.empty() ? std::vector<Threat>{} : readThreats(o.threats_path, threats_text, *terrain);
    const std::vector<RadarSite> sites =
        o.radars_path.empty() ? std::vector<RadarSite>{} : readRadarSites(o.radars_path, *terrain);
    // the policy trained on known sites only when the mission knows one (with none known it flies as without)
    const bool any_known = std::any_of(sites.begin(), sites.end(), [](const RadarSite& s) { return s.known; });
    std::unique_ptr<PolicyPilot> pilot;
    if (o.planner == "rfppo") {
      pilot = std::make_unique<PolicyPilot>(
          loadPolicyFile(o.policy_path.empty() ? defaultPolicy(o.aircraft, any_known) : o.policy_path));
      if (pilot->policy().aircraft != o.aircraft)
        throw std::invalid_argument("'" + pilot->policy().source + "' was trained for the aircraft preset '" +
                                    pilot->policy().aircraft + "', not --aircraft " + o.aircraft);
    }
    AircraftConfig aircraft = aircraftPreset(o.aircraft);
    if (o.speed && *o.speed != aircraft.cruise_speed_m_s) aircraft.cruise_speed_m_s = *o.speed, aircraft.preset = "custom";
    aircraft.min_clearance_m = o.config.min_clearance_m;
    const std::vector<TurnPoint> points = turnPoints(o, *terrain);
    Route flown;
    Flight record;
    json summary = planQuery(o, terrain, aircraft, points, threats, sites, pilot.get(), flown, &record);
    const Route route = withinMap(flown, *terrain);
    addRouteGeometry(route, *terrain, summary);
    summary["aircraft"] = aircraft.preset;
    if (o.wind_east_m_s != 0.0 || o.wind_north_m_s != 0.0 || o.gust_sigma_m_s != 0.0)
      summary["wind"] = {{"east_m_s", o.wind_east_m_s}, {"north_m_s", o.wind_north_m_s}, {"gust_sigma_m_s", o.gust_sigma_m_s}};
    if (!sites.empty()) summary["radars"] = radarsSummary(o, terrain, aircraft, points, threats, sites, pilot.get(), route);
    if (route.positions.size() < flown.positions.size()) summary["points_off_map"] = flown.positions.size() - route.positions.size();
    if (!o.out_prefix.empty()) {
      PageInput page{&record, &points, &sites, &threats};
      writeOutputs(o, *terrain, aircraft, route, page, summary);
    }
    std::cout << summary.dump(2) << std::endl;
    if (summary.contains("unreached")) std::cerr << "rfppo-plan: " << summary["unreached"].value("reason", "") << "\n";
    return summary.value("found", false) ? 0 : 3;
  } catch (const FileNotFound& e) {
    std::cerr << "rfppo-plan: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "rfppo-plan: error: " << e.what() << "\n";
    return 1;
  }
}
