// Bindings of MD-RRT*: plan and reachability queries (GIL released while planning).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/util/Console.h>

#include "settings_dict.hpp"
#include "rfppo/md_rrt_star.hpp"
#include "flight_dicts.hpp"
#include "rfppo/ompl_baseline.hpp"
#include "rfppo/route_file.hpp"
#include "rfppo/route_plan.hpp"

namespace py = pybind11;
using namespace rfppo;

namespace {

MdRrtStarConfig plannerConfig(const py::dict& d) {
  return bindings::configFromDict(mdRrtStarSettings(), d, "planner parameter");
}

py::dict pathDict(const std::vector<PathPoint>& path) {
  const auto n = static_cast<py::ssize_t>(path.size());
  py::array_t<double> pos({n, py::ssize_t{3}}), track(n), climb(n), time(n);
  for (py::ssize_t k = 0; k < n; ++k) {
    const PathPoint& p = path[static_cast<std::size_t>(k)];
    for (int a = 0; a < 3; ++a) pos.mutable_at(k, a) = p.position[a];
    track.mutable_at(k) = p.track_rad;
    climb.mutable_at(k) = p.climb_rad;
    time.mutable_at(k) = p.time_s;
  }
  py::dict d;
  d["positions"] = pos;
  d["tracks"] = track;
  d["climbs"] = climb;
  d["times"] = time;
  return d;
}

}  // namespace

namespace {

void bindOmplBaseline(py::module_& m) {
  m.def("ompl_informed_rrtstar",
        [](std::shared_ptr<Terrain> terrain, const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
           double min_clearance, double goal_radius, double range, double time_limit) {
          OmplBaselinePlan plan;
          {
            py::gil_scoped_release release;
            plan = planOmplInformedRrtStar(terrain, start, goal, min_clearance, goal_radius, range, time_limit);
          }
          py::dict out;
          out["found"] = plan.found;
          out["first_solution_time_s"] = plan.first_solution_time_s ? py::object(py::float_(*plan.first_solution_time_s))
                                                                    : py::object(py::none());
          py::array_t<double> pos({static_cast<py::ssize_t>(plan.positions.size()), py::ssize_t{3}});
          for (std::size_t k = 0; k < plan.positions.size(); ++k)
            for (int i = 0; i < 3; ++i) pos.mutable_at(static_cast<py::ssize_t>(k), i) = plan.positions[k][i];
          out["positions"] = pos;
          return out;
        },
        py::arg("terrain"), py::arg("start"), py::arg("goal"), py::arg("min_clearance"), py::arg("goal_radius"),
        py::arg("range"), py::arg("time_limit"),
        "OMPL's InformedRRTstar with the same clearance checks: the planner benchmark's peer (rfppo/ompl_baseline.hpp).");
}

void bindMdRrtStar(py::module_& m) {
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);  // no "Info:" lines from OMPL on stderr
  m.def("md_rrt_star_settings", [] { return bindings::settingsInfo(mdRrtStarSettings()); },
        "The schema of MD-RRT*'s parameters (each one an OMPL parameter of the planner).");
  py::class_<MdRrtStarConfig>(m, "MdRrtStarConfig")
      .def(py::init([](const py::dict& params) { return plannerConfig(params); }), py::arg("params") = py::dict());
  py::class_<MdRrtStar, std::shared_ptr<MdRrtStar>>(m, "MdRrtStar")
      .def(py::init([](std::shared_ptr<Terrain> terrain, const AircraftConfig& aircraft, const py::dict& params) {
             return std::make_shared<MdRrtStar>(terrain, aircraft, plannerConfig(params));
           }),
           py::arg("terrain"), py::arg("aircraft"), py::arg("params") = py::dict())
      .def("set_param",
           [](MdRrtStar& p, const std::string& name, const py::object& value) {
             // through OMPL's ParamSet, as any OMPL tool would set it; the table's check first,
             // so that a refusal raises ValueError with the reason (OMPL only returns false)
             const Setting<MdRrtStarConfig>& s = findSetting(mdRrtStarSettings(), name, "planner parameter");
             const SettingValue v = bindings::settingValue(s, value, "planner parameter");
             checkSetting(s, v, "planner parameter");
             if (!p.params().setParam(name, settings::paramString(v)))
               throw std::invalid_argument("OMPL refused planner parameter '" + name + "' = " + settings::show(v));
           },
           py::arg("name"), py::arg("value"), "Sets one parameter through OMPL's ParamSet (checked by name).")
      .def("get_param", [](const MdRrtStar& p, const std::string& name) {
             findSetting(mdRrtStarSettings(), name, "planner parameter");
             std::string out;
             p.params().getParam(name, out);
             return out;
           }, py::arg("name"), "A parameter's value as OMPL's ParamSet reports it (a string).")
      .def("ompl_params", [](const MdRrtStar& p) {
             std::vector<std::string> names;
             p.params().getParamNames(names);
             return names;
           }, "The names of the planner's OMPL parameters.")
      .def("settings", [](const MdRrtStar& p) { return bindings::settingsDict(mdRrtStarSettings(), p.config()); })
      .def("plan",
           [](MdRrtStar& p, const Eigen::Vector3d& start, double track, double climb, double start_time,
              const Eigen::Vector3d& goal, const std::vector<Threat>& threats, double time_limit,
              std::size_t max_iterations, bool stop_at_first, const std::vector<RadarSite>& radar_sites) {
             p.setQuery({start, track, climb}, start_time, goal, threats);
             p.setRadarSites(radar_sites);
             double elapsed = 0.0;
             ompl::base::PlannerStatus status;
             {
               py::gil_scoped_release release;
               status = p.solveWithin(time_limit, max_iterations, stop_at_first, elapsed);
             }
             if (status == ompl::base::PlannerStatus::INVALID_START)
               throw std::invalid_argument("start is off the map or under the ground");
             if (status == ompl::base::PlannerStatus::INVALID_GOAL)
               throw std::invalid_argument("goal is off the map or under the ground");
             py::dict out = pathDict(p.hasSolution() ? p.path() : p.closestPath());
             out["found"] = p.hasSolution();
             out["cost"] = p.hasSolution() ? py::object(py::float_(p.bestCost())) : py::object(py::none());
             out["iterations"] = p.iterations();
             out["nodes"] = p.nodeCount();
             out["pruned_nodes"] = p.prunedCount();
             out["planning_time_s"] = elapsed;
             out["first_solution_time_s"] = p.firstSolutionTime() >= 0 ? py::object(py::float_(p.firstSolutionTime())) : py::object(py::none());
             out["first_solution_iterations"] = p.firstSolutionIterations();
             out["closest_distance_m"] = p.closestDistanceToGoal();
             out["status"] = status.asString();
             return out;
           },
           py::arg("start"), py::arg("track"), py::arg("climb"), py::arg("start_time"), py::arg("goal"),
           py::arg("threats"), py::arg("time_limit"), py::arg("max_iterations"), py::arg("stop_at_first"), py::arg("radar_sites") = std::vector<RadarSite>{});

