#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

#include "rfppo/aircraft.hpp"
#include "rfppo/flight.hpp"
#include "rfppo/fluid_field.hpp"
#include "rfppo/scenario.hpp"
#include "rfppo/threat.hpp"

#include "test_terrains.hpp"

using namespace rfppo;

namespace {

using test_terrains::flat;

Threat sphere(const Eigen::Vector3d& c, double r) {
  Threat t;
  t.center_m = c;
  t.semi_axes_m = Eigen::Vector3d::Constant(r);
  t.r_obs_m = r;
  return t;
}

std::vector<Motion> allMotions() {
  return {Motion::still(), Motion::straight({20, -10, 0}), Motion::circular({1000, 500}, 3000, 0.01),
          Motion::sine({1, 1}, 2000, 200, 12), Motion::tangent({-1, 0.3}, 2500, 180, 8, 1.2)};
}

}  // namespace

// ---------------------------------------------------------------- threats (Eq 1)

TEST(Threat, VelocityIsTheDerivativeOfPosition) {
  for (const Motion& m : allMotions()) {
    Threat t = sphere({100, 200, 300}, 1000);
    t.motion = m;
    for (double time : {0.0, 13.0, 77.7, 401.0}) {
      const double h = 1e-4;
      const Eigen::Vector3d fd = (t.centerAt(time + h) - t.centerAt(time - h)) / (2 * h);
      EXPECT_LT((fd - t.velocityAt(time)).norm(), 1e-5) << m.name() << " at t=" << time;
    }
    EXPECT_LT((t.centerAt(0) - t.center_m).norm(), m.kind == MotionKind::Circular ? 4000.0 : 1e-9);
  }
}

TEST(Threat, OscillationsStayWithinTheirAmplitude) {
  for (MotionKind kind : {MotionKind::Sine, MotionKind::Tangent}) {
    Threat t = sphere({0, 0, 0}, 1000);
    t.motion = kind == MotionKind::Sine ? Motion::sine({0, 1}, 1500, 100, 10)
                                        : Motion::tangent({0, 1}, 1500, 100, 10);
    double max_lateral = 0;
    for (double time = 0; time < 300; time += 0.5) {
      const Eigen::Vector3d c = t.centerAt(time);
      EXPECT_NEAR(c.y(), 10.0 * time, 1e-6);  // advances along the direction at the speed
      max_lateral = std::max(max_lateral, std::abs(c.x()));
    }
    EXPECT_LE(max_lateral, 1500.0 + 1e-6);
    EXPECT_GT(max_lateral, 1400.0);
  }
  Threat c = sphere({4000, 0, 50}, 1000);
  c.motion = Motion::circular({1000, 0}, 3000, 0.02);
  for (double time = 0; time < 400; time += 7)
    EXPECT_NEAR((c.centerAt(time).head<2>() - Eigen::Vector2d(1000, 0)).norm(), 3000.0, 1e-6);
}

TEST(Threat, BadParametersAreRefused) {
  EXPECT_THROW(Motion::circular({0, 0}, -5, 0.1), std::invalid_argument);
  EXPECT_THROW(Motion::sine({0, 0}, 100, 10, 5), std::invalid_argument);
  EXPECT_THROW(Motion::sine({1, 0}, 100, 0, 5), std::invalid_argument);
  EXPECT_THROW(Motion::sine({1, 0}, 100, 10, -5), std::invalid_argument);
  EXPECT_THROW(Motion::straight({NAN, 0, 0}), std::invalid_argument);
  Threat t = sphere({0, 0, 0}, 100);
  t.semi_axes_m.y() = 0;
  EXPECT_THROW(t.validate(), std::invalid_argument);
  t = sphere({0, 0, INFINITY}, 100);
  EXPECT_THROW(t.validate(), std::invalid_argument);
  t = sphere({0, 0, 0}, 100);
  t.exponents.x() = 0.5;
  EXPECT_THROW(t.validate(), std::invalid_argument);
}

