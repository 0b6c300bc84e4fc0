#include "rfppo/aircraft.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "rfppo/angles.hpp"
#include "rfppo/obstacle_guard.hpp"
#include "validate.hpp"

namespace rfppo {

void AircraftConfig::validate() const {
  // 1 m/s .. 1000 m/s (found by fuzzing: 1e154 m/s overflowed positions to inf and NaN)
  detail::requireRange(cruise_speed_m_s, 1.0, 1000.0, "cruise speed (m/s)");
  detail::requireRange(max_bank_rad, 1e-3, 1.4, "max bank angle (rad)");
  detail::requireRange(max_climb_rad, 1e-3, 1.4, "max climb angle (rad)");
  detail::requireRange(max_dive_rad, 1e-3, 1.4, "max dive angle (rad)");
  detail::requireRange(max_load_factor, 1.0 + 1e-6, 20.0, "max load factor");
  detail::requireRange(min_load_factor, -10.0, std::cos(std::max(max_climb_rad, max_dive_rad)) - 1e-6,
                       "min load factor");
  detail::requireRange(min_clearance_m, 0.0, 10000.0, "min clearance (m)");
  detail::requireRange(safety_horizon_s, 0.0, 600.0, "safety horizon (s)");
  detail::requireRange(max_roll_rate_rad_s, 0.0, 10.0, "max roll rate (rad/s)");
  detail::requireFinite(wind_m_s, "wind (m/s)");
  if (!(wind_m_s.norm() < 0.9 * cruise_speed_m_s))
    throw std::invalid_argument("the wind (" + detail::str(wind_m_s.norm()) + " m/s) must be below 0.9 x the cruise speed (" +
                                detail::str(cruise_speed_m_s) + " m/s)");
  performance.validate();
}

AltitudeLimits AircraftConfig::limitsAt(double altitude) const {
  AltitudeLimits l{max_dive_rad, max_load_factor, min_load_factor, max_climb_rad};
  if (!performance.enabled) return l;
  const PerformancePoint p = performance.at(cruise_speed_m_s, altitude);
  l.performance = true;
  l.excess_sin = p.excess_sin, l.induced_sin = p.induced_sin, l.margin = performance.planning_margin;
  l.dive_rad = std::min(max_dive_rad, std::asin(std::clamp(performance.planning_margin * p.descent_sin, -1.0, 1.0)));
  l.pull_up_load_factor = std::min(max_load_factor, p.lift_load_factor);
  return l;
}

double AltitudeLimits::climbRad(double load_factor) const {
  if (!performance) return max_climb_rad;
  const double excess = excess_sin - induced_sin * (load_factor * load_factor - 1.0);
  return std::min(max_climb_rad, std::asin(std::clamp(margin * excess, -1.0, 1.0)));
}

double AltitudeLimits::climbRateUp(double gamma, double speed) const {
  return kGravity * (pull_up_load_factor - std::cos(gamma)) / speed;
}

double AltitudeLimits::climbRateDown(double gamma, double speed) const {
  return kGravity * (push_over_load_factor - std::cos(gamma)) / speed;  // negative
}

double AircraftConfig::climbAngleLimit(double altitude, double load_factor) const {
  return limitsAt(altitude).climbRad(load_factor);
}

double AircraftConfig::diveAngleLimit(double altitude) const { return limitsAt(altitude).dive_rad; }

namespace {
/// The level-turn radius v^2 / (g tan bank): its one formula.
double turnRadius(double speed_m_s, double bank_rad) { return speed_m_s * speed_m_s / (kGravity * std::tan(bank_rad)); }
}  // namespace

double AircraftConfig::minTurnRadius() const { return turnRadius(cruise_speed_m_s, max_bank_rad); }

double levelTurnRadius(double speed_m_s, double bank_rad) {
  constexpr double kDeg = M_PI / 180.0;
  if (!(speed_m_s > 0) || !std::isfinite(speed_m_s) || !(bank_rad > 0 && bank_rad < 90 * kDeg))
    throw std::invalid_argument("turn_radius needs speed > 0 and 0 < bank < 90 deg, got " + std::to_string(speed_m_s) +
                                ", " + std::to_string(bank_rad / kDeg));
  return turnRadius(speed_m_s, bank_rad);
}

const SettingTable<AircraftConfig>& aircraftSettings() {
  using C = AircraftConfig;
  namespace st = settings;
  constexpr double kDeg = M_PI / 180.0;
  static const SettingTable<C> table = {
      st::earlierName(st::real<C>("cruise_speed_m_s", "m/s", 1.0, 1000.0, "airspeed, held constant",
                                  [](C& c) -> double& { return c.cruise_speed_m_s; }), "cruise_speed"),
      st::real<C>("max_bank_deg", "deg", 1e-3 / kDeg, 1.4 / kDeg, "bank limit: the turn radius v^2 / (g tan bank)",
                  [](C& c) -> double& { return c.max_bank_rad; }, kDeg),
      st::real<C>("max_climb_deg", "deg", 1e-3 / kDeg, 1.4 / kDeg, "climb-angle limit (Eq 9)",
                  [](C& c) -> double& { return c.max_climb_rad; }, kDeg),
      st::real<C>("max_dive_deg", "deg", 1e-3 / kDeg, 1.4 / kDeg, "dive-angle limit (Eq 9, positive)",
                  [](C& c) -> double& { return c.max_dive_rad; }, kDeg),
      st::real<C>("max_load_factor", "", 1.0 + 1e-6, 20.0, "n_z upper bound of Eq 9 (pull-up)",
                  [](C& c) -> double& { return c.max_load_factor; }),
      st::real<C>("min_load_factor", "", -10.0, 1.0 - 1e-6, "n_z lower bound of Eq 9 (push-over; below the cosine "
                  "of the larger of the climb and dive limits)", [](C& c) -> double& { return c.min_load_factor; }),
      st::earlierName(st::real<C>("min_clearance_m", "m", 0.0, 10000.0, "the ground-safety rule keeps at least this "
                                  "above the ground", [](C& c) -> double& { return c.min_clearance_m; }), "min_clearance"),
      st::earlierName(st::real<C>("safety_horizon_s", "s", 0.0, 600.0, "how far ahead the ground-safety rule looks",
                                  [](C& c) -> double& { return c.safety_horizon_s; }), "safety_horizon"),
  };
  return table;
}

std::string presetNameOf(const AircraftConfig& a) {
  const AircraftConfig paper;
  const bool is_paper = a.cruise_speed_m_s == paper.cruise_speed_m_s && a.max_bank_rad == paper.max_bank_rad &&
                        a.max_climb_rad == paper.max_climb_rad && a.max_dive_rad == paper.max_dive_rad &&
                        a.max_load_factor == paper.max_load_factor && a.min_load_factor == paper.min_load_factor &&
                        a.min_clearance_m == paper.min_clearance_m && a.safety_horizon_s == paper.safety_horizon_s;
  return is_paper ? "paper" : "custom";
}

double AircraftConfig::maxTurnRate() const { return cruise_speed_m_s / minTurnRadius(); }

double AircraftConfig::maxClimbRateUp(double gamma, double altitude) const {
  return limitsAt(altitude).climbRateUp(gamma, cruise_speed_m_s);
}

double AircraftConfig::maxClimbRateDown(double gamma, double altitude) const {
  return limitsAt(altitude).climbRateDown(gamma, cruise_speed_m_s);
}

// Eq 8 (forward, horizontal)
Eigen::Vector2d horizontalArcStep(double track, double turn, double distance) {
  double bx, by;
  if (std::abs(turn) < 1e-9) {
    bx = distance;
    by = 0.0;
  } else {
    const double radius = distance / turn;  // signed: > 0 turns left (counter-clockwise)
    bx = radius * std::sin(turn);
    by = radius * (1.0 - std::cos(turn));
  }
  const double c = std::cos(track), s = std::sin(track);
  return {c * bx - s * by, s * bx + c * by};
}

// Eq 8-9 forward
AircraftState integrateStep(const AircraftState& s, double turn, double new_climb, double dt, double speed) {
  const double mean_climb = 0.5 * (s.climb_rad + new_climb);
  const double distance = speed * dt;
  AircraftState next;
  const Eigen::Vector2d dxy = horizontalArcStep(s.track_rad, turn, distance * std::cos(mean_climb));
  // Height change from the horizontal chord, so that the flown segment's flight-path angle is
  // exactly the mean climb angle (a turning arc's chord is shorter than the arc).
  next.position = s.position + Eigen::Vector3d(dxy.x(), dxy.y(), dxy.norm() * std::tan(mean_climb));
  next.track_rad = wrapAngle(s.track_rad + turn);
  next.climb_rad = new_climb;
  return next;
}

AircraftState flyStep(const AircraftState& s, double turn, double new_climb, double dt, const AircraftConfig& ac) {
  AircraftState next = integrateStep(s, turn, new_climb, dt, ac.cruise_speed_m_s);
  if (!stillAir(ac.wind_m_s)) next.position += ac.wind_m_s * dt;
  return next;
}

Eigen::Vector3d airTarget(const AircraftState& state, const Eigen::Vector3d& unrestricted_next, double dt,
                          const AircraftConfig& ac) {
  const Eigen::Vector3d& w = ac.wind_m_s;
  if (stillAir(w)) return unrestricted_next;
  const Eigen::Vector3d to = unrestricted_next - state.position;
  const double length = to.norm();
  if (!(length > 1e-9)) return unrestricted_next;
  const Eigen::Vector3d d = to / length;
  // ground speed s along d: |s d - w| = V  ->  s^2 - 2 s (d.w) + |w|^2 - V^2 = 0
  const double v = ac.cruise_speed_m_s, dw = d.dot(w);
  const double discriminant = dw * dw - w.squaredNorm() + v * v;
  if (!(discriminant >= 0.0)) return unrestricted_next;
  const double ground_speed = dw + std::sqrt(discriminant);
  if (!(ground_speed > 0.0)) return unrestricted_next;
  return state.position + (ground_speed * d - w) * dt;
}

// Eq 8 (inverse)
DesiredAngles desiredAngles(const AircraftState& state, const Eigen::Vector3d& unrestricted_next) {
  const Eigen::Vector3d d = unrestricted_next - state.position;
  const double horizontal = std::hypot(d.x(), d.y());
  return {horizontal > 1e-9 ? std::atan2(d.y(), d.x()) : state.track_rad,
          d.norm() > 1e-9 ? std::atan2(d.z(), horizontal) : state.climb_rad};
}

// Eq 8 (turn limit)
TurnRange turnRange(double dt, const AircraftConfig& ac, double previous_turn_rate) {
  const double max_turn = ac.maxTurnRate() * dt;
  if (!(ac.max_roll_rate_rad_s > 0.0) || !std::isfinite(previous_turn_rate)) return {-max_turn, max_turn};
  // the bank may move by max_roll_rate x dt from the last step's
  const double v = ac.cruise_speed_m_s;
  const double bank = std::atan(v * previous_turn_rate / kGravity);
  const double roll = ac.max_roll_rate_rad_s * dt;
  auto turnAt = [&](double b) { return kGravity * std::tan(std::clamp(b, -ac.max_bank_rad, ac.max_bank_rad)) / v * dt; };
  return {std::max(-max_turn, turnAt(bank - roll)), std::min(max_turn, turnAt(bank + roll))};
}

LimitedAngle limitTurn(const AircraftState& state, double desired_track, double dt, const AircraftConfig& ac,
                       double previous_turn_rate) {
  const double wanted_turn = wrapAngle(desired_track - state.track_rad);
  const TurnRange range = turnRange(dt, ac, previous_turn_rate);
  return {std::clamp(wanted_turn, range.lo_rad, range.hi_rad), wanted_turn < range.lo_rad || wanted_turn > range.hi_rad};
}

// Eq 9 (climb limits)
namespace {

double ceilingWithin(const AircraftState& state, double dt, double speed, const AltitudeLimits& l, double load_factor) {
  return std::min(l.climbRad(load_factor), state.climb_rad + l.climbRateUp(state.climb_rad, speed) * dt);
}

double floorWithin(const AircraftState& state, double dt, double speed, const AltitudeLimits& l) {
  return std::max(-l.dive_rad, state.climb_rad + l.climbRateDown(state.climb_rad, speed) * dt);
}

/// The limits a step's climb ceiling is taken at (`here`: the start altitude's): those of the
/// highest altitude the step can reach. Under the performance model the climb limit falls with
/// altitude and the step's end flies its climb there; with the start's limit every climbing step
/// ended a little above its own altitude's limit (0.02 deg for the large transport; docs/model.md 4).
AltitudeLimits ceilingLimits(const AircraftState& state, double dt, const AircraftConfig& ac, const AltitudeLimits& here) {
  if (!here.performance) return here;
  return ac.limitsAt(state.position.z() + ac.cruise_speed_m_s * dt * std::sin(here.climbRad()));
}

}  // namespace

double climbCeiling(const AircraftState& state, double dt, const AircraftConfig& ac, double load_factor) {
  const AltitudeLimits here = ac.limitsAt(state.position.z());
  return ceilingWithin(state, dt, ac.cruise_speed_m_s, ceilingLimits(state, dt, ac, here), load_factor);
}

double climbFloor(const AircraftState& state, double dt, const AircraftConfig& ac) {
  return floorWithin(state, dt, ac.cruise_speed_m_s, ac.limitsAt(state.position.z()));
}

namespace {

/// The segment keeps `min_clearance`: a bound from the max pyramid first, the exact test where
/// it is not enough. `paper_bound`: the bound as the paper preset's rule has always taken it, with
/// the box's corners unordered — for a segment heading west or south maxHeightInBox then reads
/// one cell, so the bound can pass a segment the exact test would refuse (kept so that the paper
/// preset's flights stay as they were; docs/model.md 4).
bool segmentClears(const Terrain& terrain, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double min_clearance,
                   bool paper_bound = false) {
  const double lowest = std::min(a.z(), b.z());
  const double highest = paper_bound ? terrain.maxHeightInBox(a.x(), b.x(), a.y(), b.y())
                                     : terrain.maxHeightInBox(std::min(a.x(), b.x()), std::max(a.x(), b.x()),
                                                              std::min(a.y(), b.y()), std::max(a.y(), b.y()));
  if (lowest - highest >= min_clearance) return true;
  return terrain.clears(a, b, min_clearance);
}

/// A step keeps `min_clearance` (segmentClears), or it ends off the map (the flight's end there).
bool stepClears(const Terrain& terrain, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double min_clearance) {
  return !terrain.contains(b.x(), b.y()) || !terrain.contains(a.x(), a.y()) || segmentClears(terrain, a, b, min_clearance);
}

}  // namespace

AltitudeLimits escapeLimits(double altitude, const AircraftConfig& ac) {
  AltitudeLimits top = ac.limitsAt(altitude);
  if (top.performance)  // where the escape would end: the limits only fall with altitude
    top = ac.limitsAt(altitude + ac.cruise_speed_m_s * ac.safety_horizon_s * std::sin(top.climbRad()));
  return top;
}

bool escapeClearsTerrain(const AircraftState& state, const AircraftConfig& ac, const Terrain& terrain) {
  return escapeClearsTerrain(state, ac, terrain, escapeLimits(state.position.z(), ac));
}

namespace {

using Obstacles = std::vector<ThreatSample>;  // the static ones an escape keeps out of (obstacle_guard.hpp)

constexpr double kSubStep = 2.5;      // s, the straight escape's sub-step
constexpr double kEscapeSlack = 0.1;  // with turning_escape, a new step's escape keeps 10 % more clearance
constexpr int kMaxPoints = 256;       // horizon <= 600 s at 2.5 s sub-steps

/// An escape's path: its points with the times they are reached, and their bounding box.
struct EscapePath {
  std::array<Eigen::Vector3d, kMaxPoints> point;
  std::array<double, kMaxPoints> time;
  int size = 0;
  double zmin = INFINITY, xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
  Eigen::Vector3d wind = Eigen::Vector3d::Zero();  ///< the air mass's drift: a point flown (air-relative) at t is wind t further
  /// The point (x, y, z) of the air-relative path at time t (since the path's start), drifted.
  void add(double x, double y, double z, double t) {
    if (!stillAir(wind)) x += wind.x() * t, y += wind.y() * t, z += wind.z() * t;
    point[size] = Eigen::Vector3d(x, y, z);
    time[size++] = t;
    zmin = std::min(zmin, z);
    xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, y), ymax = std::max(ymax, y);
  }
};

/// How long `path` keeps `min_clearance` (infinity: all of it, or until it leaves the map): one
/// cheap bound for the whole path, then exact clearances only where that bound is not enough
/// (`paper_bound`: segmentClears's).
double clearTime(const EscapePath& path, const Terrain& terrain, double min_clearance, bool paper_bound) {
  if (path.zmin - terrain.maxHeightInBox(path.xmin, path.xmax, path.ymin, path.ymax) >= min_clearance) return INFINITY;
  // Segment by segment: a bound from the max pyramid first, the exact test where it is not enough.
  for (int k = 1; k < path.size; ++k) {
    if (!terrain.contains(path.point[k].x(), path.point[k].y())) return INFINITY;  // flies off the map
    if (!segmentClears(terrain, path.point[k - 1], path.point[k], min_clearance, paper_bound)) return path.time[k - 1];
  }
  return INFINITY;
}

/// The smallest clearance along `path` up to where it leaves the map (exact; a segment whose
/// block-maximum bound cannot lower it is skipped), or any value <= `floor` once it is known to
/// be below it (the caller needs no more).
double pathMargin(const EscapePath& path, const Terrain& terrain, double floor) {
  double margin = INFINITY;
  for (int k = 1; k < path.size && margin > floor; ++k) {
    const Eigen::Vector3d &a = path.point[k - 1], &b = path.point[k];
    if (!terrain.contains(b.x(), b.y())) break;
    const double bound = std::min(a.z(), b.z()) - terrain.maxHeightInBox(std::min(a.x(), b.x()), std::max(a.x(), b.x()),
                                                                          std::min(a.y(), b.y()), std::max(a.y(), b.y()));
    if (bound < margin) margin = std::min(margin, terrain.clearance(a, b).min_clearance_m);
  }
  return margin;
}

/// Appends to `path` (whose last point is `state`, reached at t0) the straight escape from
/// `state` up to the horizon: straight along the track, the climb angle rising at the largest
/// rate to the climb limit, in 2.5 s sub-steps.
void appendStraightEscape(EscapePath& path, const AircraftState& state, double t0, const AircraftConfig& ac,
                          const AltitudeLimits& top) {
  const int n = std::min(kMaxPoints - path.size, static_cast<int>(std::ceil((ac.safety_horizon_s - t0) / kSubStep)));
  const double c = std::cos(state.track_rad), s = std::sin(state.track_rad);
  double climb = state.climb_rad, x = state.position.x(), y = state.position.y(), z = state.position.z();
  const double top_climb = top.climbRad();  // the paper's constant, or the climb where the escape ends
  const double top_horizontal = ac.cruise_speed_m_s * kSubStep * std::cos(top_climb);
  const double top_rise = top_horizontal * std::tan(top_climb);
  for (int k = 0; k < n; ++k) {
    double horizontal, rise;
    if (climb >= top_climb) {  // at the climb limit: the same sub-step every time
      horizontal = top_horizontal;
      rise = top_rise;
    } else {
      const double next_climb = std::min(top_climb, climb + top.climbRateUp(climb, ac.cruise_speed_m_s) * kSubStep);
      const double mean = 0.5 * (climb + next_climb);
      horizontal = ac.cruise_speed_m_s * kSubStep * std::cos(mean);
      rise = horizontal * std::tan(mean);
      climb = next_climb;
    }
    x += c * horizontal;
    y += s * horizontal;
    z += rise;
    path.add(x, y, z, t0 + (k + 1) * kSubStep);
  }
}

/// The climb angle after h seconds of an escape at bank phi: toward the climb limit at the load
/// factor 1 / cos(phi), at most climbRateUpInBank up and Eq 9's push-over rate down.
double escapeClimb(double gamma, double bank, double h, const AircraftConfig& ac, const AltitudeLimits& top) {
  const double limit = top.climbRad(1.0 / std::cos(bank));
  const double v = ac.cruise_speed_m_s;
  if (gamma <= limit) return std::min(limit, gamma + climbRateUpInBank(top, gamma, bank, v) * h);
  return std::max(limit, gamma + top.climbRateDown(gamma, v) * h);
}

/// The bank after h seconds of rolling from `bank` toward `target` (at once without a limit, or
/// from an unknown bank).
double rollToward(double bank, double target, double h, const AircraftConfig& ac) {
  if (!(ac.max_roll_rate_rad_s > 0.0) || !std::isfinite(bank)) return target;
  const double roll = ac.max_roll_rate_rad_s * h;
  return std::clamp(target, bank - roll, bank + roll);
}

/// A step of h seconds of an escape rolling toward `target` (updates the bank).
AircraftState escapeStepOf(const AircraftState& s, double& bank, double target, double h, const AircraftConfig& ac,
                           const AltitudeLimits& top) {
  bank = rollToward(bank, target, h, ac);
  return integrateStep(s, kGravity * std::tan(bank) / ac.cruise_speed_m_s * h, escapeClimb(s.climb_rad, bank, h, ac, top),
                       h, ac.cruise_speed_m_s);
}

/// The path of the escape from `state` (banked `bank`) toward the `target` bank over the
/// horizon: rolling at the roll rate in the flight's own steps (each one the correction can fly,
/// and the chords it flies: a 2.5 s chord cuts inside a turn's arc), at most kMaxPoints of them;
/// a turn (target != 0) stays in those steps, the straight escape (target 0) goes on wings level
/// in 2.5 s sub-steps — at once when the bank is 0, unknown or not rate-limited (the paper
/// preset's escape). Empty when there is nothing to check (off the map, no horizon).
void escapePath(EscapePath& path, const AircraftState& state, double bank, double target, double dt,
                const AircraftConfig& ac, const Terrain& terrain, const AltitudeLimits& top) {
  path.size = 0;
  path.zmin = INFINITY, path.xmin = INFINITY, path.xmax = -INFINITY, path.ymin = INFINITY, path.ymax = -INFINITY;
  path.wind = ac.wind_m_s;
  if (!terrain.contains(state.position.x(), state.position.y())) return;
  const double horizon = ac.safety_horizon_s;
  if (!(horizon > 0.0)) return;
  path.add(state.position.x(), state.position.y(), state.position.z(), 0.0);
  if (target == 0.0 && (bank == 0.0 || !(ac.max_roll_rate_rad_s > 0.0) || !std::isfinite(bank))) {
    appendStraightEscape(path, state, 0.0, ac, top);  // wings level at once
    return;
  }
  const double h = std::max(dt, horizon / (kMaxPoints - 1));
  const double steady_climb = top.climbRad(1.0 / std::cos(target));  // at the target bank
  AircraftState s = state;
  double t = 0.0;
  while (t < horizon && path.size < kMaxPoints && (target != 0.0 || bank != 0.0)) {
    if (target != 0.0 && bank == target && s.climb_rad == steady_climb) break;  // the steady turn
    s = escapeStepOf(s, bank, target, h, ac, top);
    t += h;
    path.add(s.position.x(), s.position.y(), s.position.z(), t);
  }
  if (target == 0.0) {
    if (t < horizon) appendStraightEscape(path, s, t, ac, top);
    return;
  }
  // The steady climbing turn: every step the same one, turned by the step's heading change.
  const double turn = kGravity * std::tan(target) / ac.cruise_speed_m_s * h;
  Eigen::Vector3d p = s.position, d = integrateStep(s, turn, steady_climb, h, ac.cruise_speed_m_s).position - p;
  const double c = std::cos(turn), sn = std::sin(turn);
  while (t < horizon && path.size < kMaxPoints) {
    p += d;
    d = Eigen::Vector3d(c * d.x() - sn * d.y(), sn * d.x() + c * d.y(), d.z());
    t += h;
    path.add(p.x(), p.y(), p.z(), t);
  }
}

/// The straight escape's target bank and, with turning_escape, the turns' (the side the state
/// banks to first).
std::array<double, 3> escapeTargets(double bank, const AircraftConfig& ac) {
  const double side = bank < 0.0 ? -1.0 : 1.0;
  return {0.0, side * ac.max_bank_rad, -side * ac.max_bank_rad};
}

/// How long the escape toward `target` keeps `clearance` (infinity: over the horizon) and, with
/// `obstacles`, keeps out of every one of them.
double escapeClearTime(const AircraftState& state, double bank, double target, double dt, const AircraftConfig& ac,
                       const Terrain& terrain, const AltitudeLimits& top, double clearance,
                       const Obstacles* obstacles = nullptr) {
  EscapePath path;
  escapePath(path, state, bank, target, dt, ac, terrain, top);
  if (path.size == 0) return INFINITY;
  const double terrain_time = clearTime(path, terrain, clearance, !ac.turning_escape);
  int entered = 0;
  if (obstacles && !pathAvoidsObstacles(path.point.data(), path.size, *obstacles, &entered))
    return std::min(terrain_time, path.time[entered]);
  return terrain_time;
}

/// True when an escape from `state` (banked `bank`) keeps `clearance` over the horizon: the
/// straight one (with turning_escape rolling wings level first), or with turning_escape a turn.
bool anEscapeClears(const AircraftState& state, double bank, double dt, const AircraftConfig& ac,
                    const Terrain& terrain, const AltitudeLimits& top, double clearance,
                    const Obstacles* obstacles = nullptr) {
  const std::array<double, 3> targets = escapeTargets(bank, ac);
  for (int k = 0; k < (ac.turning_escape ? 3 : 1); ++k)
    if (std::isinf(escapeClearTime(state, bank, targets[k], dt, ac, terrain, top, clearance, obstacles))) return true;
  return false;
}

/// The smallest clearance of the step from `from` to `next` and then of the best of the escapes
/// from `next` (banked `bank`): how far from the terrain the step keeps its way out (or any
/// value <= `floor` once it is known to be below it).
double stepEscapeMargin(const Eigen::Vector3d& from, const AircraftState& next, double bank, double dt,
                        const AircraftConfig& ac, const Terrain& terrain, const AltitudeLimits& top, double floor) {
  if (!terrain.contains(from.x(), from.y()) || !terrain.contains(next.position.x(), next.position.y())) return INFINITY;
  const double step = terrain.clearance(from, next.position).min_clearance_m;
  if (step <= floor) return step;
  double best = -INFINITY;
  EscapePath path;
  for (double target : escapeTargets(bank, ac)) {
    escapePath(path, next, bank, target, dt, ac, terrain, top);
    best = std::max(best, pathMargin(path, terrain, std::max(floor, best)));
    if (best >= step) break;  // the step itself bounds it
  }
  return std::min(step, best);
}

}  // namespace

