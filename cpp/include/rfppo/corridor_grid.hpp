#pragma once
// The stations-and-offsets grid both corridors plan on (docs/model.md 2.4, 2.5): stations along
// the start-goal line, offsets across it, within the ellipse of tracks no longer than a factor x
// the line, on the map and, off the line, a margin inside its edge.
#include <Eigen/Core>

#include <vector>

#include "rfppo/terrain.hpp"

namespace rfppo {

struct Scenario;

struct CorridorGrid {
  Eigen::Vector2d a = Eigen::Vector2d::Zero(), along = Eigen::Vector2d::UnitX(), across = Eigen::Vector2d::UnitY();
  double length = 0, station_m = 1000.0, offset_m = 500.0;
  double semi_major = 0, semi_minor = 0;  ///< of the ellipse of tracks within the length budget
  std::size_t stations = 0, offsets = 0, centre = 0;
  /// The point of station i, `offset` offsets across the line (signed; fractional between them).
  Eigen::Vector2d point(std::size_t i, double offset) const {
    return a + std::min(static_cast<double>(i) * station_m, length) * along + offset * offset_m * across;
  }
  /// Per node (stations x offsets): 1 where a corridor may pass — within the ellipse, on the map
  /// and, off the straight line, edge_margin_m inside the map's edge.
  std::vector<char> allowedNodes(const Terrain& terrain, double edge_margin_m) const;
};

/// The grid of the scenario's start-goal line.
CorridorGrid corridorGrid(const Scenario& scenario, double station_m, double offset_m, double max_length_factor);

}  // namespace rfppo
