#include "rfppo/observation.hpp"

#include <algorithm>
#include <stdexcept>
#include <cmath>
#include <iterator>
#include <vector>

#include "rfppo/angles.hpp"

namespace rfppo {

namespace {
constexpr std::size_t kThreatFeatures = 8;   // per threat slot: surface vector (3), velocity (3), R_obs, present
constexpr double kForesightScaleM = 1000.0;  // the foresight margins, in km
constexpr double kEdgeScaleM = 10000.0;      // the map's edge, in units of 10 km

/// What every block's writer reads: the flight, the env's settings and the heading frame.
struct ObservationInput {
  const FlightSimulator& sim;
  const EnvConfig& config;
  double initial_distance;
  const float* previous_action;
  const Scenario& sc = sim.scenario();
  const AircraftState& st = sim.state();
  const Eigen::Vector3d& p = st.position;
  const double c = std::cos(st.track_rad), sn = std::sin(st.track_rad);
  /// World -> heading frame (x along the track, y to the left, z up).
  Eigen::Vector3d toBody(const Eigen::Vector3d& v) const {
    return Eigen::Vector3d(c * v.x() + sn * v.y(), -sn * v.x() + c * v.y(), v.z());
  }
};

/// Writes the observation's floats in order, each clipped to +-kObservationLimit.
struct ObservationWriter {
  float* out;
  std::size_t k = 0;
  void put(double v) {
    out[k++] = static_cast<float>(
        std::clamp(v, -static_cast<double>(kObservationLimit), static_cast<double>(kObservationLimit)));
  }
};

void putGoalVector(const ObservationInput& in, ObservationWriter& w) {
  const Eigen::Vector3d to_goal = in.toBody(in.sc.goal - in.p);
  for (int a = 0; a < 3; ++a) w.put(to_goal[a] / in.config.distance_scale_m);
}

void putStartVector(const ObservationInput& in, ObservationWriter& w) {
  const Eigen::Vector3d to_start = in.toBody(in.sc.start - in.p);
  for (int a = 0; a < 3; ++a) w.put(to_start[a] / in.config.distance_scale_m);
}

void putGoalDistance(const ObservationInput& in, ObservationWriter& w) {
  w.put((in.sc.goal - in.p).norm() / in.initial_distance);
}

void putHeight(const ObservationInput& in, ObservationWriter& w) {
  const double ground = in.sc.terrain->heightClamped(in.p.x(), in.p.y());
  w.put((in.p.z() - ground) / in.config.height_scale_m);
}

void putGoalBearing(const ObservationInput& in, ObservationWriter& w) {
  const double bearing = std::atan2(in.sc.goal.y() - in.p.y(), in.sc.goal.x() - in.p.x());
  w.put(std::sin(wrapAngle(bearing - in.st.track_rad)));
  w.put(std::cos(wrapAngle(bearing - in.st.track_rad)));
}

void putClimb(const ObservationInput& in, ObservationWriter& w) { w.put(in.st.climb_rad / in.sc.aircraft.max_climb_rad); }

void putTrack(const ObservationInput& in, ObservationWriter& w) {
  w.put(in.sn);
  w.put(in.c);
}

/// Altitude above the terrain at each profile distance ahead along the track.
void putTerrainProfile(const ObservationInput& in, ObservationWriter& w) {
  const Terrain& t = *in.sc.terrain;
  for (double d : in.config.profile_ahead_m)
    w.put((in.p.z() - t.heightClamped(in.p.x() + in.c * d, in.p.y() + in.sn * d)) / in.config.height_scale_m);
}

struct SeenThreat {
  double F;
  int index;
};

/// The nearest `slots` perceived threats by Eq 1's F, nearest first, into `nearest`; their count.
int nearestPerceivedThreats(const ObservationInput& in, int slots, SeenThreat* nearest) {
  int count = 0;
  const std::vector<ThreatSample>& now = in.sim.threatStates();
  for (int idx : in.sim.perceivedThreats()) {
    const double F = threatFunction(now[static_cast<std::size_t>(idx)], in.p);
    int pos = std::min(count, slots);
    while (pos > 0 && nearest[pos - 1].F > F) {
      if (pos < slots) nearest[pos] = nearest[pos - 1];
      --pos;
    }
    if (pos < slots) {
      nearest[pos] = {F, idx};
      count = std::min(count + 1, slots);
    }
  }
  return count;
}

void putThreats(const ObservationInput& in, ObservationWriter& w) {
  const int slots = in.config.threat_slots;
  if (slots <= 0) return;
  SeenThreat nearest[64];
  const int count = nearestPerceivedThreats(in, slots, nearest);
  const std::vector<ThreatSample>& now = in.sim.threatStates();
  for (int j = 0; j < slots; ++j) {
    if (j >= count) {
      for (std::size_t a = 0; a < kThreatFeatures; ++a) w.put(0.0);
      continue;
    }
    const Threat& th = in.sc.threats[static_cast<std::size_t>(nearest[j].index)];
    const ThreatSample& ks = now[static_cast<std::size_t>(nearest[j].index)];
    // Vector to the nearest point of the threat's surface (exact for spheres).
    const double F = std::max(nearest[j].F, 1e-12);
    const Eigen::Vector3d v = in.toBody((ks.center - in.p) * (1.0 - 1.0 / std::sqrt(F)));
    const Eigen::Vector3d rel = in.toBody(ks.velocity) / in.sc.aircraft.cruise_speed_m_s;
    for (int a = 0; a < 3; ++a) w.put(v[a] / in.config.threat_scale_m);
    for (int a = 0; a < 3; ++a) w.put(rel[a]);
    w.put(th.r_obs_m / in.config.threat_scale_m);
    w.put(1.0);
  }
}

void putPreviousAction(const ObservationInput& in, ObservationWriter& w) {
  for (int a = 0; a < 4; ++a) w.put(in.previous_action[a]);
}

/// Only the perceived threats, as the safety filter sees them.
void putForesightMargins(const ObservationInput& in, ObservationWriter& w) {
  if (!in.config.foresight_observation) return;
  std::vector<PredictedThreat> seen;
  in.sim.predictThreats(seen);
  const ForesightMargins m = foresightMargins(in.sc, in.st, seen, in.config.action.map(in.previous_action),
                                              in.config.safety, in.sim.lastTurnRate());
  w.put(m.keep_m / kForesightScaleM);  // +-infinity: clipped to the observation limit
  w.put(m.left_m / kForesightScaleM);
  w.put(m.right_m / kForesightScaleM);
}

/// The aircraft's own map: where it ends, along the track and across it.
void putMapEdge(const ObservationInput& in, ObservationWriter& w) {
  if (!in.config.edge_observation) return;
  const Bounds box = in.sc.terrain->bounds();
  w.put(distanceToEdge(box, in.p.x(), in.p.y(), in.c, in.sn) / kEdgeScaleM);
  w.put(distanceToEdge(box, in.p.x(), in.p.y(), -in.sn, in.c) / kEdgeScaleM);  // left: the track + 90 degrees
  w.put(distanceToEdge(box, in.p.x(), in.p.y(), in.sn, -in.c) / kEdgeScaleM);
}

constexpr double kSiteMarginScaleM = 500.0;  // the margins below the radar sites' coverage
constexpr double kSiteMarginLimit = 2.0;
constexpr double kSiteProbeBearingsDeg[] = {-45.0, 0.0, 45.0};
constexpr double kSiteProbeDistancesM[] = {3000.0, 6000.0, 12000.0};
constexpr std::size_t kSiteSlots = 2;
constexpr std::size_t kSiteObservationSize =
    2 + std::size(kSiteProbeBearingsDeg) * std::size(kSiteProbeDistancesM) + 3 * kSiteSlots;

double siteMargin(double depth_m) {
  return std::clamp(-depth_m / kSiteMarginScaleM, -kSiteMarginLimit, kSiteMarginLimit);
}

/// The radar sites the aircraft knows now (a known site, or an unknown one once perceived): how far
/// below their coverage it is, here and at probes ahead at its present height above the ground,
/// how many see it, and where the nearest two are.
void putRadarSites(const ObservationInput& in, ObservationWriter& w) {
  if (!in.config.site_observation) return;
  const Terrain& t = *in.sc.terrain;
  const auto& coverages = in.sim.siteCoverages();
  w.put(siteMargin(in.sim.knownCoverageDepth()));
  int seeing = 0;
  for (std::size_t k = 0; k < coverages.size(); ++k) seeing += in.sim.siteKnown(k) && coverages[k]->sees(in.p);
  w.put(seeing / 3.0);
  const double agl = in.p.z() - t.heightClamped(in.p.x(), in.p.y());
  for (double bearing_deg : kSiteProbeBearingsDeg) {
    const double heading = in.st.track_rad + bearing_deg * M_PI / 180.0;
    for (double d : kSiteProbeDistancesM) {
      const double x = in.p.x() + d * std::cos(heading), y = in.p.y() + d * std::sin(heading);
      w.put(siteMargin(in.sim.knownCoverageDepthAt({x, y, t.heightClamped(x, y) + agl})));
    }
  }
  // The nearest known sites (horizontal distance), nearest first.
  std::pair<double, std::size_t> nearest[kSiteSlots];
  std::size_t count = 0;
  for (std::size_t k = 0; k < coverages.size(); ++k) {
    if (!in.sim.siteKnown(k)) continue;
    const double d = (coverages[k]->site().position_m - in.p.head<2>()).norm();
    std::size_t pos = std::min(count, kSiteSlots);
    while (pos > 0 && nearest[pos - 1].first > d) {
      if (pos < kSiteSlots) nearest[pos] = nearest[pos - 1];
      --pos;
    }
    if (pos < kSiteSlots) {
      nearest[pos] = {d, k};
      count = std::min(count + 1, kSiteSlots);
    }
  }
  for (std::size_t j = 0; j < kSiteSlots; ++j) {
    if (j >= count) {
      w.put(0.0), w.put(0.0), w.put(kSiteMarginLimit);
      continue;
    }
    const RadarSite& site = coverages[nearest[j].second]->site();
    const double bearing = std::atan2(site.position_m.y() - in.p.y(), site.position_m.x() - in.p.x());
    w.put(std::sin(wrapAngle(bearing - in.st.track_rad)));
    w.put(std::cos(wrapAngle(bearing - in.st.track_rad)));
    w.put(std::min(nearest[j].first / site.range_m, kSiteMarginLimit));
  }
}

void putWind(const ObservationInput& in, ObservationWriter& w) {
  if (!in.config.wind_observation) return;
  const Eigen::Vector3d wind = in.toBody(in.sim.wind()) / in.sc.aircraft.cruise_speed_m_s;
  for (int a = 0; a < 3; ++a) w.put(wind[a]);
}

struct BlockSpec {
  const char* name;
  const char* scale;
  const char* doc;
  std::size_t (*size)(const EnvConfig&);
  void (*write)(const ObservationInput&, ObservationWriter&);
};

/// The blocks in the order of the observation: the one definition of its layout.
const BlockSpec kBlocks[] = {
    {"goal_vector", "distance_scale_m", "the vector to the goal in the heading frame (x along the track, y left, z up)",
     [](const EnvConfig&) -> std::size_t { return 3; }, putGoalVector},
    {"start_vector", "distance_scale_m", "the vector to the start in the heading frame",
     [](const EnvConfig&) -> std::size_t { return 3; }, putStartVector},
    {"goal_distance", "the initial distance", "the distance to the goal",
     [](const EnvConfig&) -> std::size_t { return 1; }, putGoalDistance},
    {"height", "height_scale_m", "the height above the ground", [](const EnvConfig&) -> std::size_t { return 1; },
     putHeight},
    {"goal_bearing", "1", "sin and cos of (the goal bearing - the track), the difference wrapped (wrapAngle)",
     [](const EnvConfig&) -> std::size_t { return 2; }, putGoalBearing},
    {"climb", "the climb limit", "the climb angle", [](const EnvConfig&) -> std::size_t { return 1; }, putClimb},
    {"track", "1", "sin and cos of the track angle", [](const EnvConfig&) -> std::size_t { return 2; }, putTrack},
    {"terrain_profile", "height_scale_m", "the altitude above the terrain at each profile_ahead_m distance ahead "
     "along the track", [](const EnvConfig& c) -> std::size_t { return c.profile_ahead_m.size(); }, putTerrainProfile},
    {"threats", "threat_scale_m; the cruise speed", "threat_slots nearest perceived threats (by F of Eq 1), nearest "
     "first, 8 each: the vector to the nearest point of the field surface / threat_scale_m (3), the velocity / the "
     "cruise speed (3), R_obs / threat_scale_m (1), present (1); empty slots all 0",
     [](const EnvConfig& c) -> std::size_t { return static_cast<std::size_t>(c.threat_slots) * kThreatFeatures; },
     putThreats},
    {"previous_action", "1", "the previous step's action, clipped to [-1, 1]",
     [](const EnvConfig&) -> std::size_t { return 4; }, putPreviousAction},
    {"foresight_margins", "1 km", "with foresight_observation: the safety filter's look-ahead margins of keeping the "
     "previous action, of breaking left and of breaking right (foresightMargins)",
     [](const EnvConfig& c) -> std::size_t { return c.foresight_observation ? 3 : 0; }, putForesightMargins},
    {"map_edge", "10 km", "with edge_observation: how far the map reaches straight ahead, to the left and to the "
     "right of the track (distanceToEdge)", [](const EnvConfig& c) -> std::size_t { return c.edge_observation ? 3 : 0; },
     putMapEdge},
    {"radar_sites", "500 m; the site's range", "with site_observation: of the radar sites known now, the margin "
     "below their coverage here (the lowest altitude one in range sees, minus the altitude) / 500 m, clipped to +-2 "
     "(1); how many see the aircraft / 3 (1); the same margin at 9 probes 3, 6 and 12 km ahead on bearings -45, 0 "
     "and 45 degrees off the track, at the present height above the ground (15); the nearest two sites: sin and "
     "cos of their bearing off the track, distance / range (2 x 3; an empty slot 0, 0, 2)",
     [](const EnvConfig& c) -> std::size_t { return c.site_observation ? kSiteObservationSize : 0; }, putRadarSites},
    {"wind", "the cruise speed", "with wind_observation: the wind the aircraft flies in (its air data) in the heading "
     "frame (x along the track, y left, z up)", [](const EnvConfig& c) -> std::size_t { return c.wind_observation ? 3 : 0; },
     putWind},
};

}  // namespace

std::vector<ObservationBlock> observationLayout(const EnvConfig& config) {
  std::vector<ObservationBlock> out;
  std::size_t start = 0;
  for (const BlockSpec& b : kBlocks) {
    out.push_back({b.name, start, b.size(config), b.scale, b.doc});
    start += out.back().size;
  }
  return out;
}

std::size_t EnvConfig::observationSize() const {
  std::size_t size = 0;
  for (const BlockSpec& b : kBlocks) size += b.size(*this);
  return size;
}

void buildObservation(const FlightSimulator& sim, const EnvConfig& config, double initial_distance,
                      const float previous_action[4], float* out) {
  const ObservationInput in{sim, config, initial_distance, previous_action};
  ObservationWriter writer{out};
  for (const BlockSpec& b : kBlocks) {
    const std::size_t size = b.size(config), before = writer.k;
    if (size == 0) continue;  // a block that is off writes nothing
    b.write(in, writer);
    if (writer.k - before != size)  // the layout is the one definition: a writer that disagrees is a bug
      throw std::logic_error(std::string("observation block '") + b.name + "' wrote " + std::to_string(writer.k - before) +
                             " values, its layout says " + std::to_string(size));
  }
}

}  // namespace rfppo
