#include "rfppo/observation.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "rfppo/angles.hpp"

namespace rfppo {

namespace {
constexpr int kThreatFeatures = 8;
constexpr int kBaseFeatures = 13;  // goal(3) start(3) progress(1) height(1) bearing(2) climb(1) track(2)
constexpr int kForesightFeatures = 3;       // foresight margins: keep, left, right
constexpr double kForesightScaleM = 1000.0;  // ... in km
constexpr int kEdgeFeatures = 3;             // the map's edge: ahead, left, right
constexpr double kEdgeScaleM = 10000.0;      // ... in units of 10 km
constexpr float kObsLimit = 10.0f;
}  // namespace

std::size_t EnvConfig::observationSize() const {
  return kBaseFeatures + profile_ahead_m.size() + static_cast<std::size_t>(threat_slots) * kThreatFeatures + 4 +
         (foresight_observation ? kForesightFeatures : 0) + (edge_observation ? kEdgeFeatures : 0);
}

void buildObservation(const FlightSimulator& sim, const EnvConfig& config_, double initial_distance,
                      const float previous_action[4], float* out) {
  const Scenario& sc = sim.scenario();
  const Terrain& t = *sc.terrain;
  const AircraftState& st = sim.state();
  const Eigen::Vector3d& p = st.position;
  const double c = std::cos(st.track_rad), sn = std::sin(st.track_rad);
  // World -> heading frame (x along the track, y to the left, z up).
  auto toBody = [&](const Eigen::Vector3d& v) {
    return Eigen::Vector3d(c * v.x() + sn * v.y(), -sn * v.x() + c * v.y(), v.z());
  };
  std::size_t k = 0;
  auto put = [&](double v) {
    out[k++] = static_cast<float>(std::clamp(v, -static_cast<double>(kObsLimit), static_cast<double>(kObsLimit)));
  };
  const Eigen::Vector3d to_goal = toBody(sc.goal - p), to_start = toBody(sc.start - p);
  for (int a = 0; a < 3; ++a) put(to_goal[a] / config_.distance_scale_m);
  for (int a = 0; a < 3; ++a) put(to_start[a] / config_.distance_scale_m);
  put((sc.goal - p).norm() / initial_distance);
  const double ground = t.heightClamped(p.x(), p.y());
  put((p.z() - ground) / config_.height_scale_m);
  const double bearing = std::atan2(sc.goal.y() - p.y(), sc.goal.x() - p.x());
  put(std::sin(wrapAngle(bearing - st.track_rad)));
  put(std::cos(wrapAngle(bearing - st.track_rad)));
  put(st.climb_rad / sc.aircraft.max_climb_rad);
  put(sn);
  put(c);
  // Terrain profile ahead along the track: altitude above the terrain there.
  for (double d : config_.profile_ahead_m)
    put((p.z() - t.heightClamped(p.x() + c * d, p.y() + sn * d)) / config_.height_scale_m);
  // The nearest perceived threats (by Eq 1's F), nearest first.
  const int slots = config_.threat_slots;
  if (slots > 0) {
    struct Seen {
      double F;
      int index;
    };
    Seen nearest[64];
    int count = 0;
    const std::vector<ThreatSample>& now = sim.threatStates();
    for (int idx : sim.perceivedThreats()) {
      const double F = threatFunction(now[static_cast<std::size_t>(idx)], p);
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
    for (int j = 0; j < slots; ++j) {
      if (j < count) {
        const Threat& th = sc.threats[static_cast<std::size_t>(nearest[j].index)];
        const ThreatSample& ks = now[static_cast<std::size_t>(nearest[j].index)];
        // Vector to the nearest point of the threat's surface (exact for spheres).
        const double F = std::max(nearest[j].F, 1e-12);
        const Eigen::Vector3d v = toBody((ks.center - p) * (1.0 - 1.0 / std::sqrt(F)));
        const Eigen::Vector3d rel = toBody(ks.velocity) / sc.aircraft.cruise_speed_m_s;
        for (int a = 0; a < 3; ++a) put(v[a] / config_.threat_scale_m);
        for (int a = 0; a < 3; ++a) put(rel[a]);
        put(th.r_obs_m / config_.threat_scale_m);
        put(1.0);
      } else {
        for (int a = 0; a < kThreatFeatures; ++a) put(0.0);
      }
    }
  }
  for (int a = 0; a < 4; ++a) put(previous_action[a]);
  if (config_.foresight_observation) {  // only the perceived threats, as the filter sees them
    std::vector<PredictedThreat> seen;
    sim.predictThreats(seen);
    const ForesightMargins m =
        foresightMargins(sc, st, seen, config_.action.map(previous_action), config_.safety, sim.lastTurnRate());
    put(m.keep_m / kForesightScaleM);  // +-infinity: clipped to the observation limit
    put(m.left_m / kForesightScaleM);
    put(m.right_m / kForesightScaleM);
  }
  if (config_.edge_observation) {  // the aircraft's own map: where it ends, along the track and across it
    const Bounds box = t.bounds();
    put(distanceToEdge(box, p.x(), p.y(), c, sn) / kEdgeScaleM);
    put(distanceToEdge(box, p.x(), p.y(), -sn, c) / kEdgeScaleM);  // left: the track + 90 degrees
    put(distanceToEdge(box, p.x(), p.y(), sn, -c) / kEdgeScaleM);
  }
}

}  // namespace rfppo
