// A DEM that is not the ground and navigation error: the error field's statistics, a coarse DEM
// that cuts a ridge (the margin keeps the true clearance), the flight judged on the truth while
// it decides on its belief.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "rfppo/flight.hpp"
#include "rfppo/terrain_error.hpp"
#include "test_terrains.hpp"

using namespace rfppo;

TEST(TerrainError, TheRandomErrorHasItsRmsAndCorrelationLength) {
  const auto flat = test_terrains::flat(500.0, 120000.0, 200.0);
  const double sigma = 16.0, L = 2000.0;
  const Terrain noisy = perturbedTerrain(*flat, sigma, L, 7);
  double sum = 0, sq = 0, lag = 0;
  std::size_t n = 0, m = 0;
  for (double y = -55000; y <= 55000; y += 1000)
    for (double x = -55000; x <= 55000 - L; x += 1000) {
      const double e = noisy.height(x, y) - 500.0, f = noisy.height(x + L, y) - 500.0;
      sum += e, sq += e * e, ++n;
      lag += e * f, ++m;
    }
  const double mean = sum / n, rms = std::sqrt(sq / n - mean * mean);
  EXPECT_NEAR(rms, sigma, 0.12 * sigma);
  EXPECT_NEAR(lag / m / (rms * rms), std::exp(-0.5), 0.12);  // covariance sigma^2 exp(-d^2 / 2L^2)
  EXPECT_THROW(perturbedTerrain(*flat, -1.0, L, 7), std::invalid_argument);
  EXPECT_THROW(coarserTerrain(*flat, 0.5), std::invalid_argument);
}

namespace {

/// A narrow ridge 800 m high (300 m wide at its base) across flat ground at 0, x = 0.
std::shared_ptr<Terrain> ridge() {
  const std::size_t n = 1201;
  std::vector<float> h(n * n);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c) {
      const double x = -30000.0 + 50.0 * c;
      h[r * n + c] = static_cast<float>(std::max(0.0, 800.0 * (1.0 - std::abs(x) / 150.0)));
    }
  return std::make_shared<Terrain>(GridSpec{-30000, -30000, 50.0, n, n}, h, nullptr);
}

Flight flyOver(std::shared_ptr<const Terrain> truth, std::shared_ptr<const Terrain> planning, double margin) {
  Scenario s;
  s.terrain = planning;
  s.truth_terrain = truth;
  s.terrain_margin_m = margin;
  s.start = {-20000, 0, 300};
  s.goal = {20000, 0, 300};
  s.band_low_m = 250, s.band_high_m = 350;
  FlightSimulator sim(s);
  sim.run(FieldAction{}, s.stepLimit());
  return sim.flight();
}

double lowestTrueClearance(const Flight& f) {
  double lowest = INFINITY;
  for (double c : f.min_step_clearances) lowest = std::min(lowest, c);
  return lowest;
}

}  // namespace

TEST(TerrainError, TheMarginKeepsTheClearanceOverARidgeTheCoarseDemCuts) {
  const auto truth = ridge();
  const auto coarse = std::make_shared<Terrain>(coarserTerrain(*truth, 10.0));  // 500 m posts: the ridge mostly gone
  const double cut = truth->height(0.0, 0.0) - coarse->height(0.0, 0.0);
  ASSERT_GT(cut, 400.0);
  const Flight believed = flyOver(coarse, coarse, 0.0);  // what the aircraft thinks it flies
  const Flight without = flyOver(truth, coarse, 0.0);
  const Flight with = flyOver(truth, coarse, cut);
  EXPECT_GE(lowestTrueClearance(believed), AircraftConfig{}.min_clearance_m - 1.0);
  EXPECT_EQ(without.status, FlightStatus::TerrainCollision);  // planned over the cut ridge: into it
  EXPECT_EQ(with.status, FlightStatus::ReachedGoal);
  // the margin keeps it (within a few metres: the cut is measured at the crest, the coarse DEM peaks beside it)
  EXPECT_GE(lowestTrueClearance(with), AircraftConfig{}.min_clearance_m - 5.0);
  // the record's heights are the true ones: over the ridge, lower than over the planning DEM
  EXPECT_EQ(with.heights_above_ground.size(), with.positions.size());
  for (std::size_t k = 0; k < with.positions.size(); ++k)
    ASSERT_NEAR(with.heights_above_ground[k], with.positions[k].z() - truth->heightClamped(with.positions[k].x(), with.positions[k].y()), 1e-6);
}

TEST(NavigationError, TheAircraftDecidesOnItsBeliefAndIsJudgedOnTheTruth) {
  Scenario s;
  s.terrain = test_terrains::flat(0.0, 200000.0, 500.0);
  s.start = {-60000, 0, 600};
  s.goal = {60000, 0, 600};
  s.nav_horizontal_sigma_m = 5.0;
  s.nav_vertical_sigma_m = 15.0;
  s.nav_correlation_s = 30.0;
  FlightSimulator sim(s);
  double sq_h = 0, sq_v = 0;
  int n = 0;
  while (!sim.done()) {
    const Eigen::Vector3d e = sim.state().position - sim.truePosition();
    sq_h += 0.5 * (e.x() * e.x() + e.y() * e.y()), sq_v += e.z() * e.z(), ++n;
    sim.step(FieldAction{});
  }
  EXPECT_EQ(sim.status(), FlightStatus::ReachedGoal);
  EXPECT_NEAR(std::sqrt(sq_h / n), 5.0, 2.0);  // ~800 steps of a 30 s process: a loose check of the RMS
  EXPECT_NEAR(std::sqrt(sq_v / n), 15.0, 6.0);
  // the record is the truth: its last point is where the aircraft is, not where it thinks it is
  EXPECT_EQ(sim.flight().positions.back(), sim.truePosition());
  EXPECT_NE(sim.flight().positions.back(), sim.state().position);
  s.nav_vertical_sigma_m = -1.0;
  EXPECT_THROW(s.validate(), std::invalid_argument);
}