  m.def("check_reachability",
        [](std::shared_ptr<Terrain> terrain, const AircraftConfig& aircraft, const py::dict& params,
           const Eigen::Vector3d& position, double track, double climb, double time, const Eigen::Vector3d& goal,
           const std::vector<Threat>& threats, std::size_t max_iterations, double time_limit) {
          const MdRrtStarConfig c = plannerConfig(params);
          py::gil_scoped_release release;
          const Reachability r =
              checkReachability(terrain, aircraft, c, {position, track, climb}, time, goal, threats, max_iterations, time_limit);
          py::gil_scoped_acquire acquire;
          return py::make_tuple(r.reachable, r.fail_step, r.iterations, r.planning_time_s);
        },
        py::arg("terrain"), py::arg("aircraft"), py::arg("params"), py::arg("position"), py::arg("track"),
        py::arg("climb"), py::arg("time"), py::arg("goal"), py::arg("threats"), py::arg("max_iterations"),
        py::arg("time_limit"));
}

py::dict legDict(const LegPlan& leg) {
  py::dict d;
  d["from"] = leg.from, d["to"] = leg.to, d["found"] = leg.found, d["status"] = leg.status, d["reason"] = leg.reason;
  d["arrays"] = bindings::flightArrays(leg.flight);
  d["metrics"] = bindings::metricsDict(leg.metrics);
  d["start"] = leg.scenario.start, d["goal"] = leg.scenario.goal, d["start_time_s"] = leg.scenario.start_time_s;
  d["planning_time_s"] = leg.planning_time_s, d["iterations"] = leg.iterations, d["nodes"] = leg.nodes;
  d["replans"] = leg.replans;
  d["cost"] = std::isfinite(leg.cost) ? py::object(py::float_(leg.cost)) : py::object(py::none());
  return d;
}

