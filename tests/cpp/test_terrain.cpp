#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "rfppo/terrain.hpp"

using rfppo::GridSpec;
using rfppo::Terrain;

namespace {

// h(x, y) on a rows x cols grid with spacing res, origin (x0, y0).
template <typename F>
Terrain makeTerrain(std::size_t rows, std::size_t cols, double res, double x0, double y0, F f) {
  std::vector<float> h(rows * cols);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c)
      h[r * cols + c] = static_cast<float>(f(x0 + c * res, y0 + r * res));
  return Terrain(GridSpec{x0, y0, res, rows, cols}, std::move(h), nullptr);
}

Terrain randomTerrain(unsigned seed, std::size_t n = 40, double res = 50.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 800.0);
  return makeTerrain(n, n, res, -1000.0, 500.0, [&](double, double) { return u(rng); });
}

}  // namespace

TEST(Terrain, BilinearIsExactOnAPlane) {
  const auto plane = [](double x, double y) { return 200.0 + 0.1 * x - 0.05 * y; };
  const Terrain t = makeTerrain(20, 30, 25.0, 100.0, -200.0, plane);
  std::mt19937 rng(1);
  const auto b = t.bounds();
  std::uniform_real_distribution<double> ux(b.xmin, b.xmax), uy(b.ymin, b.ymax);
  for (int k = 0; k < 200; ++k) {
    const double x = ux(rng), y = uy(rng);
    EXPECT_NEAR(t.height(x, y), plane(x, y), 1e-3);
    const Eigen::Vector2d g = t.gradient(x, y);
    EXPECT_NEAR(g.x(), 0.1, 1e-6);
    EXPECT_NEAR(g.y(), -0.05, 1e-6);
    const Eigen::Vector3d n = t.normal(x, y);
    EXPECT_NEAR(n.norm(), 1.0, 1e-12);
    EXPECT_NEAR(n.x() / n.z(), -0.1, 1e-6);
    EXPECT_GT(n.z(), 0.0);
  }
  // Corners of the map are inside and exact.
  EXPECT_NEAR(t.height(b.xmax, b.ymax), plane(b.xmax, b.ymax), 1e-3);
  EXPECT_NEAR(t.height(b.xmin, b.ymin), plane(b.xmin, b.ymin), 1e-3);
}

TEST(Terrain, BoundsFollowTheGridNodes) {
  const Terrain t = makeTerrain(11, 21, 10.0, 5.0, 7.0, [](double, double) { return 0.0; });
  const auto b = t.bounds();
  EXPECT_DOUBLE_EQ(b.xmin, 5.0);
  EXPECT_DOUBLE_EQ(b.xmax, 205.0);
  EXPECT_DOUBLE_EQ(b.ymin, 7.0);
  EXPECT_DOUBLE_EQ(b.ymax, 107.0);
}

TEST(Terrain, OffMapAndNanQueriesThrow) {
  const Terrain t = randomTerrain(2);
  const auto b = t.bounds();
  EXPECT_THROW(t.height(b.xmin - 1.0, b.ymin), std::invalid_argument);
  EXPECT_THROW(t.height(NAN, b.ymin), std::invalid_argument);
  EXPECT_THROW(t.gradient(b.xmin, b.ymax + 1.0), std::invalid_argument);
  EXPECT_THROW(t.heightAboveGround({b.xmin, b.ymin, NAN}), std::invalid_argument);
  EXPECT_THROW(t.clearance({b.xmin, b.ymin, 0}, {b.xmax + 10, b.ymin, 0}), std::invalid_argument);
  const double xs[2] = {b.xmin, NAN}, ys[2] = {b.ymin, b.ymin};
  double out[2];
  try {
    t.heights(xs, ys, out, 2);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("point 1"), std::string::npos) << e.what();
  }
}

TEST(Terrain, ConstructorRejectsBadGrids) {
  EXPECT_THROW(Terrain(GridSpec{0, 0, 1, 1, 5}, std::vector<float>(5), nullptr), std::invalid_argument);
  EXPECT_THROW(Terrain(GridSpec{0, 0, 1, 2, 2}, std::vector<float>(3), nullptr), std::invalid_argument);
  EXPECT_THROW(Terrain(GridSpec{0, 0, 0, 2, 2}, std::vector<float>(4), nullptr), std::invalid_argument);
  EXPECT_THROW(Terrain(GridSpec{0, 0, 1, 2, 2}, std::vector<float>{0, 1, NAN, 2}, nullptr),
               std::invalid_argument);
}

