// Terrain masking (radar.hpp), the look-ahead ground field and the terrain-following reward terms.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "rfppo/batch_env.hpp"
#include "rfppo/flight.hpp"
#include "rfppo/fluid_field.hpp"
#include "rfppo/radar.hpp"
#include "rfppo/reward.hpp"
#include "test_terrains.hpp"

using namespace rfppo;

namespace {

/// Flat ground at 0 m with a ridge 1000 m high along x = 0 (|x| < 1 km), cells of 100 m.
std::shared_ptr<Terrain> ridge() {
  const std::size_t n = 401;  // 40 km square centred on the origin
  std::vector<float> h(n * n, 0.0f);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c) {
      const double x = -20000.0 + 100.0 * static_cast<double>(c);
      if (std::abs(x) < 1000.0) h[r * n + c] = 1000.0f;
    }
  return std::make_shared<Terrain>(GridSpec{-20000.0, -20000.0, 100.0, n, n}, h, nullptr);
}

}  // namespace

TEST(Radar, ARidgeMasksTheAircraftAndOpenGroundDoesNot) {
  const auto t = ridge();
  const Eigen::Vector3d radar(-8000.0, 0.0, 15.0);
  EXPECT_FALSE(radarSees(*t, radar, 30000.0, {8000.0, 0.0, 500.0}));   // behind the ridge, low
  EXPECT_TRUE(radarSees(*t, radar, 30000.0, {8000.0, 0.0, 3000.0}));   // above the ridge's shadow
  EXPECT_TRUE(radarSees(*t, radar, 30000.0, {-3000.0, 0.0, 500.0}));   // same side, open ground
  EXPECT_FALSE(radarSees(*t, radar, 4000.0, {-3000.0, 0.0, 500.0}));   // out of range
  EXPECT_FALSE(radarSees(*t, radar, 0.0, {-3000.0, 0.0, 500.0}));      // no radar
  EXPECT_FALSE(radarSees(*t, {-8000.0, 0.0, -5.0}, 30000.0, {-3000.0, 0.0, 500.0}));  // under the ground
  EXPECT_FALSE(radarSees(*t, {-30000.0, 0.0, 15.0}, 30000.0, {-3000.0, 0.0, 500.0}));  // off the map
  // a ground radar's antenna follows the terrain under the threat; NaN: at the centre
  EXPECT_DOUBLE_EQ(radarPosition(*t, {0.0, 0.0, 400.0}, 15.0).z(), 1015.0);
  EXPECT_DOUBLE_EQ(radarPosition(*t, {0.0, 0.0, 400.0}, NAN).z(), 400.0);
}

TEST(Radar, TheFlightRecordsDetectionsAndTheMetricsCountThem) {
  const auto t = ridge();
  Scenario s;
  s.terrain = t;
  s.start = {-15000.0, 0.0, 500.0};
  s.goal = {15000.0, 0.0, 500.0};
  Threat radar = Threat::make({-12000.0, 15000.0, 15.0}, {100.0, 100.0, 100.0}, {1, 1, 1}, 50.0, 0.0, Motion{}, 20000.0);
  s.threats = {radar};
  s.perception.sensor_range_m = 0.0;  // not perceived: the field ignores it
  FlightSimulator sim(s);
  sim.run(FieldAction{}, 400);
  const Flight& f = sim.flight();
  ASSERT_EQ(f.detections.size(), f.positions.size());
  std::size_t seen = 0, seen_beyond_ridge = 0;
  for (std::size_t k = 1; k < f.positions.size(); ++k) {
    seen += f.detections[k] > 0;
    if (f.positions[k].x() > 2000.0 && f.positions[k].z() < 1500.0) seen_beyond_ridge += f.detections[k] > 0;
  }
  EXPECT_GT(seen, 10u);
  EXPECT_EQ(seen_beyond_ridge, 0u);
  // radarsSeeing, asked afterwards at each recorded time, gives what the flight recorded
  for (std::size_t k = 0; k < f.positions.size(); k += 13)
    EXPECT_EQ(radarsSeeing(*t, s.threats, f.times[k], f.positions[k]), f.detections[k]) << "step " << k;
  Threat second = radar;
  second.radar_range_m = 0.0;  // no radar: never counted
  EXPECT_EQ(radarsSeeing(*t, {radar, radar, second}, 0.0, {-12000.0, 10000.0, 500.0}), 2);
  const FlightMetrics m = computeMetrics(f, s);
  EXPECT_NEAR(m.exposure_frac, static_cast<double>(seen) / static_cast<double>(m.steps), 1e-12);
  EXPECT_NEAR(m.exposure_s, static_cast<double>(seen) * s.dt_s, 1e-12);
}

