#include "rfppo/md_rrt_star.hpp"

#include "rfppo/radar.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

#include <ompl/base/PlannerData.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/datastructures/NearestNeighborsGNATNoThreadSafety.h>
#include <ompl/geometric/PathGeometric.h>

#include "rfppo/angles.hpp"
#include "rfppo/segment.hpp"
#include "validate.hpp"

namespace ob = ompl::base;

namespace rfppo {

namespace {

/// The heading change while rolling wings level from `bank` at max_roll_rate (a coordinated turn
/// each step: g tan(bank) / V x dt).
double rollOutTurn(double bank, double dt, const AircraftConfig& ac) {
  const double roll = ac.max_roll_rate_rad_s * dt;
  double turn = 0.0;
  while (bank != 0.0) {
    bank = bank > 0.0 ? std::max(0.0, bank - roll) : std::min(0.0, bank + roll);
    turn += kGravity * std::tan(bank) / ac.cruise_speed_m_s * dt;
  }
  return turn;
}

/// The track a pursuit toward `bearing` asks for when the bank moves at most max_roll_rate x dt
/// a step (from the bank of `turn_rate`): rolling out once the heading left is what the roll-out
/// turns (rollOutTurn), else rolling toward the largest bank on the bearing's side; never past
/// the bearing within the step.
double pursuitTrack(double track, double bearing, double turn_rate, double dt, const AircraftConfig& ac) {
  const double v = ac.cruise_speed_m_s;
  const double bank = std::atan(v * turn_rate / kGravity);
  const double roll = ac.max_roll_rate_rad_s * dt;
  const double left = wrapAngle(bearing - track);
  const double out = rollOutTurn(bank, dt, ac);
  double next_bank;
  if (left * bank > 0.0 && std::abs(left) <= std::abs(out))
    next_bank = bank > 0.0 ? std::max(0.0, bank - roll) : std::min(0.0, bank + roll);
  else
    next_bank = bank + std::clamp(std::copysign(ac.max_bank_rad, left) - bank, -roll, roll);
  double turn = kGravity * std::tan(next_bank) / v * dt;
  if (turn * left > 0.0 && std::abs(turn) > std::abs(left)) turn = left;
  return track + turn;
}

/// OMPL's state validity: the motion validator's, at `min_clearance_m`.
ob::StateValidityCheckerFn clearanceChecker(std::shared_ptr<const Terrain> terrain, double min_clearance_m) {
  return [terrain, min_clearance_m](const ob::State* s) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
    return MdRrtMotionValidator::stateValid(*terrain, {v->values[0], v->values[1], v->values[2]}, min_clearance_m);
  };
}
}  // namespace

bool MdRrtMotionValidator::stateValid(const Terrain& terrain, const Eigen::Vector3d& p, double clearance_m) {
  return terrain.contains(p.x(), p.y()) && p.z() - terrain.heightClamped(p.x(), p.y()) >= clearance_m;
}

bool MdRrtMotionValidator::stepValid(const PathPoint& a, const PathPoint& b) const {
  if (!terrain_.contains(b.position.x(), b.position.y())) return false;
  if (!terrain_.clears(a.position, b.position, config_.min_clearance_m)) return false;
  for (const Threat& th : threats_) {
    // At the predicted position mid-step, or where the threat was when planning began.
    const Eigen::Vector3d c = th.centerAt(config_.predict_threats ? 0.5 * (a.time_s + b.time_s) : start_time_s_);
    if (segmentPointDistance(a.position, b.position, c) < th.r_obs_m + config_.threat_margin_m) return false;
  }
  return true;
}


