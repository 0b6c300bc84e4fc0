#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <ompl/base/PlannerData.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/util/Console.h>

#include "rfppo/md_rrt_star.hpp"
#include "rfppo/radar.hpp"

using namespace rfppo;
namespace ob = ompl::base;

namespace {

std::shared_ptr<Terrain> hills(double wall_height = 0.0) {
  const std::size_t n = 241;
  std::vector<float> h(n * n);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c) {
      double z = 500.0 + 500.0 * std::sin(r * 0.09) * std::cos(c * 0.07);
      if (wall_height > 0 && c >= 118 && c <= 122) z = wall_height;  // a wall across the map at x ~ 0
      h[r * n + c] = static_cast<float>(z);
    }
  return std::make_shared<Terrain>(GridSpec{-30000, -30000, 250.0, n, n}, h, nullptr);
}

AircraftState above(const Terrain& t, double x, double y, double track, double clearance = 500.0) {
  return {{x, y, t.height(x, y) + clearance}, track, 0.0};
}

ob::PlannerTerminationCondition iterations(const MdRrtStar& p, std::size_t n) {
  return ob::PlannerTerminationCondition([&p, n] { return p.iterations() >= n; });
}

}  // namespace

class MdRrtStarTest : public ::testing::Test {
 protected:
  void SetUp() override { ompl::msg::setLogLevel(ompl::msg::LOG_WARN); }
};

TEST_F(MdRrtStarTest, EveryEdgeOfThePathIsFlyable) {
  const auto t = hills();
  AircraftConfig ac;
  MdRrtStarConfig cfg;
  MdRrtStar planner(t, ac, cfg);
  const Eigen::Vector3d goal(20000, 18000, t->height(20000, 18000) + 500);
  planner.setQuery(above(*t, -22000, -20000, 0.8), 0.0, goal);
  planner.setup();
  ASSERT_EQ(planner.solve(iterations(planner, 3000)), ob::PlannerStatus::EXACT_SOLUTION);
  const auto path = planner.path();
  ASSERT_GT(path.size(), 10u);
  EXPECT_LE((path.back().position - goal).norm(), cfg.goal_radius_m);
  for (std::size_t k = 1; k < path.size(); ++k) {
    const PathPoint& a = path[k - 1];
    const PathPoint& b = path[k];
    EXPECT_NEAR(b.time_s - a.time_s, cfg.dt_s, 1e-9);
    EXPECT_LE(std::abs(std::remainder(b.track_rad - a.track_rad, 2 * M_PI)), ac.maxTurnRate() * cfg.dt_s + 1e-9) << k;
    EXPECT_LE(b.climb_rad, ac.max_climb_rad + 1e-9);
    EXPECT_GE(b.climb_rad, -ac.max_dive_rad - 1e-9);
    EXPECT_LE(b.climb_rad - a.climb_rad, ac.maxClimbRateUp(a.climb_rad) * cfg.dt_s + 1e-9) << k;
    EXPECT_GE(b.climb_rad - a.climb_rad, ac.maxClimbRateDown(a.climb_rad) * cfg.dt_s - 1e-9) << k;
    EXPECT_LE((b.position - a.position).norm(), ac.cruise_speed_m_s * cfg.dt_s + 1e-6);
    // Clearance re-sampled from the terrain, not taken from the planner.
    EXPECT_GE(t->clearance(a.position, b.position).min_clearance_m, cfg.min_clearance_m - 1e-6) << k;
  }
}

