// Radar sites as mission data: the lowest visible altitude, the coverage raster against the exact
// line of sight, the shared cache, detections and perception in a flight, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "rfppo/flight.hpp"
#include "rfppo/observation.hpp"
#include "rfppo/radar.hpp"
#include "rfppo/radar_coverage.hpp"
#include "rfppo/site_corridor.hpp"
#include "test_terrains.hpp"

using namespace rfppo;

namespace {

/// Rugged hills on a 100 m grid (60 km square): ridges at several scales, so masking is common.
std::shared_ptr<Terrain> rugged() {
  const std::size_t n = 601;
  std::vector<float> h(n * n);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c)
      h[r * n + c] = static_cast<float>(800.0 + 500.0 * std::sin(r * 0.031) * std::cos(c * 0.027) +
                                        150.0 * std::sin(r * 0.17 + c * 0.11) + 40.0 * std::cos(r * 0.9 - c * 0.7));
  return std::make_shared<Terrain>(GridSpec{-30000, -30000, 100.0, n, n}, h, nullptr);
}

/// Flat ground at 0 (200 km square) and a route along y = 0 from x = -half to x = half, 500 m up.
Scenario flatRoute(double half_m) {
  Scenario s;
  s.terrain = test_terrains::flat(0.0, 200000.0, 500.0);
  s.start = {-half_m, 0.0, 500.0};
  s.goal = {half_m, 0.0, 500.0};
  return s;
}

}  // namespace

TEST(RadarSite, LowestVisibleAltitudeIsWhereTheExactLineOfSightStartsToClear) {
  const auto terrain = rugged();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> xy(-25000.0, 25000.0);
  const Eigen::Vector3d antenna(1000.0, -2000.0, terrain->height(1000.0, -2000.0) + 15.0);
  int masked = 0;
  for (int k = 0; k < 400; ++k) {
    const double x = xy(rng), y = xy(rng);
    const double z = terrain->lowestVisibleAltitude(antenna, x, y);
    const double ground = terrain->height(x, y);
    ASSERT_GE(z, ground - 1e-6);
    EXPECT_TRUE(terrain->clears(antenna, {x, y, z + 0.01}, 0.0)) << x << " " << y;
    if (z - 0.5 > ground) {
      ++masked;
      EXPECT_FALSE(terrain->clears(antenna, {x, y, z - 0.5}, 0.0)) << x << " " << y;
    }
  }
  EXPECT_GT(masked, 100);  // the terrain does mask: the test above is not vacuous
}

TEST(RadarSite, BehindAWallTheShadowFollowsTheLineOverItsTop) {
  // Flat ground at 0 with a wall 300 m high along x = 0; antenna 15 m up at x = -5 km.
  const double res = 50.0;
  const std::size_t n = 401;
  std::vector<float> h(n * n, 0.0f);
  for (std::size_t r = 0; r < n; ++r) h[r * n + 200] = 300.0f;
  const Terrain t(GridSpec{-10000, -10000, res, n, n}, h, nullptr);
  const Eigen::Vector3d antenna(-5000.0, 0.0, 15.0);
  for (double x : {2000.0, 5000.0, 9000.0}) {
    const double expected = 15.0 + (300.0 - 15.0) * (x + 5000.0) / 5000.0;  // the line over the crest
    EXPECT_NEAR(t.lowestVisibleAltitude(antenna, x, 0.0), expected, 1e-6) << x;
  }
  EXPECT_NEAR(t.lowestVisibleAltitude(antenna, -2000.0, 0.0), 0.0, 1e-9);  // in front of the wall: the ground
  const auto flat = test_terrains::flat(200.0, 20000.0, 100.0);
  EXPECT_NEAR(flat->lowestVisibleAltitude({0, 0, 215}, 7000.0, -3000.0), 200.0, 1e-9);
}

