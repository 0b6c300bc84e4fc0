// The ground-safety rule's turning escape (docs/model.md 4): a wall ahead too tall to out-climb
// within the horizon, open to one side. The straight escape hits it, a turning one clears it,
// the correction steers into that turn, and an IFDS flight under the C-130 class at the wall
// neither collides nor goes below the preset's minimum clearance; with the setting off the
// rule is the straight one only.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "rfppo/aircraft.hpp"
#include "rfppo/angles.hpp"
#include "rfppo/flight.hpp"
#include "rfppo/obstacle_guard.hpp"

using namespace rfppo;

namespace {

/// Flat ground at 0 m on a 60 km square (100 m cells) centred on the origin, with a wall 2500 m
/// high across the track from x = 3 km to 5 km for every y below `wall_end_y` (open beyond), and,
/// when `right_ridge`, a ridge 2500 m high along the track for y in [-3.5, -1.4] km (a right turn
/// flies into it).
std::shared_ptr<Terrain> wallAhead(double wall_end_y = 60000.0, bool right_ridge = true) {
  const std::size_t n = 601;
  const double res = 100.0, origin = -30000.0;
  std::vector<float> h(n * n, 0.0f);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c) {
      const double x = origin + static_cast<double>(c) * res, y = origin + static_cast<double>(r) * res;
      const bool wall = x >= 3000.0 && x <= 5000.0 && y <= wall_end_y;
      const bool ridge = right_ridge && y >= -3500.0 && y <= -1400.0 && x >= -10000.0;
      if (wall || ridge) h[r * n + c] = 2500.0f;
    }
  return std::make_shared<Terrain>(GridSpec{origin, origin, res, n, n}, h, nullptr);
}

AircraftConfig mediumTransport(bool turning) {
  AircraftConfig a = aircraftPreset("medium-transport");
  a.turning_escape = turning;
  return a;
}

}  // namespace

TEST(TerrainEscape, ATurningEscapeClearsAWallTheStraightOneHits) {
  const auto terrain = wallAhead();
  const AircraftConfig ac = mediumTransport(true);
  const AircraftState s{{1000, 0, 500}, 0.0, 0.0};  // 500 m above the ground, 2 km before the wall
  const AltitudeLimits top = escapeLimits(s.position.z(), ac);
  EXPECT_FALSE(escapeClearsTerrain(s, ac, *terrain, top));
  EXPECT_TRUE(turningEscapeClearsTerrain(s, 0.0, +1, 1.0, ac, *terrain, top));   // left: open ground
  EXPECT_FALSE(turningEscapeClearsTerrain(s, 0.0, -1, 1.0, ac, *terrain, top));  // right: the ridge
  EXPECT_TRUE(terrainEscapeAvailable(s, 0.0, 1.0, ac, *terrain, top));
  // Without the setting only the straight escape counts.
  EXPECT_FALSE(terrainEscapeAvailable(s, 0.0, 1.0, mediumTransport(false), *terrain, top));
  // Banked hard right, the roll to the left takes (40 + 40) / 10 = 8 s, turning right meanwhile:
  // the left turn then reaches the ridge or the wall.
  EXPECT_FALSE(turningEscapeClearsTerrain(s, -ac.max_bank_rad, +1, 1.0, ac, *terrain, top));
  AircraftConfig instant = ac;
  instant.max_roll_rate_rad_s = 0.0;  // no roll-rate limit: the bank reverses at once
  EXPECT_TRUE(turningEscapeClearsTerrain(s, -ac.max_bank_rad, +1, 1.0, instant, *terrain, top));
}