TEST_F(MdRrtStarTest, EdgesNeverRollFasterThanThePresetsRollRate) {
  // Under the 747 class (5 deg/s roll rate, 25 deg bank) every step of the planned path, the
  // tree's and the shortcut one, banks within max_roll_rate x dt of the step before it (the bank
  // of a step: tan(bank) = V chi_dot / g), starting wings level; without the limit in the edges
  // the pure pursuit reverses a 25 deg bank in one step.
  const auto t = hills();
  const AircraftConfig ac = aircraftPreset("large-transport");
  MdRrtStarConfig cfg;
  cfg.min_clearance_m = 150.0;
  const Eigen::Vector3d goal(20000, 18000, t->height(20000, 18000) + 500);
  double most_roll_without = 0.0;
  for (bool limited : {true, false}) {
    AircraftConfig a = ac;
    if (!limited) a.max_roll_rate_rad_s = 0.0;
    MdRrtStar planner(t, a, cfg);
    planner.setQuery(above(*t, -22000, -20000, 0.8), 0.0, goal, {}, 0.0);
    planner.setup();
    ASSERT_EQ(planner.solve(iterations(planner, 3000)), ob::PlannerStatus::EXACT_SOLUTION) << limited;
    const auto path = planner.path();
    ASSERT_GT(path.size(), 10u);
    double bank = 0.0, most_roll = 0.0;
    for (std::size_t k = 1; k < path.size(); ++k) {
      const double turn = std::remainder(path[k].track_rad - path[k - 1].track_rad, 2 * M_PI);
      const double next_bank = bankOfTurnRate(turn / cfg.dt_s, ac.cruise_speed_m_s);
      most_roll = std::max(most_roll, std::abs(next_bank - bank));
      if (limited) {
        EXPECT_LE(std::abs(next_bank - bank), ac.max_roll_rate_rad_s * cfg.dt_s + 1e-9) << k;
        EXPECT_NEAR(path[k].turn_rate_rad_s, turn / cfg.dt_s, 1e-9) << k;
      }
      bank = next_bank;
    }
    if (!limited) most_roll_without = most_roll;
  }
  EXPECT_GT(most_roll_without, 2.0 * ac.max_roll_rate_rad_s * cfg.dt_s);  // the test can fail
}

TEST_F(MdRrtStarTest, SameSeedSamePathAndSolveClearSolveRepeats) {
  const auto t = hills();
  const Eigen::Vector3d goal(15000, 15000, t->height(15000, 15000) + 500);
  MdRrtStar a(t, AircraftConfig{}), b(t, AircraftConfig{});
  for (MdRrtStar* p : {&a, &b}) {
    p->setQuery(above(*t, -15000, -15000, 0.7), 0.0, goal);
    p->setup();
    p->solve(iterations(*p, 1500));
  }
  ASSERT_TRUE(a.hasSolution());
  EXPECT_EQ(a.bestCost(), b.bestCost());
  EXPECT_EQ(a.path().size(), b.path().size());
  const double cost = a.bestCost();
  a.clear();
  EXPECT_FALSE(a.hasSolution());
  a.solve(iterations(a, 1500));
  EXPECT_EQ(a.bestCost(), cost);
  // An always-true termination condition returns at once, cleanly.
  MdRrtStar c(t, AircraftConfig{});
  c.setQuery(above(*t, -15000, -15000, 0.7), 0.0, goal);
  c.setup();
  const auto status = c.solve(ob::PlannerTerminationCondition([] { return true; }));
  EXPECT_NE(status, ob::PlannerStatus::EXACT_SOLUTION);
  EXPECT_EQ(c.iterations(), 0u);
}

TEST_F(MdRrtStarTest, CostNeverIncreasesWithMoreIterations) {
  const auto t = hills();
  const Eigen::Vector3d goal(22000, 20000, t->height(22000, 20000) + 500);
  double previous = INFINITY;
  for (std::size_t budget : {800u, 1600u, 3200u, 6400u}) {
    MdRrtStar p(t, AircraftConfig{});
    p.setQuery(above(*t, -22000, -20000, 0.7), 0.0, goal);
    p.setup();
    p.solve(iterations(p, budget));
    if (!p.hasSolution()) continue;
    EXPECT_LE(p.bestCost(), previous + 1e-9) << budget;
    previous = p.bestCost();
  }
  EXPECT_TRUE(std::isfinite(previous));
}

