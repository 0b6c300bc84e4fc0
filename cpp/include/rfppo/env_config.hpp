#pragma once
// The settings of the RL environment (EnvConfig) and their table (envConfigSettings): the one
// schema the bindings, Python's EnvConfig dataclass and policy files read.
#include <cstdint>
#include <string>
#include <vector>

#include "rfppo/action_map.hpp"
#include "rfppo/config_table.hpp"
#include "rfppo/reward.hpp"
#include "rfppo/safety_filter.hpp"
#include "rfppo/scenario.hpp"

namespace rfppo {

struct EnvConfig {
  RewardConfig reward;
  ActionMap action;
  int threat_slots = 4;                  ///< nearest perceived threats in the observation
  double threat_scale_m = 10000.0;       ///< normalisation of threat vectors
  double distance_scale_m = 100000.0;    ///< normalisation of start/goal vectors
  double height_scale_m = 1000.0;        ///< normalisation of heights
  std::vector<double> profile_ahead_m = {500.0, 1000.0, 2000.0, 4000.0, 8000.0};
  bool key_points = true;                ///< Alg 2 reachability checks (when a judge is set)
  std::vector<double> key_distances_m = {90e3, 75e3, 60e3, 45e3, 30e3, 15e3};
  // Applied to generated scenarios:
  std::string aircraft = "paper";        ///< aircraft preset (aircraftPreset)
  std::string ground_field = "paper";    ///< the scenarios' ground field (parseGroundField)
  /// The look-ahead ground field's constants for the env's scenarios (docs/model.md 3.2; IFDS's
  /// FieldConfig defaults are 500 m and 1: these smoother ones were measured for the policy)
  double lookahead_slope_baseline_m = 750.0;
  double lookahead_ground_gain = 2.0;
  /// The share of the climb-angle limit the look-ahead floor assumes (FluidFieldConfig's; 0.6 as IFDS's)
  double lookahead_climb_share = 0.6;
  /// The map-edge deflection of the env's scenarios' field (FluidFieldConfig::edge_margin_m; 0: off)
  double edge_margin_m = 0.0;
  double sensor_range_m = 10000.0;
  double dropout_probability = 0.05;
  /// The tracker keeps a perceived threat through this many consecutive dropouts (PerceptionConfig).
  std::size_t track_coast_steps = 0;
  double goal_radius_m = 1500.0;
  std::size_t max_steps = 0;             ///< 0: the scenario's default limit
  PaperScenarioConfig generator;
  /// Generated scenarios use seeds drawn uniformly from [low, high): by default the training
  /// seeds (validation: 900 000 - 999 999; test: from 1 000 000).
  std::uint64_t scenario_seed_low = 0, scenario_seed_high = 900'000;
  /// false: each episode draws a scenario (from the list, or a seed from the range) at random;
  /// true: environment i's j-th episode takes number (i + j * num_envs) mod count of the list, or
  /// seed low + that mod (high - low) (for evaluation: one env per scenario, in order).
  bool sequential_scenarios = false;
  /// Hard-scenario replay (docs/model.md 6.7): the probability that a generated episode takes
  /// its seed from the list set by BatchEnv::setHardScenarioSeeds (the trainer's recent
  /// hard episodes) instead of the uniform draw; 0: off (and no extra draw: flights as before).
  /// Ignored with sequential_scenarios or a scenario list.
  double hard_replay_probability = 0.0;
  int num_threads = 1;                   ///< threads per batch step
  /// Every environment's flight behind the look-ahead safety filter (docs/model.md 5.1).
  bool safety_filter = false;
  SafetyFilterConfig safety;
  /// Three more observations: the safety filter's look-ahead margins of keeping the previous
  /// action and of breaking left / right (foresightMargins, docs/model.md 6.4), in km.
  bool foresight_observation = false;
  /// Three more observations: how far the map (the DEM the aircraft carries) reaches ahead, to
  /// the left and to the right of the track, in units of 10 km (docs/model.md 6.6).
  bool edge_observation = false;
  /// More observations of the radar sites the aircraft knows (docs/model.md 6.10): how far below
  /// their coverage it is now and at probes ahead, and where the nearest two are.
  bool site_observation = false;
  /// Every flight flies the corridor through the known radar sites' coverage (Scenario::site_corridor).
  bool site_corridor = false;
  /// Every flight flies the valley corridor (Scenario::terrain_corridor).
  bool terrain_corridor = false;
  /// Three more observations (docs/model.md 4.4): the wind the aircraft flies in (its own air
  /// data) in the heading frame, / the cruise speed. Last in the observation.
  bool wind_observation = false;
  /// Training in wind (docs/model.md 4.4): each generated episode gets a steady wind of a speed
  /// uniform in [0, wind_max_m_s] from a uniform direction, drawn from its scenario seed, and gusts
  /// of this RMS (drawTrainingWind). 0, 0: still air.
  double wind_max_m_s = 0.0, wind_gust_sigma_m_s = 0.0;
  /// Throws std::invalid_argument naming a setting outside its range (envConfigSettings()),
  /// or seeds with low >= high.
  void validate() const;
  std::size_t observationSize() const;
};

/// `field` with the ground field and its look-ahead constants of the env a policy was trained in:
/// a policy flies the field it learned (the env's scenarios, rfppo-plan, simulate).
FluidFieldConfig trainedField(const EnvConfig& config, FluidFieldConfig field);

/// The schema of EnvConfig: every setting's name (as Python spells it), unit, range and meaning.
const SettingTable<EnvConfig>& envConfigSettings();

}  // namespace rfppo
