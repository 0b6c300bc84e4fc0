#pragma once
// MD-RRT* (paper II.D, Alg 1): RRT* on OMPL's machinery whose edges are flown with the
// aircraft model of the environment (Eq 8-9 kinematic correction at the same dt), with
// informed sampling in the ellipse of the best solution (OMPL's ProlateHyperspheroid on the
// horizontal position), a horizontal-length + terrain-following cost, and a reachability
// query for the key points of Alg 2.
#include <Eigen/Core>
#include <cstdint>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <vector>

#include <ompl/base/Planner.h>
#include <ompl/datastructures/NearestNeighbors.h>
#include <ompl/util/ProlateHyperspheroid.h>
#include <ompl/util/RandomNumbers.h>

#include "rfppo/aircraft.hpp"
#include "rfppo/radar_coverage.hpp"
#include "rfppo/config_table.hpp"
#include "rfppo/reachability.hpp"
#include "rfppo/terrain.hpp"
#include "rfppo/threat.hpp"

namespace rfppo {

struct MdRrtStarConfig {
  double dt_s = 1.0;               ///< integration step of the edges (the env's dt)
  int steer_steps = 40;            ///< steps per extension (range = steps * V * dt)
  /// ... at least this share of the start-goal distance (long routes); 0: steer_steps only
  double steer_route_fraction = 0.04;
  double min_clearance_m = 100.0;  ///< an edge closer to the terrain is invalid
  double band_low_m = 450.0;       ///< terrain-following band: cost outside it
  double band_high_m = 550.0;
  double tf_weight = 0.02;         ///< cost = horizontal length * (1 + tf_weight * deviation / tf_scale)
  double tf_scale_m = 100.0;
  double goal_radius_m = 1500.0;
  double goal_bias = 0.1;          ///< probability of sampling the goal
  double first_goal_bias = 0.3;    ///< ... until the first solution
  bool rewire_after_first = true;  ///< plain RRT until the first solution, RRT* after it
  double altitude_span_m = 500.0;  ///< samples lie band_low .. band_high + span above the terrain
  /// the same span for Alg 2's reachability check (checkReachability): room to climb over the
  /// terrain ahead matters more there than a low route
  double reachability_altitude_span_m = 1500.0;
  double rewire_radius_factor = 1.5;  ///< near radius = factor * extension range
  int max_parent_candidates = 6;   ///< near nodes tried by ChooseParent
  /// rewire a node with children only when its subtree has at most this many nodes, all of them
  /// re-flown from the new states (0: leaves only)
  int rewire_subtree_limit = 64;
  bool informed = true;            ///< sample the ellipse of the best solution (Alg 1)
  bool predict_threats = true;     ///< check threats at their predicted positions along the edge
  double threat_margin_m = 0.0;    ///< extra distance kept from R_obs
  /// Alg 1's threat term: cost += exposure_weight * horizontal length of the steps some radar
  /// sees (range and line of sight, radar.hpp) at their predicted time; 0: threats only as
  /// obstacles
  double exposure_weight = 0.0;
  /// drop the nodes that cannot improve the solution (cost so far + horizontal distance left
  /// > best cost) whenever the best cost has fallen by 1 %, and reuse their slots
  bool prune = true;
  std::uint32_t seed = 1;
  std::size_t max_nodes = 500000;  ///< tree size limit (with prune: pruned to make room, then stop)
  /// Throws std::invalid_argument naming a setting outside its range (mdRrtStarSettings()) or
  /// a band with low >= high.
  void validate() const;
};

/// The schema of MdRrtStarConfig: every setting is also an OMPL parameter of MdRrtStar
/// (params().setParam(name, value) checks the value against this table).
const SettingTable<MdRrtStarConfig>& mdRrtStarSettings();

/// One state of a flown path.
struct PathPoint {
  Eigen::Vector3d position;
  double track_rad, climb_rad, time_s;
  /// the heading rate of the step that led here (rad/s; NaN: unknown): the next step's bank
  /// moves at most max_roll_rate x dt from its bank
  double turn_rate_rad_s = std::numeric_limits<double>::quiet_NaN();
};

/// MD-RRT*'s motion validator, its one definition of validity (docs/model.md 7): the OMPL state
/// validity checker, every flown step of an edge (steer) and solve()'s start and goal ask it.
class MdRrtMotionValidator {
 public:
  /// Steps of a query among `threats` planned from `start_time_s`, under `config`'s clearance,
  /// threat margin and threat prediction (read when a step is checked).
  MdRrtMotionValidator(const Terrain& terrain, const MdRrtStarConfig& config, const std::vector<Threat>& threats,
                       double start_time_s)
      : terrain_(terrain), config_(config), threats_(threats), start_time_s_(start_time_s) {}
  /// A state: on the map and at least `clearance_m` above the terrain (OMPL's states:
  /// min_clearance_m; a query's start and goal: 0, on or above the ground).
  static bool stateValid(const Terrain& terrain, const Eigen::Vector3d& p, double clearance_m);
  /// A query's start or goal: on the map, on or above the ground.
  bool endpointValid(const Eigen::Vector3d& p) const { return stateValid(terrain_, p, 0.0); }
  /// The flown step a -> b: b on the map, the segment min_clearance_m clear of the terrain, and
  /// every threat farther than R_obs + threat_margin_m from it (at its predicted position
  /// mid-step with predict_threats, else where it was when planning began).
  bool stepValid(const PathPoint& a, const PathPoint& b) const;