TEST(TerrainEscape, TheEscapeStepRollsAtTheRollRateAndClimbsAtTheTurnsLimit) {
  const AircraftConfig ac = mediumTransport(true);
  const AltitudeLimits top = escapeLimits(500.0, ac);
  AircraftState s{{0, 0, 500}, 0.0, -0.05};
  double bank = -0.2;
  for (int k = 0; k < 30; ++k) {
    const EscapeStep e = escapeStep(s, bank, ac.max_bank_rad, 1.0, ac, top);
    EXPECT_LE(std::abs(e.bank_rad - bank), ac.max_roll_rate_rad_s * 1.0 + 1e-12);
    EXPECT_LE(e.bank_rad, ac.max_bank_rad + 1e-12);
    EXPECT_NEAR(std::tan(e.bank_rad), ac.cruise_speed_m_s * e.turn_rad / kGravity, 1e-12);
    EXPECT_NEAR(wrapAngle(e.next.track_rad - s.track_rad), e.turn_rad, 1e-12);
    // never above the sustained climb at the turn's load factor, never faster than Eq 9
    EXPECT_LE(e.next.climb_rad, std::max(s.climb_rad, top.climbRad(1.0 / std::cos(e.bank_rad))) + 1e-12);
    EXPECT_LE(e.next.climb_rad - s.climb_rad, top.climbRateUp(s.climb_rad, ac.cruise_speed_m_s) + 1e-12);
    s = e.next;
    bank = e.bank_rad;
  }
  EXPECT_DOUBLE_EQ(bank, ac.max_bank_rad);
  EXPECT_NEAR(s.climb_rad, top.climbRad(1.0 / std::cos(ac.max_bank_rad)), 1e-9);
  EXPECT_LT(top.climbRad(1.0 / std::cos(ac.max_bank_rad)), top.climbRad());  // the turn costs climb
}

TEST(TerrainEscape, TheCorrectionSteersIntoTheTurnAndKeepsTheClearance) {
  const auto terrain = wallAhead();
  for (bool turning : {false, true}) {
    const AircraftConfig ac = mediumTransport(turning);
    AircraftState s{{-3000, 0, 500}, 0.0, 0.0};
    double turn_rate = 0.0, lowest = INFINITY, most_turn = 0.0;
    bool hit = false;
    for (int k = 0; k < 300 && !hit; ++k) {
      // asked to fly level straight along +x, into the wall
      const Eigen::Vector3d level = s.position + Eigen::Vector3d(ac.cruise_speed_m_s, 0, 0);
      const CorrectionResult c = kinematicCorrection(s, level, 1.0, ac, terrain.get(), turn_rate);
      const double clearance = terrain->clearance(s.position, c.next.position).min_clearance_m;
      hit = clearance < 0.0;
      lowest = std::min(lowest, clearance);
      // the step stays within the roll-rate limit
      const double bank = bankOfTurnRate(c.turn_rad, ac.cruise_speed_m_s);
      EXPECT_LE(std::abs(bank - bankOfTurnRate(turn_rate, ac.cruise_speed_m_s)), ac.max_roll_rate_rad_s + 1e-9);
      most_turn = std::max(most_turn, std::abs(c.turn_rad));
      turn_rate = c.turn_rad;
      s = c.next;
    }
    if (turning) {
      EXPECT_FALSE(hit);
      EXPECT_GE(lowest, ac.min_clearance_m - 1.0);
      EXPECT_GT(most_turn, 0.5 * ac.maxTurnRate());  // it steered
    } else {
      EXPECT_TRUE(hit);  // the straight escape only: climbs as it can and flies into the wall
      EXPECT_EQ(most_turn, 0.0);  // and never turns
    }
  }
}

TEST(TerrainEscape, AnIfdsFlightUnderTheMediumTransportNeitherHitsTheWallNorGoesBelowTheClearance) {
  Scenario sc;
  sc.terrain = wallAhead(8000.0, false);  // the wall ends 8 km left of the track
  sc.start = {-5000, 0, 500};
  sc.goal = {20000, 0, 500};
  sc.perception.dropout_probability = 0.0;
  for (bool turning : {false, true}) {
    sc.aircraft = mediumTransport(turning);
    FlightSimulator sim(sc);
    sim.run(FieldAction{}, 100000);
    const FlightMetrics m = computeMetrics(sim.flight(), sc);
    if (turning) {
      EXPECT_NE(sim.status(), FlightStatus::TerrainCollision);
      EXPECT_GE(m.min_clearance_m, sc.aircraft.min_clearance_m - 1.0);
    } else {
      EXPECT_EQ(sim.status(), FlightStatus::TerrainCollision);
    }
  }
}

