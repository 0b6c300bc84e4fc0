// The performance model (ISA, thrust, drag, lift), the presets and the obstacle guard.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "rfppo/aircraft.hpp"
#include "rfppo/flight.hpp"
#include "rfppo/obstacle_guard.hpp"
#include "rfppo/performance.hpp"
#include "rfppo/scenario.hpp"
#include "test_terrains.hpp"

using namespace rfppo;
using rfppo::test_terrains::flat;

TEST(Performance, IsaMatchesTheStandardTable) {
  EXPECT_NEAR(isaAtmosphere(0).density_kg_m3, 1.225, 1e-9);
  EXPECT_NEAR(isaAtmosphere(0).speed_of_sound_m_s, 340.294, 1e-2);
  EXPECT_NEAR(isaAtmosphere(5000).density_kg_m3, 0.73612, 1e-4);   // ICAO standard atmosphere
  EXPECT_NEAR(isaAtmosphere(11000).density_kg_m3, 0.36392, 1e-4);
  EXPECT_NEAR(isaAtmosphere(15000).density_kg_m3, 0.19367, 1e-4);  // isothermal layer (geopotential km)
}

TEST(Performance, ClimbFallsWithAltitudeAndWithLoadFactorAndIsZeroWhereThrustEqualsDrag) {
  const AircraftConfig a = aircraftPreset("large-transport");
  const PerformanceModel& p = a.performance;
  double previous = INFINITY;
  for (double h : {0.0, 2000.0, 4000.0, 8000.0}) {
    const double climb = p.sustainedClimbAngle(a.cruise_speed_m_s, h);
    EXPECT_LT(climb, previous);
    EXPECT_LT(p.sustainedClimbAngle(a.cruise_speed_m_s, h, 1.3), climb);
    previous = climb;
  }
  // zero excess power: thrust equal to drag (no thrust at all: a glide, the descent at idle x 0)
  PerformanceModel glider = p;
  glider.thrust_sea_level_n = p.drag(a.cruise_speed_m_s, 0.0, 1.0, false);
  glider.thrust_mach_slope_n = 0.0;
  EXPECT_NEAR(glider.sustainedClimbAngle(a.cruise_speed_m_s, 0.0), 0.0, 1e-12);
  // the point evaluation agrees with the separate functions
  const PerformancePoint at = p.at(a.cruise_speed_m_s, 1500.0);
  EXPECT_NEAR(std::asin(at.excess_sin), p.sustainedClimbAngle(a.cruise_speed_m_s, 1500.0), 1e-12);
  EXPECT_NEAR(std::asin(at.descent_sin), p.steepestDescentAngle(a.cruise_speed_m_s, 1500.0), 1e-12);
  EXPECT_NEAR(at.lift_load_factor, p.liftLimitedLoadFactor(a.cruise_speed_m_s, 1500.0), 1e-12);
}

TEST(Performance, ThePaperPresetIsTheKinematicModel) {
  const AircraftConfig paper = aircraftPreset("paper");
  EXPECT_FALSE(paper.performance.enabled);
  for (double h : {0.0, 5000.0, 9000.0}) {
    EXPECT_EQ(paper.climbAngleLimit(h, 1.4), paper.max_climb_rad);
    EXPECT_EQ(paper.diveAngleLimit(h), paper.max_dive_rad);
    EXPECT_EQ(paper.maxClimbRateUp(0.1, h), kGravity * (paper.max_load_factor - std::cos(0.1)) / paper.cruise_speed_m_s);
  }
  EXPECT_THROW(aircraftPreset("glider"), std::invalid_argument);
}

TEST(Performance, BadPerformanceNumbersAreRefusedByName) {
  AircraftConfig a = aircraftPreset("medium-transport");
  a.performance.mass_kg = -1;
  try {
    a.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mass"), std::string::npos) << e.what();
  }
  a = aircraftPreset("medium-transport");
  a.performance.planning_margin = NAN;
  EXPECT_THROW(a.validate(), std::invalid_argument);
}

TEST(Performance, TheCorrectionKeepsTheTransportsClimbBelowItsPlannedLimit) {
  const AircraftConfig a = aircraftPreset("large-transport");
  AircraftState s;
  s.position = {0, 0, 3000};
  for (int k = 0; k < 120; ++k)  // ask for a 40 deg climb for two minutes
    s = kinematicCorrection(s, s.position + Eigen::Vector3d(100, 0, 100 * std::tan(0.7)), 1.0, a, nullptr).next;
  EXPECT_LE(s.climb_rad, a.climbAngleLimit(s.position.z()) + 1e-3);
  EXPECT_GT(s.climb_rad, 0.5 * a.climbAngleLimit(s.position.z()));
}

TEST(ObstacleGuard, AStaticSphereStraightAheadIsNeverEntered) {
  for (const std::string& name : aircraftPresetNames()) {
    Scenario s;
    s.terrain = flat(0.0, 400000.0, 1000.0);
    s.aircraft = aircraftPreset(name);
    s.start = {-60000, 0, 1000};
    s.goal = {60000, 0, 1000};
    s.threats.push_back(Threat::make({0, 0, 1000}, {4000, 4000, 4000}, {1, 1, 1}));
    s.perception.dropout_probability = 0.3;  // the guard knows static sites; dropouts do not matter
    FlightSimulator sim(s);
    FieldAction greedy;  // a field that barely avoids: the guard must do the rest
    greedy.rho = 0.05, greedy.sigma = 0.05;
    while (!sim.done()) sim.step(greedy);
    double gap = INFINITY;
    for (const Eigen::Vector3d& p : sim.flight().positions) gap = std::min(gap, (p - Eigen::Vector3d(0, 0, 1000)).norm());
    EXPECT_GT(gap, 4000.0) << name;
    EXPECT_EQ(sim.flight().status, FlightStatus::ReachedGoal) << name;
  }
}