const SettingTable<MdRrtStarConfig>& mdRrtStarSettings() {
  using C = MdRrtStarConfig;
  namespace st = settings;
  constexpr double kBig = 1e7;
  static const SettingTable<C> table = {
      st::real<C>("dt", "s", 1e-3, 60, "integration step of the edges (the env's dt)", [](C& c) -> double& { return c.dt_s; }),
      st::integer<C>("steer_steps", "steps", 1, 10000, "steps per extension (range = steps x speed x dt)",
                     [](C& c) -> int& { return c.steer_steps; }),
      st::real<C>("min_clearance_m", "m", 0, kBig, "an edge closer to the terrain than this is invalid",
                  [](C& c) -> double& { return c.min_clearance_m; }),
      st::real<C>("band_low_m", "m", -kBig, kBig, "terrain-following band, lower edge (cost outside the band)",
                  [](C& c) -> double& { return c.band_low_m; }),
      st::real<C>("band_high_m", "m", -kBig, kBig, "terrain-following band, upper edge",
                  [](C& c) -> double& { return c.band_high_m; }),
      st::real<C>("tf_weight", "", 0, kBig, "cost = horizontal length x (1 + tf_weight x band deviation / tf_scale_m)",
                  [](C& c) -> double& { return c.tf_weight; }),
      st::real<C>("tf_scale_m", "m", 1e-6, kBig, "band deviation scale of the cost", [](C& c) -> double& { return c.tf_scale_m; }),
      st::real<C>("goal_radius_m", "m", 1e-6, kBig, "a node this close to the goal reaches it",
                  [](C& c) -> double& { return c.goal_radius_m; }),
      st::real<C>("goal_bias", "", 0, 1, "probability of sampling the goal once a solution exists",
                  [](C& c) -> double& { return c.goal_bias; }),
      st::real<C>("first_goal_bias", "", 0, 1, "probability of sampling the goal until the first solution",
                  [](C& c) -> double& { return c.first_goal_bias; }),
      st::boolean<C>("rewire_after_first", "plain RRT until the first solution, RRT* after it",
                     [](C& c) -> bool& { return c.rewire_after_first; }),
      st::real<C>("altitude_span_m", "m", 0, kBig, "samples lie from band_low_m to band_high_m + this above the terrain",
                  [](C& c) -> double& { return c.altitude_span_m; }),
      st::real<C>("steer_route_fraction", "", 0, 1,
                  "extensions are at least this share of the start-goal distance long (0: steer_steps only)",
                  [](C& c) -> double& { return c.steer_route_fraction; }),
      st::real<C>("reachability_altitude_span_m", "m", 0, kBig,
                  "altitude_span_m of Alg 2's reachability check (checkReachability)",
                  [](C& c) -> double& { return c.reachability_altitude_span_m; }),
      st::real<C>("rewire_radius_factor", "", 1e-6, 1e3, "near radius = factor x extension range",
                  [](C& c) -> double& { return c.rewire_radius_factor; }),
      st::integer<C>("max_parent_candidates", "", 0, 1000, "near nodes tried by ChooseParent",
                     [](C& c) -> int& { return c.max_parent_candidates; }),
      st::integer<C>("rewire_subtree_limit", "", 0, 100000,
                     "rewire a node with children only if its subtree (at most this many nodes) can be re-flown "
                     "(0: leaves only)", [](C& c) -> int& { return c.rewire_subtree_limit; }),
      st::boolean<C>("informed", "sample the ellipse of the best solution (Alg 1)", [](C& c) -> bool& { return c.informed; }),
      st::boolean<C>("predict_threats", "check threats at their predicted positions along each edge",
                     [](C& c) -> bool& { return c.predict_threats; }),
      st::real<C>("threat_margin_m", "m", 0, kBig, "extra distance kept from R_obs",
                  [](C& c) -> double& { return c.threat_margin_m; }),
      st::real<C>("exposure_weight", "", 0, kBig, "cost += this x horizontal length of the steps a radar sees "
                  "(a threat's or a known site's; Alg 1's threat term, with line of sight; 0: threats only as obstacles)",
                  [](C& c) -> double& { return c.exposure_weight; }),
      st::boolean<C>("prune", "drop nodes that cannot improve the solution (cost + distance left > best cost)",
                     [](C& c) -> bool& { return c.prune; }),
      st::integer<C>("seed", "", 0, 4294967295.0, "seed of the planner's random generator (ompl::RNG)",
                     [](C& c) -> std::uint32_t& { return c.seed; }),
      st::integer<C>("max_nodes", "", 1, 5e7, "tree size limit", [](C& c) -> std::size_t& { return c.max_nodes; }),
  };
  return table;
}

void MdRrtStarConfig::validate() const {
  checkSettings(mdRrtStarSettings(), *this, "planner parameter");
  if (!(band_low_m < band_high_m))
    throw std::invalid_argument("planner band needs band_low_m < band_high_m, got " + detail::str(band_low_m) + " and " +
                                detail::str(band_high_m));
}

ob::SpaceInformationPtr MdRrtStar::makeSpaceInformation(std::shared_ptr<const Terrain> terrain,
                                                        double min_clearance_m) {
  if (!terrain) throw std::invalid_argument("the planner needs a terrain");
  auto space = std::make_shared<ob::RealVectorStateSpace>(3);
  const Bounds b = terrain->bounds();
  ob::RealVectorBounds bounds(3);
  bounds.setLow(0, b.xmin), bounds.setHigh(0, b.xmax);
  bounds.setLow(1, b.ymin), bounds.setHigh(1, b.ymax);
  bounds.setLow(2, terrain->minHeight()), bounds.setHigh(2, terrain->ceiling());
  space->setBounds(bounds);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker(clearanceChecker(terrain, min_clearance_m));
  si->setup();
  return si;
}