TEST(LookAheadField, TheFloorRisesBeforeARidgeAndNotBeyondTheRange) {
  const auto t = ridge();
  const Eigen::Vector2d east(1.0, 0.0);
  const double g = 0.2;
  // 4.1 km before the ridge's first 1000 m node (x = -900): floor 1000 - 4100 g, climbing at g
  LookAheadFloor f = lookAheadFloor(*t, {-5000.0, 0.0}, east, 15000.0, 100.0, g, 500.0);
  EXPECT_NEAR(f.floor_m, 1000.0 - 4100.0 * g, 1e-6);
  EXPECT_NEAR(f.slope, g, 1e-9);
  // farther, where the climb at g would clear the ridge from the ground: the ground
  f = lookAheadFloor(*t, {-7000.0, 0.0}, east, 15000.0, 100.0, g, 500.0);
  EXPECT_DOUBLE_EQ(f.floor_m, 0.0);
  // the ridge beyond the look-ahead: the floor is the ground
  f = lookAheadFloor(*t, {-17000.0, 0.0}, east, 5000.0, 100.0, g, 500.0);
  EXPECT_DOUBLE_EQ(f.floor_m, 0.0);
  EXPECT_DOUBLE_EQ(f.slope, 0.0);
  // the samples stay put as the aircraft moves: between samples the floor is still exact
  // (moving samples would make it a saw-tooth of 100 m g)
  for (double dx : {13.0, 37.0, 50.0, 71.0, 99.0}) {
    f = lookAheadFloor(*t, {-5000.0 + dx, 0.0}, east, 15000.0, 100.0, g, 500.0);
    EXPECT_NEAR(f.floor_m, 1000.0 - (4100.0 - dx) * g, 1e-6) << dx;
  }
  // flat ground: floor = ground, slope 0
  const auto flat = test_terrains::flat(300.0);
  f = lookAheadFloor(*flat, {0.0, 0.0}, east, 15000.0, 250.0, g, 500.0);
  EXPECT_DOUBLE_EQ(f.floor_m, 300.0);
  EXPECT_DOUBLE_EQ(f.slope, 0.0);
}

