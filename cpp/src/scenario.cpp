#include "rfppo/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "uniform_draw.hpp"
#include "validate.hpp"

namespace rfppo {

void PerceptionConfig::validate() const {
  detail::requireNonNegative(sensor_range_m, "sensor range");
  detail::requireRange(dropout_probability, 0.0, 1.0, "dropout probability");
  if (track_coast_steps > 100)
    throw std::invalid_argument("track_coast_steps must be at most 100, got " + std::to_string(track_coast_steps));
}

namespace {
constexpr std::size_t kMaxSteps = 10'000'000;
constexpr std::size_t kMaxThreats = 10'000;

void requireOnMapAboveGround(const Terrain& t, const Eigen::Vector3d& p, const std::string& name) {
  detail::requireFinite(p, name);
  if (!t.contains(p.x(), p.y())) {
    const Bounds b = t.bounds();
    throw std::invalid_argument(name + " " + detail::str(p) + " is off the map (x in [" +
                                detail::str(b.xmin) + ", " + detail::str(b.xmax) + "], y in [" +
                                detail::str(b.ymin) + ", " + detail::str(b.ymax) + "])");
  }
  const double h = p.z() - t.height(p.x(), p.y());
  if (h <= 0.0)
    throw std::invalid_argument(name + " " + detail::str(p) + " is " + detail::str(-h) +
                                " m under the ground");
  if (p.z() > t.ceiling())
    throw std::invalid_argument(name + " " + detail::str(p) + " is above the planners' ceiling (" +
                                detail::str(t.ceiling()) + " m: the highest summit + " +
                                detail::str(Terrain::kCeilingAboveSummit_m) + " m)");
}
}  // namespace

void Scenario::validate() const {
  if (!terrain) throw std::invalid_argument("scenario has no terrain");
  requireOnMapAboveGround(*terrain, start, "start");
  requireOnMapAboveGround(*terrain, goal, "goal");
  detail::requireRange(dt_s, 1e-3, 60.0, "dt (s)");
  detail::requirePositive(goal_radius_m, "goal radius");
  detail::requireFinite(band_low_m, "band low");
  detail::requireFinite(band_high_m, "band high");
  if (!(band_low_m < band_high_m))
    throw std::invalid_argument("clearance band needs low < high, got (" + detail::str(band_low_m) +
                                ", " + detail::str(band_high_m) + ")");
  if ((goal - start).norm() <= goal_radius_m)
    throw std::invalid_argument("start lies within the goal radius of the goal");
  if (threats.size() > kMaxThreats)
    throw std::invalid_argument("scenario has " + std::to_string(threats.size()) +
                                " threats, more than the limit of " + std::to_string(kMaxThreats));
  for (std::size_t k = 0; k < threats.size(); ++k) {
    try {
      threats[k].validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("threat " + std::to_string(k) + ": " + e.what());
    }
  }
  if (radar_sites.size() > kMaxRadarSites)
    throw std::invalid_argument("scenario has " + std::to_string(radar_sites.size()) +
                                " radar sites, more than the limit of " + std::to_string(kMaxRadarSites));
  for (std::size_t k = 0; k < radar_sites.size(); ++k) {
    radar_sites[k].validate(*terrain, "radar site " + std::to_string(k));
  }
  if (max_steps > kMaxSteps)
    throw std::invalid_argument("max_steps " + std::to_string(max_steps) + " exceeds the limit of " +
                                std::to_string(kMaxSteps));
  if (!std::isnan(initial_track_rad)) detail::requireFinite(initial_track_rad, "initial track");
  detail::requireRange(initial_climb_rad, -0.5 * M_PI, 0.5 * M_PI, "initial climb (rad)");
  detail::requireRange(initial_turn_rate_rad_s, -M_PI, M_PI, "initial turn rate (rad/s)");
  detail::requireRange(start_time_s, -1e9, 1e9, "start time (s)");
  detail::requireRange(terrain_margin_m, 0.0, 2000.0, "terrain margin (m)");
  detail::requireRange(corridor_lookahead_m, 100.0, 50000.0, "corridor look-ahead (m)");
  detail::requireRange(corridor_clearance_m, 0.0, 5000.0, "corridor clearance (m)");
  detail::requireRange(corridor_length_factor, 1.0, 2.0, "corridor length factor");
  if (site_corridor && terrain_corridor)
    throw std::invalid_argument("site_corridor and terrain_corridor are exclusive: a flight follows one corridor");
  if (corridor_threat_rule > 1)
    throw std::invalid_argument("corridor_threat_rule must be 0 or 1, got " + std::to_string(corridor_threat_rule));
  detail::requireRange(nav_horizontal_sigma_m, 0.0, 1000.0, "navigation error, horizontal RMS (m)");
  detail::requireRange(nav_vertical_sigma_m, 0.0, 1000.0, "navigation error, vertical RMS (m)");
  detail::requireRange(nav_correlation_s, 1.0, 1e5, "navigation error correlation time (s)");
  if (truth_terrain) {
    requireOnMapAboveGround(*truth_terrain, start, "start (on the true ground)");
    requireOnMapAboveGround(*truth_terrain, goal, "goal (on the true ground)");
  }
  detail::requireRange(wind_east_m_s, -100.0, 100.0, "wind east (m/s)");
  detail::requireRange(wind_north_m_s, -100.0, 100.0, "wind north (m/s)");
  detail::requireRange(gust_sigma_m_s, 0.0, 20.0, "gust RMS (m/s)");
  detail::requireRange(gust_length_m, 10.0, 10000.0, "gust scale length (m)");
  const double wind = std::hypot(wind_east_m_s, wind_north_m_s);
  if (wind > 100.0)
    throw std::invalid_argument("the wind (" + detail::str(wind) + " m/s) is faster than 100 m/s");
  if (!(wind + 3.0 * gust_sigma_m_s < 0.8 * aircraft.cruise_speed_m_s))
    throw std::invalid_argument("the wind (" + detail::str(wind) + " m/s, gusts of RMS " + detail::str(gust_sigma_m_s) +
                                " m/s) needs wind + 3 x gust RMS below 0.8 x the cruise speed (" +
                                detail::str(aircraft.cruise_speed_m_s) + " m/s)");
  aircraft.validate();
  field.validate();
  perception.validate();
}

const SettingTable<Scenario>& scenarioSettings() {
  using C = Scenario;
  namespace st = settings;
  constexpr double kPositive = std::numeric_limits<double>::denorm_min();  // validate(): > 0
  constexpr double kFinite = std::numeric_limits<double>::max();  // validate(): finite
  static const SettingTable<C> table = {
      st::earlierName(st::real<C>("dt_s", "s", 1e-3, 60.0, "the decision step", [](C& c) -> double& { return c.dt_s; }), "dt"),
      st::earlierName(st::real<C>("sensor_range_m", "m", 0.0, kFinite, "threats are perceived within this range",
                  [](C& c) -> double& { return c.perception.sensor_range_m; }), "sensor_range"),
      st::real<C>("dropout", "", 0.0, 1.0, "probability that a perceived threat is lost for a step",
                  [](C& c) -> double& { return c.perception.dropout_probability; }),
      st::integer<C>("track_coast_steps", "steps", 0, 100, "the aircraft's tracker keeps a perceived threat through up to "
                     "this many consecutive dropouts (docs/model.md 5.3)",
                     [](C& c) -> std::size_t& { return c.perception.track_coast_steps; }),
      st::earlierName(st::real<C>("goal_radius_m", "m", kPositive, kFinite, "the goal is reached within this distance",
                  [](C& c) -> double& { return c.goal_radius_m; }), "goal_radius"),
      st::real<C>("band_low_m", "m", -kFinite, kFinite, "clearance band, lower edge (below band_high_m)",
                  [](C& c) -> double& { return c.band_low_m; }),
      st::real<C>("band_high_m", "m", -kFinite, kFinite, "clearance band, upper edge",
                  [](C& c) -> double& { return c.band_high_m; }),
      st::integer<C>("max_steps", "steps", 0, static_cast<double>(kMaxSteps), "episode step limit (0: 3x the "
                     "straight-line time to the goal)", [](C& c) -> std::size_t& { return c.max_steps; }),
      st::boolean<C>("site_corridor", "fly the corridor through the known radar sites' coverage, planned at take-off "
                     "(docs/model.md 2.4)", [](C& c) -> bool& { return c.site_corridor; }),
      st::boolean<C>("terrain_corridor", "fly the valley corridor, planned at take-off: the track whose lowest flyable "
                     "profile keeps nearest the band (docs/model.md 2.5)", [](C& c) -> bool& { return c.terrain_corridor; }),
      st::real<C>("corridor_lookahead_m", "m", 100.0, 50000.0, "the field aims this far ahead along the corridor",
                  [](C& c) -> double& { return c.corridor_lookahead_m; }),
      st::real<C>("corridor_clearance_m", "m", 0.0, 5000.0, "the height above the ground the corridor's exposure is judged at",
                  [](C& c) -> double& { return c.corridor_clearance_m; }),
      st::real<C>("corridor_length_factor", "", 1.0, 2.0, "the corridor is no longer than this x the start-goal line",
                  [](C& c) -> double& { return c.corridor_length_factor; }),
      st::integer<C>("corridor_threat_rule", "", 0, 1, "near a threat the field aims at the goal: 0 a threat near the "
                     "aircraft, 1 a threat between the aircraft and the corridor's point",
                     [](C& c) -> std::size_t& { return c.corridor_threat_rule; }),
      st::real<C>("wind_east_m_s", "m/s", -100.0, 100.0, "the steady wind toward the east (local frame x; docs/model.md 4.4)",
                  [](C& c) -> double& { return c.wind_east_m_s; }),
      st::real<C>("wind_north_m_s", "m/s", -100.0, 100.0, "the steady wind toward the north (local frame y)",
                  [](C& c) -> double& { return c.wind_north_m_s; }),
      st::real<C>("gust_sigma_m_s", "m/s", 0.0, 20.0, "the gusts' RMS per axis (0: none; light 1.5, moderate 3, severe 6.4)",
                  [](C& c) -> double& { return c.gust_sigma_m_s; }),
      st::real<C>("gust_length_m", "m", 10.0, 10000.0, "the gusts' scale length (Dryden, 533 m above 2000 ft)",
                  [](C& c) -> double& { return c.gust_length_m; }),
      st::real<C>("nav_horizontal_sigma_m", "m", 0.0, 1000.0, "navigation error, RMS per horizontal axis (GNSS; 0: none)",
                  [](C& c) -> double& { return c.nav_horizontal_sigma_m; }),
      st::real<C>("nav_vertical_sigma_m", "m", 0.0, 1000.0, "navigation error, RMS of the altitude (baro; 0: none)",
                  [](C& c) -> double& { return c.nav_vertical_sigma_m; }),
      st::real<C>("nav_correlation_s", "s", 1.0, 1e5, "navigation error correlation time",
                  [](C& c) -> double& { return c.nav_correlation_s; }),
      st::real<C>("terrain_margin_m", "m", 0.0, 2000.0, "extra clearance kept for the DEM's error (docs/model.md 1.4)",
                  [](C& c) -> double& { return c.terrain_margin_m; }),
  };
  return table;
}

std::size_t Scenario::stepLimit() const {
  if (max_steps > 0) return max_steps;
  const double straight_time = (goal - start).norm() / aircraft.cruise_speed_m_s;
  return std::min<std::size_t>(kMaxSteps, static_cast<std::size_t>(std::ceil(3.0 * straight_time / dt_s)) + 10);
}

using detail::uniform;

const SettingTable<PaperScenarioConfig>& paperScenarioSettings() {
  using C = PaperScenarioConfig;
  namespace st = settings;
  static const SettingTable<C> table = {
      st::real<C>("route_length_m", "m", 1.0, 1e8, "start-goal distance (shortened on small maps)",
                  [](C& c) -> double& { return c.route_length_m; }),
      st::integer<C>("threat_groups", "", 0, 1000, "groups of moving threats near the route",
                     [](C& c) -> int& { return c.threat_groups; }),
      st::integer<C>("min_threats_per_group", "", 0, 10, "threats per group, at least",
                     [](C& c) -> int& { return c.min_threats_per_group; }),
      st::integer<C>("max_threats_per_group", "", 0, 10, "threats per group, at most",
                     [](C& c) -> int& { return c.max_threats_per_group; }),
      st::real<C>("start_clearance_m", "m", 1e-3, 1e5, "height of start and goal above the terrain",
                  [](C& c) -> double& { return c.start_clearance_m; }),
      st::real<C>("radar_range_min_m", "m", 0, 1e6, "each threat's radar range, at least (0, 0: no radars)",
                  [](C& c) -> double& { return c.radar_range_min_m; }),
      st::real<C>("radar_range_max_m", "m", 0, 1e6, "each threat's radar range, at most",
                  [](C& c) -> double& { return c.radar_range_max_m; }),
      st::real<C>("radar_height_m", "m", -1.0, 1e5, "the radars' antenna above the ground under each threat's "
                  "centre (-1: at the centre)", [](C& c) -> double& { return c.radar_height_m; }),
      st::text<C>("threat_volume", "sphere (the paper's) or column (rising from the ground, vertical semi-axis "
                  "column_height_m)", {"sphere", "column"}, [](C& c) -> std::string& { return c.threat_volume; }),
      st::real<C>("column_height_m", "m", 1.0, 1e5, "column threats: vertical semi-axis of Eq 1",
                  [](C& c) -> double& { return c.column_height_m; }),
      st::text<C>("threat_set", "paper (groups of moving spheres) or air-defence (the transports' sites, "
                  "docs/model.md 2.2)", {"paper", "air-defence"}, [](C& c) -> std::string& { return c.threat_set; }),
      st::integer<C>("sites", "", 0, 100, "air-defence: sites drawn (fewer where the spacing rule leaves no room)",
                     [](C& c) -> int& { return c.sites; }),
      st::real<C>("site_turn_radius_m", "m", 100.0, 1e5, "air-defence: the turn radius the sites are spaced for "
                  "(two of it clear between zones and around start and goal)",
                  [](C& c) -> double& { return c.site_turn_radius_m; }),
      st::real<C>("site_engagement_min_m", "m", 100.0, 1e5, "air-defence: kill-zone radius R_obs, at least",
                  [](C& c) -> double& { return c.site_engagement_min_m; }),
      st::real<C>("site_engagement_max_m", "m", 100.0, 1e5, "air-defence: kill-zone radius R_obs, at most",
                  [](C& c) -> double& { return c.site_engagement_max_m; }),
      st::real<C>("site_lateral_spread_m", "m", 0.0, 1e5, "air-defence: site centres within this of the route line",
                  [](C& c) -> double& { return c.site_lateral_spread_m; }),
      st::real<C>("site_sensor_range_m", "m", 0.0, 1e6, "air-defence: the scenarios' perception range",
                  [](C& c) -> double& { return c.site_sensor_range_m; }),
      st::integer<C>("radar_sites", "", 0, 100, "radar sites as mission data: this many of the map's candidates "
                     "near the route (docs/model.md 2.3; 0: none)", [](C& c) -> int& { return c.radar_sites; }),
      st::real<C>("radar_site_spacing_m", "m", 1000.0, 1e6, "radar sites: the candidates' lattice (one per cell, at a "
                  "fixed place in it)", [](C& c) -> double& { return c.radar_site_spacing_m; }),
      st::real<C>("radar_site_lateral_m", "m", 0.0, 1e6, "radar sites: candidates within this of the route line",
                  [](C& c) -> double& { return c.radar_site_lateral_m; }),
      st::real<C>("radar_site_range_m", "m", 1.0, 1e6, "radar sites: each one's range",
                  [](C& c) -> double& { return c.radar_site_range_m; }),
      st::real<C>("radar_site_mast_m", "m", 0.0, 1000.0, "radar sites: each one's antenna above the ground",
                  [](C& c) -> double& { return c.radar_site_mast_m; }),
      st::real<C>("radar_site_known_probability", "", 0.0, 1.0, "radar sites: each one known before take-off with "
                  "this probability (else perceived in flight)",
                  [](C& c) -> double& { return c.radar_site_known_probability; }),
  };
  return table;
}

void PaperScenarioConfig::validate() const {
  checkSettings(paperScenarioSettings(), *this, "paper scenario setting");
  if (max_threats_per_group < min_threats_per_group)
    throw std::invalid_argument("paper scenario: max_threats_per_group (" + std::to_string(max_threats_per_group) +
                                ") is below min_threats_per_group (" + std::to_string(min_threats_per_group) + ")");
  if (site_engagement_max_m < site_engagement_min_m)
    throw std::invalid_argument("paper scenario: site_engagement_max_m (" + detail::str(site_engagement_max_m) +
                                ") is below site_engagement_min_m (" + detail::str(site_engagement_min_m) + ")");
  if (radar_range_max_m < radar_range_min_m)
    throw std::invalid_argument("paper scenario: radar_range_max_m (" + detail::str(radar_range_max_m) +
                                ") is below radar_range_min_m (" + detail::str(radar_range_min_m) + ")");
}

RadarSiteDraw PaperScenarioConfig::radarSiteDraw() const {
  RadarSiteDraw d;
  d.sites = radar_sites;
  d.spacing_m = radar_site_spacing_m;
  d.lateral_m = radar_site_lateral_m;
  d.range_m = radar_site_range_m;
  d.mast_m = radar_site_mast_m;
  d.known_probability = radar_site_known_probability;
  return d;
}

PaperScenarioGenerator::PaperScenarioGenerator(std::shared_ptr<const Terrain> terrain,
                                               const PaperScenarioConfig& config)
    : terrain_(std::move(terrain)), config_(config) {
  if (!terrain_) throw std::invalid_argument("paper scenario needs a terrain");
  config.validate();
  site_candidates_ = candidateRadarSites(*terrain_, config.radarSiteDraw());
  const Terrain& t = *terrain_;
  const Bounds b = t.bounds();
  along_y_ = (b.ymax - b.ymin) >= (b.xmax - b.xmin);
  const double long_lo = along_y_ ? b.ymin : b.xmin, long_hi = along_y_ ? b.ymax : b.xmax;
  const double long_extent = long_hi - long_lo;
  margin_ = std::min(3000.0, 0.05 * long_extent);
  length_ = std::min(config.route_length_m, long_extent - 2.0 * margin_ - 2000.0);
  if (length_ < 5000.0)
    throw std::invalid_argument("the map is too small for the paper scenario (needs >= 5 km routes)");

  // The most mountainous stretch of the long axis: the window of the route's length with
  // the highest mean terrain height (mean over the map's width, sampled every grid node).
  const GridSpec& g = t.grid();
  const std::size_t n_long = along_y_ ? g.rows : g.cols, n_lat = along_y_ ? g.cols : g.rows;
  std::vector<double> line_mean(n_long, 0.0);
  for (std::size_t i = 0; i < n_long; ++i) {
    double sum = 0.0;
    for (std::size_t j = 0; j < n_lat; ++j)
      sum += along_y_ ? t.heights()[i * g.cols + j] : t.heights()[j * g.cols + i];
    line_mean[i] = sum / static_cast<double>(n_lat);
  }
  lo_centre_ = long_lo + margin_ + 0.5 * length_ + 1000.0;
  hi_centre_ = long_hi - margin_ - 0.5 * length_ - 1000.0;
  best_centre_ = 0.5 * (lo_centre_ + hi_centre_);
  double best_mean = -INFINITY;
  for (double c = lo_centre_; c <= hi_centre_; c += std::max(g.resolution_m, (hi_centre_ - lo_centre_) / 200.0)) {
    const auto i0 = static_cast<std::size_t>(std::clamp((c - 0.5 * length_ - long_lo) / g.resolution_m, 0.0, n_long - 1.0));
    const auto i1 = static_cast<std::size_t>(std::clamp((c + 0.5 * length_ - long_lo) / g.resolution_m, 0.0, n_long - 1.0));
    double sum = 0.0;
    for (std::size_t i = i0; i <= i1; ++i) sum += line_mean[i];
    const double mean = sum / static_cast<double>(i1 - i0 + 1);
    if (mean > best_mean) best_mean = mean, best_centre_ = c;
  }
}

Scenario paperScenario(std::shared_ptr<const Terrain> terrain, std::uint64_t seed,
                       const PaperScenarioConfig& config) {
  return PaperScenarioGenerator(std::move(terrain), config).sample(seed);
}

namespace {

/// Where a threat group of the route gathers: along 15-90 % of the route, within 6 km of its
/// line, on the map, and (after at most 50 attempts) more than 8 km from the start and the goal.
Eigen::Vector2d groupCentre(const Scenario& s, const Bounds& b, std::mt19937_64& rng) {
  const Eigen::Vector2d route = (s.goal - s.start).head<2>();
  const Eigen::Vector2d route_dir = route.normalized();
  const Eigen::Vector2d route_normal(-route_dir.y(), route_dir.x());
  Eigen::Vector2d group_xy;
  for (int attempt = 0;; ++attempt) {
    group_xy = s.start.head<2>() + route * uniform(rng, 0.15, 0.9) +
               route_normal * uniform(rng, -6000.0, 6000.0);
    group_xy.x() = std::clamp(group_xy.x(), b.xmin + 1000.0, b.xmax - 1000.0);
    group_xy.y() = std::clamp(group_xy.y(), b.ymin + 1000.0, b.ymax - 1000.0);
    const double d_start = (group_xy - s.start.head<2>()).norm();
    const double d_goal = (group_xy - s.goal.head<2>()).norm();
    if ((d_start > 8000.0 && d_goal > 8000.0) || attempt > 50) break;
  }
  return group_xy;
}

/// The group's motion pattern `kind` for a threat at `xy` of a group heading along `dir`.
void setGroupMotion(Threat& th, MotionKind kind, const Eigen::Vector2d& xy, const Eigen::Vector2d& dir,
                    std::mt19937_64& rng) {
  switch (kind) {
    case MotionKind::Straight:
      th.motion = Motion::straight(Eigen::Vector3d(dir.x(), dir.y(), 0.0) * uniform(rng, 10.0, 30.0));
      break;
    case MotionKind::Circular: {
      const double r = uniform(rng, 2000.0, 4000.0);
      const double sense = (rng() & 1) ? 1.0 : -1.0;
      th.motion = Motion::circular(xy - dir * r, r, sense * uniform(rng, 10.0, 30.0) / r);
      break;
    }
    case MotionKind::Sine:
      th.motion = Motion::sine(dir, uniform(rng, 1500.0, 3000.0), uniform(rng, 150.0, 300.0),
                               uniform(rng, 5.0, 15.0));
      break;
    case MotionKind::Tangent:
      th.motion = Motion::tangent(dir, uniform(rng, 1500.0, 3000.0), uniform(rng, 150.0, 300.0),
                                  uniform(rng, 5.0, 15.0), 1.2);
      break;
    case MotionKind::Static: break;
  }
}

/// One threat of a group gathered at `group_xy`: within 2 km of it, up to 800 m above the terrain.
Threat groupThreat(const Terrain& t, const PaperScenarioConfig& config, MotionKind kind,
                   const Eigen::Vector2d& group_xy, const Eigen::Vector2d& dir, std::mt19937_64& rng,
                   std::mt19937_64& radar_rng) {
  const Bounds b = t.bounds();
  Threat th;
  // Kill zone R_obs inside a warning band of the same width: the field's super-ellipsoid
  // (Eq 1) is the whole warning zone, R_obs + R_threaten, so the field steers clear of it.
  const double r_obs = uniform(rng, 1500.0, 2500.0);
  Eigen::Vector2d xy = group_xy + Eigen::Vector2d(uniform(rng, -2000.0, 2000.0), uniform(rng, -2000.0, 2000.0));
  xy.x() = std::clamp(xy.x(), b.xmin, b.xmax);
  xy.y() = std::clamp(xy.y(), b.ymin, b.ymax);
  th.center_m = Eigen::Vector3d(xy.x(), xy.y(), t.height(xy.x(), xy.y()) + uniform(rng, 0.0, 800.0));
  th.r_obs_m = r_obs;
  th.r_threaten_m = r_obs;
  th.semi_axes_m = Eigen::Vector3d::Constant(th.r_obs_m + th.r_threaten_m);
  th.exponents = Eigen::Vector3d::Ones();
  if (config.threat_volume == "column") {
    th.semi_axes_m.z() = config.column_height_m;
    th.exponents.z() = 2.0;
  }
  th.radar_range_m = uniform(radar_rng, config.radar_range_min_m, config.radar_range_max_m);
  th.radar_height_m = config.radar_height_m >= 0.0 ? config.radar_height_m : std::numeric_limits<double>::quiet_NaN();
  setGroupMotion(th, kind, xy, dir, rng);
  return th;
}

/// Threat groups along the route, each with one motion pattern; the four patterns cycle.
void addThreatGroups(Scenario& s, const PaperScenarioConfig& config, std::mt19937_64& rng,
                     std::mt19937_64& radar_rng) {
  const Terrain& t = *s.terrain;
  const MotionKind patterns[4] = {MotionKind::Sine, MotionKind::Circular, MotionKind::Tangent,
                                  MotionKind::Straight};
  const int first_pattern = static_cast<int>(rng() % 4);
  for (int group = 0; group < config.threat_groups; ++group) {
    const MotionKind kind = patterns[(first_pattern + group) % 4];
    const int count = config.min_threats_per_group +
                      static_cast<int>(rng() % static_cast<std::uint64_t>(
                                                   config.max_threats_per_group - config.min_threats_per_group + 1));
    const Eigen::Vector2d group_xy = groupCentre(s, t.bounds(), rng);
    const double heading = uniform(rng, -M_PI, M_PI);
    const Eigen::Vector2d dir(std::cos(heading), std::sin(heading));
    for (int k = 0; k < count; ++k) s.threats.push_back(groupThreat(t, config, kind, group_xy, dir, rng, radar_rng));
  }
}

}  // namespace

Scenario PaperScenarioGenerator::sample(std::uint64_t seed) const {
  const PaperScenarioConfig& config = config_;
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ULL + 0x632BE59BD9B4E019ULL);
  std::mt19937_64 radar_rng(seed * 0xBF58476D1CE4E5B9ULL + 0x94D049BB133111EBULL);  // radars: a stream of their own
  Scenario s = routeEnds(seed, rng);
  if (config.threat_set == "air-defence") {
    AirDefenceSiteConfig sites;
    sites.sites = config.sites;
    sites.turn_radius_m = config.site_turn_radius_m;
    sites.engagement_min_m = config.site_engagement_min_m;
    sites.engagement_max_m = config.site_engagement_max_m;
    sites.lateral_spread_m = config.site_lateral_spread_m;
    s.threats = airDefenceSites(*terrain_, s.start, s.goal, sites, rng, radar_rng);
    s.perception.sensor_range_m = config.site_sensor_range_m;
  } else {
    addThreatGroups(s, config, rng, radar_rng);
  }
  if (config.radar_sites > 0) {
    std::mt19937_64 site_rng(seed * 0x94D049BB133111EBULL + 0x2545F4914F6CDD1DULL);
    s.radar_sites = drawRadarSites(site_candidates_, s.start, s.goal, config.radarSiteDraw(), site_rng);
  }
  s.validate();
  return s;
}

