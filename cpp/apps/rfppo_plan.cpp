// rfppo-plan: the global MD-RRT* planner on any DEM, from the command line (no Python).
//   rfppo-plan DEM [DEM ...] --start LON,LAT,ALT --goal LON,LAT,ALT [options]
// Prints a JSON summary on stdout; --out PREFIX writes PREFIX.csv and PREFIX.geojson.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/util/Console.h>

#include "rfppo/dem.hpp"
#include "rfppo/errors.hpp"
#include "rfppo/md_rrt_star.hpp"
#include "rfppo/threat_json.hpp"

using json = nlohmann::json;
using namespace rfppo;

namespace {

constexpr double kDeg = M_PI / 180.0;

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

const char* kHelp =
    "usage: rfppo-plan DEM [DEM ...] --start A,B,C --goal A,B,C [options]\n"
    "\n"
    "Plans a flyable terrain-following route with MD-RRT* (the global RRT* baseline of rfppo)\n"
    "over one or more DEM files (SRTM .hgt, GeoTIFF, netCDF, ...; several tiles are mosaicked).\n"
    "\n"
    "positions:\n"
    "  --start LON,LAT,ALT     start, degrees and metres above sea level (see --agl, --metric)\n"
    "  --goal LON,LAT,ALT      goal\n"
    "  --metric                --start/--goal are x,y,z in the map's local frame (metres)\n"
    "  --agl                   ALT/z are heights above ground instead of altitudes\n"
    "options:\n"
    "  --threats FILE.json     threats: a list (or an object with \"threats\") of\n"
    "                          {\"center_lonlat\": [lon, lat, alt] | \"center\": [x, y, z],\n"
    "                           \"semi_axes\": [a, b, c], \"r_obs\": m, \"r_threat\": m,\n"
    "                           \"motion\": {\"kind\": \"static|straight|circular|sine|tangent\", ...}}\n"
    "  --time-limit S          planning time in seconds (default 2)\n"
    "  --seed N                random seed (default 1)\n"
    "  --band LOW,HIGH         terrain-following clearance band in m (default 450,550)\n"
    "  --min-clearance M       minimum clearance of every edge in m (default 100)\n"
    "  --speed V               cruise speed in m/s (default 150)\n"
    "  --resolution M          terrain grid spacing in m (default: the DEM's)\n"
    "  --out PREFIX            write PREFIX.csv (every step) and PREFIX.geojson (LineString)\n"
    "  -h, --help              this help\n";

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

std::vector<Threat> readThreats(const std::string& path, const Terrain& t) {
  std::ifstream in(path);
  if (!in) throw FileNotFound(path);
  std::stringstream text;
  text << in.rdbuf();
  try {
    return threatsFromJson(text.str(), &t);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("'" + path + "': " + e.what());
  }
}

}  // namespace

