#pragma once
// Multi-leg routes: turn points (take-off, entry point, drop zone, exit, ...) flown leg by leg
// with one planner (MD-RRT*, the RFPPO policy or IFDS), each leg starting in the state the last
// one ended in (position, track, climb, bank, time: moving threats and the perception go on
// where they were), the legs joined into one flight. A one-leg route is rfppo-plan's
// --start / --goal query.
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rfppo/flight.hpp"
#include "rfppo/md_rrt_star.hpp"
#include "rfppo/policy_pilot.hpp"

namespace rfppo {

/// One turn point of a route: a position in the terrain's local frame (z: altitude above the
/// DEM's datum) and the name the route file gave it ("" when none).
struct TurnPoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  std::string name;
  /// "turn point 3 (DZ)" in messages: 0-based, as the legs count them.
  std::string label(std::size_t index) const;
};

/// The largest route: turn points in one file or command line.
constexpr std::size_t kMaxTurnPoints = 1000;

enum class RoutePlanner { MdRrt, Rfppo, Ifds };
const char* routePlannerName(RoutePlanner planner);  ///< "md-rrt", "rfppo", "ifds"
/// Throws std::invalid_argument naming an unknown planner.
RoutePlanner parseRoutePlanner(const std::string& name);

struct RoutePlanConfig {
  RoutePlanner planner = RoutePlanner::MdRrt;
  // rfppo / ifds: the closed loop of each leg
  bool safety_filter = true;  ///< rfppo: the filter the policy was trained with; ifds flies without
  std::optional<double> sensor_range_m, dropout_probability;  ///< none: the policy's, else the paper's
  std::string ground_field;   ///< "": the policy's, the paper's Eq 3 for ifds
  std::size_t max_steps_per_leg = 0;  ///< 0: 3 x the leg's straight-line time
  // md-rrt
  double time_limit_s = 2.0;  ///< per leg
  MdRrtStarConfig md_rrt;     ///< its band, clearance and seed are set from this config's
  std::optional<double> exposure_weight;  ///< none: 2 with known radar sites, else md_rrt's
  // every planner
  double band_low_m = 450.0, band_high_m = 550.0;
  /// The wind of every leg (Scenario's wind_east_m_s, ...; wind.hpp): rfppo and ifds fly in it
  /// (gusts too), MD-RRT*'s edges fly the steady wind.
  double wind_east_m_s = 0.0, wind_north_m_s = 0.0, gust_sigma_m_s = 0.0, gust_length_m = 533.4;
  std::uint64_t seed = 1;  ///< leg k plans / perceives with seed + k
  /// A leg that cannot go on from where the last one ended re-plans the last one with another
  /// seed (its end state differs) up to this many times before the route fails there.
  std::size_t replans = 3;
  void validate() const;
};

/// One planned leg, turn point `from` to turn point `to`.
struct LegPlan {
  std::size_t from = 0, to = 1;
  bool found = false;         ///< the leg ended within the goal radius of its turn point
  std::string status;         ///< statusName of its flight ("reached_goal", "terrain_collision", ...)
  std::string reason;         ///< when not found: why, in a sentence naming the turn point
  Scenario scenario;          ///< the leg's (its start state the last leg's end)
  Flight flight;              ///< the leg's record; md-rrt: its planned path stepped through (stepTo)
  FlightMetrics metrics{};
  std::array<float, 4> policy_action_at_end{};  ///< rfppo: the pilot's last action (the next leg starts from it)
  std::size_t replans = 0;  ///< times this leg was planned again (another seed) because the next could not go on from its end
  // md-rrt's statistics (zero / NaN for the field planners)
  double planning_time_s = 0.0, first_solution_time_s = -1.0, cost = NAN;
  std::size_t nodes = 0, iterations = 0;
};

struct RoutePlan {
  std::vector<LegPlan> legs;  ///< up to the first leg not found (a route cannot go on from a crash)
  Flight flight;              ///< the legs joined, each leg's first point (the last one's end) once
  Scenario scenario;          ///< the whole route's: first turn point to last, for `metrics`
  FlightMetrics metrics{};
  bool complete = false;      ///< every turn point reached
  std::string reason;         ///< when not: the first unreached leg's
};

/// Throws std::invalid_argument naming the first bad turn point: fewer than 2 or more than
/// kMaxTurnPoints, non-finite, off the map, under the ground (below min_clearance_m above it),
/// inside a static threat, or within goal_radius_m of the one before it.
void checkTurnPoints(const std::vector<TurnPoint>& points, const Terrain& terrain, const std::vector<Threat>& threats,
                     double min_clearance_m, double goal_radius_m);

/// Plans every leg in turn (checkTurnPoints first); a leg that fails from the last one's end
/// re-plans that one (config.replans). `pilot` is the policy for RoutePlanner::Rfppo
/// (required then, ignored otherwise); its goal radius and perception are the legs'. Known radar
/// sites enter MD-RRT*'s cost and the policy's corridor; an unknown site the aircraft perceives
/// on one leg is known on the next.
RoutePlan planRoute(std::shared_ptr<const Terrain> terrain, const AircraftConfig& aircraft,
                    const std::vector<TurnPoint>& points, const std::vector<Threat>& threats,
                    const std::vector<RadarSite>& sites, const RoutePlanConfig& config, PolicyPilot* pilot = nullptr);

/// The goal radius of a route's legs: the policy's for rfppo, else the scenario default (1500 m).
double routeGoalRadius(const RoutePlanConfig& config, const PolicyPilot* pilot);

}  // namespace rfppo