TEST_F(MdRrtStarTest, PruningKeepsTheBestPathAndTheTreeWithinItsLimitAndTheSearchGoesOn) {
  const auto t = hills();
  const Eigen::Vector3d goal(22000, 20000, t->height(22000, 20000) + 500);
  MdRrtStarConfig cfg;
  cfg.max_nodes = 4000;
  MdRrtStar p(t, AircraftConfig{}, cfg);
  p.setQuery(above(*t, -22000, -20000, 0.7), 0.0, goal);
  p.setup();
  double previous = INFINITY;
  std::size_t done = 0;
  for (int round = 0; round < 8; ++round) {  // a long run in rounds: the same query continued
    done += 1500;
    p.solve(iterations(p, done));
    EXPECT_LE(p.nodeCount(), cfg.max_nodes);
    if (p.hasSolution()) {
      EXPECT_LE(p.bestCost(), previous + 1e-9) << round;
      previous = p.bestCost();
    }
  }
  ASSERT_TRUE(std::isfinite(previous));
  EXPECT_GT(p.prunedCount(), 0u);
  // the tree OMPL sees: exactly the live nodes, one edge each but the root
  ob::PlannerData data(p.getSpaceInformation());
  p.getPlannerData(data);
  EXPECT_EQ(data.numVertices(), p.nodeCount());
  EXPECT_EQ(data.numEdges() + 1, p.nodeCount());
  // without pruning the same run stops when the tree is full; with it, it went on searching
  cfg.prune = false;
  MdRrtStar q(t, AircraftConfig{}, cfg);
  q.setQuery(above(*t, -22000, -20000, 0.7), 0.0, goal);
  q.setup();
  q.solve(iterations(q, done));
  EXPECT_EQ(q.prunedCount(), 0u);
  EXPECT_EQ(q.nodeCount(), cfg.max_nodes);
  EXPECT_GT(p.iterations(), q.iterations());
}

TEST_F(MdRrtStarTest, TheExposureTermChargesExactlyTheStepsARadarSees) {
  const auto t = hills();
  Threat radar = Threat::make({0.0, 0.0, t->height(0, 0) + 15.0}, {100, 100, 100}, {1, 1, 1}, 50.0, 0.0, Motion{},
                              40000.0);
  MdRrtStarConfig cfg;
  cfg.tf_weight = 0.0;
  MdRrtStar plain(t, AircraftConfig{}, cfg);
  cfg.exposure_weight = 3.0;
  MdRrtStar charged(t, AircraftConfig{}, cfg);
  const Eigen::Vector3d goal(20000, 0, t->height(20000, 0) + 3000);
  for (MdRrtStar* p : {&plain, &charged}) p->setQuery(above(*t, -20000, 0, 0.0, 3000.0), 0.0, goal, {radar});
  std::vector<PathPoint> path;
  for (int k = 0; k <= 40; ++k) {
    const double x = -20000.0 + 1000.0 * k;
    path.push_back({{x, 0.0, t->height(x, 0.0) + (k % 2 ? 50.0 : 3000.0)}, 0.0, 0.0, 10.0 * k});
  }
  double expected = 0.0, seen_length = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) {
    const double len = (path[k].position - path[k - 1].position).head<2>().norm();
    expected += len;
    if (radarsSeeing(*t, {radar}, 0.5 * (path[k].time_s + path[k - 1].time_s),
                     0.5 * (path[k].position + path[k - 1].position)) > 0)
      seen_length += len;
  }
  EXPECT_GT(seen_length, 0.0);
  EXPECT_LT(seen_length, expected);  // some steps are masked
  EXPECT_NEAR(plain.pathCost(path), expected, 1e-6);
  EXPECT_NEAR(charged.pathCost(path), expected + 3.0 * seen_length, 1e-6);
}

