// Policy files are read from untrusted places: every corruption is a clear exception, never a
// crash or a read out of bounds (CI runs this under AddressSanitizer).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "rfppo/errors.hpp"
#include "rfppo/policy_file.hpp"

using namespace rfppo;

namespace {

const std::string kShipped = std::string(RFPPO_PACKAGE_DATA_DIR) + "/policy.safetensors";

std::string readAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

std::string writeTemp(const std::string& bytes, const std::string& name) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

/// Loads `bytes` as a policy file: true when it loaded, false when it was refused cleanly.
bool loads(const std::string& bytes) {
  const std::string path = writeTemp(bytes, "corrupt.policy.safetensors");
  try {
    loadPolicyFile(path);
    return true;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt.policy.safetensors"), std::string::npos) << e.what();
    return false;
  }
}

}  // namespace

TEST(PolicyFile, TheShippedPolicyLoadsWithTheEnvItWasTrainedIn) {
  const PolicyFile f = loadPolicyFile(kShipped);
  // the terrain-following policy: 54 observations plus the three foresight margins, trained
  // behind the filter with the 700 m margin it then flies (docs/model.md 6.4, 6.5)
  EXPECT_TRUE(f.env.foresight_observation);
  EXPECT_EQ(f.env.observationSize(), 57u);
  EXPECT_TRUE(f.env.safety_filter);
  EXPECT_EQ(f.env.safety.margin_m, 700.0);
  EXPECT_EQ(f.policy.actionSize(), 4u);
  EXPECT_EQ(f.aircraft, "paper");
  EXPECT_TRUE(f.normalize);
  EXPECT_THROW(loadPolicyFile(::testing::TempDir() + "no_such.policy.safetensors"), FileNotFound);
}

TEST(PolicyFile, EveryTruncationFlipAndHeaderEditIsRefusedWithoutACrash) {
  const std::string good = readAll(kShipped);
  ASSERT_GT(good.size(), 1000u);
  ASSERT_TRUE(loads(good));
  for (std::size_t cut : {0ul, 4ul, 8ul, 9ul, 100ul, good.size() / 3, good.size() / 2, good.size() - 1})
    EXPECT_FALSE(loads(good.substr(0, cut))) << "cut at " << cut;
  std::mt19937 rng(7);
  std::uint64_t header = 0;
  for (int k = 7; k >= 0; --k) header = (header << 8) | static_cast<unsigned char>(good[static_cast<std::size_t>(k)]);
  for (int trial = 0; trial < 300; ++trial) {  // flips in the length and the JSON header (the data may stay valid)
    std::string bad = good;
    const std::size_t at = std::uniform_int_distribution<std::size_t>(0, 8 + header - 1)(rng);
    bad[at] = static_cast<char>(bad[at] ^ (1 << std::uniform_int_distribution<int>(0, 7)(rng)));
    loads(bad);  // either loads (a harmless change) or is refused by name; never crashes
  }
  // hostile numbers in the header: huge or negative shapes and offsets
  const std::string json_header = good.substr(8, header);
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"\"shape\":[", "\"shape\":[4294967296,"},
                                 {"\"data_offsets\":[", "\"data_offsets\":[18446744073709551000,"},
                                 {"\"data_offsets\":[", "\"data_offsets\":[-5,"},
                                 {"\"F32\"", "\"F16\""},
                                 {"\"format\":\"rfppo-policy/1\"", "\"format\":7"}}) {
    std::string edited = json_header;
    const std::size_t pos = edited.find(from);
    ASSERT_NE(pos, std::string::npos) << from;
    edited.replace(pos, from.size(), to);
    std::string bytes(8, '\0');
    for (int k = 0; k < 8; ++k) bytes[static_cast<std::size_t>(k)] = static_cast<char>((edited.size() >> (8 * k)) & 0xff);
    EXPECT_FALSE(loads(bytes + edited + good.substr(8 + header))) << to;
  }
}