Scenario PaperScenarioGenerator::routeEnds(std::uint64_t seed, std::mt19937_64& rng) const {
  const Terrain& t = *terrain_;
  const Bounds b = t.bounds();
  const bool along_y = along_y_;
  const double lat_lo = along_y ? b.xmin : b.ymin, lat_hi = along_y ? b.xmax : b.ymax;
  const double lat_extent = lat_hi - lat_lo;
  const double length = length_;
  const double centre = std::clamp(best_centre_ + uniform(rng, -5000.0, 5000.0), lo_centre_, hi_centre_);
  auto point = [&](double along, double lateral) {
    return along_y ? Eigen::Vector2d(lateral, along) : Eigen::Vector2d(along, lateral);
  };
  auto withClearance = [&](const Eigen::Vector2d& xy, double clearance) {
    return Eigen::Vector3d(xy.x(), xy.y(), t.height(xy.x(), xy.y()) + clearance);
  };
  // Start and goal `length` apart (straight-line, horizontal): lateral positions within the
  // middle 70 % of the map's width, the rest of the distance along the long axis.
  const double lat_margin = 0.15 * lat_extent;
  const double start_lat = uniform(rng, lat_lo + lat_margin, lat_hi - lat_margin);
  const double max_shift = std::min(0.35 * length, 0.5 * lat_extent);
  const double goal_lat = std::clamp(start_lat + uniform(rng, -max_shift, max_shift), lat_lo + lat_margin,
                                     lat_hi - lat_margin);
  const double along = std::sqrt(std::max(0.0, length * length - (goal_lat - start_lat) * (goal_lat - start_lat)));
  Scenario s;
  s.terrain = terrain_;
  s.seed = seed;
  s.start = withClearance(point(centre - 0.5 * along, start_lat), config_.start_clearance_m);
  s.goal = withClearance(point(centre + 0.5 * along, goal_lat), config_.start_clearance_m);
  return s;
}

}  // namespace rfppo

namespace rfppo {

PaperScenarioConfig classScenarioConfig(const AircraftConfig& aircraft) {
  PaperScenarioConfig c;
  if (aircraft.preset == "paper") return c;
  c.threat_set = "air-defence";
  c.site_turn_radius_m = aircraft.minTurnRadius();
  return c;
}

Scenario classScenario(std::shared_ptr<const Terrain> terrain, std::uint64_t seed, const AircraftConfig& aircraft) {
  return classScenario(std::move(terrain), seed, aircraft, classScenarioConfig(aircraft));
}

Scenario classScenario(std::shared_ptr<const Terrain> terrain, std::uint64_t seed, const AircraftConfig& aircraft,
                       const PaperScenarioConfig& config) {
  aircraft.validate();
  Scenario s = paperScenario(std::move(terrain), seed, config);
  s.aircraft = aircraft;
  s.validate();
  return s;
}

}  // namespace rfppo