bool escapeClearsTerrain(const AircraftState& state, const AircraftConfig& ac, const Terrain& terrain,
                         const AltitudeLimits& top) {
  return std::isinf(escapeClearTime(state, 0.0, 0.0, 1.0, ac, terrain, top, ac.min_clearance_m));
}

double bankOfTurnRate(double turn_rate, double speed) { return std::atan(speed * turn_rate / kGravity); }

double climbRateUpInBank(const AltitudeLimits& l, double gamma, double bank, double speed) {
  const double rate = kGravity * (l.pull_up_load_factor * std::cos(bank) - std::cos(gamma)) / speed;
  return std::clamp(rate, l.climbRateDown(gamma, speed), l.climbRateUp(gamma, speed));
}

EscapeStep escapeStep(const AircraftState& state, double bank, double target_bank, double dt, const AircraftConfig& ac,
                      const AltitudeLimits& top) {
  EscapeStep e;
  e.bank_rad = bank;
  e.next = escapeStepOf(state, e.bank_rad, target_bank, dt, ac, top);
  if (!stillAir(ac.wind_m_s)) e.next.position += ac.wind_m_s * dt;
  e.turn_rad = wrapAngle(e.next.track_rad - state.track_rad);
  return e;
}

bool turningEscapeClearsTerrain(const AircraftState& state, double bank, int side, double dt, const AircraftConfig& ac,
                                const Terrain& terrain, const AltitudeLimits& top) {
  return std::isinf(escapeClearTime(state, bank, side * ac.max_bank_rad, dt, ac, terrain, top, ac.min_clearance_m));
}