TEST(Field, ThreatFunctionIsOneOnTheSurfaceAndNormalIsItsGradient) {
  ThreatSample k{{10, -20, 30}, {0, 0, 0}, {300, 200, 100}, {1, 2, 1.5}};
  std::mt19937 rng(1);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::Vector3d dir(g(rng), g(rng), g(rng));
    dir.normalize();
    // Scale along dir until F = 1 (F is monotone along rays from the centre).
    double lo = 0, hi = 1000;
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      (threatFunction(k, k.center + mid * dir) < 1 ? lo : hi) = mid;
    }
    const Eigen::Vector3d p = k.center + lo * dir;
    EXPECT_NEAR(threatFunction(k, p), 1.0, 1e-9);
    const Eigen::Vector3d q = p + Eigen::Vector3d(g(rng), g(rng), g(rng)) * 50.0;
    Eigen::Vector3d fd;
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[i] = 1e-4;
      fd[i] = (threatFunction(k, q + e) - threatFunction(k, q - e)) / 2e-4;
    }
    EXPECT_LT((fd - threatNormal(k, q)).norm(), 1e-6 * (1 + fd.norm()));
  }
}

// ---------------------------------------------------------------- the field (Eq 2-7)

TEST(Field, FarFromEveryThreatTheFlowIsNominal) {
  const auto terrain = flat();
  const FluidFieldConfig cfg;
  const Eigen::Vector3d p(0, 0, 500), goal(50000, 20000, 800);
  const std::vector<ThreatSample> far = {
      sampleThreat(sphere({0, cfg.influence_radius_m + 1.0, 500}, 3000), 0.0),
      sampleThreat(sphere({-30000, 0, 500}, 3000), 0.0)};
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.05, 5);
  for (int trial = 0; trial < 50; ++trial) {
    const FieldAction a{u(rng), u(rng), u(rng), u(rng) - 2.5};
    const Eigen::Vector3d expected = nominalFlow(p, goal, 150) +
                                     groundDisturbanceVelocity(500, Eigen::Vector3d::UnitZ(), a.beta, 150, cfg);
    EXPECT_LT((fieldVelocity(p, goal, far, *terrain, a, AircraftConfig{}, cfg) - expected).norm(), 1e-12);
    EXPECT_LT((fieldVelocity(p, goal, {}, *terrain, a, AircraftConfig{}, cfg) - expected).norm(), 1e-12);
  }
  // At the equilibrium height beta * h_safe the ground term vanishes: pure nominal flow.
  const FieldAction a{1.0, 0.6, 0.8, 1.1};
  const Eigen::Vector3d at_eq(0, 0, cfg.safe_height_m);
  EXPECT_LT((fieldVelocity(at_eq, goal, {}, *terrain, a, AircraftConfig{}, cfg) - nominalFlow(at_eq, goal, 150)).norm(), 1e-9);
  EXPECT_NEAR(nominalFlow(p, goal, 150).norm(), 150.0, 1e-9);
}

