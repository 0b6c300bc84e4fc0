#include "rfppo/aircraft.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "rfppo/angles.hpp"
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

double AircraftConfig::minTurnRadius() const {
  return cruise_speed_m_s * cruise_speed_m_s / (kGravity * std::tan(max_bank_rad));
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

// Eq 8 (inverse)
DesiredAngles desiredAngles(const AircraftState& state, const Eigen::Vector3d& unrestricted_next) {
  const Eigen::Vector3d d = unrestricted_next - state.position;
  const double horizontal = std::hypot(d.x(), d.y());
  return {horizontal > 1e-9 ? std::atan2(d.y(), d.x()) : state.track_rad,
          d.norm() > 1e-9 ? std::atan2(d.z(), horizontal) : state.climb_rad};
}

// Eq 8 (turn limit)
LimitedAngle limitTurn(const AircraftState& state, double desired_track, double dt, const AircraftConfig& ac,
                       double previous_turn_rate) {
  const double max_turn = ac.maxTurnRate() * dt;
  const double wanted_turn = wrapAngle(desired_track - state.track_rad);
  if (!(ac.max_roll_rate_rad_s > 0.0) || !std::isfinite(previous_turn_rate))
    return {std::clamp(wanted_turn, -max_turn, max_turn), std::abs(wanted_turn) > max_turn};
  // the bank may move by max_roll_rate x dt from the last step's
  const double v = ac.cruise_speed_m_s;
  const double bank = std::atan(v * previous_turn_rate / kGravity);
  const double roll = ac.max_roll_rate_rad_s * dt;
  auto turnAt = [&](double b) { return kGravity * std::tan(std::clamp(b, -ac.max_bank_rad, ac.max_bank_rad)) / v * dt; };
  const double lo = std::max(-max_turn, turnAt(bank - roll)), hi = std::min(max_turn, turnAt(bank + roll));
  return {std::clamp(wanted_turn, lo, hi), wanted_turn < lo || wanted_turn > hi};
}

// Eq 9 (climb limits)
namespace {

double ceilingWithin(const AircraftState& state, double dt, double speed, const AltitudeLimits& l, double load_factor) {
  return std::min(l.climbRad(load_factor), state.climb_rad + l.climbRateUp(state.climb_rad, speed) * dt);
}

double floorWithin(const AircraftState& state, double dt, double speed, const AltitudeLimits& l) {
  return std::max(-l.dive_rad, state.climb_rad + l.climbRateDown(state.climb_rad, speed) * dt);
}

}  // namespace

double climbCeiling(const AircraftState& state, double dt, const AircraftConfig& ac, double load_factor) {
  return ceilingWithin(state, dt, ac.cruise_speed_m_s, ac.limitsAt(state.position.z()), load_factor);
}

double climbFloor(const AircraftState& state, double dt, const AircraftConfig& ac) {
  return floorWithin(state, dt, ac.cruise_speed_m_s, ac.limitsAt(state.position.z()));
}

namespace {

bool segmentClears(const Terrain& terrain, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                   double min_clearance) {
  const double lowest = std::min(a.z(), b.z());
  if (lowest - terrain.maxHeightInBox(a.x(), b.x(), a.y(), b.y()) >= min_clearance) return true;
  return terrain.clears(a, b, min_clearance);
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

bool escapeClearsTerrain(const AircraftState& state, const AircraftConfig& ac, const Terrain& terrain,
                         const AltitudeLimits& top) {
  if (!terrain.contains(state.position.x(), state.position.y())) return true;
  constexpr double kSubStep = 2.5;  // s
  constexpr int kMaxPoints = 256;   // horizon <= 600 s at 2.5 s sub-steps
  const int n = std::min(kMaxPoints - 1, static_cast<int>(std::ceil(ac.safety_horizon_s / kSubStep)));
  if (n <= 0) return true;
  // The escape path: straight along the track, the climb angle rising at the largest rate to
  // the climb limit. Its points first, then one cheap bound for the whole path, then exact
  // clearances only where that bound is not enough.
  std::array<Eigen::Vector3d, kMaxPoints> path;
  int points = 0;
  path[points++] = state.position;
  const double c = std::cos(state.track_rad), s = std::sin(state.track_rad);
  double climb = state.climb_rad, x = state.position.x(), y = state.position.y(), z = state.position.z();
  double zmin = z, xmin = x, xmax = x, ymin = y, ymax = y;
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
    path[points++] = Eigen::Vector3d(x, y, z);
    zmin = std::min(zmin, z);
    xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, y), ymax = std::max(ymax, y);
  }
  if (zmin - terrain.maxHeightInBox(xmin, xmax, ymin, ymax) >= ac.min_clearance_m) return true;
  // Segment by segment: a bound from the max pyramid first, the exact test where it is not enough.
  for (int k = 1; k < points; ++k) {
    if (!terrain.contains(path[k].x(), path[k].y())) return true;  // flies off the map
    if (!segmentClears(terrain, path[k - 1], path[k], ac.min_clearance_m)) return false;
  }
  return true;
}

CorrectionResult kinematicCorrection(const AircraftState& state,
                                     const Eigen::Vector3d& unrestricted_next, double dt,
                                     const AircraftConfig& ac, const Terrain* terrain, double previous_turn_rate) {
  CorrectionResult out;
  const DesiredAngles desired = desiredAngles(state, unrestricted_next);
  const LimitedAngle turn = limitTurn(state, desired.track_rad, dt, ac, previous_turn_rate);
  out.turn_rad = turn.value_rad;
  out.turn_limited = turn.limited;
  // A turn costs climb under the performance model: lift 1 / cos(bank), tan(bank) = V chi_dot / g.
  const double turn_load_factor = ac.performance.enabled
                                      ? std::hypot(1.0, ac.cruise_speed_m_s * out.turn_rad / (dt * kGravity))
                                      : 1.0;
  const AltitudeLimits limits = ac.limitsAt(state.position.z());
  const double climb_lo = floorWithin(state, dt, ac.cruise_speed_m_s, limits);
  const double climb_hi = std::max(climb_lo, ceilingWithin(state, dt, ac.cruise_speed_m_s, limits, turn_load_factor));
  const double climb = std::clamp(desired.climb_rad, climb_lo, climb_hi);
  out.climb_limited = climb != desired.climb_rad;
  out.next = integrateStep(state, out.turn_rad, climb, dt, ac.cruise_speed_m_s);

  // Ground-safety rule: keep an escape manoeuvre available; otherwise climb harder (the least
  // extra climb that restores it, or the most the limits allow).
  // The escape's limits from this step's altitude, for every check of the step (the next
  // state is within one step's climb of it).
  const AltitudeLimits escape_top = terrain ? escapeLimits(state.position.z(), ac) : limits;
  if (terrain && !escapeClearsTerrain(out.next, ac, *terrain, escape_top) && climb < climb_hi) {
    out.ground_safety = true;
    const AircraftState steepest = integrateStep(state, out.turn_rad, climb_hi, dt, ac.cruise_speed_m_s);
    if (!escapeClearsTerrain(steepest, ac, *terrain, escape_top)) {
      out.next = steepest;
    } else {
      double lo = climb, hi = climb_hi;
      for (int it = 0; it < 8; ++it) {  // climb to within 1/256 of the allowed range
        const double mid = 0.5 * (lo + hi);
        if (escapeClearsTerrain(integrateStep(state, out.turn_rad, mid, dt, ac.cruise_speed_m_s), ac, *terrain,
                                escape_top))
          hi = mid;
        else
          lo = mid;
      }
      out.next = integrateStep(state, out.turn_rad, hi, dt, ac.cruise_speed_m_s);
    }
  }
  return out;
}

}  // namespace rfppo