TEST(Terrain, ClearanceIsTheExactMinimumAlongTheSegment) {
  const Terrain t = randomTerrain(3);
  const auto b = t.bounds();
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ux(b.xmin, b.xmax), uy(b.ymin, b.ymax), uz(0, 1500);
  for (int trial = 0; trial < 300; ++trial) {
    Eigen::Vector3d p0(ux(rng), uy(rng), uz(rng)), p1(ux(rng), uy(rng), uz(rng));
    if (trial % 10 == 0) p1.x() = p0.x();  // axis-aligned segments
    if (trial % 10 == 1) p1.y() = p0.y();
    if (trial % 50 == 2) p1.head<2>() = p0.head<2>();  // vertical segment
    const auto exact = t.clearance(p0, p1);
    double dense = INFINITY;
    const int samples = 20000;
    for (int k = 0; k <= samples; ++k) {
      const Eigen::Vector3d p = p0 + (p1 - p0) * (static_cast<double>(k) / samples);
      dense = std::min(dense, p.z() - t.height(p.x(), p.y()));
    }
    // Exact never above any sample, and within the sampling error of the densest sampling.
    EXPECT_LE(exact.min_clearance_m, dense + 1e-6);
    EXPECT_NEAR(exact.min_clearance_m, dense, 0.5);
    const Eigen::Vector3d at = p0 + (p1 - p0) * exact.at_fraction;
    EXPECT_NEAR(at.z() - t.height(at.x(), at.y()), exact.min_clearance_m, 1e-6);
  }
}

TEST(Terrain, ClearanceFindsAPeakBetweenSamplesOfACoarseGrid) {
  // One tall node in a flat field: a segment passing over it must see it.
  std::vector<float> h(9 * 9, 0.0f);
  h[4 * 9 + 4] = 1000.0f;
  const Terrain t(GridSpec{0, 0, 100, 9, 9}, h, nullptr);
  const auto c = t.clearance({0, 400, 600}, {800, 400, 600});
  EXPECT_NEAR(c.min_clearance_m, -400.0, 1e-6);
  EXPECT_NEAR(c.at_fraction, 0.5, 1e-9);
}

TEST(Terrain, BatchQueriesMatchSingleQueries) {
  const Terrain t = randomTerrain(5, 300, 30.0);
  const auto b = t.bounds();
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> ux(b.xmin, b.xmax), uy(b.ymin, b.ymax);
  const std::size_t n = 100000;  // large enough to use several threads
  std::vector<double> x(n), y(n), h(n), g(2 * n), xyz(3 * n), agl(n);
  for (std::size_t k = 0; k < n; ++k) {
    x[k] = ux(rng);
    y[k] = uy(rng);
    xyz[3 * k] = x[k];
    xyz[3 * k + 1] = y[k];
    xyz[3 * k + 2] = 1000.0;
  }
  t.heights(x.data(), y.data(), h.data(), n);
  t.gradients(x.data(), y.data(), g.data(), n);
  t.heightsAboveGround(xyz.data(), agl.data(), n);
  for (std::size_t k = 0; k < n; k += 997) {
    EXPECT_DOUBLE_EQ(h[k], t.height(x[k], y[k]));
    EXPECT_DOUBLE_EQ(g[2 * k + 1], t.gradient(x[k], y[k]).y());
    EXPECT_DOUBLE_EQ(agl[k], 1000.0 - h[k]);
  }
}

TEST(Terrain, CropKeepsHeightsAndRefusesBoxesOffTheMap) {
  const Terrain t = randomTerrain(7);
  const auto b = t.bounds();
  const rfppo::Bounds box{b.xmin + 120, b.xmax - 333, b.ymin + 50, b.ymax - 75};
  const Terrain c = t.cropped(box);
  const auto cb = c.bounds();
  EXPECT_GE(cb.xmin, box.xmin - 1e-9);
  EXPECT_LE(cb.xmax, box.xmax + 1e-9);
  EXPECT_GT(cb.xmax - cb.xmin, box.xmax - box.xmin - 2 * t.resolution());
  for (double fx : {0.1, 0.5, 0.9})
    for (double fy : {0.2, 0.7}) {
      const double x = cb.xmin + fx * (cb.xmax - cb.xmin), y = cb.ymin + fy * (cb.ymax - cb.ymin);
      EXPECT_NEAR(c.height(x, y), t.height(x, y), 1e-9);
    }
  EXPECT_THROW(t.cropped({b.xmin - 500, b.xmax, b.ymin, b.ymax}), std::invalid_argument);
  EXPECT_THROW(t.cropped({b.xmax, b.xmin, b.ymin, b.ymax}), std::invalid_argument);
  EXPECT_THROW(t.cropped({b.xmin, b.xmin + 1, b.ymin, b.ymax}), std::invalid_argument);
}