TEST(Field, TheMapEdgeDeflectionTurnsTheFlowAlongTheEdgeItHeadsFor) {
  const Bounds box{-10000, 10000, -10000, 10000};
  const Eigen::Vector3d goal(0, 9000, 500);  // north of the aircraft: the tangent on its side is +y
  const Eigen::Vector3d out(150, 0, 20);     // straight east, out through x = 10 km, climbing a little
  auto at = [&](double x) { return Eigen::Vector3d(x, 0, 500); };
  EXPECT_EQ(mapEdgeDeflection(out, at(9000), goal, box, 0.0), out);        // off
  EXPECT_EQ(mapEdgeDeflection(out, at(3000), goal, box, 6000.0), out);     // 7 km out: beyond the margin
  EXPECT_EQ(mapEdgeDeflection(-out, at(9000), goal, box, 6000.0), -out);   // heading inward
  const Eigen::Vector3d edge = mapEdgeDeflection(out, at(10000), goal, box, 6000.0);  // on the edge: along it
  EXPECT_NEAR(edge.x(), 0.0, 1e-9);
  EXPECT_NEAR(edge.y(), 150.0, 1e-9);
  EXPECT_EQ(edge.z(), 20.0);  // the vertical part is kept
  const Eigen::Vector3d half = mapEdgeDeflection(out, at(7000), goal, box, 6000.0);  // half way: 45 degrees
  EXPECT_NEAR(half.head<2>().norm(), 150.0, 1e-9);
  EXPECT_NEAR(std::atan2(half.y(), half.x()), M_PI / 4, 1e-9);
  const Eigen::Vector3d south = mapEdgeDeflection(out, at(10000), Eigen::Vector3d(0, -9000, 500), box, 6000.0);
  EXPECT_NEAR(south.y(), -150.0, 1e-9);  // the goal's side
  // a flight heading off the map with the deflection on stays on it
  const auto terrain = flat();
  FluidFieldConfig cfg;
  cfg.edge_margin_m = 6000.0;
  const Bounds b = terrain->bounds();
  Eigen::Vector3d p(b.xmax - 8000.0, 0.5 * (b.ymin + b.ymax), 500);
  const Eigen::Vector3d target(b.xmax - 1000.0, b.ymax - 1000.0, 500);  // near the north-east corner
  const FieldAction a{1.0, 0.6, 0.8, 1.1};
  const Eigen::Vector3d u_out = fieldVelocity(p, Eigen::Vector3d(b.xmax + 30000.0, p.y(), 500), {}, *terrain, a,
                                              AircraftConfig{}, cfg);
  EXPECT_GT(u_out.x(), 0.0);  // not yet turned: 8 km from the edge
  for (int step = 0; step < 200; ++step) {
    p += fieldVelocity(p, Eigen::Vector3d(b.xmax + 1.0, target.y(), 500), {}, *terrain, a, AircraftConfig{}, cfg);
    ASSERT_TRUE(terrain->contains(p.x(), p.y())) << "step " << step;
  }
  FluidFieldConfig bad;
  bad.edge_margin_m = -1.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(Field, GroundTermPushesUpBelowAndDownAboveTheEquilibrium) {
  const FluidFieldConfig cfg;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  for (double beta : {0.3, 1.0, 2.5}) {
    const double eq = beta * cfg.safe_height_m;
    EXPECT_GT(groundDisturbanceVelocity(0.5 * eq, up, beta, 150, cfg).z(), 0.0);
    EXPECT_LT(groundDisturbanceVelocity(2.0 * eq, up, beta, 150, cfg).z(), 0.0);
    EXPECT_NEAR(groundDisturbanceVelocity(eq, up, beta, 150, cfg).z(), 0.0, 1e-9);
    // Bounded pull-down, unbounded push-up near the ground.
    EXPECT_GE(groundDisturbanceVelocity(1e7, up, beta, 150, cfg).z(), -std::log(2.0) * 150 - 1e-9);
  }
  // Larger beta: more upward velocity at every height.
  for (double h : {10.0, 200.0, 500.0, 3000.0})
    EXPECT_GT(groundDisturbanceVelocity(h, up, 2.0, 150, cfg).z(), groundDisturbanceVelocity(h, up, 1.0, 150, cfg).z());
}

TEST(Field, WeightsSumToOneAndSelectAThreatOnItsSurface) {
  EXPECT_EQ(threatWeights({3.0}), std::vector<double>{1.0});
  const auto w = threatWeights({4.0, 2.0, 9.0, 1.5});
  double sum = 0;
  for (double v : w) {
    sum += v;
    EXPECT_GE(v, 0.0);
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_GT(w[3], w[1]);  // the nearest (smallest F) weighs most
  EXPECT_GT(w[1], w[0]);
  const auto on_surface = threatWeights({4.0, 1.0, 9.0});
  EXPECT_NEAR(on_surface[1], 1.0, 1e-12);
}

TEST(Field, NoFlowThroughTheSurfaceOfAStaticThreat) {
  const auto terrain = flat();
  const FluidFieldConfig cfg;
  const Threat t = sphere({10000, 0, 2000}, 2500);
  const std::vector<ThreatSample> ks = {sampleThreat(t, 0.0),
                                        sampleThreat(sphere({16000, 6000, 2000}, 2000), 0.0)};
  const Eigen::Vector3d goal(40000, 1000, 1500);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.1, 5), ang(-M_PI, M_PI);
  for (int trial = 0; trial < 200; ++trial) {
    const FieldAction a{u(rng), u(rng), u(rng), ang(rng)};
    // A point on the first sphere's surface (F = 1).
    const double az = ang(rng), el = 0.5 * ang(rng);
    const Eigen::Vector3d n(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    const Eigen::Vector3d p = t.center_m + 2500.0 * n;
    const Eigen::Vector3d v = fieldVelocity(p, goal, ks, *terrain, a, AircraftConfig{}, cfg);
    EXPECT_NEAR(v.dot(n), 0.0, 1e-9 * (1 + v.norm())) << "trial " << trial;
  }
}

TEST(Field, StreamlinesNeverEnterAStaticThreat) {
  const auto terrain = flat();
  const FluidFieldConfig cfg;
  const ThreatSample k = sampleThreat(sphere({10000, 0, 3000}, 2500), 0.0);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0.1, 5), ang(-M_PI, M_PI), off(-1500, 1500);
  for (int trial = 0; trial < 40; ++trial) {
    const FieldAction a{u(rng), u(rng), u(rng), ang(rng)};
    // Aim straight at the threat from upstream.
    Eigen::Vector3d p(0, off(rng), 3000 + off(rng));
    const Eigen::Vector3d goal(20000, 0, 3000);
    double min_F = INFINITY;
    for (int step = 0; step < 4000 && (p - goal).norm() > 500; ++step) {
      // RK4 on dp/ds = v / |v| with 5 m arc steps.
      auto dir = [&](const Eigen::Vector3d& q) {
        const Eigen::Vector3d v = fieldVelocity(q, goal, {k}, *terrain, a, AircraftConfig{}, cfg);
        return Eigen::Vector3d(v / std::max(v.norm(), 1e-9));
      };
      const double h = 5.0;
      const Eigen::Vector3d k1 = dir(p), k2 = dir(p + 0.5 * h * k1), k3 = dir(p + 0.5 * h * k2),
                            k4 = dir(p + h * k3);
      p += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
      min_F = std::min(min_F, threatFunction(k, p));
    }
    EXPECT_GE(min_F, 0.999) << "trial " << trial << " rho=" << a.rho << " sigma=" << a.sigma;
  }
}

TEST(Field, MovingObstacleTermVanishesAsFGrows) {
  const auto terrain = flat();
  FluidFieldConfig cfg;
  cfg.influence_radius_m = 1e9;
  Threat moving = sphere({0, 0, 2000}, 1000);
  moving.motion = Motion::straight({40, 30, 0});
  const Threat still = sphere({0, 0, 2000}, 1000);
  const FieldAction a{1.0, 0.6, 0.8, 1.1};
  const Eigen::Vector3d goal(90000, 0, 2000);
  double previous = INFINITY;
  for (double d : {1100.0, 1500.0, 2500.0, 5000.0, 10000.0}) {
    const Eigen::Vector3d p(-d, 300, 2000);
    const double diff = (fieldVelocity(p, goal, {sampleThreat(moving, 0)}, *terrain, a, AircraftConfig{}, cfg) -
                         fieldVelocity(p, goal, {sampleThreat(still, 0)}, *terrain, a, AircraftConfig{}, cfg)).norm();
    EXPECT_LT(diff, previous);
    previous = diff;
  }
  EXPECT_LT(previous, 1e-6);
}

// ---------------------------------------------------------------- kinematics (Eq 8-9)

TEST(Kinematics, CorrectedStepsNeverExceedTheLimits) {
  AircraftConfig ac;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ang(-M_PI, M_PI), climb(-ac.max_dive_rad, ac.max_climb_rad),
      far(-3000, 3000);
  const double dt = 1.0;
  for (int trial = 0; trial < 5000; ++trial) {
    const AircraftState s{{far(rng), far(rng), far(rng)}, ang(rng), climb(rng)};
    const Eigen::Vector3d target = s.position + Eigen::Vector3d(far(rng), far(rng), far(rng));
    const CorrectionResult r = kinematicCorrection(s, target, dt, ac, nullptr);
    const double turn = std::remainder(r.next.track_rad - s.track_rad, 2 * M_PI);
    EXPECT_LE(std::abs(turn), ac.maxTurnRate() * dt + 1e-12);
    EXPECT_LE(r.next.climb_rad, ac.max_climb_rad + 1e-12);
    EXPECT_GE(r.next.climb_rad, -ac.max_dive_rad - 1e-12);
    EXPECT_LE(r.next.climb_rad - s.climb_rad, ac.maxClimbRateUp(s.climb_rad) * dt + 1e-12);
    EXPECT_GE(r.next.climb_rad - s.climb_rad, ac.maxClimbRateDown(s.climb_rad) * dt - 1e-12);
    // Flown at cruise speed: the arc is v dt long, so the chord is at most v dt.
    const double chord = (r.next.position - s.position).norm();
    EXPECT_LE(chord, ac.cruise_speed_m_s * dt + 1e-9);
    EXPECT_GT(chord, 0.99 * ac.cruise_speed_m_s * dt);
    // The segment's flight-path angle stays within the climb limits.
    const Eigen::Vector3d seg = r.next.position - s.position;
    const double path_angle = std::atan2(seg.z(), seg.head<2>().norm());
    EXPECT_LE(path_angle, ac.max_climb_rad + 1e-9);
    EXPECT_GE(path_angle, -ac.max_dive_rad - 1e-9);
  }
}

TEST(Kinematics, AFeasibleTargetIsReachedExactly) {
  AircraftConfig ac;
  const AircraftState s{{0, 0, 1000}, 0.3, 0.05};
  // Straight ahead at the current climb angle: reached with no correction.
  const Eigen::Vector3d ahead =
      s.position + ac.cruise_speed_m_s * Eigen::Vector3d(std::cos(0.05) * std::cos(0.3),
                                                         std::cos(0.05) * std::sin(0.3), std::sin(0.05));
  const CorrectionResult r = kinematicCorrection(s, ahead, 1.0, ac, nullptr);
  EXPECT_LT((r.next.position - ahead).norm(), 1e-9);
  EXPECT_FALSE(r.turn_limited || r.climb_limited || r.ground_safety);
  // Turn radius: a long run at the turn limit closes a circle of radius R_min.
  AircraftState c{{0, 0, 1000}, 0.0, 0.0};
  const double R = ac.minTurnRadius();
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d left = c.position + 1000.0 * Eigen::Vector3d(-std::sin(c.track_rad), std::cos(c.track_rad), 0);
    c = kinematicCorrection(c, left, 1.0, ac, nullptr).next;
    EXPECT_NEAR((c.position.head<2>() - Eigen::Vector2d(0, R)).norm(), R, 1e-6);
  }
}

