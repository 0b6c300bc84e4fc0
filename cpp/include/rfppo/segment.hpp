#pragma once
// Distances along one straight step: shared by the simulator's hit and goal tests and the
// safety filter's look-ahead, so both judge a step the same way.
#include <Eigen/Core>
#include <algorithm>

namespace rfppo {

/// Where along the segment a-b (0 at a, 1 at b) the point nearest q lies.
template <class Vector>
inline double segmentParameter(const Vector& a, const Vector& b, const Vector& q) {
  const Vector ab = b - a;
  const double len2 = ab.squaredNorm();
  return len2 > 0 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
}

/// Distance from q to the segment a-b.
inline double segmentPointDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& q) {
  return (a + segmentParameter(a, b, q) * (b - a) - q).norm();
}

/// Closest approach between the aircraft flying from -> to and a threat centre moving
/// center_before -> center_after over the same step, both in a straight line: the distance of
/// the relative motion's segment from the origin.
inline double closestApproach(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                              const Eigen::Vector3d& center_before, const Eigen::Vector3d& center_after) {
  return segmentPointDistance(from - center_before, to - center_after, Eigen::Vector3d::Zero());
}

}  // namespace rfppo
