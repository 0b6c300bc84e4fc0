// Readers of untrusted files and the all-or-nothing writer (rfppo/file_io.hpp): bounded reads,
// nesting limits, and property tests ("fuzz targets") of the threat and DEM readers, run by CI
// under AddressSanitizer + UndefinedBehaviorSanitizer (docs/robustness.md).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "rfppo/dem.hpp"
#include "rfppo/errors.hpp"
#include "rfppo/file_io.hpp"
#include "rfppo/threat_json.hpp"

using namespace rfppo;
namespace fs = std::filesystem;

namespace {

fs::path freshFolder(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string readAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

const char* kThreats = R"({"threats": [
  {"center": [1000, 2000, 800], "semi_axes": [3000, 3000, 3000], "r_obs": 500, "r_threat": 400, "radar_range": 20000,
   "motion": {"kind": "circular", "center": [0, 0], "radius": 4000, "angular_speed": 0.01}},
  {"center": [5000, -2000, 900], "semi_axes": [2000, 2500, 3000], "exponents": [1, 1, 2],
   "motion": {"kind": "sine", "direction": [1, 0], "amplitude": 2000, "period": 300, "speed": 50}},
  {"center": [-4000, 0, 700], "semi_axes": [3000, 3000, 3000], "motion": {"kind": "tangent", "direction": [0, 1],
   "amplitude": 1500, "period": 200, "speed": 40, "max_angle": 1.0}},
  {"center": [0, 6000, 600], "semi_axes": [2500, 2500, 2500], "motion": {"kind": "straight", "velocity": [10, -5, 0]}}
]})";

}  // namespace

TEST(OutputFiles, AFailingTargetLeavesEveryFileAsItWas) {
  const fs::path dir = freshFolder("outputs_fail");
  { std::ofstream(dir / "route.csv") << "the last good route\n"; }
  fs::create_directory(dir / "route.geojson");  // the issue's case: one target is a directory
  OutputFiles files;
  files.add((dir / "route.plan").string(), "new plan");
  files.add((dir / "route.csv").string(), "new csv");
  files.add((dir / "route.geojson").string(), "new geojson");
  EXPECT_THROW(files.commit(), std::runtime_error);
  EXPECT_EQ(readAll(dir / "route.csv"), "the last good route\n");
  EXPECT_FALSE(fs::exists(dir / "route.plan"));
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 2u) << "temporary files were left behind";
  OutputFiles missing_folder;
  missing_folder.add((dir / "no_such_folder" / "route.csv").string(), "x");
  EXPECT_THROW(missing_folder.commit(), std::runtime_error);
}

TEST(OutputFiles, ACommitWritesEveryFileAndNoTemporary) {
  const fs::path dir = freshFolder("outputs_ok");
  { std::ofstream(dir / "route.csv") << "old\n"; }
  OutputFiles files;
  files.add((dir / "route.csv").string(), "new csv\n");
  files.add((dir / "route.plan").string(), std::string(100000, 'p'));
  files.commit();
  EXPECT_EQ(readAll(dir / "route.csv"), "new csv\n");
  EXPECT_EQ(readAll(dir / "route.plan"), std::string(100000, 'p'));
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 2u);
}

TEST(BoundedRead, DevicesDirectoriesMissingAndOversizedFilesAreRefused) {
  EXPECT_THROW(readBoundedFile("/dev/zero", 1 << 20, "threats file"), std::invalid_argument);
  EXPECT_THROW(readBoundedFile(::testing::TempDir(), 1 << 20, "threats file"), std::invalid_argument);
  EXPECT_THROW(readBoundedFile(::testing::TempDir() + "no_such_file.json", 1 << 20, "threats file"), FileNotFound);
  const fs::path big = freshFolder("bounded") / "big.json";
  { std::ofstream(big) << "x"; }
  fs::resize_file(big, 2 << 20);  // sparse
  try {
    readBoundedFile(big.string(), 1 << 20, "threats file");
    ADD_FAILURE() << "an oversized file was read";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("more than the 1.0 MB"), std::string::npos) << e.what();
  }
  EXPECT_EQ(readBoundedFile(big.string(), 4 << 20, "threats file").size(), std::size_t{2} << 20);
}

