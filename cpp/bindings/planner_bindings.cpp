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
#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/util/Console.h>

#include "settings_dict.hpp"
#include "rfppo/md_rrt_star.hpp"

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

/// Straight-line edges checked with the same exact terrain clearance as MD-RRT*'s steps.
class ClearanceMotionValidator : public ompl::base::MotionValidator {
 public:
  ClearanceMotionValidator(const ompl::base::SpaceInformationPtr& si, std::shared_ptr<const Terrain> t, double m)
      : ompl::base::MotionValidator(si), terrain_(std::move(t)), min_clearance_(m) {}
  bool checkMotion(const ompl::base::State* a, const ompl::base::State* b) const override {
    const Eigen::Vector3d p = point(a), q = point(b);
    if (!terrain_->contains(q.x(), q.y())) {
      invalid_++;
      return false;
    }
    const bool ok = terrain_->clears(p, q, min_clearance_);
    (ok ? valid_ : invalid_)++;
    return ok;
  }
  bool checkMotion(const ompl::base::State* a, const ompl::base::State* b,
                   std::pair<ompl::base::State*, double>& last) const override {
    const bool ok = checkMotion(a, b);
    if (!ok) {
      si_->copyState(last.first, a);
      last.second = 0.0;
    }
    return ok;
  }

 private:
  static Eigen::Vector3d point(const ompl::base::State* s) {
    const auto* v = s->as<ompl::base::RealVectorStateSpace::StateType>();
    return {v->values[0], v->values[1], v->values[2]};
  }
  std::shared_ptr<const Terrain> terrain_;
  double min_clearance_;
};

}  // namespace

void bindPlanner(py::module_& m) {
  m.def("ompl_informed_rrtstar",
        [](std::shared_ptr<Terrain> terrain, const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
           double min_clearance, double goal_radius, double range, double time_limit) {
          // OMPL's own InformedRRTstar on positions (straight-line edges, path-length objective),
          // with the same clearance checks: the peer of the planner benchmark.
          namespace ob = ompl::base;
          auto si = MdRrtStar::makeSpaceInformation(terrain, min_clearance);
          si->setMotionValidator(std::make_shared<ClearanceMotionValidator>(si, terrain, min_clearance));
          si->setup();
          auto pdef = std::make_shared<ob::ProblemDefinition>(si);
          ob::ScopedState<ob::RealVectorStateSpace> s(si->getStateSpace()), g(si->getStateSpace());
          for (int i = 0; i < 3; ++i) s[i] = start[i], g[i] = goal[i];
          pdef->addStartState(s);
          auto gs = std::make_shared<ob::GoalState>(si);
          gs->setState(g);
          gs->setThreshold(goal_radius);
          pdef->setGoal(gs);
          pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));
          double first = -1.0;
          const auto t0 = std::chrono::steady_clock::now();
          pdef->setIntermediateSolutionCallback(
              [&](const ob::Planner*, const std::vector<const ob::State*>&, const ob::Cost&) {
                if (first < 0) first = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
              });
          auto planner = std::make_shared<ompl::geometric::InformedRRTstar>(si);
          planner->setRange(range);
          planner->setProblemDefinition(pdef);
          planner->setup();
          ob::PlannerStatus status;
          {
            py::gil_scoped_release release;
            status = planner->solve(ob::timedPlannerTerminationCondition(time_limit));
          }
          py::dict out;
          const bool found = status == ob::PlannerStatus::EXACT_SOLUTION;
          out["found"] = found;
          out["first_solution_time_s"] = first >= 0 ? py::object(py::float_(first)) : py::object(py::none());
          std::vector<double> flat;
          if (pdef->hasSolution()) {
            auto path = pdef->getSolutionPath()->as<ompl::geometric::PathGeometric>();
            for (std::size_t k = 0; k < path->getStateCount(); ++k) {
              const auto* v = path->getState(k)->as<ob::RealVectorStateSpace::StateType>();
              for (int i = 0; i < 3; ++i) flat.push_back(v->values[i]);
            }
          }
          py::array_t<double> pos({static_cast<py::ssize_t>(flat.size() / 3), py::ssize_t{3}});
          std::copy(flat.begin(), flat.end(), pos.mutable_data());
          out["positions"] = pos;
          return out;
        },
        py::arg("terrain"), py::arg("start"), py::arg("goal"), py::arg("min_clearance"), py::arg("goal_radius"),
        py::arg("range"), py::arg("time_limit"));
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
              std::size_t max_iterations, bool stop_at_first) {
             if (!(time_limit >= 0.0) || !std::isfinite(time_limit))
               throw std::invalid_argument("time_limit must be a finite number of seconds >= 0, got " +
                                           std::to_string(time_limit));
             if (time_limit == 0.0 && max_iterations == 0)
               throw std::invalid_argument("give a time_limit > 0 or max_iterations > 0");
             p.setQuery({start, track, climb}, start_time, goal, threats);
             if (!p.isSetup()) p.setup();
             ompl::base::PlannerStatus status;
             double elapsed;
             {
               py::gil_scoped_release release;
               const auto t0 = std::chrono::steady_clock::now();
               const auto deadline = t0 + std::chrono::duration<double>(time_limit);
               const ompl::base::PlannerTerminationCondition ptc([&] {
                 return (max_iterations > 0 && p.iterations() >= max_iterations) ||
                        (time_limit > 0.0 && std::chrono::steady_clock::now() > deadline) ||
                        (stop_at_first && p.hasSolution());
               });
               status = p.solve(ptc);
               elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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
             out["planning_time_s"] = elapsed;
             out["first_solution_time_s"] = p.firstSolutionTime() >= 0 ? py::object(py::float_(p.firstSolutionTime())) : py::object(py::none());
             out["first_solution_iterations"] = p.firstSolutionIterations();
             out["closest_distance_m"] = p.closestDistanceToGoal();
             out["status"] = status.asString();
             return out;
           },
           py::arg("start"), py::arg("track"), py::arg("climb"), py::arg("start_time"), py::arg("goal"),
           py::arg("threats"), py::arg("time_limit"), py::arg("max_iterations"), py::arg("stop_at_first"));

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
