// The achievable bound's profile (rfppo/lowest_profile.hpp) on a synthetic ridge under known limits.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "rfppo/aircraft.hpp"
#include "rfppo/lowest_profile.hpp"

using namespace rfppo;

namespace {

/// A triangular ridge 1000 m high, 10 km wide at its foot, centred at 20 km on flat ground at 0.
std::vector<double> ridge(const std::vector<double>& s) {
  std::vector<double> g;
  for (double d : s) g.push_back(std::max(0.0, 1000.0 - 0.2 * std::abs(d - 20000.0)));
  return g;
}

std::vector<double> stations(double step, double length) {
  std::vector<double> s;
  for (double d = 0.0; d <= length + 1e-9; d += step) s.push_back(d);
  return s;
}

}  // namespace

TEST(LowestProfile, UnderConstantLimitsItIsTheRidgeWidenedByTheClimbAndDiveSlopes) {
  AircraftConfig paper;  // +-25 deg everywhere: the profile is analytic
  const auto s = stations(10.0, 40000.0);
  const auto g = ridge(s);
  const auto z = lowestProfile(g, s, 500.0, paper);
  // tan 25 deg = 0.47 > the ridge's 0.2: it follows the ridge exactly
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_NEAR(z[i], g[i] + 500.0, 1e-9);
  // a 10 deg aircraft cannot follow the 11.3 deg flanks: it climbs early and descends late
  AircraftConfig shallow;
  shallow.max_climb_rad = shallow.max_dive_rad = 10.0 * M_PI / 180.0;
  const auto y = lowestProfile(g, s, 500.0, shallow);
  const double t = std::tan(shallow.max_climb_rad);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double expected = std::max(500.0, 1500.0 - t * std::abs(s[i] - 20000.0));
    EXPECT_NEAR(y[i], expected, 1e-6) << s[i];
  }
}

TEST(LowestProfile, UnderAltitudeDependentLimitsEverySegmentIsFlyableAndTheProfileIsLowest) {
  for (const char* preset : {"large-transport", "medium-transport"}) {
    const AircraftConfig a = aircraftPreset(preset);
    const auto s = stations(50.0, 40000.0);
    const auto g = ridge(s);
    const auto z = lowestProfile(g, s, 500.0, a);
    bool dive_binds = false;
    for (std::size_t i = 0; i < s.size(); ++i) {
      EXPECT_GE(z[i], g[i] + 500.0 - 1e-9);
      if (i == 0) continue;
      const double ds = s[i] - s[i - 1], dz = z[i] - z[i - 1];
      const double top = std::max(z[i], z[i - 1]);
      EXPECT_LE(dz, ds * std::tan(a.climbAngleLimit(top)) + 1e-6) << preset << " at " << s[i];
      EXPECT_GE(dz, -ds * std::tan(a.diveAngleLimit(top)) - 1e-6) << preset << " at " << s[i];
    }
    for (std::size_t i = 1; i + 1 < s.size(); ++i) {
      // lowest: each point is at its floor, or held up by the climb to the next or the descent from the last
      const bool floor = std::abs(z[i] - g[i] - 500.0) < 1e-6;
      const bool climb = std::abs(z[i + 1] - z[i] - (s[i + 1] - s[i]) * std::tan(a.climbAngleLimit(z[i + 1]))) < 1e-6;
      const bool dive = std::abs(z[i - 1] - z[i] - (s[i] - s[i - 1]) * std::tan(a.diveAngleLimit(z[i - 1]))) < 1e-6;
      EXPECT_TRUE(floor || climb || dive) << preset << " at " << s[i];
      dive_binds = dive_binds || (dive && !floor);
    }
    // the 747 class descends at 5 deg (the ridge's back at 11 deg binds) and climbs at 14: both limits show
    EXPECT_TRUE(dive_binds) << preset;
  }
}

TEST(LowestProfile, BadInputIsRefusedByName) {
  AircraftConfig a;
  EXPECT_THROW(lowestProfile({0, 0}, {0}, 500.0, a), std::invalid_argument);
  EXPECT_THROW(lowestProfile({0, 0}, {10, 0}, 500.0, a), std::invalid_argument);
  EXPECT_THROW(lowestProfile({0, NAN}, {0, 10}, 500.0, a), std::invalid_argument);
  EXPECT_TRUE(lowestProfile({}, {}, 500.0, a).empty());
}
