// The valley corridor (rfppo/terrain_corridor.hpp, docs/model.md 2.5).
#include <gtest/gtest.h>

#include <cmath>

#include "rfppo/flight.hpp"
#include "rfppo/lowest_profile.hpp"
#include "rfppo/scenario.hpp"
#include "rfppo/site_corridor.hpp"
#include "rfppo/terrain_corridor.hpp"

using namespace rfppo;

namespace {

/// Flat ground at 0 m crossed by a 1500 m ridge 4 km thick along x = 0, with a gap at ground level
/// from y = 4 km to y = 8 km; 500 m cells on 200 km x 200 km.
std::shared_ptr<Terrain> ridgeWithAGap() {
  const std::size_t n = 401;
  const double half = 100000.0, res = 500.0;
  std::vector<float> h(n * n, 0.0f);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c) {
      const double x = -half + res * static_cast<double>(c), y = -half + res * static_cast<double>(r);
      if (std::abs(x) <= 2000.0 && !(y >= 4000.0 && y <= 8000.0)) h[r * n + c] = 1500.0;
    }
  return std::make_shared<Terrain>(GridSpec{-half, -half, res, n, n}, h, nullptr);
}

Scenario acrossTheRidge(std::shared_ptr<const Terrain> terrain) {
  Scenario s;
  s.terrain = std::move(terrain);
  s.aircraft = aircraftPreset("medium-transport");
  s.start = {-40000.0, 0.0, 500.0};
  s.goal = {40000.0, 0.0, 500.0};
  return s;
}

/// Mean height above the ground of the lowest profile keeping 450 m along a polyline (100 m steps).
double meanLowestProfileHeight(const Terrain& t, const std::vector<Eigen::Vector2d>& track, const AircraftConfig& a) {
  std::vector<double> ground, distance;
  double d = 0.0;
  for (std::size_t i = 0; i + 1 < track.size(); ++i) {
    const double len = (track[i + 1] - track[i]).norm();
    for (double u = 0.0; u < len; u += 100.0) {
      const Eigen::Vector2d p = track[i] + (u / len) * (track[i + 1] - track[i]);
      ground.push_back(t.height(p.x(), p.y()));
      distance.push_back(d + u);
    }
    d += len;
  }
  const std::vector<double> z = lowestProfile(ground, distance, 450.0, a);
  double sum = 0.0;
  for (std::size_t i = 0; i < z.size(); ++i) sum += z[i] - ground[i];
  return sum / static_cast<double>(z.size());
}

}  // namespace

TEST(TerrainCorridor, PassesARidgeThroughItsGapWithinTheLengthBudget) {
  const Scenario s = acrossTheRidge(ridgeWithAGap());
  const TerrainCorridorConfig config;
  const std::vector<Eigen::Vector3d> c = lowestTerrainCorridor(s, config);
  ASSERT_EQ(c.size(), 81u);  // a point per 1 km station
  EXPECT_NEAR((c.front() - s.start).head<2>().norm(), 0.0, 1e-6);
  EXPECT_NEAR((c.back() - s.goal).head<2>().norm(), 0.0, 1e-6);
  std::vector<Eigen::Vector2d> track;
  double length = 0.0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    track.push_back(c[i].head<2>());
    if (i > 0) length += (c[i] - c[i - 1]).head<2>().norm();
    if (std::abs(c[i].x()) <= 2000.0) {  // on the ridge's stations: in the gap
      EXPECT_GT(c[i].y(), 4000.0) << c[i].x();
      EXPECT_LT(c[i].y(), 8000.0) << c[i].x();
    }
  }
  EXPECT_LE(length, config.max_length_factor * 80000.0);
  const double corridor = meanLowestProfileHeight(*s.terrain, track, s.aircraft);
  const double straight = meanLowestProfileHeight(*s.terrain, {s.start.head<2>(), s.goal.head<2>()}, s.aircraft);
  EXPECT_NEAR(corridor, 450.0, 1.0);  // the gap is at ground level: the floor all the way
  EXPECT_GT(straight, corridor + 150.0) << straight;  // 647 m: the climb over the ridge and the descent after
}

TEST(TerrainCorridor, IsEmptyWhereLeavingTheLineBuysNoHeight) {
  Scenario s = acrossTheRidge(std::make_shared<Terrain>(GridSpec{-100000.0, -100000.0, 500.0, 401, 401},
                                                        std::vector<float>(401 * 401, 300.0f), nullptr));
  EXPECT_TRUE(lowestTerrainCorridor(s).empty());
  // Nor through a gap too narrow to be worth it: min_gain_m above what the gap gives on average.
  s.terrain = ridgeWithAGap();
  TerrainCorridorConfig config;
  config.min_gain_m = 1000.0;
  EXPECT_TRUE(lowestTerrainCorridor(s, config).empty());
}

TEST(TerrainCorridor, TheFlightFollowsItThroughTheGap) {
  Scenario s = acrossTheRidge(ridgeWithAGap());
  s.terrain_corridor = true;
  s.validate();
  FlightSimulator sim(s, true);
  ASSERT_FALSE(sim.scenario().corridor.empty());
  // The field's attractor lies on the corridor, the look-ahead past the aircraft.
  const std::vector<Eigen::Vector3d>& c = sim.scenario().corridor;
  const Eigen::Vector3d aim = fieldAttractor(sim.scenario(), {-20000.0, 0.0, 500.0});
  const double u = (aim.x() - c.front().x()) / 1000.0;
  const auto i = static_cast<std::size_t>(std::floor(u));
  EXPECT_NEAR(aim.y(), c[i].y() + (u - i) * (c[i + 1].y() - c[i].y()), 1e-6);  // between its stations
  while (!sim.done()) sim.step(FieldAction{});
  EXPECT_EQ(sim.status(), FlightStatus::ReachedGoal);
  double highest = -INFINITY;
  for (const Eigen::Vector3d& p : sim.flight().positions) highest = std::max(highest, p.z());
  EXPECT_LT(highest, 1500.0 + 150.0);  // never over the ridge, which the straight line crosses
}

TEST(TerrainCorridor, IsExclusiveWithTheSiteCorridor) {
  Scenario s = acrossTheRidge(ridgeWithAGap());
  s.terrain_corridor = true;
  s.site_corridor = true;
  EXPECT_THROW(s.validate(), std::invalid_argument);
}

TEST(TerrainCorridor, AGridTooLargeToPlanIsRefusedByName) {
  // 1900 km over a 2000 km flat square within twice the line's length: 1901 stations x 6581 offsets.
  Scenario s;
  s.terrain = std::make_shared<Terrain>(GridSpec{-1000000.0, -1000000.0, 5000.0, 401, 401},
                                        std::vector<float>(401 * 401, 100.0f), nullptr);
  s.aircraft = aircraftPreset("medium-transport");
  s.start = {-950000.0, 0.0, 600.0};
  s.goal = {950000.0, 0.0, 600.0};
  TerrainCorridorConfig config;
  config.max_length_factor = 2.0;
  try {
    lowestTerrainCorridor(s, config);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("too large"), std::string::npos) << e.what();
  }
  config.max_length_factor = 1.02;  // the same line in a narrow ellipse: planned (flat: no gain, empty)
  EXPECT_TRUE(lowestTerrainCorridor(s, config).empty());
}
