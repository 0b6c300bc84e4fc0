#include "rfppo/corridor_grid.hpp"

#include <algorithm>
#include <cmath>

#include "rfppo/scenario.hpp"

namespace rfppo {

CorridorGrid corridorGrid(const Scenario& s, double station_m, double offset_m, double max_length_factor) {
  CorridorGrid g;
  g.station_m = station_m;
  g.offset_m = offset_m;
  g.a = s.start.head<2>();
  const Eigen::Vector2d d = s.goal.head<2>() - g.a;
  g.length = d.norm();
  g.along = d / std::max(g.length, 1e-9);
  g.across = {-g.along.y(), g.along.x()};
  g.stations = static_cast<std::size_t>(std::ceil(g.length / station_m)) + 1;
  g.semi_major = 0.5 * max_length_factor * g.length;
  const double half = 0.5 * g.length;
  g.semi_minor = std::sqrt(std::max(g.semi_major * g.semi_major - half * half, 0.0));
  g.centre = static_cast<std::size_t>(g.semi_minor / offset_m);
  g.offsets = 2 * g.centre + 1;
  return g;
}

std::vector<char> CorridorGrid::allowedNodes(const Terrain& t, double e) const {
  std::vector<char> allowed(stations * offsets, 0);
  const double half = 0.5 * length;
  for (std::size_t i = 0; i < stations; ++i) {
    const double si = std::min(static_cast<double>(i) * station_m, length);
    const double width = semi_minor * std::sqrt(std::max(1.0 - (si - half) * (si - half) / (semi_major * semi_major), 0.0));
    for (std::size_t o = 0; o < offsets; ++o) {
      const double off = static_cast<double>(o) - static_cast<double>(centre);
      if (std::abs(off) * offset_m > width + 1e-6) continue;
      const Eigen::Vector2d xy = point(i, off);
      if (!t.contains(xy.x(), xy.y())) continue;
      if (o != centre && !(t.contains(xy.x() - e, xy.y()) && t.contains(xy.x() + e, xy.y()) && t.contains(xy.x(), xy.y() - e) &&
                           t.contains(xy.x(), xy.y() + e)))
        continue;
      allowed[i * offsets + o] = 1;
    }
  }
  return allowed;
}

}  // namespace rfppo