namespace {

struct WallFlight {
  double lowest_clearance = INFINITY, smallest_f = INFINITY, first_turn = 0.0;
  int guard_steps = 0;
};

/// One flight of the correction and the obstacle guard (as FlightSimulator::advance does) asked
/// to fly level along +x into the wall across every y (only a turn back clears it), starting
/// banked left; `joint`: the ground-safety rule's escapes keep out of the obstacles too.
/// `first_turn`: +1 when the aircraft has turned left by the 60th step, -1 right.
WallFlight flyIntoTheWallBeside(const std::vector<ThreatSample>& obstacles, bool joint) {
  const auto terrain = wallAhead(60000.0, false);
  const AircraftConfig ac = mediumTransport(true);
  AircraftState s{{-3000, 0, 500}, 0.0, 0.0};
  double turn_rate = 0.3 * ac.maxTurnRate();
  WallFlight out;
  for (int k = 0; k < 300 && out.lowest_clearance >= 0.0; ++k) {
    const Eigen::Vector3d level = s.position + Eigen::Vector3d(ac.cruise_speed_m_s, 0, 0);
    const CorrectionResult c = kinematicCorrection(s, level, 1.0, ac, terrain.get(), turn_rate, joint ? &obstacles : nullptr);
    const GuardedStep g = keepOutOfObstacles(s, c.next, obstacles, 1.0, ac, terrain.get(), turn_rate);
    out.guard_steps += g.intervened;
    out.lowest_clearance = std::min(out.lowest_clearance, terrain->clearance(s.position, g.next.position).min_clearance_m);
    out.smallest_f = std::min(out.smallest_f, obstacleFunctionAlongStep(s.position, g.next.position, obstacles));
    turn_rate = wrapAngle(g.next.track_rad - s.track_rad);
    if (k == 60) out.first_turn = s.track_rad > 0 ? 1.0 : -1.0;
    s = g.next;
  }
  return out;
}

}  // namespace

TEST(TerrainEscape, TheEscapeKeptAlsoKeepsOutOfTheStaticObstacles) {
  // A static site's 900 m sphere where the left turn back from the wall flies. The rule keeping a
  // terrain-only escape turns left (the way the aircraft banks) toward the site; the obstacle
  // guard turned it away from the site and into the wall (the flight measured on the C-130
  // class's bundled-map suite, route 56, IFDS behind the filter). Keeping an escape that is both
  // turns right, and the guard never has to act.
  const std::vector<ThreatSample> site{{{2400.0, 1700.0, 1150.0}, Eigen::Vector3d::Zero(), {900, 900, 900}, {1, 1, 1}}};
  const WallFlight joint = flyIntoTheWallBeside(site, true);
  EXPECT_GE(joint.lowest_clearance, mediumTransport(true).min_clearance_m - 1.0);
  EXPECT_GT(joint.smallest_f, kObstacleOutside);
  EXPECT_EQ(joint.first_turn, -1.0);
  EXPECT_EQ(joint.guard_steps, 0);
  // A rule keeping a terrain-only escape leaves it to the guard, which turned it into the wall
  // while it ranked obstacle escapes above terrain ones; terrain first, it keeps the clearance.
  const WallFlight alone = flyIntoTheWallBeside(site, false);
  EXPECT_GT(alone.guard_steps, 0);
  EXPECT_GE(alone.lowest_clearance, mediumTransport(true).min_clearance_m - 1.0);
  EXPECT_GT(alone.smallest_f, kObstacleOutside);
  // without the site it turns the way it banks
  const WallFlight free_sky = flyIntoTheWallBeside({}, true);
  EXPECT_EQ(free_sky.first_turn, 1.0);
  EXPECT_GE(free_sky.lowest_clearance, mediumTransport(true).min_clearance_m - 1.0);
}

TEST(TerrainEscape, TheObstacleGuardRanksStepsThatLeaveTheMap) {
  // Level along +x 100 m inside the map's east edge, a static site's sphere just beyond it: the
  // corrected step enters the sphere, so the guard ranks its candidates, which end off the map
  // (the flight's end there), where there is no terrain to check.
  const auto terrain = wallAhead(-1e9, false);  // flat: no wall, no ridge
  for (bool turning : {false, true}) {
    const AircraftConfig ac = mediumTransport(turning);
    const AircraftState from{{29900.0, 0.0, 500.0}, 0.0, 0.0};
    const AircraftState corrected = flyStep(from, 0.0, 0.0, 1.0, ac);
    ASSERT_FALSE(terrain->contains(corrected.position.x(), corrected.position.y()));
    const std::vector<ThreatSample> site{{{32000.0, 0.0, 500.0}, Eigen::Vector3d::Zero(), {2000, 2000, 2000}, {1, 1, 1}}};
    ASSERT_LE(obstacleFunctionAlongStep(from.position, corrected.position, site), kObstacleOutside);
    GuardedStep g;
    EXPECT_NO_THROW(g = keepOutOfObstacles(from, corrected, site, 1.0, ac, terrain.get(), 0.0));
    EXPECT_TRUE(g.next.position.allFinite());
  }
}
