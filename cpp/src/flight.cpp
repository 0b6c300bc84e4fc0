#include "rfppo/flight.hpp"

#include "rfppo/obstacle_guard.hpp"

#include "rfppo/angles.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "rfppo/radar.hpp"
#include "rfppo/segment.hpp"
#include "rfppo/site_corridor.hpp"
#include "rfppo/terrain_corridor.hpp"
#include "validate.hpp"

namespace rfppo {

const char* statusName(FlightStatus status) {
  switch (status) {
    case FlightStatus::Flying: return "flying";
    case FlightStatus::ReachedGoal: return "reached_goal";
    case FlightStatus::TerrainCollision: return "terrain_collision";
    case FlightStatus::ThreatCollision: return "threat_collision";
    case FlightStatus::LeftMap: return "left_map";
    case FlightStatus::StepLimit: return "step_limit";
  }
  return "?";
}

namespace {

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

FlightSimulator::FlightSimulator(Scenario scenario, bool keep_record)
    : scenario_(std::move(scenario)), record_(keep_record) {
  scenario_.validate();
  wind_ = WindModel(scenario_);
  scenario_.aircraft.wind_m_s = wind_.now();
  state_.position = scenario_.start;
  const Eigen::Vector3d to_goal = scenario_.goal - scenario_.start;
  state_.track_rad = std::isnan(scenario_.initial_track_rad) ? std::atan2(to_goal.y(), to_goal.x())
                                                             : scenario_.initial_track_rad;
  state_.climb_rad = scenario_.initial_climb_rad;
  true_position_ = state_.position;
  nav_error_ = GaussMarkovProcess(
      {scenario_.nav_horizontal_sigma_m, scenario_.nav_horizontal_sigma_m, scenario_.nav_vertical_sigma_m},
      scenario_.nav_correlation_s, scenario_.seed ^ 0x9E3779B97F4A7C15ULL);
  if (!nav_error_.off()) state_.position = true_position_ + nav_error_.value();
  turn_rate_ = scenario_.initial_turn_rate_rad_s;
  time_ = scenario_.start_time_s;
  rng_.seed(scenario_.seed ^ 0xD1B54A32D192ED03ULL);
  site_rng_.seed(scenario_.seed ^ 0x8CB92BA72F3D8DD7ULL);
  flight_.threat_count = scenario_.threats.size();
  const std::size_t K = scenario_.threats.size();
  active_.assign(K, 1);
  was_active_.assign(K, 1);
  next_sample_time_.assign(K, -INFINITY);
  relevance_radius_.resize(K);
  max_closing_speed_.resize(K);
  for (std::size_t k = 0; k < K; ++k) {
    const Threat& th = scenario_.threats[k];
    // Beyond this distance a threat is neither perceived, nor hit, nor inside its warning zone,
    // nor seen by its radar.
    relevance_radius_[k] =
        std::max({scenario_.perception.sensor_range_m, th.r_obs_m + th.r_threaten_m, th.radar_range_m}) + 1.0;
    max_closing_speed_[k] = scenario_.aircraft.cruise_speed_m_s + th.motion.maxSpeed() + 1e-9;
  }
  coverages_ = sharedCoverages(scenario_.terrain, scenario_.radar_sites);
  true_coverages_ = scenario_.truth_terrain ? sharedCoverages(scenario_.truth_terrain, scenario_.radar_sites) : coverages_;
  scenario_.aircraft.min_clearance_m += scenario_.terrain_margin_m;
  site_known_.resize(scenario_.radar_sites.size());
  for (std::size_t k = 0; k < site_known_.size(); ++k) site_known_[k] = scenario_.radar_sites[k].known;
  if (scenario_.site_corridor && scenario_.corridor.empty())
    scenario_.corridor = knownSiteCorridor(scenario_, knownCoverages(scenario_.terrain, scenario_.radar_sites),
                                           corridorConfigOf(scenario_));
  if (scenario_.terrain_corridor && scenario_.corridor.empty())
    scenario_.corridor = lowestTerrainCorridor(scenario_, terrainCorridorConfigOf(scenario_));
  threats_now_.resize(K);
  threats_before_.resize(K);  // swapped with threats_now_ every step: both hold K entries
  sampleThreats();
  detect();
  record(0.0, nullptr, INFINITY);
  perceive();
}

void FlightSimulator::detect() {
  detections_ = 0;
  const Terrain& terrain = trueTerrain();
  for (std::size_t k = 0; k < scenario_.threats.size(); ++k)
    if (active_[k] && scenario_.threats[k].radar_range_m > 0.0 &&
        radarSees(terrain, radarPosition(terrain, threats_now_[k].center, scenario_.threats[k].radar_height_m),
                  scenario_.threats[k].radar_range_m, true_position_))
      ++detections_;
  known_detections_ = 0;
  for (std::size_t k = 0; k < true_coverages_.size(); ++k)
    if (true_coverages_[k]->sees(true_position_)) {
      ++detections_;
      known_detections_ += scenario_.radar_sites[k].known;
    }
}

double FlightSimulator::knownCoverageDepthAt(const Eigen::Vector3d& p) const {
  double lowest = INFINITY;
  for (std::size_t k = 0; k < coverages_.size(); ++k) {
    if (!site_known_[k]) continue;
    const RadarCoverage& c = *coverages_[k];
    if ((p - c.antenna()).squaredNorm() > c.site().range_m * c.site().range_m) continue;
    lowest = std::min(lowest, c.lowestSeenAltitude(p.x(), p.y()));
  }
  return p.z() - lowest;
}

void FlightSimulator::sampleThreats() {
  for (std::size_t k = 0; k < scenario_.threats.size(); ++k) {
    was_active_[k] = active_[k];
    if (record_ || time_ >= next_sample_time_[k]) {
      threats_now_[k] = sampleThreat(scenario_.threats[k], time_);
      active_[k] = 1;
      if (!record_) {
        // No closer than relevance_radius before this time, at the largest closing speed.
        const double gap = (threats_now_[k].center - true_position_).norm() - relevance_radius_[k];
        next_sample_time_[k] = gap > 0.0 ? time_ + gap / max_closing_speed_[k] : -INFINITY;
      }
    } else {
      active_[k] = 0;
    }
  }
}

void FlightSimulator::perceive() {
  perceived_.clear();
  const double range2 = scenario_.perception.sensor_range_m * scenario_.perception.sensor_range_m;
  coasted_.resize(scenario_.threats.size(), kNotTracked);
  for (std::size_t k = 0; k < scenario_.threats.size(); ++k) {
    // One random draw per threat and step, seen or not, so dropouts do not depend on geometry.
    const bool dropped = uniform01(rng_) < scenario_.perception.dropout_probability;
    const bool in_range = active_[k] && (threats_now_[k].center - true_position_).squaredNorm() <= range2;
    // A track the tracker keeps through a dropout: perceived at the last step, in range, within the
    // coasting budget (its state is the threat's now, the one-step prediction of a track).
    const bool coasted = dropped && in_range && coasted_[k] < scenario_.perception.track_coast_steps;
    if (!in_range || (dropped && !coasted)) {
      coasted_[k] = kNotTracked;
      continue;
    }
    coasted_[k] = coasted ? coasted_[k] + 1 : 0;
    perceived_.push_back(static_cast<int>(k));
  }
  // Unknown radar sites as the threats, from a stream of their own (the threats' draws stay the same).
  for (std::size_t k = 0; k < site_known_.size(); ++k) {
    if (site_known_[k]) continue;
    const bool dropped = uniform01(site_rng_) < scenario_.perception.dropout_probability;
    if (!dropped && (coverages_[k]->antenna() - true_position_).squaredNorm() <= range2) site_known_[k] = 1;
  }
}

void FlightSimulator::record(double decision_s, const FieldAction* action, double step_clearance) {
  if (!record_) return;
  const Terrain& t = trueTerrain();
  const Eigen::Vector3d& p = true_position_;
  flight_.positions.push_back(p);
  flight_.times.push_back(time_);
  flight_.heights_above_ground.push_back(p.z() - t.heightClamped(p.x(), p.y()));
  flight_.climb_angles.push_back(state_.climb_rad);
  flight_.track_angles.push_back(state_.track_rad);
  for (const ThreatSample& th : threats_now_) flight_.threat_distances.push_back((th.center - p).norm());
  flight_.detections.push_back(static_cast<std::uint16_t>(std::min(detections_, 65535)));
  flight_.known_detections.push_back(static_cast<std::uint16_t>(std::min(known_detections_, 65535)));
  flight_.sites_known = site_known_;
  if (action) {
    flight_.actions.push_back(*action);
    flight_.decision_times_s.push_back(decision_s);
    flight_.min_step_clearances.push_back(step_clearance);
  }
}

FlightStatus FlightSimulator::step(const FieldAction& action, double extra_decision_s) {
  if (done()) throw std::logic_error(std::string("the flight is over (") + statusName(flight_.status) + ")");
  action.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const Terrain& terrain = *scenario_.terrain;
  seen_.clear();
  for (int k : perceived_) seen_.push_back(threats_now_[static_cast<std::size_t>(k)]);
  const double speed = scenario_.aircraft.cruise_speed_m_s;
  last_filtered_ = false;
  FieldAction flown = action;
  if (safety_filter_) {
    predictThreats(predicted_);
    const SafetyDecision d = filterAction(scenario_, state_, predicted_, action, *safety_filter_, turn_rate_);
    last_filtered_ = d.intervened;
    flight_.safety_filter_steps += d.intervened;
    if (d.manoeuvre.kind == Manoeuvre::Kind::Heading) {
      const FieldAction none{NAN, NAN, NAN, NAN};
      last_flown_ = none;
      return advance(state_.position + d.manoeuvre.heading * (speed * scenario_.dt_s), none, t0, extra_decision_s);
    }
    flown = d.manoeuvre.action;
  }
  last_flown_ = flown;
  const Eigen::Vector3d u =
      fieldVelocity(state_.position, fieldAttractor(scenario_, state_.position, seen_), seen_, terrain, flown, scenario_.aircraft,
                    scenario_.field);
  return advance(state_.position + u * scenario_.dt_s, flown, t0, extra_decision_s);
}

void FlightSimulator::predictThreats(std::vector<PredictedThreat>& out) const {
  out.clear();
  for (int k : perceived_)
    out.push_back({threats_now_[static_cast<std::size_t>(k)], scenario_.threats[static_cast<std::size_t>(k)].r_obs_m});
}

double FlightSimulator::proposalMargin(const FieldAction& action, const SafetyFilterConfig& config) {
  action.validate();
  predictThreats(predicted_);
  return rfppo::proposalMargin(scenario_, state_, predicted_, action, config, turn_rate_);
}

void FlightSimulator::setSafetyFilter(const std::optional<SafetyFilterConfig>& config) {
  if (config) config->validate();
  safety_filter_ = config;
}

FlightStatus FlightSimulator::advance(const Eigen::Vector3d& unrestricted_next, const FieldAction& action,
                                      std::chrono::steady_clock::time_point t0, double extra_decision_s) {
  const Terrain& terrain = *scenario_.terrain;
  // The static obstacles, known sites from before take-off (IFDS's promise is for those;
  // moving threats are Eq 7's and the safety filter's).
  guard_obstacles_.clear();
  // An obstacle the aircraft is already in (a scenario may start there) is not guarded: the
  // promise is never to enter one.
  for (std::size_t k = 0; k < scenario_.threats.size(); ++k)
    if (scenario_.threats[k].motion.kind == MotionKind::Static &&
        threatFunction(threats_now_[k], state_.position) > kObstacleOutside)
      guard_obstacles_.push_back(threats_now_[k]);
  // the ground-safety rule keeps an escape that keeps out of them too (the guard's way out)
  CorrectionResult c = kinematicCorrection(state_, unrestricted_next, scenario_.dt_s, scenario_.aircraft, &terrain,
                                           turn_rate_, &guard_obstacles_);
  const GuardedStep guarded =
      keepOutOfObstacles(state_, c.next, guard_obstacles_, scenario_.dt_s, scenario_.aircraft, &terrain, turn_rate_);
  if (guarded.intervened) {
    c.next = guarded.next;
    ++flight_.obstacle_guard_steps;
  }
  flight_.turn_limited_steps += c.turn_limited;
  flight_.climb_limited_steps += c.climb_limited;
  flight_.ground_safety_steps += c.ground_safety;
  return arrive(c.next, action, t0, extra_decision_s);
}

FlightStatus FlightSimulator::stepTo(const AircraftState& next) {
  if (done()) throw std::logic_error(std::string("the flight is over (") + statusName(flight_.status) + ")");
  if (!next.position.allFinite() || !std::isfinite(next.track_rad) || !std::isfinite(next.climb_rad))
    throw std::invalid_argument("stepTo: the next state is not finite");
  const FieldAction none{NAN, NAN, NAN, NAN};
  last_filtered_ = false;
  last_flown_ = none;
  return arrive(next, none, std::chrono::steady_clock::now(), 0.0);
}

FlightStatus FlightSimulator::arrive(const AircraftState& next, const FieldAction& action,
                                     std::chrono::steady_clock::time_point t0, double extra_decision_s) {
  const Terrain& terrain = trueTerrain();  // collisions and clearances on the true ground
  const double decision =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() + extra_decision_s;

  const Eigen::Vector3d from = true_position_;
  turn_rate_ = wrapAngle(next.track_rad - state_.track_rad) / scenario_.dt_s;
  // the aircraft flies the step it decided on its belief: the truth moves by the same displacement
  true_position_ = nav_error_.off() ? next.position : Eigen::Vector3d(true_position_ + (next.position - state_.position));
  state_ = next;
  if (!nav_error_.off()) {
    nav_error_.advance(scenario_.dt_s);
    state_.position = true_position_ + nav_error_.value();
  }
  time_ += scenario_.dt_s;
  if (!wind_.calm()) {
    wind_.advance(scenario_.dt_s);
    scenario_.aircraft.wind_m_s = wind_.now();
  }
  threats_before_.swap(threats_now_);
  sampleThreats();
  detect();

  double step_clearance = INFINITY;
  const Eigen::Vector3d& to = true_position_;
  if (!terrain.contains(to.x(), to.y())) {
    flight_.status = FlightStatus::LeftMap;
  } else {
    // Exact minimum clearance of the step; without a record, a cheap bound that proves the
    // step clear is enough.
    // (the box's corners ordered: a westward or southward step read one cell and could pass a crest)
    const bool surely_clear =
        !record_ && std::min(from.z(), to.z()) - terrain.maxHeightInBox(std::min(from.x(), to.x()), std::max(from.x(), to.x()),
                                                                         std::min(from.y(), to.y()), std::max(from.y(), to.y())) >
                        0.0;
    step_clearance = surely_clear ? INFINITY : terrain.clearance(from, to).min_clearance_m;
    if (step_clearance < 0.0) {
      flight_.status = FlightStatus::TerrainCollision;
    } else {
      for (std::size_t k = 0; k < scenario_.threats.size(); ++k) {
        if (!active_[k]) continue;  // provably out of reach
        // A hit: closer than the fire-control radius R_obs during the step.
        const Eigen::Vector3d before = was_active_[k] ? threats_before_[k].center
                                                      : scenario_.threats[k].centerAt(time_ - scenario_.dt_s);
        if (closestApproach(from, to, before, threats_now_[k].center) < scenario_.threats[k].r_obs_m) {
          flight_.status = FlightStatus::ThreatCollision;
          flight_.hit_threat = static_cast<int>(k);
          break;
        }
      }
    }
    if (flight_.status == FlightStatus::Flying) {
      if (segmentPointDistance(from, to, scenario_.goal) <= scenario_.goal_radius_m)
        flight_.status = FlightStatus::ReachedGoal;
      else if (steps_ + 1 >= scenario_.stepLimit())
        flight_.status = FlightStatus::StepLimit;
    }
  }
  ++steps_;
  last_clearance_ = step_clearance;
  record(decision, &action, step_clearance);
  if (!done()) perceive();
  return flight_.status;
}

FlightStatus FlightSimulator::runPath(const std::vector<Eigen::Vector3d>& path, std::size_t lookahead,
                                      std::size_t max_steps, double first_decision_s) {
  for (const Eigen::Vector3d& p : path)
    if (!p.allFinite()) throw std::invalid_argument("the path has a non-finite point");
  const FieldAction none{NAN, NAN, NAN, NAN};
  const double step_length = scenario_.aircraft.cruise_speed_m_s * scenario_.dt_s;
  std::size_t nearest = 0;
  for (std::size_t k = 0; k < max_steps && !done(); ++k) {
    if (done()) throw std::logic_error("the flight is over");
    const auto t0 = std::chrono::steady_clock::now();
    const Eigen::Vector3d& p = state_.position;
    // The nearest path point, searched forward from the last one (the path is flown in order).
    const std::size_t window_end = std::min(path.size(), nearest + 4 * lookahead + 8);
    double best = INFINITY;
    for (std::size_t i = nearest; i < window_end; ++i) {
      const double d = (path[i] - p).squaredNorm();
      if (d < best) best = d, nearest = i;
    }
    const std::size_t target_index = nearest + lookahead;
    const Eigen::Vector3d target = target_index < path.size() ? path[target_index] : scenario_.goal;
    const Eigen::Vector3d d = target - p;
    const Eigen::Vector3d unrestricted = d.norm() > 1e-9 ? Eigen::Vector3d(p + d * (step_length / d.norm())) : target;
    advance(unrestricted, none, t0, k == 0 ? first_decision_s : 0.0);
  }
  return flight_.status;
}

FlightStatus FlightSimulator::run(const FieldAction& action, std::size_t max_steps) {
  action.validate();
  for (std::size_t k = 0; k < max_steps && !done(); ++k) step(action);
  return flight_.status;
}

namespace {
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (v[j] - v[i]) * (pos - static_cast<double>(i));
}

double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}
}  // namespace