TEST(LookAheadField, OverFlatGroundItIsEq3AndBeforeARidgeItClimbsEarlier) {
  const auto flat = test_terrains::flat(0.0);
  FluidFieldConfig paper, ahead;
  ahead.ground_field = GroundField::LookAhead;
  const AircraftConfig aircraft;
  // Over flat ground: Eq 3 with its gain times lookahead_ground_gain
  ahead.lookahead_ground_gain = 2.0;
  FluidFieldConfig paper_scaled = paper;
  paper_scaled.ground_gain = paper.ground_gain * ahead.lookahead_ground_gain;
  for (double h : {100.0, 500.0, 2000.0}) {
    const Eigen::Vector3d p(0.0, 0.0, h), goal(50000.0, 0.0, h);
    EXPECT_LT((fieldVelocity(p, goal, {}, *flat, FieldAction{}, aircraft, paper_scaled) -
               fieldVelocity(p, goal, {}, *flat, FieldAction{}, aircraft, ahead)).norm(), 1e-9);
  }
  ahead.lookahead_ground_gain = 1.0;  // and Eq 3 exactly at gain 1
  for (double h : {100.0, 500.0, 2000.0}) {
    const Eigen::Vector3d p(0.0, 0.0, h), goal(50000.0, 0.0, h);
    EXPECT_LT((fieldVelocity(p, goal, {}, *flat, FieldAction{}, aircraft, paper) -
               fieldVelocity(p, goal, {}, *flat, FieldAction{}, aircraft, ahead)).norm(), 1e-9);
  }
  ahead.lookahead_ground_gain = FluidFieldConfig{}.lookahead_ground_gain;
  // The RL env's scenarios (and so a policy trained in it) fly the env's look-ahead constants.
  EnvConfig env;
  env.ground_field = "look-ahead";
  env.lookahead_slope_baseline_m = 1000.0;
  env.lookahead_ground_gain = 3.0;
  const FluidFieldConfig trained = trainedField(env, paper);
  EXPECT_EQ(trained.ground_field, GroundField::LookAhead);
  EXPECT_EQ(trained.lookahead_slope_baseline_m, 1000.0);
  EXPECT_EQ(trained.lookahead_ground_gain, 3.0);
  EXPECT_EQ(trained.safe_height_m, paper.safe_height_m);
  env.lookahead_ground_gain = -1.0;
  EXPECT_THROW(trainedField(env, paper), std::invalid_argument);
  // 2 km before a 1000 m ridge at 500 m: Eq 3 holds level (equilibrium), the look-ahead climbs
  const auto t = ridge();
  const Eigen::Vector3d p(-3000.0, 0.0, 500.0), goal(15000.0, 0.0, 500.0);
  const Eigen::Vector3d u_paper = fieldVelocity(p, goal, {}, *t, FieldAction{}, aircraft, paper);
  const Eigen::Vector3d u_ahead = fieldVelocity(p, goal, {}, *t, FieldAction{}, aircraft, ahead);
  EXPECT_NEAR(u_paper.z(), 0.0, 1e-6);
  EXPECT_GT(u_ahead.z(), 10.0);
  // On sloping hills the look-ahead ground term is vertical (Eq 3 as printed acts along the
  // terrain's normal): without threats the horizontal flow is the nominal flow's.
  const auto hills = test_terrains::hills();
  for (double z : {700.0, 1200.0, 2500.0}) {
    const Eigen::Vector3d q(1234.0, -2345.0, z), far(40000.0, 10000.0, z);
    const Eigen::Vector3d u = fieldVelocity(q, far, {}, *hills, FieldAction{}, aircraft, ahead);
    EXPECT_LT((u.head<2>() - nominalFlow(q, far, aircraft.cruise_speed_m_s).head<2>()).norm(), 1e-9) << z;
  }
}

TEST(LookAheadField, BadSettingsAreRefusedByName) {
  FluidFieldConfig c;
  c.lookahead_step_m = 0.0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = {};
  c.lookahead_climb_share = 1.5;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = {};
  c.lookahead_ground_gain = -1.0;
  try {
    c.validate();
    FAIL() << "a negative lookahead_ground_gain was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lookahead_ground_gain"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parseGroundField("ahead"), std::invalid_argument);
  EXPECT_EQ(parseGroundField("look-ahead"), GroundField::LookAhead);
}

