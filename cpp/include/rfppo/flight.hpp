#pragma once
// Flying a scenario: the simulator of one decision step, the record of a whole flight and
// its metrics.
#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "rfppo/radar_coverage.hpp"
#include "rfppo/safety_filter.hpp"
#include "rfppo/scenario.hpp"
#include "rfppo/random_process.hpp"
#include "rfppo/wind.hpp"

namespace rfppo {

enum class FlightStatus { Flying, ReachedGoal, TerrainCollision, ThreatCollision, LeftMap, StepLimit };
const char* statusName(FlightStatus status);

/// Everything recorded about one flight; point k is the state after k steps (k = 0: start).
struct Flight {
  std::vector<Eigen::Vector3d> positions;
  std::vector<double> times, heights_above_ground, climb_angles, track_angles;
  std::vector<FieldAction> actions;      ///< one per step
  std::vector<double> decision_times_s;  ///< one per step (controller + field + correction)
  std::vector<double> threat_distances;  ///< points x threats, distance to each centre (m)
  std::vector<double> min_step_clearances;  ///< one per step: exact minimum over the segment
  /// One per point: how many radars see the aircraft there, the threats' (radar.hpp) and the
  /// radar sites' (radar_coverage.hpp); and how many of those are known sites.
  std::vector<std::uint16_t> detections, known_detections;
  std::size_t threat_count = 0;
  /// One per radar site of the scenario: whether the aircraft knows it at the end of the flight
  /// (a known one from the start, an unknown one once perceived).
  std::vector<std::uint8_t> sites_known;
  std::size_t turn_limited_steps = 0, climb_limited_steps = 0, ground_safety_steps = 0;
  std::size_t obstacle_guard_steps = 0;  ///< steps the obstacle guard changed (obstacle_guard.hpp)
  std::size_t safety_filter_steps = 0;  ///< steps where the safety filter replaced the action
  FlightStatus status = FlightStatus::Flying;
  int hit_threat = -1;
};

/// Metrics of a flight (Table I and more).
struct FlightMetrics {
  bool reached_goal, terrain_collision, threat_collision, left_map;
  double path_length_km, max_climb_deg, smoothness_rad2, min_threat_distance_m,
      clearance_in_band_frac, min_clearance_m, decision_ms_median, decision_ms_p99,
      flight_time_s, max_turn_rate_deg_s, max_climb_rate_deg_s;
  /// Height above ground over the flown points (after the start): median and 90th percentile.
  double agl_median_m, agl_p90_m;
  /// Fraction of steps ending where some radar sees the aircraft, and that time in seconds.
  double exposure_frac, exposure_s;
  /// Fraction of steps ending where some known radar site sees the aircraft.
  double exposure_known_frac;
  /// Steepest descent (positive, like max_climb_deg) and the 99th percentiles of the steps'
  /// climb and descent angles (0 when the flight never climbs / descends).
  double max_dive_deg, climb_p99_deg, dive_p99_deg;
  std::size_t steps;
  std::size_t safety_filter_steps;  ///< steps where the safety filter replaced the action
};
FlightMetrics computeMetrics(const Flight& flight, const Scenario& scenario);

/// One flight, stepped one decision at a time (for controllers outside C++), or run to the
/// end with a fixed action (the IFDS baseline) in one call.
class FlightSimulator {
 public:
  /// With `record` false only the current state is kept (no per-step arrays): for RL envs.
  explicit FlightSimulator(Scenario scenario, bool keep_record = true);

  const Scenario& scenario() const { return scenario_; }
  /// The ground the flight is judged on: the scenario's truth_terrain, else its terrain.
  const Terrain& trueTerrain() const { return scenario_.truth_terrain ? *scenario_.truth_terrain : *scenario_.terrain; }
  const Flight& flight() const { return flight_; }
  /// The state the aircraft believes it is in (with navigation error; the truth without): what
  /// every decision uses (the field, the observation, the safety filter, the correction).
  const AircraftState& state() const { return state_; }
  /// Where the aircraft truly is: what collisions, the goal, the radars and the record use.
  const Eigen::Vector3d& truePosition() const { return true_position_; }
  double time() const { return time_; }
  bool done() const { return flight_.status != FlightStatus::Flying; }
  std::size_t steps() const { return steps_; }
  FlightStatus status() const { return flight_.status; }
  /// Exact minimum clearance of the last step's segment (infinity before the first step).
  double lastStepClearance() const { return last_clearance_; }
  /// The last step's heading rate (rad/s; 0 before the first step, wings level): the roll-rate
  /// limit of the next step and of the safety filter's look-ahead start from its bank.
  double lastTurnRate() const { return turn_rate_; }
  /// The wind the aircraft flies in now (m/s; the scenario's steady wind plus the gusts).
  const Eigen::Vector3d& wind() const { return scenario_.aircraft.wind_m_s; }

