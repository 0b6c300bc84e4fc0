#pragma once
// A scenario: terrain, start, goal, threats, aircraft, field and perception settings; and
// the paper's scenario generator.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "rfppo/air_defence_sites.hpp"
#include "rfppo/aircraft.hpp"
#include "rfppo/fluid_field.hpp"
#include "rfppo/radar_site.hpp"
#include "rfppo/radar_site_network.hpp"
#include "rfppo/config_table.hpp"
#include "rfppo/terrain.hpp"
#include "rfppo/threat.hpp"

namespace rfppo {

struct PerceptionConfig {
  double sensor_range_m = 10000.0;  ///< threats are seen only within this distance
  double dropout_probability = 0.05;  ///< per step and threat, its information is lost
  /// The aircraft's tracker keeps a threat it perceived through up to this many consecutive
  /// dropouts (docs/model.md 5.3; 0: none, the paper's perception).
  std::size_t track_coast_steps = 0;
  void validate() const;
};

struct Scenario {
  /// The DEM the aircraft plans and flies by (its field, observation, safety filter, ground
  /// safety). When `truth_terrain` is set, it is not the ground (terrain_error.hpp): collisions,
  /// clearances, heights above the ground and the radars' line of sight are judged on the truth.
  std::shared_ptr<const Terrain> terrain;
  std::shared_ptr<const Terrain> truth_terrain;
  /// Extra clearance for the DEM's error (docs/model.md 1.4): added to the aircraft's minimum
  /// clearance in the ground-safety rule and the safety filter (0: none).
  double terrain_margin_m = 0.0;
  /// How the planning DEM was made from the truth ("coarse:3", "noise:16,2000,7": the recipe a
  /// scenario file keeps; "" without truth_terrain or for a DEM given as it is).
  std::string terrain_error;
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
  std::vector<Threat> threats;
  /// Ground radars given as mission data (radar_site.hpp), apart from the threats' own radars.
  std::vector<RadarSite> radar_sites;
  /// Fly the corridor through the known sites' coverage (site_corridor.hpp, docs/model.md 2.4):
  /// the flight plans it at take-off into `corridor`, and the field's nominal flow aims
  /// corridor_lookahead_m ahead along it (fieldAttractor) instead of at the goal.
  bool site_corridor = false;
  /// Fly the valley corridor (terrain_corridor.hpp, docs/model.md 2.5): planned at take-off into
  /// `corridor` like the site corridor (the two are exclusive), followed the same way.
  bool terrain_corridor = false;
  double corridor_lookahead_m = 1500.0;
  double corridor_clearance_m = 500.0;  ///< the height above the ground the corridor's exposure is judged at
  double corridor_length_factor = 1.15;  ///< the corridor is no longer than this x the start-goal line
  /// Near a threat the field aims at the goal again: 0 when a threat is near the aircraft, 1 only
  /// when a threat stands between the aircraft and the corridor's point (docs/model.md 2.4).
  std::size_t corridor_threat_rule = 1;
  std::vector<Eigen::Vector3d> corridor;
  AircraftConfig aircraft;
  FluidFieldConfig field;
  PerceptionConfig perception;
  double dt_s = 1.0;
  double goal_radius_m = 1500.0;
  double band_low_m = 450.0;   ///< clearance band (paper: 450 m .. 550 m)
  double band_high_m = 550.0;
  std::size_t max_steps = 0;   ///< 0: 3x the straight-line time to the goal
  std::uint64_t seed = 0;      ///< perception dropouts
  /// Initial track angle; NaN = toward the goal.
  double initial_track_rad = std::numeric_limits<double>::quiet_NaN();
  /// The state a flight starts in (defaults: a new flight, level, wings level, at t = 0). A leg of
  /// a multi-leg route starts in the state the last leg ended in (route_plan.hpp), so that moving
  /// threats and the roll-rate limit go on where they were.
  double initial_climb_rad = 0.0;
  double initial_turn_rate_rad_s = 0.0;  ///< the heading rate flown on the step before the start
  double start_time_s = 0.0;
  /// The steady wind (m/s; the local frame: x east, y north) and the gusts on it (wind.hpp):
  /// their RMS per axis (0: none) and scale length. Still air by default.
  double wind_east_m_s = 0.0, wind_north_m_s = 0.0;
  double gust_sigma_m_s = 0.0, gust_length_m = 533.4;
  /// Navigation error (docs/model.md 5.2): what the aircraft believes its position is, minus the
  /// truth, a Gauss-Markov process per axis of these RMS (GNSS horizontal, baro altitude) and
  /// correlation time. The aircraft decides on the belief and is judged on the truth. 0: none.
  double nav_horizontal_sigma_m = 0.0, nav_vertical_sigma_m = 0.0, nav_correlation_s = 120.0;