int main(int argc, char** argv) {
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  std::vector<std::string> dems;
  std::string start_text, goal_text, threats_path, out_prefix;
  bool metric = false, agl = false;
  double time_limit = 2.0, speed = 150.0, resolution = 0.0;
  MdRrtStarConfig config;
  try {
    for (int k = 1; k < argc; ++k) {
      const std::string a = argv[k];
      auto value = [&]() -> std::string {
        if (k + 1 >= argc) throw UsageError(a + " needs a value");
        return argv[++k];
      };
      auto number = [&](double lo, double hi) {
        const std::string v = value();
        const double x = numbers(v, 1, a)[0];
        if (!(x >= lo && x <= hi)) throw UsageError(a + " must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + v);
        return x;
      };
      if (a == "-h" || a == "--help") {
        std::cout << kHelp;
        return 0;
      } else if (a == "--start") start_text = value();
      else if (a == "--goal") goal_text = value();
      else if (a == "--metric") metric = true;
      else if (a == "--agl") agl = true;
      else if (a == "--threats") threats_path = value();
      else if (a == "--time-limit") time_limit = number(1e-3, 3600.0);
      else if (a == "--seed") config.seed = static_cast<std::uint32_t>(number(0, 4294967295.0));
      else if (a == "--band") {
        const auto b = numbers(value(), 2, a);
        if (!(b[0] >= 0 && b[0] < b[1])) throw UsageError("--band needs 0 <= LOW < HIGH");
        config.band_low_m = b[0], config.band_high_m = b[1];
      } else if (a == "--min-clearance") config.min_clearance_m = number(0.0, 5000.0);
      else if (a == "--speed") speed = number(10.0, 1000.0);
      else if (a == "--resolution") resolution = number(1.0, 100000.0);
      else if (a == "--out") out_prefix = value();
      else if (a == "--dem") dems.push_back(value());
      else if (!a.empty() && a[0] == '-') throw UsageError("unknown option '" + a + "' (see --help)");
      else dems.push_back(a);
    }
    if (dems.empty()) throw UsageError("give at least one DEM file (see --help)");
    if (start_text.empty() || goal_text.empty()) throw UsageError("--start and --goal are required (see --help)");
  } catch (const UsageError& e) {
    std::cerr << "rfppo-plan: error: " << e.what() << "\n";
    return 2;
  }
  try {
    DemLoadConfig dc;
    dc.resolution_m = resolution;
    auto terrain = std::make_shared<Terrain>(loadDem(dems, dc));
    if (!metric && !terrain->frame()) throw std::invalid_argument("the DEM has no geographic frame; use --metric");
    const Eigen::Vector3d start = toMetric(*terrain, numbers(start_text, 3, "--start"), metric, agl, "start");
    const Eigen::Vector3d goal = toMetric(*terrain, numbers(goal_text, 3, "--goal"), metric, agl, "goal");
    const std::vector<Threat> threats = threats_path.empty() ? std::vector<Threat>{} : readThreats(threats_path, *terrain);
    AircraftConfig aircraft;
    aircraft.cruise_speed_m_s = speed;
    MdRrtStar planner(terrain, aircraft, config);
    planner.setQuery({start, std::atan2(goal.y() - start.y(), goal.x() - start.x()), 0.0}, 0.0, goal, threats);
    planner.setup();
    const auto t0 = std::chrono::steady_clock::now();
    const auto status = planner.solve(ompl::base::timedPlannerTerminationCondition(time_limit));
    const double planning_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (status == ompl::base::PlannerStatus::INVALID_START) throw std::invalid_argument("the start is under the ground");
    if (status == ompl::base::PlannerStatus::INVALID_GOAL) throw std::invalid_argument("the goal is under the ground");
    const std::vector<PathPoint> path = planner.hasSolution() ? planner.path() : planner.closestPath();
    double length = 0, max_climb = 0, min_clearance = INFINITY;
    for (std::size_t k = 1; k < path.size(); ++k) {
      const Eigen::Vector3d seg = path[k].position - path[k - 1].position;
      length += seg.norm();
      max_climb = std::max(max_climb, std::abs(std::atan2(seg.z(), seg.head<2>().norm())));
      min_clearance = std::min(min_clearance, terrain->clearance(path[k - 1].position, path[k].position).min_clearance_m);
    }
    json summary = {{"found", planner.hasSolution()},
                    {"path_length_km", length / 1000.0},
                    {"max_climb_deg", max_climb / kDeg},
                    {"min_clearance_m", std::isfinite(min_clearance) ? json(min_clearance) : json(nullptr)},
                    {"planning_time_s", planning_time},
                    {"first_solution_time_s", planner.firstSolutionTime() >= 0 ? json(planner.firstSolutionTime()) : json(nullptr)},
                    {"nodes", planner.nodeCount()},
                    {"iterations", planner.iterations()},
                    {"cost", planner.hasSolution() ? json(planner.bestCost()) : json(nullptr)},
                    {"points", path.size()}};
    if (!out_prefix.empty()) {
      std::vector<double> xs, ys, lons(path.size()), lats(path.size());
      for (const PathPoint& p : path) xs.push_back(p.position.x()), ys.push_back(p.position.y());
      if (terrain->frame()) terrain->frame()->toLonLat(xs.data(), ys.data(), lons.data(), lats.data(), path.size());
      std::ofstream csv(out_prefix + ".csv");
      csv << "t_s,x_m,y_m,z_m,lon_deg,lat_deg,alt_m,track_deg,climb_deg,height_above_ground_m\n";
      csv.precision(10);
      json coords = json::array();
      for (std::size_t k = 0; k < path.size(); ++k) {
        const PathPoint& p = path[k];
        csv << p.time_s << ',' << p.position.x() << ',' << p.position.y() << ',' << p.position.z() << ','
            << lons[k] << ',' << lats[k] << ',' << p.position.z() << ',' << p.track_rad / kDeg << ','
            << p.climb_rad / kDeg << ',' << p.position.z() - terrain->height(p.position.x(), p.position.y()) << '\n';
        coords.push_back({lons[k], lats[k], p.position.z()});
      }
      if (!csv) throw std::runtime_error("cannot write '" + out_prefix + ".csv'");
      json geo = {{"type", "FeatureCollection"},
                  {"features", json::array({{{"type", "Feature"},
                                             {"geometry", {{"type", "LineString"}, {"coordinates", coords}}},
                                             {"properties", summary}}})}};
      std::ofstream gj(out_prefix + ".geojson");
      gj << geo.dump(1) << '\n';
      if (!gj) throw std::runtime_error("cannot write '" + out_prefix + ".geojson'");
      summary["csv"] = out_prefix + ".csv";
      summary["geojson"] = out_prefix + ".geojson";
    }
    std::cout << summary.dump(2) << std::endl;
    return planner.hasSolution() ? 0 : 3;
  } catch (const FileNotFound& e) {
    std::cerr << "rfppo-plan: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "rfppo-plan: error: " << e.what() << "\n";
    return 1;
  }
}