TEST(RadarSite, TheRasterAgreesWithTheExactLineOfSightAndErrsTowardSeen) {
  const auto terrain = rugged();
  RadarSite site;
  site.position_m = {-3000.0, 4000.0};
  site.range_m = 25000.0;
  const RadarCoverage coverage(*terrain, site);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0), agl(50.0, 1200.0);
  int agree = 0, raster_hidden_exact_seen = 0, seen = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {  // uniform over the range's disk (on the map)
    const double rho = site.range_m * std::sqrt(unit(rng)), phi = 2.0 * M_PI * unit(rng);
    const double x = std::clamp(site.position_m.x() + rho * std::cos(phi), -30000.0, 30000.0);
    const double y = std::clamp(site.position_m.y() + rho * std::sin(phi), -30000.0, 30000.0);
    const Eigen::Vector3d p(x, y, terrain->height(x, y) + agl(rng));
    const bool exact = radarSees(*terrain, coverage.antenna(), site.range_m, p);
    const bool raster = coverage.sees(p);
    ASSERT_EQ(coverage.seesExactly(*terrain, p), exact);
    agree += exact == raster;
    seen += exact;
    raster_hidden_exact_seen += exact && !raster;
  }
  EXPECT_GT(seen, n / 10);
  EXPECT_LT(seen, n * 9 / 10);  // both answers are common: agreement is not vacuous
  EXPECT_GE(agree, n * 99 / 100) << "agreement " << agree << " of " << n;
  std::printf("raster vs exact: %d of %d agree, %d raster-hidden exact-seen, %d seen\n", agree, n,
              raster_hidden_exact_seen, seen);
  EXPECT_LE(raster_hidden_exact_seen, n / 2000) << raster_hidden_exact_seen;
  // Beyond the range nothing is seen, however high.
  EXPECT_FALSE(coverage.sees({-3000.0 + 25100.0, 4000.0, 5000.0}));
}

TEST(RadarSite, TheCacheBuildsEachSiteOnceAndTellsTerrainsApart) {
  const auto terrain = rugged();
  RadarSite site;
  site.position_m = {500.0, 500.0};
  site.range_m = 8000.0;
  const std::size_t before = coverageBuilds();
  const auto a = sharedCoverage(terrain, site);
  const auto b = sharedCoverage(terrain, site);
  EXPECT_EQ(a.get(), b.get());
  EXPECT_EQ(coverageBuilds(), before + 1);
  RadarSite taller = site;
  taller.mast_m = 30.0;
  EXPECT_NE(sharedCoverage(terrain, taller).get(), a.get());
  const auto other = rugged();  // the same heights, another terrain object
  EXPECT_NE(sharedCoverage(other, site).get(), a.get());
  EXPECT_EQ(coverageBuilds(), before + 3);
}

TEST(RadarSite, AFlightCountsKnownSitesAndPerceivesAnUnknownOneOnlyInRange) {
  Scenario s = flatRoute(60000.0);
  const auto& terrain = s.terrain;
  s.perception.dropout_probability = 0.0;
  RadarSite known, unknown;
  known.position_m = {-60000.0, 5000.0};
  known.range_m = 20000.0;
  unknown.position_m = {30000.0, 0.0};
  unknown.range_m = 20000.0;
  unknown.known = false;
  s.radar_sites = {known, unknown};
  FlightSimulator sim(s, true);
  EXPECT_TRUE(sim.siteKnown(0));
  EXPECT_FALSE(sim.siteKnown(1));
  EXPECT_EQ(sim.knownDetections(), 1);
  EXPECT_EQ(sim.detections(), 1);
  bool came_in_range = false;
  while (!sim.done()) {
    sim.step({});
    const double d = (sim.siteCoverages()[1]->antenna() - sim.state().position).norm();
    came_in_range = came_in_range || d <= s.perception.sensor_range_m;
    ASSERT_EQ(sim.siteKnown(1), came_in_range) << d;  // known from the first step in range, and then for good
  }
  EXPECT_TRUE(sim.siteKnown(1));
  const FlightMetrics m = computeMetrics(sim.flight(), s);
  // Flat ground: a site sees everything within its range. Seen by the known one for 20 km of 120,
  // by the unknown one for 40 km: exposure 60 of 120 km, known exposure 20 of 120 km.
  EXPECT_NEAR(m.exposure_known_frac, 20.0 / 118.5, 0.03);
  EXPECT_NEAR(m.exposure_frac, 60.0 / 118.5, 0.03);
}

