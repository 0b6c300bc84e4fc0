#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>

#include "rfppo/dem.hpp"
#include "rfppo/errors.hpp"

namespace fs = std::filesystem;

namespace {

constexpr int kHgtSize = 1201;  // SRTM3 tile: 1201 x 1201, row 0 north, 3" spacing

// A smooth synthetic surface in lon/lat (degrees), metres.
double smoothHeight(double lon, double lat) {
  return 1500.0 + 600.0 * std::sin(lon * 9.0) * std::cos(lat * 7.0);
}

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("rfppo_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
             "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

// Writes an SRTM3 .hgt tile whose SW corner is (lon0, lat0); heights from f(lon, lat), or a
// void (-32768) where is_void(row, col) holds.
void writeHgt(const std::string& path, int lon0, int lat0,
              const std::function<double(double, double)>& f,
              const std::function<bool(int, int)>& is_void = nullptr,
              std::size_t truncate_to = 0) {
  std::vector<unsigned char> bytes(2u * kHgtSize * kHgtSize);
  for (int r = 0; r < kHgtSize; ++r)
    for (int c = 0; c < kHgtSize; ++c) {
      const double lat = lat0 + 1.0 - r / 1200.0, lon = lon0 + c / 1200.0;
      const int16_t v = (is_void && is_void(r, c))
                            ? static_cast<int16_t>(-32768)
                            : static_cast<int16_t>(std::lround(f(lon, lat)));
      const auto u = static_cast<uint16_t>(v);
      const std::size_t k = 2u * (static_cast<std::size_t>(r) * kHgtSize + c);
      bytes[k] = static_cast<unsigned char>(u >> 8);  // big-endian
      bytes[k + 1] = static_cast<unsigned char>(u & 0xff);
    }
  if (truncate_to) bytes.resize(truncate_to);
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                              static_cast<std::streamsize>(bytes.size()));
}

double heightAtLonLat(const rfppo::Terrain& t, double lon, double lat) {
  double x, y;
  t.frame()->toXY(&lon, &lat, &x, &y, 1);
  return t.height(x, y);
}

}  // namespace

TEST(Dem, LoadsAnSrtmTileIntoALocalMetricFrame) {
  TempDir dir;
  const std::string path = dir.file("N10E020.hgt");
  writeHgt(path, 20, 10, smoothHeight);
  rfppo::DemLoadReport report;
  const rfppo::Terrain t = rfppo::loadDem({path}, {}, &report);
  EXPECT_TRUE(report.reprojected);
  EXPECT_EQ(report.void_cells, 0u);
  // 3" at 10.5 N is about 91 m east-west and 92 m north-south: native spacing is the finer.
  EXPECT_NEAR(t.resolution(), 91.2, 0.5);
  const auto b = t.bounds();
  EXPECT_NEAR(b.xmax - b.xmin, 109.4e3, 1.5e3);  // ~1 degree of longitude at 10.5 N
  EXPECT_NEAR(b.ymax - b.ymin, 110.6e3, 1.5e3);
  // The frame is centred on the tile.
  EXPECT_NEAR(0.5 * (b.xmin + b.xmax), 0.0, 200.0);
  for (double lon : {20.1, 20.5, 20.93})
    for (double lat : {10.07, 10.5, 10.91})
      EXPECT_NEAR(heightAtLonLat(t, lon, lat), smoothHeight(lon, lat), 2.0)
          << "at " << lon << ", " << lat;
}

TEST(Dem, FillsVoidsByInterpolation) {
  TempDir dir;
  const std::string path = dir.file("N10E020.hgt");
  // A 21 x 21 void block around row 600, col 600 (lon 20.5, lat 10.5).
  writeHgt(path, 20, 10, smoothHeight,
           [](int r, int c) { return std::abs(r - 600) <= 10 && std::abs(c - 600) <= 10; });
  rfppo::DemLoadReport report;
  const rfppo::Terrain t = rfppo::loadDem({path}, {}, &report);
  EXPECT_EQ(report.void_cells, 21u * 21u);
  EXPECT_NEAR(heightAtLonLat(t, 20.5, 10.5), smoothHeight(20.5, 10.5), 30.0);
  EXPECT_GT(t.minHeight(), 800.0f);  // no -32768 left anywhere
}

TEST(Dem, RefusesAMostlyVoidRaster) {
  TempDir dir;
  const std::string path = dir.file("N10E020.hgt");
  writeHgt(path, 20, 10, smoothHeight, [](int r, int) { return r < 1000; });
  try {
    rfppo::loadDem({path});
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("void"), std::string::npos) << e.what();
  }
  writeHgt(path, 20, 10, smoothHeight, [](int, int) { return true; });
  EXPECT_THROW(rfppo::loadDem({path}), std::invalid_argument);
}

TEST(Dem, MosaicsTilesThatShareAnEdgeRow) {
  TempDir dir;
  const std::string north = dir.file("N11E020.hgt"), south = dir.file("N10E020.hgt");
  writeHgt(north, 20, 11, smoothHeight);
  writeHgt(south, 20, 10, smoothHeight);
  const rfppo::Terrain t = rfppo::loadDem({north, south});
  const auto b = t.bounds();
  EXPECT_NEAR(b.ymax - b.ymin, 221.2e3, 2e3);
  for (double lat : {10.3, 10.999, 11.0, 11.001, 11.7})
    EXPECT_NEAR(heightAtLonLat(t, 20.4, lat), smoothHeight(20.4, lat), 2.0) << lat;
}

