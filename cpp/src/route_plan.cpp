#include "rfppo/route_plan.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "rfppo/env_config.hpp"
#include "rfppo/fluid_field.hpp"
#include "validate.hpp"

namespace rfppo {

std::string TurnPoint::label(std::size_t index) const {
  return "turn point " + std::to_string(index) + (name.empty() ? "" : " (" + name + ")");
}

const char* routePlannerName(RoutePlanner planner) {
  switch (planner) {
    case RoutePlanner::MdRrt: return "md-rrt";
    case RoutePlanner::Rfppo: return "rfppo";
    case RoutePlanner::Ifds: return "ifds";
  }
  return "?";
}

RoutePlanner parseRoutePlanner(const std::string& name) {
  if (name == "md-rrt") return RoutePlanner::MdRrt;
  if (name == "rfppo") return RoutePlanner::Rfppo;
  if (name == "ifds") return RoutePlanner::Ifds;
  throw std::invalid_argument("unknown planner '" + name + "' (one of md-rrt, rfppo, ifds)");
}

void RoutePlanConfig::validate() const {
  if (sensor_range_m) detail::requireRange(*sensor_range_m, 0.0, 1e7, "sensor range (m)");
  if (dropout_probability) detail::requireRange(*dropout_probability, 0.0, 1.0, "dropout probability");
  if (!ground_field.empty()) parseGroundField(ground_field);
  detail::requireRange(time_limit_s, 1e-3, 3600.0, "planning time limit (s)");
  if (exposure_weight) detail::requireRange(*exposure_weight, 0.0, 1e6, "exposure weight");
  detail::requireFinite(band_low_m, "band low");
  detail::requireFinite(band_high_m, "band high");
  if (!(band_low_m >= 0.0 && band_low_m < band_high_m))
    throw std::invalid_argument("the clearance band needs 0 <= low < high, got (" + detail::str(band_low_m) + ", " +
                                detail::str(band_high_m) + ")");
}

double routeGoalRadius(const RoutePlanConfig& config, const PolicyPilot* pilot) {
  return config.planner == RoutePlanner::Rfppo && pilot ? pilot->policy().env.goal_radius_m : Scenario{}.goal_radius_m;
}

void checkTurnPoints(const std::vector<TurnPoint>& points, const Terrain& terrain, const std::vector<Threat>& threats,
                     double min_clearance_m, double goal_radius_m) {
  if (points.size() < 2)
    throw std::invalid_argument("a route needs at least 2 turn points (a start and a goal), got " +
                                std::to_string(points.size()));
  if (points.size() > kMaxTurnPoints)
    throw std::invalid_argument("a route of " + std::to_string(points.size()) + " turn points is more than the limit of " +
                                std::to_string(kMaxTurnPoints));
  for (std::size_t k = 0; k < points.size(); ++k) {
    const Eigen::Vector3d& p = points[k].position;
    const std::string label = points[k].label(k);
    if (!p.allFinite()) throw std::invalid_argument(label + " is not a finite position");
    if (!terrain.contains(p.x(), p.y())) throw std::invalid_argument(label + " lies outside the terrain");
    const double clearance = p.z() - terrain.height(p.x(), p.y());
    if (clearance < 0.0)
      throw std::invalid_argument(label + " is under the ground (" + detail::str(-clearance) + " m below it)");
    if (clearance < min_clearance_m)
      throw std::invalid_argument(label + " is " + detail::str(clearance) + " m above the ground, below the minimum clearance of " +
                                  detail::str(min_clearance_m) + " m");
    for (std::size_t j = 0; j < threats.size(); ++j) {
      if (threats[j].motion.kind != MotionKind::Static) continue;
      const ThreatSample t = sampleThreat(threats[j], 0.0);
      if ((p - t.center).norm() < threats[j].r_obs_m || threatFunction(t, p) <= 1.0)
        throw std::invalid_argument(label + " lies inside static threat " + std::to_string(j));
    }
    if (k > 0 && (p - points[k - 1].position).norm() <= goal_radius_m)
      throw std::invalid_argument(label + " lies within the goal radius (" + detail::str(goal_radius_m) + " m) of " +
                                  points[k - 1].label(k - 1) + ": a leg needs two turn points farther apart");
  }
}

namespace {

/// The leg's scenario: from the state `previous` ended in (the first leg: level at the first turn
/// point, heading for the second), to turn point `to`.
Scenario legScenario(const std::shared_ptr<const Terrain>& terrain, const AircraftConfig& aircraft,
                     const std::vector<TurnPoint>& points, std::size_t to, const std::vector<Threat>& threats,
                     std::vector<RadarSite> sites, const RoutePlanConfig& config, const PolicyPilot* pilot,
                     const LegPlan* previous) {
  Scenario s;
  s.terrain = terrain;
  s.goal = points[to].position;
  s.threats = threats;
  s.aircraft = aircraft;
  if (previous) {
    const Flight& f = previous->flight;
    s.start = f.positions.back();
    s.initial_track_rad = f.track_angles.back();
    s.initial_climb_rad = f.climb_angles.back();
    s.start_time_s = f.times.back();
    if (f.track_angles.size() > 1) {
      const double dt = previous->scenario.dt_s;
      const std::size_t n = f.track_angles.size();
      s.initial_turn_rate_rad_s = std::remainder(f.track_angles[n - 1] - f.track_angles[n - 2], 2.0 * M_PI) / dt;
    } else {
      s.initial_turn_rate_rad_s = previous->scenario.initial_turn_rate_rad_s;
    }
    // a site perceived on the last leg stays known
    for (std::size_t k = 0; k < sites.size() && k < f.sites_known.size(); ++k) sites[k].known = sites[k].known || f.sites_known[k];
  } else {
    s.start = points[to - 1].position;
  }
  s.radar_sites = std::move(sites);
  const bool rfppo = config.planner == RoutePlanner::Rfppo;
  // The policy flies the corridor through the known sites (docs/model.md 2.4); IFDS knows no sites.
  s.site_corridor = rfppo && std::any_of(s.radar_sites.begin(), s.radar_sites.end(), [](const RadarSite& r) { return r.known; });
  const PerceptionConfig paper;
  s.perception.sensor_range_m =
      config.sensor_range_m.value_or(rfppo ? pilot->policy().env.sensor_range_m : paper.sensor_range_m);
  s.perception.dropout_probability =
      config.dropout_probability.value_or(rfppo ? pilot->policy().env.dropout_probability : paper.dropout_probability);
  s.band_low_m = config.band_low_m, s.band_high_m = config.band_high_m;
  s.wind_east_m_s = config.wind_east_m_s, s.wind_north_m_s = config.wind_north_m_s;
  s.gust_sigma_m_s = config.gust_sigma_m_s, s.gust_length_m = config.gust_length_m;
  s.max_steps = config.max_steps_per_leg;
  s.seed = config.seed + (to - 1);
  s.goal_radius_m = routeGoalRadius(config, pilot);
  // A policy flies the ground field it was trained with (and its look-ahead constants); IFDS the
  // paper's Eq 3 unless told.
  if (rfppo) s.field = trainedField(pilot->policy().env, s.field);
  if (!config.ground_field.empty() || !rfppo)
    s.field.ground_field = parseGroundField(config.ground_field.empty() ? "paper" : config.ground_field);
  s.validate();
  return s;
}

std::string notReachedReason(const LegPlan& leg, const std::vector<TurnPoint>& points) {
  std::ostringstream why;
  why << points[leg.to].label(leg.to) << " not reached on leg " << leg.from << "-" << leg.to << ": ";
  const Flight& f = leg.flight;
  const double t = f.times.empty() ? 0.0 : f.times.back() - f.times.front();
  switch (f.status) {
    case FlightStatus::TerrainCollision: why << "terrain collision after " << t << " s"; break;
    case FlightStatus::ThreatCollision: why << "hit threat " << f.hit_threat << " after " << t << " s"; break;
    case FlightStatus::LeftMap: why << "left the map after " << t << " s"; break;
    case FlightStatus::StepLimit:
    case FlightStatus::Flying: {
      const double d = f.positions.empty() ? NAN : (f.positions.back() - points[leg.to].position).norm();
      if (leg.iterations > 0)
        why << "MD-RRT* found no route within " << leg.planning_time_s << " s (" << leg.iterations
            << " iterations; its closest state " << d << " m from it)";
      else
        why << "step limit after " << t << " s, " << d << " m from it";
      break;
    }
    case FlightStatus::ReachedGoal: why << "reached"; break;
  }
  return why.str();
}

/// MD-RRT*'s leg: planned from the leg's start state, then its path stepped through as a flight.
void planMdRrtLeg(const std::shared_ptr<const Terrain>& terrain, const AircraftConfig& aircraft,
                  const RoutePlanConfig& config, LegPlan& leg) {
  const Scenario& s = leg.scenario;
  MdRrtStarConfig c = config.md_rrt;
  c.band_low_m = config.band_low_m, c.band_high_m = config.band_high_m;
  c.min_clearance_m = aircraft.min_clearance_m;
  c.goal_radius_m = s.goal_radius_m;
  c.dt_s = s.dt_s;
  c.seed = static_cast<std::uint32_t>(s.seed);
  const bool any_known = std::any_of(s.radar_sites.begin(), s.radar_sites.end(), [](const RadarSite& r) { return r.known; });
  c.exposure_weight = config.exposure_weight.value_or(any_known ? 2.0 : config.md_rrt.exposure_weight);
  AircraftConfig flown = aircraft;
  flown.wind_m_s = {s.wind_east_m_s, s.wind_north_m_s, 0.0};  // the edges fly the steady wind
  MdRrtStar planner(terrain, flown, c);
  planner.setRadarSites(s.radar_sites);
  AircraftState start;
  start.position = s.start;
  start.track_rad = std::isnan(s.initial_track_rad) ? std::atan2(s.goal.y() - s.start.y(), s.goal.x() - s.start.x())
                                                    : s.initial_track_rad;
  start.climb_rad = s.initial_climb_rad;
  planner.setQuery(start, s.start_time_s, s.goal, s.threats, s.initial_turn_rate_rad_s);
  double elapsed = 0.0;
  const auto status = planner.solveWithin(config.time_limit_s, 0, false, elapsed);
  if (status == ompl::base::PlannerStatus::INVALID_START)
    throw std::invalid_argument("leg " + std::to_string(leg.from) + "-" + std::to_string(leg.to) +
                                ": its start is invalid for MD-RRT* (under the ground, below the minimum clearance or in a threat)");
  if (status == ompl::base::PlannerStatus::INVALID_GOAL)
    throw std::invalid_argument("turn point " + std::to_string(leg.to) + " is invalid for MD-RRT* (under the ground or in a threat)");
  leg.planning_time_s = elapsed;
  leg.first_solution_time_s = planner.firstSolutionTime();
  leg.nodes = planner.nodeCount();
  leg.iterations = std::max<std::size_t>(planner.iterations(), 1);
  leg.cost = planner.hasSolution() ? planner.bestCost() : NAN;
  const std::vector<PathPoint> path = planner.hasSolution() ? planner.path() : planner.closestPath();
  FlightSimulator sim(s);
  for (std::size_t k = 1; k < path.size() && !sim.done(); ++k)
    sim.stepTo({path[k].position, path[k].track_rad, path[k].climb_rad});
  leg.flight = sim.flight();
  if (!planner.hasSolution() && leg.flight.status == FlightStatus::ReachedGoal) leg.flight.status = FlightStatus::StepLimit;
}

void flyFieldLeg(const RoutePlanConfig& config, PolicyPilot* pilot, const LegPlan* previous, LegPlan& leg) {
  if (config.planner == RoutePlanner::Rfppo) {
    PolicyFlightOptions options;
    if (config.safety_filter) options.safety_filter = pilot->policy().env.safety;
    if (previous) options.previous_action = previous->policy_action_at_end;
    leg.flight = flyPolicy(leg.scenario, *pilot, options);
    leg.policy_action_at_end = pilot->previousAction();
  } else {
    FlightSimulator sim(leg.scenario);
    sim.run(FieldAction{}, leg.scenario.stepLimit());
    leg.flight = sim.flight();
  }
}

template <class T>
void append(std::vector<T>& to, const std::vector<T>& from, std::size_t skip) {
  to.insert(to.end(), from.begin() + static_cast<std::ptrdiff_t>(std::min(skip, from.size())), from.end());
}

/// `leg` appended to `joined`: its points after the first (the last leg's end), all its steps.
void join(Flight& joined, const Flight& leg) {
  if (joined.positions.empty()) {
    joined = leg;
    return;
  }
  append(joined.positions, leg.positions, 1);
  append(joined.times, leg.times, 1);
  append(joined.heights_above_ground, leg.heights_above_ground, 1);
  append(joined.climb_angles, leg.climb_angles, 1);
  append(joined.track_angles, leg.track_angles, 1);
  append(joined.threat_distances, leg.threat_distances, leg.threat_count);
  append(joined.detections, leg.detections, 1);
  append(joined.known_detections, leg.known_detections, 1);
  append(joined.actions, leg.actions, 0);
  append(joined.decision_times_s, leg.decision_times_s, 0);
  append(joined.min_step_clearances, leg.min_step_clearances, 0);
  joined.turn_limited_steps += leg.turn_limited_steps;
  joined.climb_limited_steps += leg.climb_limited_steps;
  joined.ground_safety_steps += leg.ground_safety_steps;
  joined.obstacle_guard_steps += leg.obstacle_guard_steps;
  joined.safety_filter_steps += leg.safety_filter_steps;
  joined.sites_known = leg.sites_known;
  joined.status = leg.status;
  joined.hit_threat = leg.hit_threat;
}

}  // namespace

RoutePlan planRoute(std::shared_ptr<const Terrain> terrain, const AircraftConfig& aircraft,
                    const std::vector<TurnPoint>& points, const std::vector<Threat>& threats,
                    const std::vector<RadarSite>& sites, const RoutePlanConfig& config, PolicyPilot* pilot) {
  if (!terrain) throw std::invalid_argument("planRoute: no terrain");
  config.validate();
  aircraft.validate();
  if (config.planner == RoutePlanner::Rfppo && !pilot) throw std::invalid_argument("planRoute: the rfppo planner needs a policy");
  if (config.planner != RoutePlanner::Rfppo) pilot = nullptr;
  checkTurnPoints(points, *terrain, threats, 0.0, routeGoalRadius(config, pilot));
  for (std::size_t k = 0; k < sites.size(); ++k) sites[k].validate(*terrain, "radar site " + std::to_string(k));
  auto planLeg = [&](std::size_t to, const LegPlan* previous, std::uint64_t seed_offset) {
    LegPlan leg;
    leg.from = to - 1, leg.to = to;
    RoutePlanConfig c = config;
    c.seed += seed_offset;
    leg.scenario = legScenario(terrain, aircraft, points, to, threats, sites, c, pilot, previous);
    if (config.planner == RoutePlanner::MdRrt) planMdRrtLeg(terrain, aircraft, c, leg);
    else flyFieldLeg(c, pilot, previous, leg);
    leg.status = statusName(leg.flight.status);
    leg.found = leg.flight.status == FlightStatus::ReachedGoal;
    leg.metrics = computeMetrics(leg.flight, leg.scenario);
    if (!leg.found) leg.reason = notReachedReason(leg, points);
    return leg;
  };
  RoutePlan plan;
  for (std::size_t to = 1; to < points.size(); ++to) {
    LegPlan leg = planLeg(to, plan.legs.empty() ? nullptr : &plan.legs.back(), 0);
    // The last leg's end may be a trap for this one (heading into a ridge, low and diving):
    // fly the last leg again with other seeds and go on from where each ends.
    for (std::size_t attempt = 1; !leg.found && to >= 2 && attempt <= config.replans; ++attempt) {
      const LegPlan* before = to >= 3 ? &plan.legs[plan.legs.size() - 2] : nullptr;
      LegPlan last = planLeg(to - 1, before, attempt * 1000003ULL);
      if (!last.found) continue;
      LegPlan next = planLeg(to, &last, 0);
      if (!next.found) continue;
      last.replans = attempt;
      plan.legs.back() = std::move(last);
      leg = std::move(next);
    }
    plan.legs.push_back(std::move(leg));
    if (!plan.legs.back().found) break;
  }
  for (const LegPlan& leg : plan.legs) join(plan.flight, leg.flight);
  plan.scenario = plan.legs.front().scenario;
  plan.scenario.goal = points.back().position;
  plan.complete = plan.legs.size() == points.size() - 1 && plan.legs.back().found;
  if (!plan.complete) plan.reason = plan.legs.back().reason;
  plan.metrics = computeMetrics(plan.flight, plan.scenario);
  return plan;
}

}  // namespace rfppo