TEST(RadarSite, BadSitesAreRefusedNamingTheValue) {
  const auto terrain = rugged();
  RadarSite off;
  off.position_m = {1e6, 0.0};
  try {
    off.validate(*terrain, "radar site 2");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("radar site 2 (1e+06, 0) lies outside"), std::string::npos) << e.what();
  }
  RadarSite nan_site;
  nan_site.position_m = {NAN, 0.0};
  EXPECT_THROW(nan_site.validate(*terrain), std::invalid_argument);
  RadarSite negative;
  negative.range_m = -5.0;
  try {
    negative.validate(*terrain);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("range_m"), std::string::npos) << e.what();
  }
  RadarSite mast;
  mast.mast_m = -1.0;
  EXPECT_THROW(mast.validate(*terrain), std::invalid_argument);
  Scenario s;
  s.terrain = terrain;
  s.start = {-20000.0, 0.0, 3000.0};
  s.goal = {20000.0, 0.0, 3000.0};
  s.radar_sites = {RadarSite{}, off};
  try {
    s.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("radar site 1"), std::string::npos) << e.what();
  }
}

TEST(RadarSite, AnUnknownSiteNeverEntersTheObservationBeforeItIsPerceived) {
  Scenario s = flatRoute(60000.0);
  const auto& terrain = s.terrain;
  s.perception.dropout_probability = 0.3;  // dropouts delay the perception, never advance it
  EnvConfig config;
  config.site_observation = true;
  std::size_t start = 0, size = 0;
  for (const ObservationBlock& b : observationLayout(config))
    if (b.name == "radar_sites") start = b.start, size = b.size;
  ASSERT_EQ(size, 17u);
  const float previous[4] = {0, 0, 0, 0};
  std::vector<float> with(config.observationSize()), without(config.observationSize());
  Scenario plain = s;
  RadarSite unknown;
  unknown.position_m = {-20000.0, 2000.0};
  unknown.known = false;
  s.radar_sites = {unknown};
  FlightSimulator sim(s, false), reference(plain, false);
  bool perceived = false;
  int steps = 0;
  while (!sim.done() && steps < 400) {
    buildObservation(sim, config, 120000.0, previous, with.data());
    buildObservation(reference, config, 120000.0, previous, without.data());
    const bool same = std::equal(with.begin() + start, with.begin() + start + size, without.begin() + start);
    if (!sim.siteKnown(0)) {
      ASSERT_TRUE(same) << "step " << steps;  // the site is in flight, but not in the observation
    } else {
      if (!perceived)  // the first step it is known: within the sensor range
        EXPECT_LE((sim.siteCoverages()[0]->antenna() - sim.state().position).norm(), s.perception.sensor_range_m);
      perceived = true;
      EXPECT_FALSE(same) << "step " << steps;
    }
    sim.step({});
    reference.step({});
    ++steps;
  }
  EXPECT_TRUE(perceived);
}

TEST(RadarSite, AKnownSiteFillsTheNearestSlotAndTheMargins) {
  Scenario s = flatRoute(60000.0);
  const auto& terrain = s.terrain;
  RadarSite ahead;
  ahead.position_m = {-40000.0, 0.0};  // 20 km dead ahead, 40 km range: flat ground is all seen
  s.radar_sites = {ahead};
  EnvConfig config;
  config.site_observation = true;
  const auto layout = observationLayout(config);
  const ObservationBlock& b = *std::find_if(layout.begin(), layout.end(), [](const ObservationBlock& x) { return x.name == "radar_sites"; });
  ASSERT_EQ(b.size, 17u);
  FlightSimulator sim(s, false);
  std::vector<float> obs(config.observationSize());
  const float previous[4] = {0, 0, 0, 0};
  buildObservation(sim, config, 120000.0, previous, obs.data());
  const float* o = obs.data() + b.start;
  EXPECT_FLOAT_EQ(o[0], -1.0f);  // 500 m inside the coverage (flat ground: seen down to it) / 500 m
  EXPECT_NEAR(o[1], 1.0 / 3.0, 1e-6);
  for (int k = 2; k < 11; ++k) EXPECT_LT(o[k], 0.0f) << k;  // every probe ahead is seen too
  EXPECT_NEAR(o[11], 0.0, 1e-6);                          // bearing: dead ahead (sin 0, cos 1)
  EXPECT_NEAR(o[12], 1.0, 1e-6);
  EXPECT_NEAR(o[13], 0.5, 1e-6);                          // 20 of 40 km
  EXPECT_EQ(o[16], 2.0f);                                 // the second slot empty
  EXPECT_NEAR(sim.knownCoverageDepth(), 500.0, 1e-6);
}

