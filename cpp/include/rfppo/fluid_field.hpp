#pragma once
// The interfered fluid field (IFDS) with a ground disturbance field: Eq 1-7 of the paper,
// one named function per equation. Pure functions of explicit inputs.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "rfppo/aircraft.hpp"
#include "rfppo/config_table.hpp"
#include "rfppo/terrain.hpp"
#include "rfppo/threat.hpp"

namespace rfppo {

/// The policy's four field parameters, in physical units. The defaults are the paper's IFDS
/// baseline (section III: rho = 0.6, sigma = 0.8, theta = 1.1; beta = 1): their one definition.
struct FieldAction {
  double beta = 1.0;   ///< ground disturbance intensity (> 0)
  double rho = 0.6;    ///< repulsive field strength (> 0)
  double sigma = 0.8;  ///< tangential field strength (> 0)
  double theta = 1.1;  ///< tangential field angle (rad)
  /// Throws std::invalid_argument for NaN/inf or non-positive beta, rho, sigma.
  void validate() const;
};

/// Which height the ground disturbance (Eq 3) acts on.
enum class GroundField {
  Paper,      ///< Eq 3 as printed: the height above the terrain below the aircraft
  LookAhead,  ///< ours (docs/model.md 3.2): the height above the terrain ahead's climb-limited floor
};
/// "paper" / "look-ahead"; parseGroundField throws std::invalid_argument naming an unknown name.
const char* groundFieldName(GroundField field);
GroundField parseGroundField(const std::string& name);

struct FluidFieldConfig {
  double influence_radius_m = 20000.0;  ///< R_conf: threats farther than this are ignored
  double moving_lambda = 2.0;           ///< lambda_k of Eq 7 (same for every threat)
  double safe_height_m = 500.0;         ///< height_safe of Eq 3: equilibrium clearance at beta = 1
  double ground_gain = 1.0;             ///< scale of the ground disturbance velocity
  double min_height_m = 1.0;            ///< heights below this count as this in Eq 3
  GroundField ground_field = GroundField::Paper;
  double lookahead_m = 15000.0;       ///< look-ahead: how far ahead the terrain is read
  double lookahead_step_m = 250.0;    ///< look-ahead: spacing of the terrain samples
  /// look-ahead: the floor assumes this share of the aircraft's climb-angle limit at its altitude
  double lookahead_climb_share = 0.6;
  double lookahead_slope_baseline_m = 500.0;  ///< look-ahead: the floor's slope is taken over this
  /// look-ahead: Eq 3's strength times this (with ground_gain; the RL env's default is 2, docs/model.md 3.2)
  double lookahead_ground_gain = 1.0;
  /// Ours (docs/model.md 3.3): within this distance of the map's edge the flow's horizontal
  /// direction is turned along the edge (0: off, the paper's field).
  double edge_margin_m = 0.0;
  void validate() const;
};

/// The schema of FluidFieldConfig (Python's FieldConfig(...)): each setting's name with its unit,
/// range (the one FluidFieldConfig::validate() checks; a test keeps them equal) and meaning.
const SettingTable<FluidFieldConfig>& fluidFieldSettings();

/// One threat as the field sees it at time t: centre, velocity, shape.
struct ThreatSample {
  Eigen::Vector3d center, velocity, semi_axes, exponents;
};
ThreatSample sampleThreat(const Threat& threat, double t_s);

/// Eq 1: F = ((x-x0)/a)^(2d) + ((y-y0)/b)^(2e) + ((z-z0)/c)^(2f); F = 1 on the surface.
double threatFunction(const ThreatSample& threat, const Eigen::Vector3d& p);
/// Eq 2: n_k = grad F.
Eigen::Vector3d threatNormal(const ThreatSample& threat, const Eigen::Vector3d& p);
/// Eq 2 (standard IFDS form): the repulsive modulation R = -n n^T / (|F|^(1/rho) n^T n), as
/// its coefficient c with R x = -c (n^T x) n; log_F = ln F, nn = n^T n (> 0).
double repulsiveCoefficient(double log_F, double inv_rho, double nn);
/// Eq 5: t = cos(theta) t1/|t1| + sin(theta) t2/|t2| with t1 = (Fy, -Fx, 0),
/// t2 = (Fx Fz, Fy Fz, -Fx^2 - Fy^2); a unit vector orthogonal to n.
Eigen::Vector3d tangentialDirection(const Eigen::Vector3d& n, double theta);
/// Eq 5 with cos(theta), sin(theta) given (hot loops).
Eigen::Vector3d tangentialDirection(const Eigen::Vector3d& n, double cos_theta, double sin_theta);
/// Eq 4: the tangential modulation T = t n^T / (|F|^(1/sigma) |t| |n|) for a unit t (Eq 5), as
/// its coefficient c with T x = c (n^T x) t.
double tangentialCoefficient(double log_F, double inv_sigma, double nn);
/// Eq 6: w_k = prod_{i != k} (F_i - 1) / ((F_i - 1) + (F_k - 1)), normalised to sum 1.
std::vector<double> threatWeights(const std::vector<double>& F);
/// Eq 6 into a caller's buffer w[0..K) (no allocation).
void threatWeights(const double* F, std::size_t K, double* w);
/// Eq 3 (interpreted, docs/model.md): ground disturbance velocity along the surface normal,
/// u_g = gain * V * (ln(1 + beta*h_safe/h) - ln 2) * n_ground: zero at h = beta*h_safe,
/// pushing up below it (unbounded as h -> 0) and pulling down above it (at most ln 2 * V).
Eigen::Vector3d groundDisturbanceVelocity(double height_above_ground_m,
                                          const Eigen::Vector3d& ground_normal, double beta,
                                          double cruise_speed_m_s, const FluidFieldConfig& config);
/// The look-ahead ground field's floor (ours, docs/model.md 3.2) at `p`: the lowest altitude
/// from which a climb at `climb_gradient` (tan of the angle) along the horizontal unit
/// `direction` stays above every terrain sample within `range_m` ahead,
/// floor(p) = max(ground(p), max_d ground(p + d direction) - d climb_gradient), samples every
/// `step_m` at fixed places along the line (multiples of step_m of p . direction, so they do
/// not slide over the terrain as p moves) and at p itself (the terrain ahead clamped to the
/// map); and its slope along `direction`, (floor(p + baseline direction) - floor(p)) / baseline
/// with baseline = `slope_baseline_m`, both from one pass over the samples.
struct LookAheadFloor {
  double floor_m, slope;
};
LookAheadFloor lookAheadFloor(const Terrain& terrain, const Eigen::Vector2d& p, const Eigen::Vector2d& direction,
                              double range_m, double step_m, double climb_gradient, double slope_baseline_m);
/// Eq 7's moving-threat velocity v_bar = sum_k w_k exp(-(F_k - 1)/lambda) v_k (F below 1 counts as 1).
Eigen::Vector3d movingThreatVelocity(const double* F, const Eigen::Vector3d* const* velocities, const double* w,
                                     std::size_t K, double lambda);
/// Nominal flow u: the cruise speed toward the goal.
Eigen::Vector3d nominalFlow(const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                            double cruise_speed_m_s);

/// The map-edge deflection (ours, docs/model.md 3.3): `velocity` with its horizontal part turned
/// toward the tangent of every edge of `box` closer than `margin_m` that it heads out through —
/// by the share 1 - distance / margin (all of it at the edge) — the tangent on the goal's side,
/// the horizontal speed and the vertical part kept. Unchanged with margin_m = 0 or off the map.
Eigen::Vector3d mapEdgeDeflection(const Eigen::Vector3d& velocity, const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                                  const Bounds& box, double margin_m);

/// Eq 7 with Eq 1-6: the field velocity at p among `threats` (already filtered by what the
/// aircraft perceives), u_bar = M_bar (u + u_g - v_bar) + v_bar, v_bar = sum_k w_k
/// exp(-(F_k - 1)/lambda) v_k, M_bar = sum_k w_k (I + R_k + T_k); threats beyond R_conf are
/// ignored. The ground term enters before the modulation so that no static threat is entered.
/// Computed in vector form (M_bar is never built): with sum w_k = 1,
/// M_bar x = x + sum_k w_k (n_k^T x) (-n_k / (F_k^(1/rho) |n_k|^2) + t_k / (F_k^(1/sigma) |n_k|)).
/// With GroundField::LookAhead, u_g = Eq 3 (upward) on the height above lookAheadFloor plus V times the
/// floor's slope upward (it follows the floor's profile and corrects toward beta h_safe above it),
/// the floor taken along the horizontal direction of M_bar (u - v_bar) + v_bar (where the flow
/// goes without the ground) at the share lookahead_climb_share of the aircraft's climb-angle
/// limit; M_bar is linear, so u_bar = [M_bar (u - v_bar) + v_bar] + M_bar u_g.
Eigen::Vector3d fieldVelocity(const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                              const std::vector<ThreatSample>& threats, const Terrain& terrain,
                              const FieldAction& action, const AircraftConfig& aircraft,
                              const FluidFieldConfig& config);

}  // namespace rfppo