MdRrtStar::MdRrtStar(std::shared_ptr<const Terrain> terrain, AircraftConfig aircraft, MdRrtStarConfig config)
    : ob::Planner(makeSpaceInformation(terrain, config.min_clearance_m), "MDRRTstar"),
      terrain_(std::move(terrain)), aircraft_(aircraft), config_(config) {
  aircraft_.validate();
  config_.validate();
  specs_.approximateSolutions = true;
  specs_.optimizingPaths = true;
  specs_.canReportIntermediateSolutions = false;
  // Every setting of the table is an OMPL parameter (ParamSet: setter, getter, range
  // suggestion); a value outside the table's range is refused (setParam returns false and OMPL
  // warns, naming the parameter) and leaves the setting as it was.
  for (const Setting<MdRrtStarConfig>& s : mdRrtStarSettings()) {
    auto set = [this, &s](SettingValue v) { setSetting(mdRrtStarSettings(), config_, s.name, v, "planner parameter"); };
    switch (s.kind) {
      case SettingKind::Bool:
        params_.declareParam<bool>(s.name, [set](bool v) { set(v); },
                                   [this, &s] { return std::get<bool>(s.get(config_)); });
        params_[s.name].setRangeSuggestion("0,1");
        break;
      case SettingKind::Integer:
        params_.declareParam<long long>(
            s.name, [set](long long v) { set(static_cast<std::int64_t>(v)); },
            [this, &s] { return static_cast<long long>(std::get<std::int64_t>(s.get(config_))); });
        params_[s.name].setRangeSuggestion(settings::show(s.min) + ":" + settings::show(s.max));
        break;
      case SettingKind::Real:
        params_.declareParam<double>(s.name, [set](double v) { set(v); },
                                     [this, &s] { return std::get<double>(s.get(config_)); });
        break;
      case SettingKind::RealList:
      case SettingKind::Text:
        break;  // (none in this table)
    }
  }
  addPlannerProgressProperty("iterations INTEGER", [this] { return std::to_string(iterations_); });
  addPlannerProgressProperty("best cost REAL", [this] { return std::to_string(bestCost()); });
}

void MdRrtStar::setQuery(const AircraftState& start, double start_time_s, const Eigen::Vector3d& goal,
                         std::vector<Threat> threats, double start_turn_rate_rad_s) {
  detail::requireFinite(start.position, "planner start");
  detail::requireFinite(goal, "planner goal");
  detail::requireFinite(start.track_rad, "start track");
  detail::requireFinite(start.climb_rad, "start climb");
  detail::requireFinite(start_time_s, "start time");
  if (std::isinf(start_turn_rate_rad_s))
    throw std::invalid_argument("start turn rate must be finite or NaN (unknown), got " +
                                detail::str(start_turn_rate_rad_s));
  // Found by fuzzing: a goal far above the state space gave an infinite fail step, and start ==
  // goal made OMPL's informed sampler throw (a zero transverse diameter).
  for (const auto& [p, name] : {std::pair{start.position, "planner start"}, std::pair{goal, "planner goal"}}) {
    if (!terrain_->contains(p.x(), p.y()))
      throw std::invalid_argument(std::string(name) + " " + detail::str(p) + " is off the map");
    if (p.z() > terrain_->ceiling())
      throw std::invalid_argument(std::string(name) + " " + detail::str(p) + " is above the planners' ceiling (" +
                                  detail::str(terrain_->ceiling()) + " m)");
  }
  if ((goal - start.position).norm() <= config_.goal_radius_m)
    throw std::invalid_argument("planner start lies within the goal radius (" + detail::str(config_.goal_radius_m) +
                                " m) of the goal: nothing to plan");
  for (std::size_t k = 0; k < threats.size(); ++k) {
    try {
      threats[k].validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("threat " + std::to_string(k) + ": " + e.what());
    }
  }
  start_ = start;
  start_.climb_rad = std::clamp(start.climb_rad, -aircraft_.max_dive_rad, aircraft_.max_climb_rad);
  start_time_ = start_time_s;
  start_turn_rate_ = start_turn_rate_rad_s;
  goal_ = goal;
  threats_ = std::move(threats);
  auto pdef = std::make_shared<ob::ProblemDefinition>(si_);
  ob::ScopedState<ob::RealVectorStateSpace> s(si_->getStateSpace()), g(si_->getStateSpace());
  for (int i = 0; i < 3; ++i) s[i] = start.position[i], g[i] = goal[i];
  pdef->addStartState(s);
  auto goal_state = std::make_shared<ob::GoalState>(si_);
  goal_state->setState(g);
  goal_state->setThreshold(config_.goal_radius_m);
  pdef->setGoal(goal_state);
  setProblemDefinition(pdef);
  query_set_ = true;
  clear();
}

void MdRrtStar::setup() {
  config_.validate();  // the cross-setting checks (each setting was checked when it was set)
  // the state validity checker with the current min clearance (an OMPL parameter may have changed it)
  si_->setStateValidityChecker(clearanceChecker(terrain_, config_.min_clearance_m));
  si_->setup();
  ob::Planner::setup();
  if (!nn_) {
    nn_ = std::make_shared<ompl::NearestNeighborsGNATNoThreadSafety<Node*>>();
    nn_->setDistanceFunction([](Node* const& a, Node* const& b) {
      return (a->key - b->key).norm();
    });
  }
}

