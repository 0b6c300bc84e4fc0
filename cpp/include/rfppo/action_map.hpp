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
  /// Ours (docs/model.md 6.9): the share of the way from the last flown action to the proposed
  /// one that a step moves — a first-order low-pass, as a transport's autopilot follows a change
  /// of its guidance; 1: the proposal itself (the paper's).
  double smoothing = 1.0;
  /// Clips each component to [-1, 1]; throws std::invalid_argument on NaN/inf.
  FieldAction map(const float* a) const;
  /// The inverse of map: the action in [-1, 1]^4 that maps to `field` (each component clipped
  /// to [-1, 1] when `field` lies outside the mapped ranges); throws std::invalid_argument for a
  /// non-finite or non-positive beta/rho/sigma, or a non-finite theta.
  void unmap(const FieldAction& field, float out[4]) const;
  /// The action a step flies after `previous` when `proposed` is asked: each component clipped
  /// to [-1, 1] and moved `smoothing` of the way from `previous` (NaN stays NaN, for map to refuse).
  void smoothed(const float previous[4], const float* proposed, float out[4]) const;
};

}  // namespace rfppo