TEST_F(MdRrtStarTest, AWallOfTerrainMakesTheGoalUnreachable) {
  const auto walled = hills(12000.0);  // higher than any climb from 1 km can clear
  const Eigen::Vector3d goal(20000, 0, walled->height(20000, 0) + 500);
  const Reachability r = checkReachability(walled, AircraftConfig{}, MdRrtStarConfig{},
                                           above(*walled, -20000, 0, 0.0), 0.0, goal, {}, 3000, 5.0);
  EXPECT_FALSE(r.reachable);
  EXPECT_GT(r.fail_step, 0.0);
  const auto open = hills();
  const Reachability ok = checkReachability(open, AircraftConfig{}, MdRrtStarConfig{},
                                            above(*open, -20000, 0, 0.0), 0.0, goal, {}, 3000, 5.0);
  EXPECT_TRUE(ok.reachable);
  EXPECT_EQ(ok.fail_step, 0.0);
  // Within the goal radius already: reachable with nothing planned (every field of the one answer set).
  const AircraftState near_goal{{goal.x() - 100.0, goal.y(), goal.z()}, 0.0, 0.0};
  const Reachability there = checkReachability(open, AircraftConfig{}, MdRrtStarConfig{}, near_goal, 0.0, goal, {}, 10, 1.0);
  EXPECT_TRUE(there.reachable);
  EXPECT_EQ(there.fail_step, 0.0);
  EXPECT_EQ(there.iterations, 0u);
  EXPECT_EQ(there.planning_time_s, 0.0);
}

TEST_F(MdRrtStarTest, ThreatsAreAvoidedAtTheirPredictedPositions) {
  const auto t = hills();
  Threat th;
  th.center_m = {0, 0, 1000};
  th.semi_axes_m = Eigen::Vector3d::Constant(3000);
  th.r_obs_m = 3000;
  th.motion = Motion::straight({0, 10, 0});
  const Eigen::Vector3d goal(20000, 0, t->height(20000, 0) + 500);
  MdRrtStar p(t, AircraftConfig{});
  p.setQuery(above(*t, -20000, 0, 0.0), 0.0, goal, {th});
  p.setup();
  p.solve(iterations(p, 3000));
  ASSERT_TRUE(p.hasSolution());
  for (const PathPoint& q : p.path()) EXPECT_GE((q.position - th.centerAt(q.time_s)).norm(), th.r_obs_m - 200.0);
}