TEST(Dem, CropsToALonLatBoxAndRefusesBoxesOffTheRaster) {
  TempDir dir;
  const std::string path = dir.file("N10E020.hgt");
  writeHgt(path, 20, 10, smoothHeight);
  rfppo::DemLoadConfig config;
  config.crop = rfppo::LonLatBox{20.2, 20.4, 10.1, 10.3};
  const rfppo::Terrain t = rfppo::loadDem({path}, config);
  const auto b = t.bounds();
  EXPECT_NEAR(b.xmax - b.xmin, 0.2 * 109.4e3, 600.0);
  EXPECT_NEAR(b.ymax - b.ymin, 0.2 * 110.6e3, 600.0);
  EXPECT_NEAR(heightAtLonLat(t, 20.3, 10.2), smoothHeight(20.3, 10.2), 2.0);
  config.crop = rfppo::LonLatBox{20.9, 21.2, 10.1, 10.3};
  EXPECT_THROW(rfppo::loadDem({path}, config), std::invalid_argument);
  config.crop = rfppo::LonLatBox{20.4, 20.2, 10.1, 10.3};
  EXPECT_THROW(rfppo::loadDem({path}, config), std::invalid_argument);
}

TEST(Dem, CoarserResolutionOnRequest) {
  TempDir dir;
  const std::string path = dir.file("N10E020.hgt");
  writeHgt(path, 20, 10, smoothHeight);
  rfppo::DemLoadConfig config;
  config.resolution_m = 500.0;
  const rfppo::Terrain t = rfppo::loadDem({path}, config);
  EXPECT_DOUBLE_EQ(t.resolution(), 500.0);
  EXPECT_NEAR(heightAtLonLat(t, 20.5, 10.5), smoothHeight(20.5, 10.5), 15.0);
}

TEST(Dem, BadFilesGiveClearErrors) {
  TempDir dir;
  EXPECT_THROW(rfppo::loadDem({dir.file("missing.hgt")}), rfppo::FileNotFound);
  const std::string text = dir.file("notes.tif");
  std::ofstream(text) << "this is not a raster\n";
  try {
    rfppo::loadDem({text});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("notes.tif"), std::string::npos) << e.what();
  }
  const std::string truncated = dir.file("N10E020.hgt");
  writeHgt(truncated, 20, 10, smoothHeight, nullptr, 1000000);
  EXPECT_THROW(rfppo::loadDem({truncated}), std::invalid_argument);
  // A raster without georeferencing: a plain PGM image.
  const std::string image = dir.file("image.pgm");
  {
    std::ofstream out(image, std::ios::binary);
    out << "P5\n4 4\n255\n";
    for (int k = 0; k < 16; ++k) out.put(static_cast<char>(k * 10));
  }
  try {
    rfppo::loadDem({image});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("georeferencing"), std::string::npos) << e.what();
  }
  EXPECT_THROW(rfppo::loadDem({}), std::invalid_argument);
}

TEST(Dem, GeoTiffRoundTripIsExact) {
  TempDir dir;
  const std::string path = dir.file("N10E020.hgt");
  writeHgt(path, 20, 10, smoothHeight);
  rfppo::DemLoadConfig config;
  config.crop = rfppo::LonLatBox{20.2, 20.5, 10.1, 10.4};
  const rfppo::Terrain t = rfppo::loadDem({path}, config);
  const std::string tif = dir.file("saved.tif");
  rfppo::saveGeoTiff(t, tif);
  rfppo::DemLoadReport report;
  const rfppo::Terrain back = rfppo::loadDem({tif}, {}, &report);
  EXPECT_FALSE(report.reprojected);
  ASSERT_EQ(back.grid().rows, t.grid().rows);
  ASSERT_EQ(back.grid().cols, t.grid().cols);
  EXPECT_NEAR(back.grid().x0_m, t.grid().x0_m, 1e-6);
  EXPECT_NEAR(back.grid().y0_m, t.grid().y0_m, 1e-6);
  EXPECT_EQ(back.heights(), t.heights());
  double lon = 20.3, lat = 10.3, x1, y1, x2, y2;
  t.frame()->toXY(&lon, &lat, &x1, &y1, 1);
  back.frame()->toXY(&lon, &lat, &x2, &y2, 1);
  EXPECT_NEAR(x1, x2, 1e-6);
  EXPECT_NEAR(y1, y2, 1e-6);
}

TEST(Dem, ReadsNetcdfTestRaster) {
  const std::string path = std::string(RFPPO_TEST_DATA_DIR) + "/tianshan_issyk_kul_gebco.nc";
  if (!fs::exists(path)) GTEST_SKIP() << "missing " << path;
  const rfppo::Terrain t = rfppo::loadDem({path});
  // Issyk-Kul lake surface is about 1607 m; GEBCO reads about 1600 m.
  EXPECT_NEAR(heightAtLonLat(t, 77.3, 42.45), 1600.0, 15.0);
}