void MdRrtStar::clear() {
  ob::Planner::clear();
  if (nn_) nn_->clear();
  nodes_.clear();
  free_.clear();
  live_ = pruned_ = 0;
  pruned_at_cost_ = INFINITY;
  best_goal_ = closest_ = nullptr;
  smoothed_.clear();
  smoothed_for_ = nullptr;
  smoothed_for_cost_ = INFINITY;
  closest_distance_ = INFINITY;
  iterations_ = first_solution_iterations_ = 0;
  first_solution_s_ = -1.0;
  phs_.reset();
  rng_.setLocalSeed(config_.seed);
}

void MdRrtStar::setRadarSites(const std::vector<RadarSite>& sites) {
  if (sites.size() > kMaxRadarSites)
    throw std::invalid_argument(std::to_string(sites.size()) + " radar sites, more than the limit of " +
                                std::to_string(kMaxRadarSites));
  for (std::size_t k = 0; k < sites.size(); ++k) sites[k].validate(*terrain_, "radar site " + std::to_string(k));
  known_sites_ = knownCoverages(terrain_, sites);
}

double MdRrtStar::bestCost() const { return best_goal_ ? best_goal_->cost : INFINITY; }

double MdRrtStar::segmentCost(const PathPoint& a, const PathPoint& b) const {
  const Eigen::Vector3d mid = 0.5 * (a.position + b.position);
  const double h = mid.z() - terrain_->heightClamped(mid.x(), mid.y());
  const double deviation = std::max(0.0, config_.band_low_m - h) + std::max(0.0, h - config_.band_high_m);
  double weight = 1.0 + config_.tf_weight * deviation / config_.tf_scale_m;
  if (config_.exposure_weight > 0.0 &&
      (std::any_of(known_sites_.begin(), known_sites_.end(), [&](const auto& c) { return c->sees(mid); }) ||
       radarsSeeing(*terrain_, threats_, 0.5 * (a.time_s + b.time_s), mid) > 0))
    weight += config_.exposure_weight;
  return (b.position - a.position).head<2>().norm() * weight;
}

bool MdRrtStar::occupied(const Eigen::Vector3d& p, const Node* except) const {
  Node probe;
  probe.key = p;
  const Node* there = nn_->nearest(&probe);
  return there && there != except && (there->key - p).squaredNorm() < 1.0;
}

MdRrtStar::Node* MdRrtStar::newNode() {
  Node* n;
  if (!free_.empty()) {
    n = free_.back();
    free_.pop_back();
    *n = Node{};
  } else {
    nodes_.push_back(Node{});
    n = &nodes_.back();
  }
  ++live_;
  return n;
}

void MdRrtStar::prune() {
  const double c_best = best_goal_->cost;
  pruned_at_cost_ = c_best;
  std::vector<Node*> doomed;
  for (Node& n : nodes_) {
    if (!n.alive || !n.parent) continue;
    const double left = std::max(0.0, (n.state.position - goal_).head<2>().norm() - config_.goal_radius_m);
    if (n.cost + left > c_best * (1.0 + 1e-12)) doomed.push_back(&n);
  }
  std::vector<Node*> stack;
  for (Node* top : doomed) {
    if (!top->alive) continue;  // already gone with an ancestor
    auto& siblings = top->parent->children;
    siblings.erase(std::remove(siblings.begin(), siblings.end(), top), siblings.end());
    stack.assign(1, top);
    while (!stack.empty()) {
      Node* n = stack.back();
      stack.pop_back();
      stack.insert(stack.end(), n->children.begin(), n->children.end());
      nn_->remove(n);
      n->alive = false;
      n->children.clear();
      n->edge.clear();
      n->edge.shrink_to_fit();
      free_.push_back(n);
      --live_;
      ++pruned_;
    }
  }
  if (closest_ && !closest_->alive) {
    closest_ = best_goal_;
    closest_distance_ = (best_goal_->state.position - goal_).norm();
  }
}