TEST(SiteCorridor, BendsOutOfAKnownSitesRangeWithinTheLengthBudget) {
  // Flat ground sees everything in range: the corridor can only hide by leaving the range. A site 30 km
  // north of the middle of a 100 km route, 34 km range: the straight line is seen for 32 km of it.
  Scenario s = flatRoute(50000.0);
  const auto& terrain = s.terrain;
  RadarSite site;
  site.position_m = {0.0, 30000.0};
  site.range_m = 34000.0;
  s.radar_sites = {site};
  const auto known = sharedCoverages(terrain, s.radar_sites);
  const SiteCorridorConfig config;
  const std::vector<Eigen::Vector3d> c = knownSiteCorridor(s, known, config);
  ASSERT_EQ(c.size(), 101u);
  EXPECT_NEAR((c.front() - s.start).head<2>().norm(), 0.0, 1e-6);
  EXPECT_NEAR((c.back() - s.goal).head<2>().norm(), 0.0, 1e-6);
  double length = 0.0;
  int seen = 0, seen_straight = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (i > 0) length += (c[i] - c[i - 1]).head<2>().norm();
    seen += known[0]->sees({c[i].x(), c[i].y(), 450.0});
    seen_straight += known[0]->sees({-50000.0 + 1000.0 * static_cast<double>(i), 0.0, 450.0});
  }
  EXPECT_LE(length, config.max_length_factor * 100000.0 + 1e-6);
  EXPECT_GT(seen_straight, 25);
  EXPECT_LT(seen, seen_straight / 2) << seen << " of " << seen_straight;
  for (const Eigen::Vector3d& p : c) EXPECT_LE(p.y(), 1e-6);  // away from the site, never toward it
  // The field aims ahead along it, and at the goal without one.
  s.corridor = c;
  const Eigen::Vector3d aim = fieldAttractor(s, {-20000.0, -3000.0, 500.0});
  EXPECT_NEAR(aim.x(), -20000.0 + s.corridor_lookahead_m, 1000.0);
  EXPECT_LT(aim.y(), 0.0);
  EXPECT_EQ(fieldAttractor(s, {49000.0, 0.0, 500.0}), s.goal);
  s.corridor.clear();
  EXPECT_EQ(fieldAttractor(s, {-20000.0, -3000.0, 500.0}), s.goal);
  // An unknown site is not planned around: no corridor.
  s.radar_sites[0].known = false;
  s.site_corridor = true;
  FlightSimulator sim(s, false);
  EXPECT_TRUE(sim.scenario().corridor.empty());
}

TEST(SiteCorridor, TheFieldLeavesTheCorridorOnlyForAThreatInTheWay) {
  // A corridor bent 6 km south of a 100 km route (hand-made), the aircraft on it at x = -20 km.
  Scenario s = flatRoute(50000.0);
  for (int i = 0; i <= 100; ++i) s.corridor.emplace_back(-50000.0 + 1000.0 * i, i > 5 && i < 95 ? -6000.0 : 0.0, 500.0);
  const Eigen::Vector3d p(-20000.0, -6000.0, 500.0);
  const Eigen::Vector3d on_corridor = fieldAttractor(s, p);
  ASSERT_NEAR(on_corridor.y(), -6000.0, 1e-9);
  ThreatSample threat;
  threat.semi_axes = {3000.0, 3000.0, 3000.0};
  // Beside the aircraft, 5 km north: near it, but not between it and the point 1.5 km ahead.
  threat.center = {-20000.0, -1000.0, 500.0};
  s.corridor_threat_rule = 1;
  EXPECT_EQ(fieldAttractor(s, p, {threat}), on_corridor);
  s.corridor_threat_rule = 0;  // the earlier rule: any threat this near sends the field to the goal
  EXPECT_EQ(fieldAttractor(s, p, {threat}), s.goal);
  // Ahead on the corridor: in the way under either rule.
  threat.center = {-19000.0, -6500.0, 500.0};
  s.corridor_threat_rule = 1;
  EXPECT_EQ(fieldAttractor(s, p, {threat}), s.goal);
}
