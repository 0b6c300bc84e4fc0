#include "rfppo/site_corridor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rfppo/corridor_grid.hpp"
#include "rfppo/scenario.hpp"

namespace rfppo {

namespace {

struct ExposureGrid : CorridorGrid {
  std::vector<double> seen;  ///< stations x offsets: 0 hidden, 1 seen, inf not allowed
  Eigen::Vector2d node(std::size_t i, std::size_t o) const {
    return point(i, static_cast<double>(o) - static_cast<double>(centre));
  }
};

ExposureGrid exposureGrid(const Scenario& s, const std::vector<std::shared_ptr<const RadarCoverage>>& known,
                          const SiteCorridorConfig& c) {
  ExposureGrid g;
  static_cast<CorridorGrid&>(g) = corridorGrid(s, c.station_m, c.offset_m, c.max_length_factor);
  g.seen.assign(g.stations * g.offsets, INFINITY);
  const Terrain& t = *s.terrain;
  const std::vector<char> allowed = g.allowedNodes(t, c.edge_margin_m);
  for (std::size_t i = 0; i < g.stations; ++i)
    for (std::size_t o = 0; o < g.offsets; ++o) {
      if (!allowed[i * g.offsets + o]) continue;
      const Eigen::Vector2d xy = g.node(i, o);
      const Eigen::Vector3d p(xy.x(), xy.y(), t.heightClamped(xy.x(), xy.y()) + c.clearance_m);
      g.seen[i * g.offsets + o] = std::any_of(known.begin(), known.end(), [&](const auto& k) { return k->sees(p); });
    }
  return g;
}

/// The track (an offset per station) from the centre to the centre, moving at most max_shift
/// offsets per station, of least exposure + length_weight x the metres each move adds.
std::vector<std::size_t> leastExposedTrack(const ExposureGrid& g, std::size_t max_shift, double length_weight,
                                           const std::vector<double>& extra_m, double& exposure, double& length_m,
                                           const SiteCorridorConfig& c) {
  const std::size_t O = g.offsets;
  std::vector<double> cost(O, INFINITY), next(O);
  std::vector<std::size_t> from(g.stations * O, 0);
  cost[g.centre] = g.seen[g.centre];
  for (std::size_t i = 1; i < g.stations; ++i) {
    for (std::size_t o = 0; o < O; ++o) {
      double best = INFINITY;
      std::size_t arg = o;
      for (std::size_t k = 0; k <= 2 * max_shift; ++k) {
        const long prev = static_cast<long>(o) + static_cast<long>(k) - static_cast<long>(max_shift);
        if (prev < 0 || prev >= static_cast<long>(O)) continue;
        const std::size_t shift = k > max_shift ? k - max_shift : max_shift - k;
        const double v = cost[static_cast<std::size_t>(prev)] + length_weight * extra_m[shift];
        if (v < best) best = v, arg = static_cast<std::size_t>(prev);
      }
      next[o] = best + g.seen[i * O + o];
      from[i * O + o] = arg;
    }
    std::swap(cost, next);
  }
  std::vector<std::size_t> track(g.stations, g.centre);
  for (std::size_t i = g.stations - 1; i > 0; --i) track[i - 1] = from[i * O + track[i]];
  exposure = 0.0;
  length_m = 0.0;
  for (std::size_t i = 0; i < g.stations; ++i) {
    exposure += g.seen[i * O + track[i]];
    if (i > 0) length_m += (g.node(i, track[i]) - g.node(i - 1, track[i - 1])).norm();
  }
  return track;
}

/// Whether the segment a-b comes within `radius` of `centre` (the plane).
bool segmentPassesNear(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& centre, double radius) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((centre - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
  return (a + t * ab - centre).squaredNorm() < radius * radius;
}

}  // namespace

SiteCorridorConfig corridorConfigOf(const Scenario& scenario) {
  SiteCorridorConfig c;
  c.clearance_m = scenario.corridor_clearance_m;
  c.max_length_factor = scenario.corridor_length_factor;
  return c;
}

std::vector<Eigen::Vector3d> knownSiteCorridor(const Scenario& scenario,
                                               const std::vector<std::shared_ptr<const RadarCoverage>>& known,
                                               const SiteCorridorConfig& c) {
  if (known.empty()) return {};
  const ExposureGrid g = exposureGrid(scenario, known, c);
  if (g.stations < 3) return {};
  const auto max_shift = static_cast<std::size_t>(std::round(c.station_m / c.offset_m));
  std::vector<double> extra_m(max_shift + 1);
  for (std::size_t k = 0; k <= max_shift; ++k) extra_m[k] = std::hypot(c.station_m, k * c.offset_m) - c.station_m;
  const double budget = c.max_length_factor * g.length;
  // The lightest length weight (per metre added) whose track fits the budget, by bisection; a tiny
  // weight always: of equally exposed tracks, the shortest.
  double exposure = 0, length = 0;
  std::vector<std::size_t> best = leastExposedTrack(g, max_shift, 1e-6, extra_m, exposure, length, c);
  if (!(length <= budget) || !std::isfinite(exposure)) {
    double low = 0.0, high = 1.0;
    best = leastExposedTrack(g, max_shift, high, extra_m, exposure, length, c);
    for (int k = 0; k < 12; ++k) {
      const double mid = 0.5 * (low + high);
      double e = 0, l = 0;
      std::vector<std::size_t> trial = leastExposedTrack(g, max_shift, mid, extra_m, e, l, c);
      if (l <= budget && std::isfinite(e)) high = mid, best = std::move(trial);
      else low = mid;
    }
  }
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < g.stations; ++i) {
    const Eigen::Vector2d xy = g.node(i, best[i]);
    const double f = std::min(static_cast<double>(i) * c.station_m / std::max(g.length, 1e-9), 1.0);
    out.emplace_back(xy.x(), xy.y(), scenario.start.z() + f * (scenario.goal.z() - scenario.start.z()));
  }
  return out;
}

Eigen::Vector3d fieldAttractor(const Scenario& s, const Eigen::Vector3d& p, const std::vector<ThreatSample>& threats) {
  const std::vector<Eigen::Vector3d>& c = s.corridor;
  if (c.size() < 2) return s.goal;
  if (s.corridor_threat_rule == 0)
    for (const ThreatSample& th : threats) {
      const double reach = std::max(th.semi_axes.x(), th.semi_axes.y()) + s.corridor_lookahead_m + 1000.0;
      if ((th.center - p).head<2>().squaredNorm() < reach * reach) return s.goal;
    }
  const Eigen::Vector2d d = s.goal.head<2>() - s.start.head<2>();
  const double length = d.norm();
  const double station_m = (c[1] - c[0]).head<2>().dot(d / std::max(length, 1e-9));  // the offsets are across
  const double along = (p.head<2>() - s.start.head<2>()).dot(d / std::max(length, 1e-9));
  // The valley corridor's point lies one level turn radius further: no nearer point can be turned onto.
  const double lookahead = s.terrain_corridor ? s.corridor_lookahead_m + levelTurnRadius(s.aircraft.cruise_speed_m_s, s.aircraft.max_bank_rad)
                                              : s.corridor_lookahead_m;
  const double ahead = along + lookahead;
  if (!(station_m > 0.0) || ahead >= length) return s.goal;
  const double last = static_cast<double>(c.size() - 1);
  Eigen::Vector2d target;
  if (s.terrain_corridor) {  // the valley corridor: the point that far ahead along it, between stations
    const double u = std::clamp(std::max(ahead, 0.0) / station_m, 0.0, last);
    const auto i = static_cast<std::size_t>(std::min(std::floor(u), last - 1.0));
    target = c[i].head<2>() + (u - static_cast<double>(i)) * (c[i + 1] - c[i]).head<2>();
  } else {  // the site corridor: the next station's point past it
    target = c[static_cast<std::size_t>(std::clamp(std::ceil(std::max(ahead, 0.0) / station_m), 0.0, last))].head<2>();
  }
  if (s.corridor_threat_rule == 1)
    for (const ThreatSample& th : threats)
      if (segmentPassesNear(p.head<2>(), target, th.center.head<2>(), std::max(th.semi_axes.x(), th.semi_axes.y()) + 1000.0))
        return s.goal;
  const double to_goal = std::max((s.goal.head<2>() - p.head<2>()).norm(), 1e-9);
  const double z = p.z() + (s.goal.z() - p.z()) * std::min(1.0, (target - p.head<2>()).norm() / to_goal);
  return {target.x(), target.y(), z};
}

}  // namespace rfppo