  /// Threats the aircraft perceives now (within sensor range, not dropped out this step).
  const std::vector<int>& perceivedThreats() const { return perceived_; }
  /// Every threat's centre, velocity and shape at the current time (evaluated once per step).
  /// Without a record, threats provably too far to be perceived, hit or felt are not
  /// re-evaluated every step: their entry is stale and threatActive() is false.
  const std::vector<ThreatSample>& threatStates() const { return threats_now_; }
  bool threatActive(std::size_t k) const { return active_[k] != 0; }
  /// How many threats' radars see the aircraft now (range and line of sight, radar.hpp): the
  /// simulator's truth, for the record and the reward, never the observation.
  int detections() const { return detections_; }
  /// How many known radar sites see the aircraft now (part of detections()).
  int knownDetections() const { return known_detections_; }
  /// The scenario's radar sites' coverage rasters (in its order), and whether the aircraft knows
  /// each now: a known site from the start, an unknown one from the step it is first perceived
  /// (within the sensor range of its antenna, not dropped out; then it stays known).
  const std::vector<std::shared_ptr<const RadarCoverage>>& siteCoverages() const { return coverages_; }
  bool siteKnown(std::size_t k) const { return site_known_[k] != 0; }
  /// How far the aircraft is inside the coverage of the sites it knows now: its altitude minus
  /// the lowest altitude one of them (within range) sees at its (x, y); -infinity with none.
  double knownCoverageDepth() const { return knownCoverageDepthAt(state_.position); }
  double knownCoverageDepthAt(const Eigen::Vector3d& p) const;

  /// Turns the look-ahead safety filter on (every later step filters its action) or off.
  void setSafetyFilter(const std::optional<SafetyFilterConfig>& config);
  const std::optional<SafetyFilterConfig>& safetyFilter() const { return safety_filter_; }
  /// The threats perceived now as the safety filter predicts them (straight on).
  void predictThreats(std::vector<PredictedThreat>& out) const;
  /// The look-ahead margin of `action` from the current state against the perceived threats
  /// (proposalMargin): what the safety filter would judge, whether it is on or not.
  double proposalMargin(const FieldAction& action, const SafetyFilterConfig& config);
  /// True when the safety filter replaced the last step's action.
  bool lastStepFiltered() const { return last_filtered_; }
  /// What the last step flew: the field action (the filter's when it replaced the proposal),
  /// NaN in every component for a constant-heading manoeuvre of the filter.
  const FieldAction& lastFlownAction() const { return last_flown_; }

  /// Advances one step with `action` (through the safety filter when it is on: the recorded
  /// action is then what was flown, NaN for a constant-heading manoeuvre); `extra_decision_s` (e.g. a Python policy's time) is
  /// added to the step's decision time. Throws std::logic_error when the flight is over.
  FlightStatus step(const FieldAction& action, double extra_decision_s = 0.0);
  /// Steps with a fixed action until the flight ends or `max_steps` more steps were taken.
  FlightStatus run(const FieldAction& action, std::size_t max_steps);
  /// Flies a given path (the global RRT* baseline): each step the unrestricted next point is
  /// one step toward the path point `lookahead` steps past the path point nearest the
  /// aircraft (pure pursuit), then the goal; the same kinematic correction as every step.
  /// `first_decision_s` (the planning time) counts as the first step's decision time. The
  /// recorded actions of these steps are NaN: no field parameters were used.
  FlightStatus runPath(const std::vector<Eigen::Vector3d>& path, std::size_t lookahead, std::size_t max_steps,
                       double first_decision_s = 0.0);
  /// Advances one step to `next` as given: a planned path's next state, flown by the planner's
  /// own aircraft model (MD-RRT*'s edges), so no field, correction or guard; collisions, the goal,
  /// detections and the record as every step. Throws std::invalid_argument for a non-finite state.
  FlightStatus stepTo(const AircraftState& next);

 private:
  void perceive();
  void sampleThreats();
  void detect();
  /// The common end of a step: correction toward `unrestricted_next`, collisions, records.
  FlightStatus advance(const Eigen::Vector3d& unrestricted_next, const FieldAction& recorded_action,
                       std::chrono::steady_clock::time_point started, double extra_decision_s);
  /// The common end of every step: the aircraft in `next`, then threats, detections, collisions, records.
  FlightStatus arrive(const AircraftState& next, const FieldAction& recorded_action,
                      std::chrono::steady_clock::time_point started, double extra_decision_s);
  void record(double decision_s, const FieldAction* action, double step_clearance);

  Scenario scenario_;  ///< its aircraft's wind_m_s is the wind now (wind_)
  WindModel wind_;
  bool record_ = true;
  std::optional<SafetyFilterConfig> safety_filter_;
  bool last_filtered_ = false;
  FieldAction last_flown_{NAN, NAN, NAN, NAN};
  std::vector<PredictedThreat> predicted_;
  std::size_t steps_ = 0;
  double last_clearance_ = INFINITY;
  AircraftState state_;            ///< believed
  Eigen::Vector3d true_position_;  ///< the truth (state_.position without navigation error)
  GaussMarkovProcess nav_error_;   ///< believed minus true position
  double time_ = 0.0;
  Flight flight_;
  std::mt19937_64 rng_, site_rng_;  ///< perception dropouts: the threats', the unknown radar sites'
  std::vector<int> perceived_;
  /// Per threat, the consecutive dropouts its track has been kept through (kNotTracked: no track).
  static constexpr std::size_t kNotTracked = static_cast<std::size_t>(-1);
  std::vector<std::size_t> coasted_;
  std::vector<ThreatSample> threats_now_, threats_before_, seen_, guard_obstacles_;
  int detections_ = 0, known_detections_ = 0;
  std::vector<std::shared_ptr<const RadarCoverage>> coverages_;  ///< on the planning DEM (what the aircraft knows)
  std::vector<std::shared_ptr<const RadarCoverage>> true_coverages_;  ///< on the truth (who sees it)
  std::vector<std::uint8_t> site_known_;
  double turn_rate_ = 0.0;  ///< the last step's (rad/s): the roll-rate limit starts from its bank
  std::vector<std::uint8_t> active_, was_active_;
  std::vector<double> next_sample_time_, relevance_radius_, max_closing_speed_;
};

}  // namespace rfppo
