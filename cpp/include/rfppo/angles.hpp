#pragma once
// Angles, the one wrapping rule (aircraft tracks, goal bearings in the observation and reward,
// turn metrics).
#include <cmath>

namespace rfppo {

/// a wrapped to [-pi, pi).
inline double wrapAngle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a < 0) a += 2.0 * M_PI;
  return a - M_PI;
}

}  // namespace rfppo
