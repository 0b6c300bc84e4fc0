// The look-ahead safety filter: it keeps a safe proposal, its prediction is the geometry of
// the look-ahead, it turns a head-on hit into a flight to the goal, bad settings are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "rfppo/angles.hpp"
#include "rfppo/flight.hpp"
#include "rfppo/obstacle_guard.hpp"
#include "rfppo/safety_filter.hpp"
#include "test_terrains.hpp"

using namespace rfppo;

namespace {


/// Start and goal 80 km apart along x, 500 m above flat ground; one threat per call.
Scenario corridor(const std::vector<Threat>& threats) {
  Scenario s;
  s.terrain = test_terrains::flat(300.0, 200000.0, 1000.0);
  s.start = {-40000, 0, 800};
  s.goal = {40000, 0, 800};
  s.threats = threats;
  s.perception.dropout_probability = 0.0;
  return s;
}

/// A sphere whose field zone is its kill zone (the field alone then lags into it).
Threat sphere(const Eigen::Vector3d& c, double r, const Motion& motion = Motion::still()) {
  Threat t;
  t.center_m = c;
  t.semi_axes_m = Eigen::Vector3d::Constant(r);
  t.r_obs_m = r;
  t.motion = motion;
  return t;
}

PredictedThreat predicted(const Threat& t, double time_s = 0.0) { return {sampleThreat(t, time_s), t.r_obs_m}; }

Manoeuvre heading(double track_rad, double climb_rad = 0.0) {
  Manoeuvre m;
  m.kind = Manoeuvre::Kind::Heading;
  m.heading = {std::cos(climb_rad) * std::cos(track_rad), std::cos(climb_rad) * std::sin(track_rad), std::sin(climb_rad)};
  return m;
}

}  // namespace

TEST(SafetyFilter, KeepsTheProposalWhenNothingIsNear) {
  const Scenario s = corridor({sphere({0, 30000, 800}, 2000)});
  AircraftState st;
  st.position = s.start;
  const FieldAction weak{1.0, 0.05, 0.05, 0.3};
  // No perceived threat, and one beyond any reach of the horizon: the proposal, untouched.
  for (const auto& threats : {std::vector<PredictedThreat>{}, std::vector<PredictedThreat>{predicted(s.threats[0])}}) {
    const SafetyDecision d = filterAction(s, st, threats, weak, SafetyFilterConfig{});
    EXPECT_FALSE(d.intervened);
    EXPECT_EQ(d.manoeuvre.kind, Manoeuvre::Kind::Field);
    EXPECT_EQ(d.manoeuvre.action.rho, weak.rho);
    EXPECT_EQ(d.manoeuvre.action.theta, weak.theta);
  }
}

TEST(SafetyFilter, PredictionIsTheGeometryOfTheLookAhead) {
  // Flying straight along +x past a threat 5 km to the side: the smallest predicted margin is
  // 5 km - R_obs - margin (no acceleration allowance), up to the 150 m step's chord.
  const Threat side = sphere({4000, 5000, 800}, 1500);
  Scenario s = corridor({side});
  AircraftState st;
  st.position = {0, 0, 800};
  SafetyFilterConfig cfg;
  cfg.horizon_steps = 60;
  cfg.margin_m = 200.0;
  cfg.threat_acceleration_m_s2 = 0.0;
  EXPECT_NEAR(predictedThreatMargin(s, st, {predicted(side)}, heading(0.0), cfg), 5000.0 - 1500.0 - 200.0, 1.0);
  // The same threat coming toward the line at 20 m/s: 60 s later it is 1200 m closer.
  const Threat closing = sphere({9000, 5000, 800}, 1500, Motion::straight({0, -20, 0}));
  const double m = predictedThreatMargin(s, st, {predicted(closing)}, heading(0.0), cfg);
  EXPECT_NEAR(m, 5000.0 - 1200.0 - 1500.0 - 200.0, 5.0);
  // With the acceleration allowance the margin shrinks by 0.5 a t^2 at the closest point.
  cfg.threat_acceleration_m_s2 = 1.0;
  EXPECT_LT(predictedThreatMargin(s, st, {predicted(closing)}, heading(0.0), cfg), m - 1000.0);
  // 10 m above flat ground, diving: the look-ahead reaches the ground and says -infinity.
  st.position = {0, 0, 310};
  st.climb_rad = -0.4;
  EXPECT_EQ(predictedThreatMargin(s, st, {predicted(side)}, heading(0.0, -0.4), cfg), -INFINITY);
}