MdRrtStar::Edge MdRrtStar::steer(const PathPoint& from, const Eigen::Vector3d& target, int steps) const {
  Edge e;
  const double step_length = aircraft_.cruise_speed_m_s * config_.dt_s;
  // reached within three quarters of a step over the ground (in a tailwind a step is longer)
  const double tolerance = 0.75 * ((aircraft_.cruise_speed_m_s + aircraft_.wind_m_s.norm()) * config_.dt_s);
  const MdRrtMotionValidator valid = validator();
  PathPoint s = from;
  for (int k = 0; k < steps; ++k) {
    const Eigen::Vector3d d = target - s.position;
    const double dist = d.norm();
    if (dist <= tolerance) {
      e.reached = true;
      break;
    }
    Eigen::Vector3d unrestricted = s.position + d * (step_length / dist);
    if (aircraft_.max_roll_rate_rad_s > 0.0 && std::isfinite(s.turn_rate_rad_s)) {
      // with a roll-rate limit, toward the heading that rolls out in time (no overshoot)
      const double chi = pursuitTrack(s.track_rad, std::atan2(d.y(), d.x()), s.turn_rate_rad_s, config_.dt_s, aircraft_);
      const double gamma = std::atan2(d.z(), d.head<2>().norm());
      unrestricted = s.position + step_length * Eigen::Vector3d(std::cos(gamma) * std::cos(chi),
                                                                std::cos(gamma) * std::sin(chi), std::sin(gamma));
    }
    // the roll-rate limit from the bank of the step that led to s (as the flight's correction)
    const CorrectionResult c = kinematicCorrection({s.position, s.track_rad, s.climb_rad}, unrestricted, config_.dt_s,
                                                   aircraft_, nullptr, s.turn_rate_rad_s);
    const PathPoint next{c.next.position, c.next.track_rad, c.next.climb_rad, s.time_s + config_.dt_s,
                         c.turn_rad / config_.dt_s};
    if (!valid.stepValid(s, next)) break;
    e.cost += segmentCost(s, next);
    e.states.push_back(next);
    s = next;
  }
  if (!e.reached) e.reached = (target - s.position).norm() <= tolerance;
  return e;
}

double MdRrtStar::groundStepLength() const {
  const double v = aircraft_.cruise_speed_m_s;
  return std::max(0.1 * v, v - aircraft_.wind_m_s.norm()) * config_.dt_s;
}

double MdRrtStar::sampleAltitude(double x, double y) {
  return terrain_->heightClamped(x, y) +
         rng_.uniformReal(config_.band_low_m, config_.band_high_m + config_.altitude_span_m);
}

Eigen::Vector3d MdRrtStar::sample() {
  const Bounds b = terrain_->bounds();
  if (rng_.uniform01() < (best_goal_ ? config_.goal_bias : config_.first_goal_bias)) {
    if (!best_goal_) return goal_;
    // once the goal is reached, a point of the goal region: new goal nodes whose ChooseParent
    // can find cheaper parents (the goal itself would only extend the best goal node)
    const double r = config_.goal_radius_m * std::sqrt(rng_.uniform01()), a = rng_.uniformReal(-M_PI, M_PI);
    const double x = goal_.x() + r * std::cos(a), y = goal_.y() + r * std::sin(a);
    if (terrain_->contains(x, y)) return {x, y, sampleAltitude(x, y)};
    return goal_;
  }
  double x = rng_.uniformReal(b.xmin, b.xmax), y = rng_.uniformReal(b.ymin, b.ymax);
  if (config_.informed && best_goal_) {
    // Alg 1 SampleInEllipse: any horizontal path of cost <= c_best lies in the ellipse with
    // foci start and goal and transverse diameter c_best (cost >= horizontal length).
    if (!phs_) {
      const double f1[2] = {start_.position.x(), start_.position.y()};
      const double f2[2] = {goal_.x(), goal_.y()};
      phs_ = std::make_shared<ompl::ProlateHyperspheroid>(2, f1, f2);
    }
    const double c_best = std::max(best_goal_->cost, phs_->getMinTransverseDiameter() * (1 + 1e-9));
    phs_->setTransverseDiameter(c_best);
    for (int attempt = 0; attempt < 8; ++attempt) {
      double xy[2];
      rng_.uniformProlateHyperspheroid(phs_, xy);
      if (terrain_->contains(xy[0], xy[1])) {
        x = xy[0], y = xy[1];
        break;
      }
    }
  }
  return {x, y, sampleAltitude(x, y)};
}

void MdRrtStar::updateSolution(Node* node) {
  const double d = (node->state.position - goal_).norm();
  if (d < closest_distance_) closest_distance_ = d, closest_ = node;
  if (d <= config_.goal_radius_m && (!best_goal_ || node->cost < best_goal_->cost)) best_goal_ = node;
}

ob::PlannerStatus MdRrtStar::solveWithin(double time_limit_s, std::size_t max_iterations, bool stop_at_first,
                                         double& elapsed_s) {
  if (!(time_limit_s >= 0.0) || !std::isfinite(time_limit_s))
    throw std::invalid_argument("time_limit must be a finite number of seconds >= 0, got " + detail::str(time_limit_s));
  if (time_limit_s == 0.0 && max_iterations == 0) throw std::invalid_argument("give a time_limit > 0 or max_iterations > 0");
  if (!isSetup()) setup();
  const auto t0 = std::chrono::steady_clock::now();
  const auto deadline = t0 + std::chrono::duration<double>(time_limit_s);
  const ob::PlannerTerminationCondition ptc([&] {
    return (max_iterations > 0 && iterations() >= max_iterations) ||
           (time_limit_s > 0.0 && std::chrono::steady_clock::now() > deadline) || (stop_at_first && hasSolution());
  });
  const ob::PlannerStatus status = solve(ptc);
  elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return status;
}