FlightMetrics computeMetrics(const Flight& f, const Scenario& s) {
  FlightMetrics m{};
  m.reached_goal = f.status == FlightStatus::ReachedGoal;
  m.terrain_collision = f.status == FlightStatus::TerrainCollision;
  m.threat_collision = f.status == FlightStatus::ThreatCollision;
  m.left_map = f.status == FlightStatus::LeftMap;
  m.steps = f.actions.size();
  m.safety_filter_steps = f.safety_filter_steps;
  double length = 0.0, max_climb = 0.0, smooth = 0.0;
  std::size_t corners = 0;
  std::vector<double> climbs, dives;  // the steps' flight-path angles (rad), by sign
  for (std::size_t k = 1; k < f.positions.size(); ++k) {
    const Eigen::Vector3d seg = f.positions[k] - f.positions[k - 1];
    length += seg.norm();
    const double angle = std::atan2(seg.z(), seg.head<2>().norm());
    max_climb = std::max(max_climb, std::abs(angle));
    (angle >= 0.0 ? climbs : dives).push_back(std::abs(angle));
    if (k >= 2) {
      const double a = angleBetween(f.positions[k - 1] - f.positions[k - 2], seg);
      smooth += a * a;
      ++corners;
    }
  }
  m.path_length_km = length / 1000.0;
  m.max_climb_deg = max_climb * 180.0 / M_PI;
  m.smoothness_rad2 = corners ? smooth / static_cast<double>(corners) : 0.0;
  m.min_threat_distance_m = INFINITY;
  for (double d : f.threat_distances) m.min_threat_distance_m = std::min(m.min_threat_distance_m, d);
  std::size_t in_band = 0;
  for (std::size_t k = 1; k < f.heights_above_ground.size(); ++k)
    in_band += f.heights_above_ground[k] > s.band_low_m && f.heights_above_ground[k] < s.band_high_m;
  m.clearance_in_band_frac = m.steps ? static_cast<double>(in_band) / static_cast<double>(m.steps) : 0.0;
  const std::vector<double> flown_heights(f.heights_above_ground.begin() + (f.heights_above_ground.empty() ? 0 : 1),
                                          f.heights_above_ground.end());
  m.agl_median_m = quantile(flown_heights, 0.5);
  m.agl_p90_m = quantile(flown_heights, 0.9);
  std::size_t detected_steps = 0;
  for (std::size_t k = 1; k < f.detections.size(); ++k) detected_steps += f.detections[k] > 0;
  m.exposure_frac = m.steps ? static_cast<double>(detected_steps) / static_cast<double>(m.steps) : 0.0;
  m.exposure_s = static_cast<double>(detected_steps) * s.dt_s;
  std::size_t known_steps = 0;
  for (std::size_t k = 1; k < f.known_detections.size(); ++k) known_steps += f.known_detections[k] > 0;
  m.exposure_known_frac = m.steps ? static_cast<double>(known_steps) / static_cast<double>(m.steps) : 0.0;
  constexpr double kDegPerRad = 180.0 / M_PI;
  m.max_dive_deg = dives.empty() ? 0.0 : kDegPerRad * *std::max_element(dives.begin(), dives.end());
  m.climb_p99_deg = kDegPerRad * quantile(climbs, 0.99);
  m.dive_p99_deg = kDegPerRad * quantile(dives, 0.99);
  m.min_clearance_m = INFINITY;
  for (double c : f.min_step_clearances) m.min_clearance_m = std::min(m.min_clearance_m, c);
  m.decision_ms_median = 1e3 * quantile(f.decision_times_s, 0.5);
  m.decision_ms_p99 = 1e3 * quantile(f.decision_times_s, 0.99);
  m.flight_time_s = f.times.empty() ? 0.0 : f.times.back() - f.times.front();
  double max_turn = 0.0, max_climb_rate = 0.0;
  for (std::size_t k = 1; k < f.track_angles.size(); ++k) {
    double dchi = wrapAngle(f.track_angles[k] - f.track_angles[k - 1]);
    max_turn = std::max(max_turn, std::abs(dchi) / s.dt_s);
    max_climb_rate = std::max(max_climb_rate, std::abs(f.climb_angles[k] - f.climb_angles[k - 1]) / s.dt_s);
  }
  m.max_turn_rate_deg_s = max_turn * 180.0 / M_PI;
  m.max_climb_rate_deg_s = max_climb_rate * 180.0 / M_PI;
  return m;
}

}  // namespace rfppo
