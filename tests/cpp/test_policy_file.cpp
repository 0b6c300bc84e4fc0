// Policy files are read from untrusted places: every corruption is a clear exception, never a
// crash or a read out of bounds (CI runs this under AddressSanitizer).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "rfppo/errors.hpp"
#include "rfppo/file_io.hpp"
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

namespace {

/// The shipped policy with its JSON header edited by `edit` (the data bytes as they are, or `data`).
std::string withHeader(const std::function<void(nlohmann::json&)>& edit, const std::string* data = nullptr) {
  const std::string good = readAll(kShipped);
  std::uint64_t n = 0;
  for (int k = 7; k >= 0; --k) n = (n << 8) | static_cast<unsigned char>(good[static_cast<std::size_t>(k)]);
  nlohmann::json header = nlohmann::json::parse(good.substr(8, n));
  edit(header);
  const std::string text = header.dump();
  std::string bytes(8, '\0');
  for (int k = 0; k < 8; ++k) bytes[static_cast<std::size_t>(k)] = static_cast<char>((text.size() >> (8 * k)) & 0xff);
  return bytes + text + (data ? *data : good.substr(8 + n));
}

/// The message loadPolicyFile refuses `bytes` with ("" when it loads).
std::string refusal(const std::string& bytes) {
  try {
    loadPolicyFile(writeTemp(bytes, "edited.policy.safetensors"));
    return "";
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
}

/// The policy document of the header, edited by `edit`.
std::function<void(nlohmann::json&)> document(const std::function<void(nlohmann::json&)>& edit) {
  return [edit](nlohmann::json& header) {
    nlohmann::json doc = nlohmann::json::parse(header["__metadata__"]["policy"].get<std::string>());
    edit(doc);
    header["__metadata__"]["policy"] = doc.dump();
  };
}

}  // namespace

TEST(PolicyFile, TensorRangesMustBeOrderedDisjointAndCoverTheData) {
  // The file: layer_1's weight pointing at layer_2's bytes flew (AGL 309 m instead of 545 m).
  const std::string overlapping = withHeader([](nlohmann::json& h) {
    h["actor/layer_1/weight"]["data_offsets"] = h["actor/layer_2/weight"]["data_offsets"];
    h["actor/layer_1/weight"]["shape"] = h["actor/layer_2/weight"]["shape"];
  });
  EXPECT_NE(refusal(overlapping).find("overlapping"), std::string::npos) << refusal(overlapping);
  const std::string good = readAll(kShipped);
  std::uint64_t n = 0;
  for (int k = 7; k >= 0; --k) n = (n << 8) | static_cast<unsigned char>(good[static_cast<std::size_t>(k)]);
  const std::string trailing = good + std::string(16, '\0');
  EXPECT_NE(refusal(trailing).find("after its last tensor"), std::string::npos) << refusal(trailing);
  // a gap: every tensor shifted 4 bytes on, 4 bytes more data
  const std::string data = std::string(4, '\0') + good.substr(8 + n);
  const std::string gap = withHeader([](nlohmann::json& h) {
    for (auto& [name, t] : h.items())
      if (name != "__metadata__") t["data_offsets"] = {t["data_offsets"][0].get<std::size_t>() + 4, t["data_offsets"][1].get<std::size_t>() + 4};
  }, &data);
  EXPECT_NE(refusal(gap).find("that no tensor holds"), std::string::npos) << refusal(gap);
  EXPECT_EQ(refusal(withHeader([](nlohmann::json&) {})), "");  // the re-serialised header itself loads
}

TEST(PolicyFile, OutOfRangeNumbersAreNamedNotWrapped) {
  const std::string minus = refusal(withHeader(document([](nlohmann::json& d) { d["observation_size"] = -1; })));
  EXPECT_NE(minus.find("observation_size must be a non-negative integer, got -1"), std::string::npos) << minus;
  // 2**70 is a double in JSON: its cast to int64 was undefined (read as -9.22e18)
  const std::string huge = refusal(withHeader(document([](nlohmann::json& d) {
    d["env_config"]["threat_slots"] = 1180591620717411303424.0;
  })));
  EXPECT_NE(huge.find("'threat_slots' is out of range"), std::string::npos) << huge;
  EXPECT_EQ(huge.find("-9.22"), std::string::npos) << huge;
  const std::string big_unsigned = refusal(withHeader(document([](nlohmann::json& d) {
    d["env_config"]["threat_slots"] = std::uint64_t{18446744073709551615ull};
  })));
  EXPECT_NE(big_unsigned.find("'threat_slots' is out of range"), std::string::npos) << big_unsigned;
}

TEST(PolicyFile, FiniteButHugeWeightsAreRefusedBeforeFlying) {
  const std::string good = readAll(kShipped);
  std::uint64_t n = 0;
  for (int k = 7; k >= 0; --k) n = (n << 8) | static_cast<unsigned char>(good[static_cast<std::size_t>(k)]);
  const nlohmann::json header = nlohmann::json::parse(good.substr(8, n));
  std::string data = good.substr(8 + n);
  const std::size_t begin = header["actor/layer_0/weight"]["data_offsets"][0].get<std::size_t>();
  const std::size_t end = header["actor/layer_0/weight"]["data_offsets"][1].get<std::size_t>();
  const float huge = 3e38f;  // finite: every value check passed; the forward pass overflowed to NaN in flight
  for (std::size_t at = begin; at < end; at += 4) std::memcpy(&data[at], &huge, 4);
  const std::string message = refusal(good.substr(0, 8 + n) + data);
  EXPECT_NE(message.find("weights are too large"), std::string::npos) << message;
  EXPECT_NE(message.find("edited.policy.safetensors"), std::string::npos) << message;
}

TEST(PolicyFile, DevicesDirectoriesAndOversizedFilesAreRefusedUnread) {
  for (const std::string path : {std::string("/dev/zero"), ::testing::TempDir()}) {
    try {
      loadPolicyFile(path);
      ADD_FAILURE() << path << " loaded";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
  const std::string sparse = ::testing::TempDir() + "sparse.policy.safetensors";
  { std::ofstream(sparse, std::ios::binary) << "x"; }
  std::filesystem::resize_file(sparse, kMaxPolicyFileBytes + 1);  // sparse: nothing is allocated on disk
  try {
    loadPolicyFile(sparse);
    ADD_FAILURE() << "an oversized policy file loaded";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("more than the"), std::string::npos) << e.what();
  }
  std::filesystem::remove(sparse);
}

TEST(PolicyFile, RandomCorruptionAnywhereIsLoadedOrRefusedByName) {  // the fuzz target (CI: under ASan + UBSan)
  const std::string good = readAll(kShipped);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    std::string bad = good;
    const int edits = std::uniform_int_distribution<int>(1, 8)(rng);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = std::uniform_int_distribution<std::size_t>(0, bad.size() - 1)(rng);
      switch (std::uniform_int_distribution<int>(0, 3)(rng)) {
        case 0: bad[at] = static_cast<char>(rng()); break;                              // a random byte
        case 1: bad.erase(at, std::uniform_int_distribution<std::size_t>(1, 64)(rng)); break;  // a deletion
        case 2: bad.insert(at, std::string(std::uniform_int_distribution<std::size_t>(1, 64)(rng), '[')); break;
        default: bad[at] = static_cast<char>(bad[at] ^ 0x80); break;                    // a sign / high bit
      }
    }
    loads(bad);  // loads, or is refused naming the file; a crash or an ASan report fails the suite
  }
}