RoutePlanConfig routeConfig(const py::dict& d) {
  RoutePlanConfig c;
  for (const auto& item : d) {
    const std::string key = py::str(item.first);
    const py::handle v = item.second;
    if (key == "planner") c.planner = parseRoutePlanner(v.cast<std::string>());
    else if (key == "safety_filter") c.safety_filter = v.cast<bool>();
    else if (key == "sensor_range_m") { if (!v.is_none()) c.sensor_range_m = v.cast<double>(); }
    else if (key == "dropout_probability") { if (!v.is_none()) c.dropout_probability = v.cast<double>(); }
    else if (key == "ground_field") c.ground_field = v.is_none() ? "" : v.cast<std::string>();
    else if (key == "max_steps_per_leg") c.max_steps_per_leg = v.cast<std::size_t>();
    else if (key == "time_limit_s") c.time_limit_s = v.cast<double>();
    else if (key == "exposure_weight") { if (!v.is_none()) c.exposure_weight = v.cast<double>(); }
    else if (key == "band_low_m") c.band_low_m = v.cast<double>();
    else if (key == "band_high_m") c.band_high_m = v.cast<double>();
    else if (key == "seed") c.seed = v.cast<std::uint64_t>();
    else if (key == "md_rrt") c.md_rrt = plannerConfig(v.cast<py::dict>());
    else throw std::invalid_argument("unknown route planning setting '" + key + "'");
  }
  return c;
}

void bindRoute(py::module_& m) {
  m.def("plan_route",
        [](std::shared_ptr<Terrain> terrain, const AircraftConfig& aircraft, const std::vector<Eigen::Vector3d>& positions,
           const std::vector<std::string>& names, const std::vector<Threat>& threats, const std::vector<RadarSite>& sites,
           const py::dict& config, PolicyPilot* pilot) {
          if (names.size() != positions.size())
            throw std::invalid_argument("plan_route: " + std::to_string(names.size()) + " names for " +
                                        std::to_string(positions.size()) + " turn points");
          std::vector<TurnPoint> points;
          for (std::size_t k = 0; k < positions.size(); ++k) points.push_back({positions[k], names[k]});
          const RoutePlanConfig c = routeConfig(config);
          RoutePlan plan;
          {
            py::gil_scoped_release release;
            plan = planRoute(terrain, aircraft, points, threats, sites, c, pilot);
          }
          py::dict out;
          out["complete"] = plan.complete, out["reason"] = plan.reason;
          out["arrays"] = bindings::flightArrays(plan.flight);
          out["metrics"] = bindings::metricsDict(plan.metrics);
          py::list legs;
          for (const LegPlan& leg : plan.legs) legs.append(legDict(leg));
          out["legs"] = legs;
          return out;
        },
        py::arg("terrain"), py::arg("aircraft"), py::arg("positions"), py::arg("names"), py::arg("threats"),
        py::arg("radar_sites"), py::arg("config"), py::arg("pilot") = nullptr,
        "Every leg of a route with one planner (rfppo/route_plan.hpp): {complete, reason, arrays, metrics, legs}.");
  m.def("read_route_file",
        [](const std::string& path, const Terrain& terrain, bool heights_above_ground, double default_height_m) {
          RouteFileOptions o;
          o.heights_above_ground = heights_above_ground, o.default_height_m = default_height_m;
          std::vector<std::pair<std::string, Eigen::Vector3d>> out;
          for (const TurnPoint& p : readRouteFile(path, terrain, o)) out.emplace_back(p.name, p.position);
          return out;
        },
        py::arg("path"), py::arg("terrain"), py::arg("heights_above_ground") = false, py::arg("default_height_m") = 500.0,
        "The turn points of a route file (rfppo/route_file.hpp): [(name, position)] in the terrain's frame.");
}

}  // namespace

void bindPlanner(py::module_& m) {
  bindOmplBaseline(m);
  bindMdRrtStar(m);
  bindRoute(m);
}
