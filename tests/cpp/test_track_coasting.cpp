// The tracker's coasting through dropouts (PerceptionConfig::track_coast_steps, docs/model.md 5.3).
#include <gtest/gtest.h>

#include <vector>

#include "rfppo/flight.hpp"
#include "rfppo/scenario.hpp"
#include "test_terrains.hpp"

using namespace rfppo;

namespace {

/// A 60 km flight over flat ground past a still sphere 6 km beside its line, seen half the time.
Scenario pastAThreat(std::size_t coast_steps) {
  Scenario s;
  s.terrain = test_terrains::flat(0.0, 200000.0, 500.0);
  s.start = {-30000.0, 0.0, 500.0};
  s.goal = {30000.0, 0.0, 500.0};
  Threat t;
  t.center_m = {0.0, 6000.0, 500.0};
  t.semi_axes_m = Eigen::Vector3d::Constant(1000.0);
  t.r_obs_m = 1000.0;
  s.threats = {t};
  s.perception.dropout_probability = 0.5;
  s.perception.track_coast_steps = coast_steps;
  s.seed = 11;
  s.validate();
  return s;
}

struct Perceived {
  std::vector<bool> perceived, in_range;
};

Perceived fly(const Scenario& s) {
  FlightSimulator sim(s, true);
  Perceived out;
  while (!sim.done()) {
    out.perceived.push_back(!sim.perceivedThreats().empty());
    out.in_range.push_back((sim.threatStates()[0].center - sim.state().position).norm() <= s.perception.sensor_range_m);
    sim.step(FieldAction{});
  }
  return out;
}

}  // namespace

TEST(TrackCoasting, KeepsAPerceivedThreatThroughUpToTheBudgetOfDropoutsAndNoLonger) {
  // Without coasting a perceived threat in range is missing exactly on the steps its draw drops it;
  // the draws (one per threat and step) are the same with coasting, so its perception follows from them.
  const Perceived plain = fly(pastAThreat(0));
  for (std::size_t budget : {1u, 3u}) {
    const Perceived kept = fly(pastAThreat(budget));
    std::size_t compared = 0, bridged = 0, lost = 0, run = 0;
    bool tracked = false;
    for (std::size_t t = 0; t < std::min(plain.perceived.size(), kept.perceived.size()); ++t) {
      if (plain.in_range[t] != kept.in_range[t]) break;  // the two flights' geometry parted: stop comparing
      bool expected = false;
      if (!plain.in_range[t]) {
        tracked = false;
      } else if (plain.perceived[t]) {
        expected = tracked = true, run = 0;
      } else if (tracked && run < budget) {
        expected = true, ++run, ++bridged;
      } else {
        tracked = false, ++lost;
      }
      ASSERT_EQ(kept.perceived[t], expected) << "step " << t << ", budget " << budget;
      ++compared;
    }
    EXPECT_GT(compared, 20u);
    EXPECT_GT(bridged, 5u) << budget;  // it did coast
    if (budget == 1) EXPECT_GT(lost, 0u);  // two dropouts in a row lose a one-step track
  }
}

TEST(TrackCoasting, IsOffByDefaultAndABadBudgetIsRefused) {
  Scenario s = pastAThreat(0);
  EXPECT_EQ(PerceptionConfig{}.track_coast_steps, 0u);
  s.perception.track_coast_steps = 101;
  EXPECT_THROW(s.validate(), std::invalid_argument);
}
