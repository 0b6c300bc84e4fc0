#pragma once
// The action of the RL environment (paper II.B): a in [-1, 1]^4 mapped to the field parameters
// (beta, rho, sigma, theta) of Eq 1-7, and back (docs/model.md section 6).
#include "rfppo/fluid_field.hpp"

namespace rfppo {

/// Maps a in [-1, 1]^4 to (beta, rho, sigma, theta); a = 0 gives the centre (the IFDS
/// baseline's parameters). beta, rho, sigma: centre * exp(a * log_span); theta: centre + a * span.
struct ActionMap {
  double beta = FieldAction{}.beta, rho = FieldAction{}.rho, sigma = FieldAction{}.sigma, theta = FieldAction{}.theta;
  double beta_log_span = 1.0986122886681098;   ///< ln 3: beta in [1/3, 3]
  double rho_log_span = 1.6094379124341003;    ///< ln 5: rho in [0.12, 3]
  double sigma_log_span = 1.6094379124341003;  ///< ln 5: sigma in [0.16, 4]
  double theta_span = 3.141592653589793;       ///< theta in [1.1 - pi, 1.1 + pi]
  /// Clips each component to [-1, 1]; throws std::invalid_argument on NaN/inf.
  FieldAction map(const float* a) const;
  /// The inverse of map: the action in [-1, 1]^4 that maps to `field` (each component clipped
  /// to [-1, 1] when `field` lies outside the mapped ranges); throws std::invalid_argument for a
  /// non-finite or non-positive beta/rho/sigma, or a non-finite theta.
  void unmap(const FieldAction& field, float out[4]) const;
};

}  // namespace rfppo