TEST(SafetyFilter, TurnsAHeadOnHitIntoAFlightToTheGoal) {
  // A threat flying down the corridor at the aircraft; a policy that asks for almost no
  // repulsion flies into it, the same policy behind the filter does not.
  const Threat oncoming = sphere({10000, 0, 800}, 2000, Motion::straight({-30, 0, 0}));
  const Scenario s = corridor({oncoming});
  const FieldAction weak{1.0, 0.02, 0.02, 0.0};
  FlightSimulator bare(s), filtered(s);
  filtered.setSafetyFilter(SafetyFilterConfig{});
  bare.run(weak, 100000);
  filtered.run(weak, 100000);
  ASSERT_EQ(bare.status(), FlightStatus::ThreatCollision);
  EXPECT_EQ(filtered.status(), FlightStatus::ReachedGoal);
  EXPECT_GT(filtered.flight().safety_filter_steps, 0u);
  EXPECT_EQ(bare.flight().safety_filter_steps, 0u);
  for (double d : filtered.flight().threat_distances) EXPECT_GT(d, oncoming.r_obs_m);
  EXPECT_EQ(computeMetrics(filtered.flight(), s).safety_filter_steps, filtered.flight().safety_filter_steps);
}

TEST(SafetyFilter, TheProposalsMarginIsWhatTheFilterJudges) {
  // A threat flying down the corridor: the simulator's margin of a weak proposal is the
  // filter's own look-ahead of it (negative: the filter would step in), +infinity while the
  // threat is beyond the horizon's reach, and asking for it changes nothing of the flight.
  const Threat oncoming = sphere({-32000, 0, 800}, 2000, Motion::straight({-30, 0, 0}));
  const FieldAction weak{1.0, 0.02, 0.02, 0.0};
  Scenario s = corridor({oncoming});
  FlightSimulator asked(s), plain(s);
  const SafetyFilterConfig cfg;
  std::vector<PredictedThreat> now;
  asked.predictThreats(now);
  ASSERT_EQ(now.size(), 1u);
  const double margin = asked.proposalMargin(weak, cfg);
  EXPECT_LT(margin, 0.0);
  Manoeuvre proposal;
  proposal.action = weak;
  EXPECT_EQ(margin, predictedThreatMargin(s, asked.state(), now, proposal, cfg));
  EXPECT_TRUE(filterAction(s, asked.state(), now, weak, cfg).intervened);
  asked.step(weak);
  plain.step(weak);
  EXPECT_EQ(asked.state().position, plain.state().position);
  Scenario far = corridor({sphere({30000, 60000, 800}, 2000)});
  FlightSimulator distant(far);
  EXPECT_EQ(distant.proposalMargin(weak, cfg), INFINITY);
}