 private:
  const Terrain& terrain_;
  const MdRrtStarConfig& config_;
  const std::vector<Threat>& threats_;
  double start_time_s_;
};

class MdRrtStar : public ompl::base::Planner {
 public:
  /// The OMPL space of positions over the terrain (x, y within the map, z in [min, max + 5 km]).
  static ompl::base::SpaceInformationPtr makeSpaceInformation(std::shared_ptr<const Terrain> terrain,
                                                              double min_clearance_m);

  MdRrtStar(std::shared_ptr<const Terrain> terrain, AircraftConfig aircraft, MdRrtStarConfig config = {});

  /// The query: from `start` (position, track, climb) at time `start_time_s` to within
  /// goal_radius of `goal`, avoiding `threats`. Sets the OMPL problem definition too.
  /// `start_turn_rate_rad_s`: the heading rate the aircraft turns at (0: wings level; NaN:
  /// unknown, the first step of each edge from the start is not roll-rate limited).
  void setQuery(const AircraftState& start, double start_time_s, const Eigen::Vector3d& goal,
                std::vector<Threat> threats = {},
                double start_turn_rate_rad_s = std::numeric_limits<double>::quiet_NaN());

  /// The mission's radar sites: the known ones enter exposure_weight's cost (the unknown ones
  /// cannot be planned around). Each checked on the map (std::invalid_argument naming it).
  void setRadarSites(const std::vector<RadarSite>& sites);

  ompl::base::PlannerStatus solve(const ompl::base::PlannerTerminationCondition& ptc) override;
  /// Solves until `time_limit_s` seconds (0: no time limit), `max_iterations` iterations of this
  /// query (0: none) or, with `stop_at_first`, the first solution; sets `elapsed_s`. Throws
  /// std::invalid_argument for a negative or non-finite time or no limit at all (an invalid start
  /// or goal is the returned status).
  ompl::base::PlannerStatus solveWithin(double time_limit_s, std::size_t max_iterations, bool stop_at_first,
                                        double& elapsed_s);
  void clear() override;
  void setup() override;
  void getPlannerData(ompl::base::PlannerData& data) const override;

  const MdRrtStarConfig& config() const { return config_; }
  MdRrtStarConfig& config() { return config_; }
  bool hasSolution() const { return best_goal_ != nullptr; }
  double bestCost() const;
  /// The best path, every dt step (empty without a solution): the tree's path, shortened by
  /// re-flying it with shortcuts when that is cheaper (see smooth()).
  std::vector<PathPoint> path() const;
  /// Dynamic shortcutting: from the start, repeatedly fly (same aircraft model, same validity
  /// checks) to the farthest later path state that can be reached; returns the input when no
  /// valid cheaper path results. Every step of the output is flown, so it stays flyable.
  std::vector<PathPoint> smooth(const std::vector<PathPoint>& path) const;
  double pathCost(const std::vector<PathPoint>& path) const;
  /// The flown path to the node closest to the goal (a partial path when there is no solution).
  std::vector<PathPoint> closestPath() const;
  double closestDistanceToGoal() const { return closest_distance_; }
  std::size_t nodeCount() const { return live_; }  ///< nodes in the tree (pruned ones not)
  std::size_t prunedCount() const { return pruned_; }  ///< nodes pruned in this query so far
  std::size_t iterations() const { return iterations_; }
  double firstSolutionTime() const { return first_solution_s_; }
  std::size_t firstSolutionIterations() const { return first_solution_iterations_; }