ob::PlannerStatus MdRrtStar::solve(const ob::PlannerTerminationCondition& ptc) {
  if (!query_set_) throw std::logic_error("MdRrtStar::solve before setQuery");
  checkValidity();
  const ob::PlannerStatus ends = checkQueryEnds();
  if (ends != ob::PlannerStatus::UNKNOWN) return ends;
  const auto t0 = std::chrono::steady_clock::now();
  if (live_ == 0) plantRoot();
  const int steer_steps = extensionSteps();
  const double range = steer_steps * (aircraft_.cruise_speed_m_s * config_.dt_s);
  const double near_radius = config_.rewire_radius_factor * range;
  GrowScratch scratch;
  while (!ptc) {
    if (live_ >= config_.max_nodes) {  // full: make room by pruning, else stop
      if (config_.prune && best_goal_) prune();
      if (live_ >= config_.max_nodes) break;
    }
    ++iterations_;
    Node* node = growTree(steer_steps, near_radius, scratch);
    if (!node) continue;
    rewire(node, scratch);
    updateSolution(node);
    if (config_.prune && best_goal_ && best_goal_->cost < 0.99 * pruned_at_cost_) prune();
    if (best_goal_ && first_solution_s_ < 0) {
      first_solution_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      first_solution_iterations_ = iterations_;
    }
  }
  return reportSolution();
}

ob::PlannerStatus MdRrtStar::checkQueryEnds() const {
  const MdRrtMotionValidator valid = validator();
  if (!valid.endpointValid(start_.position)) return ob::PlannerStatus::INVALID_START;
  if (!valid.endpointValid(goal_)) return ob::PlannerStatus::INVALID_GOAL;
  return ob::PlannerStatus::UNKNOWN;
}

void MdRrtStar::plantRoot() {
  Node* root = newNode();
  root->state = {start_.position, start_.track_rad, start_.climb_rad, start_time_, start_turn_rate_};
  root->key = root->state.position;
  nn_->add(root);
  updateSolution(root);
}

int MdRrtStar::extensionSteps() const {
  const double step_length = groundStepLength();  // the steps an edge of this length needs: in a headwind, more
  return std::max(config_.steer_steps,
                  static_cast<int>(std::ceil(config_.steer_route_fraction *
                                             (goal_ - start_.position).head<2>().norm() / step_length)));
}

MdRrtStar::Node* MdRrtStar::growTree(int steer_steps, double near_radius, GrowScratch& w) {
  w.query.key = sample();
  Node* nearest = nn_->nearest(&w.query);
  Edge edge = steer(nearest->state, w.query.key, steer_steps);
  w.near.clear();
  if (edge.states.empty()) return nullptr;
  const PathPoint end = edge.states.back();
  // A state the tree already holds (the same node flown the same way again) adds nothing, and
  // piles of identical points make the GNAT's splits recurse without end: skip it.
  if (occupied(end.position, nullptr)) return nullptr;
  // ChooseParent among the near nodes (from the first solution on when rewire_after_first: plain
  // RRT finds a first path fastest).
  Node* parent = nearest;
  double cost = nearest->cost + edge.cost;
  w.query.key = end.position;
  if (!config_.rewire_after_first || best_goal_) nn_->nearestR(&w.query, near_radius, w.near);
  chooseParent(w.near, end, parent, cost, edge);
  // ChooseParent's edge may end elsewhere
  if (parent != nearest && occupied(edge.states.back().position, nullptr)) return nullptr;
  Node* node = newNode();
  node->state = edge.states.back();
  node->cost = cost;
  node->parent = parent;
  node->edge = std::move(edge.states);
  parent->children.push_back(node);
  node->key = node->state.position;
  nn_->add(node);
  return node;
}

void MdRrtStar::chooseParent(std::vector<Node*>& near, const PathPoint& end, Node*& parent, double& cost,
                             Edge& edge) const {
  const double step_length = groundStepLength();  // the steps an edge of this length needs: in a headwind, more
  std::sort(near.begin(), near.end(), [&](Node* a, Node* b) {
    return a->cost + (a->state.position - end.position).norm() < b->cost + (b->state.position - end.position).norm();
  });
  const Node* nearest = parent;
  int tried = 0;
  for (Node* x : near) {
    if (x == nearest) continue;
    if (tried >= config_.max_parent_candidates) break;
    const double dist = (x->state.position - end.position).head<2>().norm();
    if (x->cost + dist >= cost) continue;
    ++tried;
    Edge alt = steer(x->state, end.position, static_cast<int>(std::ceil(dist / step_length)) + 3);
    if (alt.reached && !alt.states.empty() && x->cost + alt.cost < cost) {
      cost = x->cost + alt.cost;
      parent = x;
      edge = std::move(alt);
    }
  }
}