TEST(TerrainFollowingReward, EachTermsSignAndZero) {
  // band: zero inside, linear outside on both sides, in band widths
  EXPECT_EQ(bandDeviationPenalty(500.0, 450.0, 550.0), 0.0);
  EXPECT_DOUBLE_EQ(bandDeviationPenalty(650.0, 450.0, 550.0), -1.0);
  EXPECT_DOUBLE_EQ(bandDeviationPenalty(2550.0, 450.0, 550.0), -20.0);  // keeps growing (Eq 11 would not)
  EXPECT_DOUBLE_EQ(bandDeviationPenalty(250.0, 450.0, 550.0), -2.0);
  // capped: the same below the cap, the cap beyond it, zero in the band
  EXPECT_DOUBLE_EQ(bandDeviationPenalty(650.0, 450.0, 550.0, 3.0), -1.0);
  EXPECT_DOUBLE_EQ(bandDeviationPenalty(2550.0, 450.0, 550.0, 3.0), -3.0);
  EXPECT_DOUBLE_EQ(bandDeviationPenalty(-5000.0, 450.0, 550.0, 3.0), -3.0);
  EXPECT_EQ(bandDeviationPenalty(500.0, 450.0, 550.0, 3.0), 0.0);
  // exposure: -1 when seen, by one radar or several
  EXPECT_EQ(exposurePenalty(0), 0.0);
  EXPECT_EQ(exposurePenalty(1), -1.0);
  EXPECT_EQ(exposurePenalty(3), -1.0);
  // turns and pitch changes charged apart
  RewardConfig rw;
  rw.track_turn_weight = 10.0;
  rw.climb_turn_weight = 1.0;
  EXPECT_EQ(splitTurnPenalty(0.3, 0.3, 0.1, 0.1, rw), 0.0);
  EXPECT_NEAR(splitTurnPenalty(0.0, 0.1, 0.0, 0.0, rw), 10.0 * 0.01, 1e-12);
  EXPECT_NEAR(splitTurnPenalty(0.0, 0.0, 0.0, 0.1, rw), 1.0 * 0.01, 1e-12);
  EXPECT_NEAR(splitTurnPenalty(M_PI - 0.05, -M_PI + 0.05, 0, 0, rw), 10.0 * 0.01, 1e-12);  // across +-pi
  // the threat term on the volume: for the paper's spheres the distance to the centre
  const ThreatSample sphere{{0, 0, 0}, {0, 0, 0}, {4000, 4000, 4000}, {1, 1, 1}};
  EXPECT_NEAR(threatVolumeDistance(threatFunction(sphere, {3000, 0, 0}), 2000.0, 2000.0), 3000.0, 1e-9);
  // above a column the volume distance does not grow by climbing as the centre distance does
  const ThreatSample column{{0, 0, 0}, {0, 0, 0}, {4000, 4000, 8000}, {1, 1, 2}};
  const double low = threatVolumeDistance(threatFunction(column, {3000, 0, 500}), 2000, 2000);
  const double high = threatVolumeDistance(threatFunction(column, {3000, 0, 3000}), 2000, 2000);
  EXPECT_LT(high - low, 0.1 * (Eigen::Vector3d(3000, 0, 3000).norm() - Eigen::Vector3d(3000, 0, 500).norm()));
  // in the band: 1 strictly inside (as the metrics count it), 0 on and beyond its edges
  EXPECT_EQ(inBandBonus(500.0, 450.0, 550.0), 1.0);
  EXPECT_EQ(inBandBonus(450.0, 450.0, 550.0), 0.0);
  EXPECT_EQ(inBandBonus(449.0, 450.0, 550.0), 0.0);
  EXPECT_EQ(inBandBonus(551.0, 450.0, 550.0), 0.0);
  // foresight: zero while the predicted margin holds, linear in the shortfall, -1 at most
  EXPECT_EQ(predictedMarginPenalty(INFINITY, 1000.0), 0.0);
  EXPECT_EQ(predictedMarginPenalty(0.0, 1000.0), 0.0);
  EXPECT_EQ(predictedMarginPenalty(250.0, 1000.0), 0.0);
  EXPECT_DOUBLE_EQ(predictedMarginPenalty(-250.0, 1000.0), -0.25);
  EXPECT_EQ(predictedMarginPenalty(-5000.0, 1000.0), -1.0);
  EXPECT_EQ(predictedMarginPenalty(-INFINITY, 1000.0), -1.0);  // into the ground
  // shield: -1 on a step the filter replaced, 0 otherwise
  EXPECT_EQ(shieldPenalty(true), -1.0);
  EXPECT_EQ(shieldPenalty(false), 0.0);
  // all off by default: Eq 10 as before
  RewardTerms terms;
  terms.r_band = -5.0;
  terms.r_exposure = -1.0;
  terms.r_margin = -0.5;
  terms.r_shield = -1.0;
  EXPECT_EQ(totalReward(terms, RewardConfig{}), 0.0);
  RewardConfig on;
  on.band_weight = 0.1;
  on.exposure_weight = 2.0;
  on.margin_weight = 4.0;
  on.shield_weight = 3.0;
  EXPECT_DOUBLE_EQ(totalReward(terms, on), -0.5 - 2.0 - 2.0 - 3.0);
}