TEST(ThreatJson, DeepNestingIsRefusedNotRecursedInto) {
  // The issue's files: 300 000 brackets under "threats" (a copy recursed until the stack overflowed),
  // and 60 000 nested {"threats": ...} objects.
  const std::string brackets = "{\"threats\":" + std::string(300000, '[') + std::string(300000, ']') + "}";
  std::string objects_text;
  for (int k = 0; k < 60000; ++k) objects_text += "{\"threats\":";
  objects_text += "[]" + std::string(60000, '}');
  const std::string objects = objects_text;
  for (const std::string* text : {&brackets, &objects}) {
    try {
      threatsFromJson(*text, nullptr);
      ADD_FAILURE() << "deep JSON was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("nests deeper than 64 levels"), std::string::npos) << e.what();
    }
  }
  const std::string shallow = "{\"threats\":" + std::string(60, '[') + std::string(60, ']') + "}";
  EXPECT_THROW(threatsFromJson(shallow, nullptr), std::invalid_argument);  // (a list of lists: not threats)
  EXPECT_EQ(threatsFromJson(kThreats, nullptr).size(), 4u);
}

TEST(ThreatJson, RandomCorruptionIsParsedOrRefusedWithAMessage) {  // the fuzz target of the threats reader
  const std::string good = kThreats;
  std::mt19937 rng(3);
  const std::string alphabet = "[]{}\",:0123456789.-eE+ natrufl";
  const std::vector<std::string> numbers = {"1e308", "-1e308", "1e400", "NaN", "-0", "0", "5e-324", "18446744073709551616",
                                            "-9223372036854775809", "3.4e38", "[]", "{}", "null", "\"x\""};
  std::size_t parsed = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::string bad = good;
    const int edits = std::uniform_int_distribution<int>(1, 4)(rng);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = std::uniform_int_distribution<std::size_t>(0, bad.size() - 1)(rng);
      switch (std::uniform_int_distribution<int>(0, 2)(rng)) {
        case 0: bad[at] = alphabet[std::uniform_int_distribution<std::size_t>(0, alphabet.size() - 1)(rng)]; break;
        case 1: bad.erase(at, std::uniform_int_distribution<std::size_t>(1, 8)(rng)); break;
        default: {  // a hostile number where a number was
          const std::size_t digit = bad.find_first_of("0123456789", at);
          if (digit != std::string::npos)
            bad.replace(digit, 1, numbers[std::uniform_int_distribution<std::size_t>(0, numbers.size() - 1)(rng)]);
        }
      }
    }
    try {
      for (const Threat& t : threatsFromJson(bad, nullptr)) t.validate();  // what parses is a valid threat
      ++parsed;
    } catch (const std::invalid_argument& e) {
      EXPECT_GT(std::string(e.what()).size(), 10u);
    }
  }
  EXPECT_GT(parsed, 20u);  // the edits leave some files valid: the reader was exercised past the parse
}

TEST(DemReader, CorruptGeoTiffHeadersAreLoadedOrRefusedWithAMessage) {  // the fuzz target of the DEM reader
  const std::string good = readAll(fs::path(RFPPO_TEST_DATA_DIR) / "srtm_n42e001_south_edge.tif");
  ASSERT_GT(good.size(), 2000u);
  const fs::path dir = freshFolder("dem_fuzz");
  std::mt19937 rng(5);
  std::size_t loaded = 0;
  for (int trial = 0; trial < 60; ++trial) {
    std::string bad = good;
    for (int e = 0; e < 4; ++e) {  // the TIFF header, its directory and tags live in the first kilobyte
      const std::size_t at = std::uniform_int_distribution<std::size_t>(0, 1023)(rng);
      bad[at] = static_cast<char>(rng());
    }
    const fs::path path = dir / ("corrupt_" + std::to_string(trial) + ".tif");
    { std::ofstream(path, std::ios::binary) << bad; }
    try {
      const Terrain t = loadDem({path.string()});
      for (float h : t.heights()) ASSERT_TRUE(std::isfinite(h));
      ++loaded;
    } catch (const std::invalid_argument& e) {
      EXPECT_GT(std::string(e.what()).size(), 10u);
    } catch (const std::runtime_error& e) {
      EXPECT_GT(std::string(e.what()).size(), 10u);
    }
    fs::remove(path);
  }
  RecordProperty("loaded", static_cast<int>(loaded));
}