TEST(Kinematics, GroundSafetyClimbsOverARidgeThatLevelFlightWouldHit) {
  // A ridge 1200 m high rising over 6 km, 10 km ahead of an aircraft at 300 m.
  const std::size_t n = 401;
  const double res = 100.0;
  std::vector<float> h(n * n);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c) {
      const double x = -20000.0 + c * res;
      h[r * n + c] = static_cast<float>(std::clamp((x - 10000.0) / 6000.0, 0.0, 1.0) * 1200.0);
    }
  const Terrain ridge(GridSpec{-20000, -20000, res, n, n}, h, nullptr);
  AircraftConfig ac;
  for (bool with_rule : {false, true}) {
    AircraftState s{{0, 0, 300}, 0.0, 0.0};
    double min_clearance = INFINITY;
    for (int k = 0; k < 110; ++k) {
      const Eigen::Vector3d level = s.position + Eigen::Vector3d(ac.cruise_speed_m_s, 0, 0);
      s = kinematicCorrection(s, level, 1.0, ac, with_rule ? &ridge : nullptr).next;
      min_clearance = std::min(min_clearance, s.position.z() - ridge.height(s.position.x(), s.position.y()));
    }
    if (with_rule)
      EXPECT_GE(min_clearance, 0.5 * ac.min_clearance_m);
    else
      EXPECT_LT(min_clearance, 0.0);  // without the rule level flight hits the ridge
  }
}