bool terrainEscapeAvailable(const AircraftState& state, double bank, double dt, const AircraftConfig& ac,
                            const Terrain& terrain, const AltitudeLimits& top, const Obstacles* obstacles) {
  return anEscapeClears(state, bank, dt, ac, terrain, top, ac.min_clearance_m, obstacles);
}

namespace {

/// The ground-safety rule's turn (turning_escape). Candidates: `out` (no straight escape left
/// at any climb with its turn), then the first steps of the escapes from `state` — rolling wings
/// level, toward the side the step turns to, toward the other. The first whose step keeps
/// min_clearance and leaves an escape keeping min_clearance x (1 + kEscapeSlack); else the one
/// that keeps its way out farthest from the terrain (stepEscapeMargin), which is the escape the
/// last step left whenever it is still there: consecutive checks differ a little (limits, sub-
/// steps), and a step that only just kept an escape would lose it at the next.
void keepAnEscape(const AircraftState& state, CorrectionResult& out, double dt, const AircraftConfig& ac,
                  const Terrain& terrain, const AltitudeLimits& top, double previous_turn_rate, const Obstacles* obstacles,
                  bool fallback = true) {
  const double v = ac.cruise_speed_m_s;
  const double bank_before = std::isfinite(previous_turn_rate) ? bankOfTurnRate(previous_turn_rate, v) : NAN;
  const double side = out.turn_rad < 0.0 ? -1.0 : 1.0;
  std::array<EscapeStep, 4> candidates;
  candidates[0] = {out.next, out.turn_rad, bankOfTurnRate(out.turn_rad / dt, v)};
  int n = 1;
  for (double target : {0.0, side * ac.max_bank_rad, -side * ac.max_bank_rad})
    candidates[n++] = escapeStep(state, bank_before, target, dt, ac, top);
  auto take = [&](const EscapeStep& e) {
    if (&e == &candidates[0]) return;
    out.next = e.next;
    out.turn_rad = e.turn_rad;
    out.ground_safety = true;
  };
  const double slack_clearance = ac.min_clearance_m * (1.0 + kEscapeSlack);
  for (const EscapeStep& e : candidates) {
    const std::array<Eigen::Vector3d, 2> step{state.position, e.next.position};
    if (stepClears(terrain, state.position, e.next.position, ac.min_clearance_m) &&
        (!obstacles || pathAvoidsObstacles(step.data(), 2, *obstacles)) &&
        anEscapeClears(e.next, e.bank_rad, dt, ac, terrain, top, slack_clearance, obstacles))
      return take(e);
  }
  if (!fallback) return;
  const EscapeStep* best = &candidates[0];
  double widest = -INFINITY;
  for (const EscapeStep& e : candidates) {
    const double margin = stepEscapeMargin(state.position, e.next, e.bank_rad, dt, ac, terrain, top, widest);
    if (margin > widest) widest = margin, best = &e;
  }
  take(*best);
}

}  // namespace