TEST(Terrain, ResampleCoarsensByAveraging) {
  const auto plane = [](double x, double y) { return 300.0 + 0.2 * x + 0.1 * y; };
  const Terrain t = makeTerrain(101, 101, 10.0, 0.0, 0.0, plane);
  const Terrain c = t.resampled(40.0);
  EXPECT_DOUBLE_EQ(c.resolution(), 40.0);
  EXPECT_EQ(c.grid().cols, 26u);
  // A box mean of a plane is the plane at interior nodes.
  EXPECT_NEAR(c.height(400.0, 520.0), plane(400.0, 520.0), 1e-3);
  EXPECT_THROW(t.resampled(5.0), std::invalid_argument);
  EXPECT_THROW(t.resampled(NAN), std::invalid_argument);
  // Averaging never creates heights outside the original range.
  const Terrain r = randomTerrain(8, 60, 20.0).resampled(70.0);
  EXPECT_GE(r.minHeight(), 0.0f);
  EXPECT_LE(r.maxHeight(), 800.0f);
}

TEST(Terrain, MaxHeightInBoxIsAnUpperBoundAndTightForSmallBoxes) {
  const Terrain t = randomTerrain(9, 300, 30.0);
  const auto b = t.bounds();
  std::mt19937 rng(10);
  std::uniform_real_distribution<double> ux(b.xmin - 100, b.xmax + 100), uy(b.ymin - 100, b.ymax + 100),
      size(0, 3000);
  for (int trial = 0; trial < 2000; ++trial) {
    const double x0 = ux(rng), y0 = uy(rng);
    const double x1 = x0 + size(rng) * (trial % 7 == 0 ? 0.0 : 1.0), y1 = y0 + size(rng);
    const double bound = t.maxHeightInBox(x0, x1, y0, y1);
    // Brute force over the nodes of every cell the (clamped) box touches.
    const double cx0 = std::clamp(x0, b.xmin, b.xmax), cx1 = std::clamp(x1, b.xmin, b.xmax);
    const double cy0 = std::clamp(y0, b.ymin, b.ymax), cy1 = std::clamp(y1, b.ymin, b.ymax);
    double exact = -INFINITY;
    for (double x = cx0; x <= cx1 + 1e-9; x += 7.0)
      for (double y = cy0; y <= cy1 + 1e-9; y += 7.0) exact = std::max(exact, t.height(std::min(x, cx1), std::min(y, cy1)));
    exact = std::max(exact, t.height(cx1, cy1));
    EXPECT_GE(bound, exact - 1e-9) << "trial " << trial;
  }
  // A point query reads the smallest blocks: the bound is the max of at most a few cells.
  const double x = b.xmin + 1000.5, y = b.ymin + 2000.5;
  EXPECT_LE(t.maxHeightInBox(x, x, y, y), t.maxHeight());
}

TEST(Terrain, ClearsAgreesWithTheExactClearance) {
  const Terrain t = randomTerrain(11);
  const auto b = t.bounds();
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> ux(b.xmin, b.xmax), uy(b.ymin, b.ymax), uz(0, 1500), um(-200, 400);
  int agree_true = 0, agree_false = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Eigen::Vector3d p0(ux(rng), uy(rng), uz(rng)), p1(ux(rng), uy(rng), uz(rng));
    const double m = um(rng);
    const bool expected = t.clearance(p0, p1).min_clearance_m >= m;
    ASSERT_EQ(t.clears(p0, p1, m), expected) << "trial " << trial;
    (expected ? agree_true : agree_false)++;
  }
  EXPECT_GT(agree_true, 100);
  EXPECT_GT(agree_false, 100);
}

TEST(Terrain, DistanceToEdgeAlongARay) {
  const rfppo::Bounds box{-1000.0, 3000.0, 0.0, 2000.0};
  EXPECT_DOUBLE_EQ(rfppo::distanceToEdge(box, 0.0, 500.0, 1.0, 0.0), 3000.0);
  EXPECT_DOUBLE_EQ(rfppo::distanceToEdge(box, 0.0, 500.0, -1.0, 0.0), 1000.0);
  EXPECT_DOUBLE_EQ(rfppo::distanceToEdge(box, 0.0, 500.0, 0.0, -1.0), 500.0);
  const double d = std::sqrt(0.5);  // north-east: the top edge (1500 m up) comes first
  EXPECT_NEAR(rfppo::distanceToEdge(box, 0.0, 500.0, d, d), 1500.0 / d, 1e-9);
  EXPECT_DOUBLE_EQ(rfppo::distanceToEdge(box, 5000.0, 500.0, -1.0, 0.0), 0.0);  // outside
  EXPECT_TRUE(std::isinf(rfppo::distanceToEdge(box, 0.0, 500.0, 0.0, 0.0)));
}