// ---------------------------------------------------------------- scenarios and flights

TEST(Scenario, BadStartsAndGoalsAreRefusedByName) {
  Scenario s;
  s.terrain = flat(100.0);
  s.start = {0, 0, 600};
  s.goal = {50000, 0, 600};
  EXPECT_NO_THROW(s.validate());
  auto expectMessage = [&](const Scenario& bad, const std::string& word) {
    try {
      bad.validate();
      FAIL() << "expected an exception containing " << word;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  Scenario bad = s;
  bad.start.z() = 50;
  expectMessage(bad, "under the ground");
  bad = s;
  bad.goal.x() = 1e7;
  expectMessage(bad, "off the map");
  bad = s;
  bad.start.y() = NAN;
  expectMessage(bad, "finite");
  bad = s;
  bad.dt_s = 0;
  expectMessage(bad, "dt");
  bad = s;
  bad.aircraft.cruise_speed_m_s = -5;
  expectMessage(bad, "cruise speed");
  bad = s;
  bad.threats.push_back(sphere({0, 0, 0}, -1));
  expectMessage(bad, "threat 0");
  bad = s;
  bad.max_steps = 1u << 30;
  expectMessage(bad, "max_steps");
}

TEST(Scenario, PaperGeneratorIsDeterministicAndFollowsThePaper) {
  const auto terrain = flat(300.0, 300000.0, 1000.0);
  const Scenario a = paperScenario(terrain, 7), b = paperScenario(terrain, 7), c = paperScenario(terrain, 8);
  EXPECT_EQ(a.start, b.start);
  EXPECT_EQ(a.threats.size(), b.threats.size());
  EXPECT_NE(a.start, c.start);
  EXPECT_NEAR((a.goal - a.start).head<2>().norm(), 100000.0, 12000.0);
  EXPECT_GE(a.threats.size(), 10u);
  EXPECT_LE(a.threats.size(), 20u);
  int kinds[5] = {0, 0, 0, 0, 0};
  for (const Threat& t : a.threats) kinds[static_cast<int>(t.motion.kind)]++;
  EXPECT_EQ(kinds[0], 0);  // every group moves
  for (int k = 1; k < 5; ++k) EXPECT_GT(kinds[k], 0);  // all four patterns appear
  EXPECT_DOUBLE_EQ(a.perception.sensor_range_m, 10000.0);
  EXPECT_DOUBLE_EQ(a.perception.dropout_probability, 0.05);
}

TEST(Flight, SameScenarioSameFlight) {
  const auto terrain = flat(300.0, 300000.0, 1000.0);
  const Scenario s = paperScenario(terrain, 3);
  FlightSimulator one(s), two(s);
  one.run({}, 100000);
  two.run({}, 100000);
  ASSERT_EQ(one.flight().positions.size(), two.flight().positions.size());
  for (std::size_t k = 0; k < one.flight().positions.size(); ++k)
    EXPECT_EQ(one.flight().positions[k], two.flight().positions[k]);
  EXPECT_NE(one.flight().status, FlightStatus::Flying);
  EXPECT_THROW(one.step({}), std::logic_error);
  FlightSimulator three(s);
  EXPECT_THROW(three.step(FieldAction{NAN, 1, 1, 1}), std::invalid_argument);
  EXPECT_THROW(three.step(FieldAction{1, 0, 1, 1}), std::invalid_argument);
}

TEST(Flight, WithoutARecordAWestwardCollisionIsStillACollision) {
  // The env's flights keep no record and prove a step clear by a box bound; the box's corners came
  // in flight order, so a westward (or southward) step read one cell and flew through a crest
  // narrower than a step. A crest one node wide on a 50 m grid, flown at from several start points.
  const double res = 50.0;
  const std::size_t n = 801;
  std::vector<float> h(n * n, 0.0f);
  for (std::size_t r = 0; r < n; ++r) h[r * n + 300] = 3000.0f;  // x = -5 km
  const auto terrain = std::make_shared<Terrain>(GridSpec{-20000, -20000, res, n, n}, h, nullptr);
  for (double direction : {-1.0, 1.0}) {  // west through the crest, and east from the other side
    for (int offset = 0; offset < 8; ++offset) {
      Scenario s;
      s.terrain = terrain;
      const double x0 = -5000.0 - direction * (1500.0 + 17.5 * offset);
      s.start = Eigen::Vector3d(x0, 0.0, 1000.0);
      s.goal = Eigen::Vector3d(x0 + direction * 12000.0, 0.0, 1000.0);
      FlightSimulator recorded(s, true), unrecorded(s, false);
      recorded.run({}, 200);
      unrecorded.run({}, 200);
      ASSERT_EQ(recorded.status(), FlightStatus::TerrainCollision) << direction << " " << offset;
      EXPECT_EQ(unrecorded.status(), recorded.status()) << direction << " " << offset;
      EXPECT_EQ(unrecorded.steps(), recorded.steps()) << direction << " " << offset;  // the same step
    }
  }
}

// ---------------------------------------------------------------- setting tables

namespace {

/// Every real setting of `table`: validate() accepts `config` with the setting at each end of the
/// table's range and refuses it just outside (the table and validate() name one range; the ends
/// that other settings bound are left out).
template <class Config>
void expectTableRangesAreValidates(const SettingTable<Config>& table, const Config& base) {
  for (const Setting<Config>& s : table) {
    if (s.kind != SettingKind::Real) continue;
    for (const double end : {s.min, s.max}) {
      // (a relative step: the degree settings' conversion to radians would round one ulp back in)
      const double outside = end + (end == s.min ? -1e-9 : 1e-9) * std::max(1.0, std::abs(end));
      Config c = base;
      s.put(c, SettingValue(end));
      if (s.name == "min_load_factor" && end == s.max) continue;  // its bound is the climb limits' cosine
      if (s.name == "band_low_m" && end == s.max) continue;       // (below band_high_m)
      if (s.name == "band_high_m" && end == s.min) continue;
      if (s.name == "goal_radius_m" && end == s.max) continue;     // (below the start's distance to the goal)
      EXPECT_NO_THROW(c.validate()) << s.name << " = " << end;
      s.put(c, SettingValue(outside));
      EXPECT_THROW(c.validate(), std::invalid_argument) << s.name << " = " << outside;
    }
  }
}

}  // namespace

TEST(SettingTables, TheAircraftFieldAndScenarioTablesNameTheRangesValidateChecks) {
  expectTableRangesAreValidates(aircraftSettings(), AircraftConfig{});
  expectTableRangesAreValidates(fluidFieldSettings(), FluidFieldConfig{});
  Scenario s;
  s.terrain = flat();
  s.start = {-50000, 0, 500};
  s.goal = {50000, 0, 500};
  expectTableRangesAreValidates(scenarioSettings(), s);
}

TEST(SettingTables, EveryNameCarriesItsUnitAndEveryDefaultIsTheStructs) {
  auto check = [](const auto& table, const auto& defaults) {
    for (const auto& s : table) {
      if (s.unit == "m") EXPECT_TRUE(s.name.size() > 2 && s.name.substr(s.name.size() - 2) == "_m") << s.name;
      if (s.unit == "s") EXPECT_TRUE(s.name.size() > 2 && s.name.substr(s.name.size() - 2) == "_s") << s.name;
      if (s.unit == "deg") EXPECT_NE(s.name.find("_deg"), std::string::npos) << s.name;
      auto c = defaults;
      s.put(c, s.get(defaults));  // a round trip through the table leaves the struct as it was
      EXPECT_EQ(settings::show(s.get(c)), settings::show(s.get(defaults))) << s.name;
    }
  };
  check(aircraftSettings(), AircraftConfig{});
  check(fluidFieldSettings(), FluidFieldConfig{});
  check(scenarioSettings(), Scenario{});
  EXPECT_EQ(presetNameOf(AircraftConfig{}), "paper");
  AircraftConfig slower;
  slower.cruise_speed_m_s = 120.0;
  EXPECT_EQ(presetNameOf(slower), "custom");
  EXPECT_DOUBLE_EQ(levelTurnRadius(150.0, M_PI / 4), AircraftConfig{}.minTurnRadius());
  EXPECT_THROW(levelTurnRadius(150.0, M_PI / 2), std::invalid_argument);
  EXPECT_THROW(levelTurnRadius(0.0, 0.5), std::invalid_argument);
}