  /// Throws std::invalid_argument naming the bad value: NaN/inf, start or goal off the map or
  /// under the ground, non-positive dt, invalid threats or configs.
  void validate() const;
  std::size_t stepLimit() const;
};

/// The schema of a scenario's settings (Python's Scenario(...) keywords, the bindings' dict): the
/// step, the goal radius, the band, the step limit and the perception, each name with its unit and
/// the range Scenario::validate() checks (a test keeps them equal). Terrain, start, goal, threats,
/// aircraft, field and seed are the scenario's data, given apart.
const SettingTable<Scenario>& scenarioSettings();

struct PaperScenarioConfig {
  double route_length_m = 100000.0;  ///< start-goal distance (shortened on small maps)
  int threat_groups = 10;
  int min_threats_per_group = 1;
  int max_threats_per_group = 2;
  double start_clearance_m = 500.0;  ///< start and goal clearance
  /// Each threat's radar range is drawn uniformly from [min, max] (short-range air-defence
  /// radars, docs/model.md 2.1), from a stream of its own: the threats are the same with or
  /// without radars. 0, 0: no radars.
  double radar_range_min_m = 15000.0, radar_range_max_m = 30000.0;
  /// The radars' antenna height above the ground under the threat's centre; negative: at the
  /// centre (0 - 800 m above the ground). docs/model.md 2.1 on the choice.
  double radar_height_m = 15.0;
  /// "sphere": the paper's spheres of radius R_obs + R_threat; "column": super-ellipsoids rising
  /// from the ground, the same horizontal radius, vertical semi-axis column_height_m and
  /// vertical exponent 2 (Eq 1), so that the field cannot climb over them (docs/model.md 2.1).
  std::string threat_volume = "sphere";
  double column_height_m = 8000.0;
  /// "paper": the paper's groups of moving spheres (above); "air-defence": the transports' sites
  /// (rfppo/air_defence_sites.hpp, docs/model.md 2.2), spaced for an aircraft turning on
  /// site_turn_radius_m and perceived within site_sensor_range_m.
  std::string threat_set = "paper";
  int sites = 6;
  double site_turn_radius_m = 4919.0;
  double site_engagement_min_m = 2000.0, site_engagement_max_m = 3500.0;
  double site_lateral_spread_m = 8000.0;
  double site_sensor_range_m = 25000.0;
  /// Radar sites as mission data (radar_site_network.hpp, docs/model.md 2.3), drawn from a stream
  /// of their own (the threats stay the same): radar_sites of the map's candidates near the route.
  int radar_sites = 0;
  double radar_site_spacing_m = 10000.0, radar_site_lateral_m = 20000.0;
  double radar_site_range_m = 40000.0, radar_site_mast_m = 15.0;
  double radar_site_known_probability = 1.0;
  RadarSiteDraw radarSiteDraw() const;
  /// Throws std::invalid_argument naming a setting outside its range or min > max threats.
  void validate() const;
};

/// The schema of PaperScenarioConfig.
const SettingTable<PaperScenarioConfig>& paperScenarioSettings();

/// The paper's experiment on a map: start and goal about 100 km apart across the map's most
/// mountainous stretch along its long axis, 10 groups of moving threats (sine, circular,
/// tangent, straight) near the route, perception 10 km with 5 % dropouts. Deterministic in seed.
/// The corridor (the most mountainous window) is found once per generator; sample() is cheap.
class PaperScenarioGenerator {
 public:
  PaperScenarioGenerator(std::shared_ptr<const Terrain> terrain, const PaperScenarioConfig& config = {});
  Scenario sample(std::uint64_t seed) const;
  const PaperScenarioConfig& config() const { return config_; }
  const std::shared_ptr<const Terrain>& terrain() const { return terrain_; }

 private:
  /// The scenario's start and goal, route_length_m apart in the corridor (the seed's first draws).
  Scenario routeEnds(std::uint64_t seed, std::mt19937_64& rng) const;

  std::shared_ptr<const Terrain> terrain_;
  PaperScenarioConfig config_;
  bool along_y_ = true;
  double length_ = 0, margin_ = 0, best_centre_ = 0, lo_centre_ = 0, hi_centre_ = 0;
  std::vector<RadarSite> site_candidates_;  ///< the map's (candidateRadarSites), found once
};

Scenario paperScenario(std::shared_ptr<const Terrain> terrain, std::uint64_t seed,
                       const PaperScenarioConfig& config = {});

/// The generator settings of an aircraft class's scenarios (Scenario.generate): the paper's for
/// "paper"; for a transport preset the air-defence sites spaced for its turn radius.
PaperScenarioConfig classScenarioConfig(const AircraftConfig& aircraft);

/// The scenario of `seed` for the aircraft class: paperScenario for "paper" (exactly), else the
/// paper's route with the class's threat set (classScenarioConfig), flown by that aircraft.
Scenario classScenario(std::shared_ptr<const Terrain> terrain, std::uint64_t seed, const AircraftConfig& aircraft);
/// The same with the class's generator settings changed (`config`: classScenarioConfig(aircraft) with
/// some settings replaced, e.g. radar_sites).
Scenario classScenario(std::shared_ptr<const Terrain> terrain, std::uint64_t seed, const AircraftConfig& aircraft,
                       const PaperScenarioConfig& config);

}  // namespace rfppo