CorrectionResult kinematicCorrection(const AircraftState& state,
                                     const Eigen::Vector3d& unrestricted_next, double dt,
                                     const AircraftConfig& ac, const Terrain* terrain, double previous_turn_rate,
                                     const Obstacles* static_obstacles) {
  CorrectionResult out;
  const Obstacles* obstacles = static_obstacles && !static_obstacles->empty() ? static_obstacles : nullptr;
  const DesiredAngles desired = desiredAngles(state, airTarget(state, unrestricted_next, dt, ac));
  const LimitedAngle turn = limitTurn(state, desired.track_rad, dt, ac, previous_turn_rate);
  out.turn_rad = turn.value_rad;
  out.turn_limited = turn.limited;
  // A turn costs climb under the performance model: lift 1 / cos(bank), tan(bank) = V chi_dot / g.
  const double turn_load_factor = ac.performance.enabled
                                      ? std::hypot(1.0, ac.cruise_speed_m_s * out.turn_rad / (dt * kGravity))
                                      : 1.0;
  const AltitudeLimits limits = ac.limitsAt(state.position.z());
  const AltitudeLimits top = ceilingLimits(state, dt, ac, limits);
  const double climb_lo = floorWithin(state, dt, ac.cruise_speed_m_s, limits);
  const double climb_hi = std::max(climb_lo, ceilingWithin(state, dt, ac.cruise_speed_m_s, top, turn_load_factor));
  const double climb = std::clamp(desired.climb_rad, climb_lo, climb_hi);
  out.climb_limited = climb != desired.climb_rad;
  out.next = flyStep(state, out.turn_rad, climb, dt, ac);

  // Ground-safety rule: keep an escape manoeuvre available; otherwise climb harder (the least
  // extra climb that restores it, or the most the limits allow), and with turning_escape, when
  // no climb restores the straight escape, keep a turning one (steering into it if needed).
  if (!terrain) return out;
  // The escape's limits from this step's altitude, for every check of the step (the next
  // state is within one step's climb of it).
  const AltitudeLimits escape_top = escapeLimits(state.position.z(), ac);
  // With turning_escape the step itself keeps min_clearance too (a crest between two checked
  // points), its straight escape rolls wings level first (at the roll rate, from the step's
  // bank) and keeps kEscapeSlack more than min_clearance, so that the next step can still fly it
  // (its limits and sub-steps then differ a little; keepAnEscape judges with min_clearance).
  // The paper's rule checks the straight escape at min_clearance only.
  const double bank = bankOfTurnRate(out.turn_rad / dt, ac.cruise_speed_m_s);
  const double clearance = ac.min_clearance_m * (ac.turning_escape ? 1.0 + kEscapeSlack : 1.0);
  auto straightSafe = [&](const AircraftState& next) {
    return (!ac.turning_escape || stepClears(*terrain, state.position, next.position, ac.min_clearance_m)) &&
           std::isinf(escapeClearTime(next, bank, 0.0, dt, ac, *terrain, escape_top, clearance));
  };
  // A step whose straight escape clears the terrain but flies into a static obstacle keeps a way
  // out that is both by turning, when one is there (no climb: it answers the terrain alone);
  // else it stays as it is, for the obstacle guard.
  auto turnClearOfObstacles = [&]() {
    if (obstacles && ac.turning_escape &&
        !std::isinf(escapeClearTime(out.next, bank, 0.0, dt, ac, *terrain, escape_top, -INFINITY, obstacles)))
      keepAnEscape(state, out, dt, ac, *terrain, escape_top, previous_turn_rate, obstacles, false);
    return out;
  };
  if (straightSafe(out.next)) return turnClearOfObstacles();
  if (climb < climb_hi) {
    out.ground_safety = true;
    const AircraftState steepest = flyStep(state, out.turn_rad, climb_hi, dt, ac);
    if (!straightSafe(steepest)) {
      out.next = steepest;
    } else {
      double lo = climb, hi = climb_hi;
      for (int it = 0; it < 8; ++it) {  // climb to within 1/256 of the allowed range
        const double mid = 0.5 * (lo + hi);
        if (straightSafe(flyStep(state, out.turn_rad, mid, dt, ac)))
          hi = mid;
        else
          lo = mid;
      }
      out.next = flyStep(state, out.turn_rad, hi, dt, ac);
      return turnClearOfObstacles();
    }
  }
  if (ac.turning_escape) keepAnEscape(state, out, dt, ac, *terrain, escape_top, previous_turn_rate, obstacles);
  return out;
}

}  // namespace rfppo