TEST_F(MdRrtStarTest, TheMotionValidatorIsTheOneDefinitionOfValidity) {
  const auto t = hills();
  MdRrtStarConfig cfg;
  MdRrtStar planner(t, AircraftConfig{}, cfg);
  // OMPL's state validity checker is the validator's, at min_clearance_m.
  const auto si = planner.getSpaceInformation();
  ob::ScopedState<ob::RealVectorStateSpace> s(si->getStateSpace());
  int valid = 0, invalid = 0;
  for (double x = -29000; x <= 31000; x += 3700)
    for (double y = -29000; y <= 31000; y += 4100)
      for (double above_ground : {-1.0, 99.0, 100.0, 101.0, 600.0}) {
        const Eigen::Vector3d p(x, y, t->heightClamped(x, y) + above_ground);
        s[0] = p.x(), s[1] = p.y(), s[2] = p.z();
        const bool v = MdRrtMotionValidator::stateValid(*t, p, cfg.min_clearance_m);
        EXPECT_EQ(si->isValid(s.get()), v) << p.transpose();
        (v ? valid : invalid) += 1;
      }
  EXPECT_GT(valid, 0);
  EXPECT_GT(invalid, 0);
  // A step through a threat's R_obs (+ margin) is refused, the same step without it is not.
  Threat th;
  th.center_m = {0, 0, 1500};
  th.r_obs_m = 800;
  const std::vector<Threat> none, one{th};
  const PathPoint a{{-100, 0, 1500}, 0.0, 0.0, 0.0}, b{{100, 0, 1500}, 0.0, 0.0, 1.0};
  const double ground = std::max(t->heightClamped(-100, 0), t->heightClamped(100, 0));
  ASSERT_GT(1500.0 - ground, cfg.min_clearance_m);
  EXPECT_TRUE(MdRrtMotionValidator(*t, cfg, none, 0.0).stepValid(a, b));
  EXPECT_FALSE(MdRrtMotionValidator(*t, cfg, one, 0.0).stepValid(a, b));
  th.center_m = {0, 900, 1500};
  const std::vector<Threat> beside{th};
  EXPECT_TRUE(MdRrtMotionValidator(*t, cfg, beside, 0.0).stepValid(a, b));
  cfg.threat_margin_m = 200;
  EXPECT_FALSE(MdRrtMotionValidator(*t, cfg, beside, 0.0).stepValid(a, b));
  // A step off the map or into the ground is refused.
  const PathPoint off{{40000, 0, 1500}, 0.0, 0.0, 1.0}, low{{100, 0, t->heightClamped(100, 0) + 10}, 0.0, 0.0, 1.0};
  EXPECT_FALSE(MdRrtMotionValidator(*t, cfg, none, 0.0).stepValid(a, off));
  EXPECT_FALSE(MdRrtMotionValidator(*t, cfg, none, 0.0).stepValid(a, low));
  // The query's start and goal: on the map, on or above the ground (not min_clearance_m).
  const Eigen::Vector3d goal(20000, 18000, t->height(20000, 18000) + 500);
  planner.setQuery(above(*t, -22000, -20000, 0.8, -5.0), 0.0, goal);
  EXPECT_EQ(planner.solve(iterations(planner, 10)), ob::PlannerStatus::INVALID_START);
  planner.setQuery(above(*t, -22000, -20000, 0.8), 0.0, {goal.x(), goal.y(), t->height(goal.x(), goal.y()) - 5.0});
  EXPECT_EQ(planner.solve(iterations(planner, 10)), ob::PlannerStatus::INVALID_GOAL);
  planner.setQuery(above(*t, -22000, -20000, 0.8, 50.0), 0.0, goal);
  const ob::PlannerStatus low_start = planner.solve(iterations(planner, 10));
  EXPECT_NE(low_start, ob::PlannerStatus::INVALID_START);
  EXPECT_NE(low_start, ob::PlannerStatus::INVALID_GOAL);
}

TEST_F(MdRrtStarTest, EverySettingIsAnOmplParameterThatRefusesAValueOutOfItsRange) {
  MdRrtStar planner(hills(), AircraftConfig{});
  std::vector<std::string> names;
  planner.params().getParamNames(names);
  ASSERT_EQ(names.size(), mdRrtStarSettings().size());
  for (const Setting<MdRrtStarConfig>& s : mdRrtStarSettings()) {
    EXPECT_TRUE(planner.params().hasParam(s.name)) << s.name;
    if (s.kind == SettingKind::Bool) continue;  // every string is a bool to OMPL: nothing out of range
    std::string before, after;
    planner.params().getParam(s.name, before);
    const std::string bad = settings::show(s.max * 10 + 1, 17);
    EXPECT_FALSE(planner.params().setParam(s.name, bad)) << s.name << " = " << bad;
    planner.params().getParam(s.name, after);
    EXPECT_EQ(after, before) << s.name << " changed on a refused value";
  }
  EXPECT_TRUE(planner.params().setParam("goal_bias", "0.25"));
  EXPECT_DOUBLE_EQ(planner.config().goal_bias, 0.25);
  EXPECT_TRUE(planner.params().setParam("informed", "0"));
  EXPECT_FALSE(planner.config().informed);
  EXPECT_TRUE(planner.params().setParam("steer_steps", "12"));
  EXPECT_EQ(planner.config().steer_steps, 12);
}