// A near node gets the new node as its parent when the flown edge reaching it is cheaper; it then
// becomes the edge's arrival state (within the arrival tolerance of its old position). A node with
// children is rewired only when its whole subtree (at most rewire_subtree_limit nodes) can be flown
// again from the new states — each child edge re-flown toward the child's old position, re-timed
// and re-checked — with no node's cost rising; an edge that cannot be flown is never used.
void MdRrtStar::rewire(Node* node, GrowScratch& w) {
  const double step_length = groundStepLength();  // the steps an edge of this length needs: in a headwind, more
  const Node* parent = node->parent;
  if (!w.near.empty()) {
    w.ancestors.clear();
    for (const Node* a = node->parent; a; a = a->parent) w.ancestors.push_back(a);
    std::sort(w.ancestors.begin(), w.ancestors.end());
  }
  for (Node* x : w.near) {
    if (x == parent || x == node || !x->parent) continue;
    if (!x->children.empty() && (config_.rewire_subtree_limit == 0 ||
                                 std::binary_search(w.ancestors.begin(), w.ancestors.end(), x)))
      continue;  // (an ancestor of the new node cannot become its child)
    const double dist = (x->state.position - node->state.position).head<2>().norm();
    if (node->cost + dist >= x->cost) continue;
    Edge alt = steer(node->state, x->state.position, static_cast<int>(std::ceil(dist / step_length)) + 3);
    if (!alt.reached || alt.states.empty() || node->cost + alt.cost >= x->cost) continue;
    if (x == best_goal_ && (alt.states.back().position - goal_).norm() > config_.goal_radius_m) continue;
    if (occupied(alt.states.back().position, x)) continue;  // never onto another node
    if (!reflySubtree(x, node->cost + alt.cost, std::move(alt.states), w.refly)) continue;
    auto& siblings = x->parent->children;
    siblings.erase(std::remove(siblings.begin(), siblings.end(), x), siblings.end());
    x->parent = node;
    node->children.push_back(x);
    for (Refly& r : w.refly) {  // (the nodes keep their keys in the nearest-neighbour structure)
      r.node->state = r.edge.back();
      r.node->cost = r.cost;
      r.node->edge = std::move(r.edge);
      updateSolution(r.node);
    }
  }
}

ob::PlannerStatus MdRrtStar::reportSolution() {
  const Node* end = best_goal_ ? best_goal_ : closest_;
  if (!end) return ob::PlannerStatus::TIMEOUT;
  if (best_goal_ && (smoothed_for_ != best_goal_ || smoothed_for_cost_ != best_goal_->cost)) {
    smoothed_ = smooth(pathTo(best_goal_));
    smoothed_for_ = best_goal_;
    smoothed_for_cost_ = best_goal_->cost;
  }
  auto solution = std::make_shared<ompl::geometric::PathGeometric>(si_);
  ob::ScopedState<ob::RealVectorStateSpace> s(si_->getStateSpace());
  for (const PathPoint& p : best_goal_ ? path() : pathTo(end)) {
    for (int i = 0; i < 3; ++i) s[i] = p.position[i];
    solution->append(s.get());
  }
  pdef_->clearSolutionPaths();
  pdef_->addSolutionPath(solution, best_goal_ == nullptr, best_goal_ ? 0.0 : closest_distance_, getName());
  return best_goal_ ? ob::PlannerStatus::EXACT_SOLUTION : ob::PlannerStatus::APPROXIMATE_SOLUTION;
}

bool MdRrtStar::reflySubtree(Node* root, double root_cost, std::vector<PathPoint> root_edge,
                             std::vector<Refly>& out) const {
  out.clear();
  out.push_back({root, root_cost, std::move(root_edge)});
  const double step_length = groundStepLength();  // the steps an edge of this length needs: in a headwind, more
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out.size() + out[i].node->children.size() > static_cast<std::size_t>(config_.rewire_subtree_limit) + 1 &&
        !out[i].node->children.empty())
      return false;
    const PathPoint from = out[i].edge.back();
    const double from_cost = out[i].cost;
    for (Node* c : out[i].node->children) {
      const double d = (c->state.position - from.position).head<2>().norm();
      Edge e = steer(from, c->state.position, static_cast<int>(std::ceil(d / step_length)) + 3);
      if (!e.reached || e.states.empty() || from_cost + e.cost > c->cost + 1e-9) return false;
      if (c == best_goal_ && (e.states.back().position - goal_).norm() > config_.goal_radius_m) return false;
      if (occupied(e.states.back().position, c)) return false;  // never onto another node
      out.push_back({c, from_cost + e.cost, std::move(e.states)});
    }
  }
  return true;
}

std::vector<PathPoint> MdRrtStar::pathTo(const Node* node) const {
  std::vector<const Node*> chain;
  for (const Node* n = node; n; n = n->parent) chain.push_back(n);
  std::vector<PathPoint> out;
  out.push_back(chain.back()->state);
  for (auto it = chain.rbegin() + 1; it != chain.rend(); ++it)
    out.insert(out.end(), (*it)->edge.begin(), (*it)->edge.end());
  return out;
}

