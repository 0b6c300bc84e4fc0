// The transports' threat set (rfppo/air_defence_sites.hpp, classScenario): reproducible per seed,
// and every site avoidable by an aircraft of the class turning on its own radius.
#include <gtest/gtest.h>

#include <cmath>

#include "rfppo/aircraft.hpp"
#include "rfppo/air_defence_sites.hpp"
#include "rfppo/scenario.hpp"
#include "test_terrains.hpp"

using namespace rfppo;

namespace {

Eigen::Vector2d meanPosition(const Threat& site) {
  return site.motion.kind == MotionKind::Circular ? site.motion.circle_center_m : Eigen::Vector2d(site.center_m.head<2>());
}

/// The straight distance an S-turn on radius R needs to move `offset` sideways (two arcs of angle
/// psi: offset 2R(1 - cos psi), distance 2R sin psi); beyond 4R a full half turn each way.
double sTurnDistance(double offset, double radius) {
  if (offset >= 4.0 * radius) return 2.0 * radius + (offset - 4.0 * radius);  // (a generous bound)
  const double psi = std::acos(1.0 - offset / (2.0 * radius));
  return 2.0 * radius * std::sin(psi);
}

}  // namespace

TEST(AirDefenceSites, ThePaperClassIsThePaperScenarioExactly) {
  const auto terrain = test_terrains::hills();
  const Scenario a = classScenario(terrain, 17, aircraftPreset("paper")), b = paperScenario(terrain, 17);
  EXPECT_EQ(a.start, b.start);
  EXPECT_EQ(a.goal, b.goal);
  ASSERT_EQ(a.threats.size(), b.threats.size());
  for (std::size_t k = 0; k < a.threats.size(); ++k) EXPECT_EQ(a.threats[k].center_m, b.threats[k].center_m);
  EXPECT_EQ(a.perception.sensor_range_m, b.perception.sensor_range_m);
}

TEST(AirDefenceSites, ReproduciblePerSeedAndSizedToTheClass) {
  const auto terrain = test_terrains::hills();
  for (const char* preset : {"large-transport", "medium-transport"}) {
    const AircraftConfig aircraft = aircraftPreset(preset);
    const Scenario a = classScenario(terrain, 5, aircraft), b = classScenario(terrain, 5, aircraft);
    const Scenario other = classScenario(terrain, 6, aircraft);
    ASSERT_EQ(a.threats.size(), b.threats.size()) << preset;
    for (std::size_t k = 0; k < a.threats.size(); ++k) {
      EXPECT_EQ(a.threats[k].center_m, b.threats[k].center_m);
      EXPECT_EQ(a.threats[k].radar_range_m, b.threats[k].radar_range_m);
    }
    EXPECT_NE(a.start, other.start);
    // the route and the aircraft of the paper's generator, the class's threats and perception
    EXPECT_EQ(a.start, paperScenario(terrain, 5).start);
    EXPECT_EQ(a.aircraft.preset, preset);
    EXPECT_EQ(a.perception.sensor_range_m, 25000.0);
    EXPECT_EQ(classScenarioConfig(aircraft).site_turn_radius_m, aircraft.minTurnRadius());
  }
}

TEST(AirDefenceSites, EverySiteIsAvoidableWithinTheClassTurnRadius) {
  const auto terrain = test_terrains::hills();
  const Bounds box = terrain->bounds();
  for (const char* preset : {"large-transport", "medium-transport"}) {
    const AircraftConfig aircraft = aircraftPreset(preset);
    const double radius = aircraft.minTurnRadius(), gap = 2.0 * radius;
    std::size_t sites = 0, patrolling = 0;
    for (std::uint64_t seed = 0; seed < 150; ++seed) {
      const Scenario s = classScenario(terrain, seed, aircraft);
      for (std::size_t i = 0; i < s.threats.size(); ++i) {
        const Threat& site = s.threats[i];
        ++sites;
        patrolling += site.motion.kind == MotionKind::Circular;
        EXPECT_TRUE(site.motion.kind == MotionKind::Static || site.motion.kind == MotionKind::Circular);
        EXPECT_LE(site.motion.maxSpeed(), 8.0 + 1e-9);
        const Eigen::Vector2d c = meanPosition(site);
        const double reach = siteReach(site);
        // room to turn away and back: around start and goal, between zones, inside the map
        EXPECT_GE((c - s.start.head<2>()).norm(), reach + gap - 1e-6) << preset << " seed " << seed;
        EXPECT_GE((c - s.goal.head<2>()).norm(), reach + gap - 1e-6) << preset << " seed " << seed;
        const double room = reach + gap - 1e-6;
        EXPECT_TRUE(c.x() - room >= box.xmin && c.x() + room <= box.xmax && c.y() - room >= box.ymin &&
                    c.y() + room <= box.ymax);
        for (std::size_t j = 0; j < i; ++j)
          EXPECT_GE((c - meanPosition(s.threats[j])).norm(), reach + siteReach(s.threats[j]) + gap - 1e-6);
        // seen early enough: an S-turn on the class's radius clears the whole zone (site on the route
        // line, the worst case) within the distance from where it is perceived to the zone's edge
        EXPECT_LE(sTurnDistance(reach, radius), s.perception.sensor_range_m - reach) << preset;
        // a column from the ground: the field cannot climb over it (Eq 1, vertical exponent 2)
        EXPECT_EQ(site.exponents.z(), 2.0);
        EXPECT_NEAR(site.center_m.z(), terrain->height(site.center_m.x(), site.center_m.y()), 1e-6);
        EXPECT_GE(site.semi_axes_m.z(), 8000.0);
        EXPECT_GE(site.radar_range_m, 30000.0);
        EXPECT_EQ(site.radar_height_m, 15.0);
      }
    }
    EXPECT_GT(sites, 150u * 3) << preset;  // about 4 sites per route for the 747 class, 6 for the C-130 class
    EXPECT_GT(patrolling, sites / 6) << preset;
  }
}
