#include "rfppo/terrain_corridor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "rfppo/corridor_grid.hpp"
#include "rfppo/lowest_profile.hpp"
#include "rfppo/scenario.hpp"

namespace rfppo {

namespace {

constexpr double kMaxCorridorStates = 3e7;

struct Stations : CorridorGrid {
  std::vector<double> ground;  ///< stations x offsets: the ground the profile keeps above; NaN not allowed
};

Stations stationGround(const Scenario& s, const TerrainCorridorConfig& c) {
  Stations g;
  static_cast<CorridorGrid&>(g) = corridorGrid(s, c.station_m, c.offset_m, c.max_length_factor);
  // the program's states (x 3 moves x at least 3 altitudes) stay within kMaxCorridorStates
  if (static_cast<double>(g.stations) * static_cast<double>(g.offsets) * 9.0 > kMaxCorridorStates)
    throw std::invalid_argument("the valley corridor's grid of " + std::to_string(g.stations) + " stations x " +
                                std::to_string(g.offsets) + " offsets is too large (a " + std::to_string(g.length / 1000.0) +
                                " km line, corridor_length_factor " + std::to_string(c.max_length_factor) +
                                "): shorten the route or lower the factor");
  g.ground.assign(g.stations * g.offsets, std::numeric_limits<double>::quiet_NaN());
  const Terrain& t = *s.terrain;
  const std::vector<char> allowed = g.allowedNodes(t, c.edge_margin_m);
  const double h = 0.5 * c.offset_m;
  for (std::size_t i = 0; i < g.stations; ++i)
    for (std::size_t o = 0; o < g.offsets; ++o) {
      if (!allowed[i * g.offsets + o]) continue;
      const Eigen::Vector2d xy = g.point(i, static_cast<double>(o) - static_cast<double>(g.centre));
      double ground = t.heightClamped(xy.x(), xy.y());
      for (const Eigen::Vector2d& n : {Eigen::Vector2d(xy + h * g.along), Eigen::Vector2d(xy - h * g.along),
                                       Eigen::Vector2d(xy + h * g.across), Eigen::Vector2d(xy - h * g.across)})
        ground = std::max(ground, t.heightClamped(n.x(), n.y()));
      g.ground[i * g.offsets + o] = ground;
    }
  return g;
}

/// The mean height above the ground of the lowest profile keeping the band's floor through the
/// stations' points at these offsets (rfppo/lowest_profile.hpp).
double meanProfileHeight(const Scenario& s, const Stations& g, const std::vector<double>& offset,
                         const TerrainCorridorConfig& c) {
  std::vector<double> ground(g.stations), distance(g.stations, 0.0);
  for (std::size_t i = 0; i < g.stations; ++i) {
    ground[i] = g.ground[i * g.offsets + static_cast<std::size_t>(static_cast<long>(g.centre) + std::lround(offset[i]))];
    if (i > 0) distance[i] = distance[i - 1] + (g.point(i, offset[i]) - g.point(i - 1, offset[i - 1])).norm();
  }
  const std::vector<double> z = lowestProfile(ground, distance, s.band_low_m, s.aircraft);
  double sum = 0.0;
  for (std::size_t i = 0; i < g.stations; ++i) sum += z[i] - ground[i];
  return sum / static_cast<double>(g.stations);
}

}  // namespace

TerrainCorridorConfig terrainCorridorConfigOf(const Scenario& scenario) {
  TerrainCorridorConfig c;
  c.max_length_factor = scenario.corridor_length_factor;
  return c;
}

namespace {

struct AltitudeGrid {
  double z0 = 0, dz = 0;
  std::size_t Z = 0;
  std::vector<int> up, down;  ///< bins a station's climb may end at / its dive may start from
  int max_down = 0;
};

/// No lowest profile goes above the highest ground it keeps clear of, plus its clearance. The
/// altitude grid coarsens for long routes over high relief (at most kMaxCorridorStates states).
AltitudeGrid altitudeGrid(const Scenario& s, const Stations& g, const TerrainCorridorConfig& c) {
  double low = INFINITY, high = -INFINITY;
  for (double v : g.ground)
    if (!std::isnan(v)) low = std::min(low, v), high = std::max(high, v);
  AltitudeGrid a;
  a.dz = c.altitude_step_m;
  while (static_cast<double>(g.stations * g.offsets * 3) * ((high - low) / a.dz + 3.0) > kMaxCorridorStates) a.dz *= 1.5;
  a.z0 = std::floor((low + s.band_low_m) / a.dz) * a.dz;
  a.Z = static_cast<std::size_t>(std::ceil((high + s.band_low_m - a.z0) / a.dz)) + 2;
  a.up.resize(a.Z);
  a.down.resize(a.Z);
  for (std::size_t z = 0; z < a.Z; ++z) {
    const double alt = a.z0 + static_cast<double>(z) * a.dz;
    a.up[z] = static_cast<int>(std::floor(c.station_m * std::tan(s.aircraft.climbAngleLimit(alt)) / a.dz));
    a.down[z] = static_cast<int>(std::floor(c.station_m * std::tan(s.aircraft.diveAngleLimit(alt)) / a.dz));
    a.max_down = std::max(a.max_down, a.down[z]);
  }
  return a;
}

/// The offset per station of the least-cost track (empty when none reaches the goal).
std::vector<double> lowestProfileOffsets(const Scenario& s, const Stations& g, const TerrainCorridorConfig& c) {
  const std::size_t O = g.offsets;
  const AltitudeGrid a = altitudeGrid(s, g, c);
  const std::size_t Z = a.Z;
  const double z0 = a.z0, dz = a.dz, floor_m = s.band_low_m;
  const int max_down = a.max_down;
  const std::vector<int>& up = a.up;
  const std::vector<int>& down = a.down;
  // State (offset, altitude, the last move's shift -1 / 0 / 1); cost: the profile's height above
  // the floor summed over the stations so far, + shift_cost_m a move off the line's direction and
  // turn_cost_m a change of move (the corridor's turns: its roughness).
  const std::size_t S = O * Z * 3;
  auto at = [Z](std::size_t o, std::size_t z, int k) { return (o * Z + z) * 3 + static_cast<std::size_t>(k + 1); };
  std::vector<double> cost(S, INFINITY), next(S);
  std::vector<std::int16_t> from(g.stations * S, 0);  // the previous state's climb (bins) x 3 + its move + 1
  auto above = [&](std::size_t i, std::size_t o, std::size_t z) {
    const double ground = g.ground[i * O + o];
    const double h = z0 + static_cast<double>(z) * dz - ground - floor_m;
    return std::isnan(ground) || h < 0.0 ? INFINITY : h;
  };
  for (std::size_t z = 0; z < Z; ++z) cost[at(g.centre, z, 0)] = above(0, g.centre, z);
  for (std::size_t i = 1; i < g.stations; ++i) {
    std::fill(next.begin(), next.end(), INFINITY);
    for (std::size_t o = 0; o < O; ++o) {
      if (std::isnan(g.ground[i * O + o])) continue;
      for (std::size_t z = 0; z < Z; ++z) {
        const double here = above(i, o, z);
        if (!std::isfinite(here)) continue;
        for (int k = -1; k <= 1; ++k) {  // this move: from offset o - k
          const long prev_o = static_cast<long>(o) - k;
          if (prev_o < 0 || prev_o >= static_cast<long>(O)) continue;
          double best = INFINITY;
          int arg = 0;
          for (int step = -max_down; step <= up[z]; ++step) {  // z = previous + step
            const long prev_z = static_cast<long>(z) - step;
            if (prev_z < 0 || prev_z >= static_cast<long>(Z)) continue;
            if (step < 0 && -step > down[static_cast<std::size_t>(prev_z)]) continue;
            for (int kp = -1; kp <= 1; ++kp) {
              const double v = cost[at(static_cast<std::size_t>(prev_o), static_cast<std::size_t>(prev_z), kp)] +
                               c.turn_cost_m * std::abs(k - kp);
              if (v < best) best = v, arg = step * 3 + kp + 1;
            }
          }
          if (!std::isfinite(best)) continue;
          next[at(o, z, k)] = best + here + c.shift_cost_m * std::abs(k);
          from[i * S + at(o, z, k)] = static_cast<std::int16_t>(arg);
        }
      }
    }
    std::swap(cost, next);
  }
  std::size_t best_state = at(g.centre, 0, 0);
  for (std::size_t z = 0; z < Z; ++z)
    for (int k = -1; k <= 1; ++k)
      if (cost[at(g.centre, z, k)] < cost[best_state]) best_state = at(g.centre, z, k);
  if (!std::isfinite(cost[best_state])) return {};
  std::vector<double> offset(g.stations);
  std::size_t o = g.centre, z = (best_state / 3) % Z;
  int k = static_cast<int>(best_state % 3) - 1;
  for (std::size_t i = g.stations; i-- > 0;) {
    offset[i] = static_cast<double>(o) - static_cast<double>(g.centre);
    if (i == 0) break;
    const int arg = from[i * S + at(o, z, k)];
    const int kp = (arg % 3 + 3) % 3 - 1, step = (arg - (kp + 1)) / 3;
    o = static_cast<std::size_t>(static_cast<long>(o) - k);
    z = static_cast<std::size_t>(static_cast<long>(z) - step);
    k = kp;
  }
  return offset;
}

/// The corridor's points: the offsets averaged over +- smoothing_stations, z from start to goal.
std::vector<Eigen::Vector3d> smoothedCorridor(const Scenario& s, const Stations& g, const std::vector<double>& offset,
                                              const TerrainCorridorConfig& c) {
  std::vector<Eigen::Vector3d> out;
  const auto n = static_cast<long>(g.stations), w = static_cast<long>(c.smoothing_stations);
  for (long i = 0; i < n; ++i) {
    double sum = 0.0;
    long terms = 0;
    for (long j = std::max(0L, i - w); j <= std::min(n - 1, i + w); ++j) sum += offset[static_cast<std::size_t>(j)], ++terms;
    const double off = (i == 0 || i == n - 1) ? 0.0 : sum / static_cast<double>(terms);
    const Eigen::Vector2d xy = g.point(static_cast<std::size_t>(i), off);
    const double f = std::min(static_cast<double>(i) * c.station_m / std::max(g.length, 1e-9), 1.0);
    out.emplace_back(xy.x(), xy.y(), s.start.z() + f * (s.goal.z() - s.start.z()));
  }
  return out;
}

}  // namespace

std::vector<Eigen::Vector3d> lowestTerrainCorridor(const Scenario& s, const TerrainCorridorConfig& c) {
  const Stations g = stationGround(s, c);
  if (g.stations < 3) return {};
  const std::vector<double> offset = lowestProfileOffsets(s, g, c);
  if (offset.empty()) return {};
  // Off the line only for height: the corridor's lowest profile must lie min_gain_m lower on average.
  if (meanProfileHeight(s, g, std::vector<double>(g.stations, 0.0), c) - meanProfileHeight(s, g, offset, c) < c.min_gain_m)
    return {};
  return smoothedCorridor(s, g, offset, c);
}

}  // namespace rfppo