TEST(SafetyFilter, BadSettingsAreRefusedByName) {
  auto expectMessage = [](SafetyFilterConfig c, const std::string& word) {
    try {
      c.validate();
      FAIL() << "expected an exception containing " << word;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  SafetyFilterConfig c;
  c.horizon_steps = 0;
  expectMessage(c, "horizon_steps");
  c = {};
  c.margin_m = -1.0;
  expectMessage(c, "margin_m");
  c = {};
  c.threat_acceleration_m_s2 = NAN;
  expectMessage(c, "threat_acceleration");
  FlightSimulator sim(corridor({}));
  SafetyFilterConfig bad;
  bad.horizon_steps = 5000;
  EXPECT_THROW(sim.setSafetyFilter(bad), std::invalid_argument);
  EXPECT_FALSE(sim.safetyFilter().has_value());
}

TEST(SafetyFilter, ForesightProbesSeeTheSideTheThreatIsOn) {
  // The aircraft flies east down the corridor; a threat 4 km to its left (north) and ahead: the
  // break to the left runs into it, the break to the right clears it, and each probe is the
  // filter's own look-ahead of that manoeuvre. Nothing perceived: every probe is +infinity.
  const Scenario s = corridor({sphere({-36000, 4000, 800}, 2000)});
  AircraftState st;
  st.position = s.start;
  st.track_rad = 0.0;
  const SafetyFilterConfig cfg;
  const FieldAction previous{1.0, 0.6, 0.8, 1.1};
  const std::vector<PredictedThreat> seen{predicted(s.threats[0])};
  const ForesightMargins m = foresightMargins(s, st, seen, previous, cfg);
  EXPECT_LT(m.left_m, 0.0);
  EXPECT_GT(m.right_m, 0.0);
  EXPECT_EQ(m.left_m, predictedThreatMargin(s, st, seen, heading(0.5 * M_PI), cfg));
  EXPECT_EQ(m.right_m, predictedThreatMargin(s, st, seen, heading(-0.5 * M_PI), cfg));
  Manoeuvre keep;
  keep.action = previous;
  EXPECT_EQ(m.keep_m, predictedThreatMargin(s, st, seen, keep, cfg));
  const ForesightMargins none = foresightMargins(s, st, {}, previous, cfg);
  EXPECT_EQ(none.keep_m, INFINITY);
  EXPECT_EQ(none.left_m, INFINITY);
  EXPECT_EQ(none.right_m, INFINITY);
}

TEST(SafetyFilter, TheLookAheadRollsNoFasterThanThePresetsRollRate) {
  // The 747 class banked hard left (25 deg) and told to break right: the look-ahead, given the
  // aircraft's last turn rate, reverses the bank at 5 deg/s at most; without it (NaN: unknown)
  // its first step banks right at once, as a step without a known bank may.
  Scenario s = corridor({});
  s.aircraft = aircraftPreset("large-transport");
  const AircraftConfig& ac = s.aircraft;
  AircraftState st;
  st.position = {0, 0, 1300};
  const double left_turn_rate = ac.maxTurnRate();  // banked at max_bank to the left
  SafetyFilterConfig cfg;
  cfg.horizon_steps = 20;
  const Manoeuvre right = heading(-0.5 * M_PI);
  for (bool known : {true, false}) {
    const double rate = known ? left_turn_rate : NAN;
    const std::vector<AircraftState> path = lookAheadPath(s, st, {}, right, cfg, rate);
    ASSERT_EQ(path.size(), cfg.horizon_steps);
    double bank = bankOfTurnRate(left_turn_rate, ac.cruise_speed_m_s), most_roll = 0.0;
    AircraftState before = st;
    for (const AircraftState& next : path) {
      const double b = bankOfTurnRate(wrapAngle(next.track_rad - before.track_rad) / s.dt_s, ac.cruise_speed_m_s);
      if (known || &next != &path.front()) most_roll = std::max(most_roll, std::abs(b - bank));
      if (!known && &next == &path.front()) EXPECT_LT(b, 0.0);  // right at once
      bank = b;
      before = next;
    }
    EXPECT_LE(most_roll, ac.max_roll_rate_rad_s * s.dt_s + 1e-9) << known;
  }
  // The filter's margin and the look-ahead agree: the same path flown.
  EXPECT_EQ(predictedThreatMargin(s, st, {}, right, cfg, left_turn_rate), INFINITY);
}

TEST(ObstacleGuard, ItsStepsAndEscapesRollNoFasterThanThePresetsRollRate) {
  // A C-130-class aircraft banked hard right flies at a static site ahead and to its left: the guard
  // steps in, and its step may reverse the bank only by the roll rate (it reversed it at once).
  const AircraftConfig ac = aircraftPreset("medium-transport");
  const double dt = 1.0, v = ac.cruise_speed_m_s;
  const double right_rate = -ac.maxTurnRate();  // banked at the limit, turning right
  AircraftState from;
  from.position = Eigen::Vector3d(0.0, 0.0, 1000.0);
  from.track_rad = 0.0;
  Threat site = Threat::make(Eigen::Vector3d(3500.0, -1500.0, 0.0), Eigen::Vector3d(2500.0, 2500.0, 8000.0),
                             Eigen::Vector3d(1.0, 1.0, 2.0), 2000.0, 500.0, Motion::still(), 0.0, NAN);
  const std::vector<ThreatSample> obstacles = {sampleThreat(site, 0.0)};
  const AircraftState corrected = integrateStep(from, right_rate * dt, 0.0, dt, v);  // into the site
  const GuardedStep g = keepOutOfObstacles(from, corrected, obstacles, dt, ac, nullptr, right_rate);
  ASSERT_TRUE(g.intervened);
  // what it did before it knew the last turn rate: the hard left turn at once, a bank change of 80 deg
  const GuardedStep unlimited = keepOutOfObstacles(from, corrected, obstacles, dt, ac, nullptr);
  ASSERT_TRUE(unlimited.intervened);
  EXPECT_GT(wrapAngle(unlimited.next.track_rad - from.track_rad), turnRange(dt, ac, right_rate).hi_rad + 1e-6);
  const double turn = wrapAngle(g.next.track_rad - from.track_rad);
  const double bank_before = std::atan(v * right_rate / 9.80665), bank_after = std::atan(v * turn / dt / 9.80665);
  EXPECT_LE(std::abs(bank_after - bank_before), ac.max_roll_rate_rad_s * dt + 1e-9);
  const TurnRange range = turnRange(dt, ac, right_rate);
  EXPECT_GE(turn, range.lo_rad - 1e-12);
  EXPECT_LE(turn, range.hi_rad + 1e-12);
  // without the last turn rate (unknown) the whole turn-rate range is open, as before
  const TurnRange open = turnRange(dt, ac);
  EXPECT_DOUBLE_EQ(open.hi_rad, ac.maxTurnRate() * dt);
  EXPECT_LT(range.hi_rad, open.hi_rad);
}

TEST(SafetyFilter, TheMapEdgeGuardJudgesTheProposalNearTheMapsEdgeOnly) {
  // No threat at all; the map ends at x = 100 km. Heading east 1.5 km from the edge with the goal
  // far behind, the field's turn toward the goal (2.3 km radius) runs off the map first.
  const Scenario s = corridor({});
  AircraftState near_edge;
  near_edge.position = {98500, 0, 800};
  near_edge.track_rad = 0.0;
  const FieldAction ifds{};
  SafetyFilterConfig off, on;
  on.map_edge_guard = 1;
  EXPECT_EQ(proposalMargin(s, near_edge, {}, ifds, off), INFINITY);  // without the guard: never judged
  EXPECT_EQ(proposalMargin(s, near_edge, {}, ifds, on), -INFINITY);  // the look-ahead leaves the map
  // Far from every edge the guard does not look ahead (the edge is beyond the horizon's reach).
  AircraftState centre = near_edge;
  centre.position = {0, 0, 800};
  EXPECT_EQ(proposalMargin(s, centre, {}, ifds, on), INFINITY);
}