std::vector<PathPoint> MdRrtStar::path() const {
  if (!best_goal_) return {};
  if (smoothed_for_ == best_goal_ && smoothed_for_cost_ == best_goal_->cost && !smoothed_.empty()) return smoothed_;
  return pathTo(best_goal_);
}

double MdRrtStar::pathCost(const std::vector<PathPoint>& path) const {
  double c = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) c += segmentCost(path[k - 1], path[k]);
  return c;
}

std::vector<PathPoint> MdRrtStar::smooth(const std::vector<PathPoint>& path) const {
  if (path.size() < 3) return path;
  const double step_length = groundStepLength();  // the steps an edge of this length needs: in a headwind, more
  const std::size_t last = path.size() - 1;
  std::vector<PathPoint> out{path.front()};
  std::size_t i = 0;
  const std::size_t jumps[] = {400, 250, 160, 100, 64, 40, 25, 16, 10, 6, 4, 2, 1};
  while (i < last) {
    bool advanced = false;
    for (std::size_t jump : jumps) {
      const std::size_t j = std::min(last, i + jump);
      if (j <= i) continue;
      const double dist = (path[j].position - out.back().position).norm();
      Edge e = steer(out.back(), path[j].position, static_cast<int>(std::ceil(dist / step_length)) + 3);
      if (e.reached && !e.states.empty()) {
        out.insert(out.end(), e.states.begin(), e.states.end());
        i = j;
        advanced = true;
        break;
      }
      if (j == last && jump > 1) continue;
    }
    if (!advanced) return path;  // cannot continue from the re-flown state: keep the tree's path
  }
  if ((out.back().position - goal_).norm() > config_.goal_radius_m) return path;
  return pathCost(out) < pathCost(path) ? out : path;
}

std::vector<PathPoint> MdRrtStar::closestPath() const { return closest_ ? pathTo(closest_) : std::vector<PathPoint>{}; }

void MdRrtStar::getPlannerData(ob::PlannerData& data) const {
  ob::Planner::getPlannerData(data);
  // PlannerData tells vertices apart by their state's address: one state per node, held until
  // decoupleFromPlanner() has copied them into the PlannerData.
  std::unordered_map<const Node*, ob::State*> states;
  for (const Node& n : nodes_) {
    if (!n.alive) continue;
    ob::State* s = si_->allocState();
    auto* v = s->as<ob::RealVectorStateSpace::StateType>();
    for (int i = 0; i < 3; ++i) v->values[i] = n.state.position[i];
    states[&n] = s;
  }
  for (const Node& n : nodes_) {
    if (!n.alive) continue;
    if (!n.parent)
      data.addStartVertex(ob::PlannerDataVertex(states[&n]));
    else
      data.addEdge(ob::PlannerDataVertex(states[n.parent]), ob::PlannerDataVertex(states[&n]));
  }
  data.decoupleFromPlanner();
  for (auto& [node, s] : states) si_->freeState(s);
}

Reachability checkReachability(std::shared_ptr<const Terrain> terrain, const AircraftConfig& aircraft,
                               const MdRrtStarConfig& config, const AircraftState& state, double time_s,
                               const Eigen::Vector3d& goal, const std::vector<Threat>& threats,
                               std::size_t max_iterations, double time_limit_s, double turn_rate_rad_s) {
  if (max_iterations == 0) throw std::invalid_argument("max_iterations must be > 0");
  detail::requirePositive(time_limit_s, "time limit");
  if (state.position.allFinite() && goal.allFinite() &&
      (goal - state.position).norm() <= config.goal_radius_m) {
    return Reachability{};  // already within the goal radius: reachable
  }
  MdRrtStarConfig reach = config;
  reach.altitude_span_m = config.reachability_altitude_span_m;
  MdRrtStar planner(std::move(terrain), aircraft, reach);
  planner.setQuery(state, time_s, goal, threats, turn_rate_rad_s);
  Reachability r;
  // Stop at the first solution (reachable), or after the iteration budget (deterministic), or
  // at the time limit (a safety cap).
  const ob::PlannerStatus status = planner.solveWithin(time_limit_s, max_iterations, true, r.planning_time_s);
  r.iterations = planner.iterations();
  r.reachable = status == ob::PlannerStatus::EXACT_SOLUTION;
  const double step = aircraft.cruise_speed_m_s * config.dt_s;
  r.fail_step = r.reachable ? 0.0
                : (status == ob::PlannerStatus::APPROXIMATE_SOLUTION
                       ? std::ceil(std::max(0.0, planner.closestDistanceToGoal() - config.goal_radius_m) / step)
                       : std::ceil((goal - state.position).norm() / step));
  return r;
}

}  // namespace rfppo