 private:
  struct Node {
    PathPoint state;
    double cost = 0.0;
    Node* parent = nullptr;
    std::vector<Node*> children;
    std::vector<PathPoint> edge;  ///< the flown states from the parent (excluding its state)
    bool alive = true;            ///< false: pruned, its slot free for reuse
    /// where the nearest-neighbour structure holds it: the position it was added at. A rewired
    /// node moves (within the arrival tolerance) but keeps its key — OMPL's GNAT finds elements by
    /// distance, so removing and re-adding a moved node could drop another at the same distance.
    Eigen::Vector3d key = Eigen::Vector3d::Zero();
  };
  struct Refly {  ///< a node's new cost and flown edge while its subtree is re-flown
    Node* node;
    double cost;
    std::vector<PathPoint> edge;
  };
  /// Flies `root`'s subtree again from root's new edge (cost root_cost): every child edge toward
  /// the child's old position, re-timed and re-checked. False (out unusable) when an edge does not
  /// arrive, a cost would rise, the goal node would leave the goal region, or the subtree has more
  /// than rewire_subtree_limit nodes.
  struct Edge;
  bool reflySubtree(Node* root, double root_cost, std::vector<PathPoint> root_edge, std::vector<Refly>& out) const;
  struct Edge {
    std::vector<PathPoint> states;
    double cost = 0.0;
    bool reached = false;  ///< ended within the arrival tolerance of the target
  };
  /// Flies from `from` toward `target` for up to `steps` steps (the kinematic correction with
  /// the roll-rate limit from each state's turn rate); stops before the first invalid step
  /// (terrain, threat, off the map).
  Edge steer(const PathPoint& from, const Eigen::Vector3d& target, int steps) const;
  MdRrtMotionValidator validator() const { return {*terrain_, config_, threats_, start_time_}; }
  /// solve()'s steps. The scratch space of one iteration, reused across iterations:
  struct GrowScratch {
    Node query;
    std::vector<Node*> near;
    std::vector<const Node*> ancestors;
    std::vector<Refly> refly;
  };
  /// INVALID_START / INVALID_GOAL when the motion validator refuses the query's start or goal,
  /// else UNKNOWN.
  ompl::base::PlannerStatus checkQueryEnds() const;
  void plantRoot();
  /// Steps per extension: steer_steps, or a share of the start-goal distance on long routes.
  int extensionSteps() const;
  /// One iteration's new node: a sample steered toward from its nearest node, its parent chosen
  /// among the near nodes (`w.near` holds them); nullptr when the iteration adds nothing.
  Node* growTree(int steer_steps, double near_radius, GrowScratch& w);
  /// ChooseParent: the cheapest node of `near` (sorted here by cost plus distance to `end`) whose
  /// flown edge reaches `end`; `parent` (the nearest node on entry), `cost` and `edge` are replaced
  /// when one is cheaper.
  void chooseParent(std::vector<Node*>& near, const PathPoint& end, Node*& parent, double& cost, Edge& edge) const;
  /// Rewire: the near nodes `w.near` that get `node` as their parent (see solve()).
  void rewire(Node* node, GrowScratch& w);
  /// The solution path (exact, or approximate to the closest node) into the problem definition.
  ompl::base::PlannerStatus reportSolution();
  double segmentCost(const PathPoint& a, const PathPoint& b) const;
  Eigen::Vector3d sample();
  double sampleAltitude(double x, double y);
  /// The shortest step over the ground (cruise speed less the wind's speed, x dt): edge step counts.
  double groundStepLength() const;
  std::vector<PathPoint> pathTo(const Node* node) const;
  void updateSolution(Node* node);
  Node* newNode();
  /// True when a node other than `except` is held (by its key) within 1 m of p: a state the tree
  /// already has, where a new one would add nothing and piles of them stall OMPL's GNAT.
  bool occupied(const Eigen::Vector3d& p, const Node* except) const;
  /// Removes every node (and its subtree) whose cost + horizontal distance to the goal radius
  /// exceeds the best cost: none of them can lie on a better path (the cost is at least the
  /// horizontal length).
  void prune();

  std::shared_ptr<const Terrain> terrain_;
  AircraftConfig aircraft_;
  MdRrtStarConfig config_;
  AircraftState start_;
  double start_time_ = 0.0;
  double start_turn_rate_ = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  std::vector<Threat> threats_;
  std::vector<std::shared_ptr<const RadarCoverage>> known_sites_;
  std::deque<Node> nodes_;      ///< every slot (alive or pruned); pointers into it stay valid
  std::vector<Node*> free_;     ///< pruned slots for reuse
  std::size_t live_ = 0, pruned_ = 0;
  double pruned_at_cost_ = INFINITY;  ///< best cost at the last pruning
  std::shared_ptr<ompl::NearestNeighbors<Node*>> nn_;
  ompl::RNG rng_;
  std::shared_ptr<ompl::ProlateHyperspheroid> phs_;
  Node* best_goal_ = nullptr;
  std::vector<PathPoint> smoothed_;  ///< smoothed best path (computed at the end of solve)
  const Node* smoothed_for_ = nullptr;
  double smoothed_for_cost_ = INFINITY;
  Node* closest_ = nullptr;
  double closest_distance_ = 0.0;
  std::size_t iterations_ = 0, first_solution_iterations_ = 0;
  double first_solution_s_ = -1.0;
  bool query_set_ = false;
};

/// Alg 2's key-point check: can the goal be reached from `state` (within `max_iterations`
/// planner iterations, deterministic for a seed)? When not, fail_step is the predicted number
/// of steps that cannot be flown: the remaining distance from the closest reachable state to
/// the goal, over the distance of one step.
Reachability checkReachability(std::shared_ptr<const Terrain> terrain, const AircraftConfig& aircraft,
                               const MdRrtStarConfig& config, const AircraftState& state, double time_s,
                               const Eigen::Vector3d& goal, const std::vector<Threat>& threats,
                               std::size_t max_iterations, double time_limit_s,
                               double turn_rate_rad_s = std::numeric_limits<double>::quiet_NaN());

}  // namespace rfppo
