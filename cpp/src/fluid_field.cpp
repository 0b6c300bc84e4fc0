#include "rfppo/fluid_field.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <stdexcept>

#include "validate.hpp"

namespace rfppo {

void FieldAction::validate() const {
  detail::requirePositive(beta, "beta");
  detail::requirePositive(rho, "rho");
  detail::requirePositive(sigma, "sigma");
  detail::requireFinite(theta, "theta");
}

void FluidFieldConfig::validate() const {
  detail::requirePositive(influence_radius_m, "influence_radius_m");
  detail::requirePositive(moving_lambda, "moving_lambda");
  detail::requirePositive(safe_height_m, "safe_height_m");
  detail::requireNonNegative(ground_gain, "ground_gain");
  detail::requirePositive(min_height_m, "min_height_m");
}

ThreatSample sampleThreat(const Threat& threat, double t_s) {
  return {threat.centerAt(t_s), threat.velocityAt(t_s), threat.semi_axes_m, threat.exponents};
}

// Eq 1
double threatFunction(const ThreatSample& k, const Eigen::Vector3d& p) {
  double F = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double r = std::abs(p[i] - k.center[i]) / k.semi_axes[i];
    F += k.exponents[i] == 1.0 ? r * r : std::pow(r, 2.0 * k.exponents[i]);
  }
  return F;
}

// Eq 2: n_k = grad F
Eigen::Vector3d threatNormal(const ThreatSample& k, const Eigen::Vector3d& p) {
  Eigen::Vector3d n;
  for (int i = 0; i < 3; ++i) {
    const double delta = p[i] - k.center[i];
    const double a = k.semi_axes[i];
    const double e = k.exponents[i];
    n[i] = e == 1.0 ? 2.0 * delta / (a * a)
                    : 2.0 * e * std::pow(std::abs(delta) / a, 2.0 * e - 1.0) *
                          (delta >= 0 ? 1.0 : -1.0) / a;
  }
  return n;
}

// Eq 2 (standard IFDS form)
Eigen::Matrix3d repulsiveTerm(const Eigen::Vector3d& n, double F, double rho) {
  const double nn = n.squaredNorm();
  if (nn == 0.0) return Eigen::Matrix3d::Zero();
  return -(n * n.transpose()) / (std::pow(std::abs(F), 1.0 / rho) * nn);
}

// Eq 5
Eigen::Vector3d tangentialDirection(const Eigen::Vector3d& n, double theta) {
  Eigen::Vector3d t1(n.y(), -n.x(), 0.0);
  Eigen::Vector3d t2(n.x() * n.z(), n.y() * n.z(), -(n.x() * n.x() + n.y() * n.y()));
  const double n1 = t1.norm(), n2 = t2.norm();
  if (n1 < 1e-12 * n.norm() || n2 < 1e-12 * n.norm() * n.norm()) {
    // n is vertical (directly above or below the centre): the frame of Eq 5 degenerates;
    // take the x axis as t1 and complete the right-handed frame.
    t1 = Eigen::Vector3d::UnitX();
    t2 = n.normalized().cross(t1);
  } else {
    t1 /= n1;
    t2 /= n2;
  }
  return std::cos(theta) * t1 + std::sin(theta) * t2;
}

// Eq 4
Eigen::Matrix3d tangentialTerm(const Eigen::Vector3d& n, const Eigen::Vector3d& t, double F,
                               double sigma) {
  const double scale = std::pow(std::abs(F), 1.0 / sigma) * t.norm() * n.norm();
  if (scale == 0.0) return Eigen::Matrix3d::Zero();
  return (t * n.transpose()) / scale;
}

// Eq 6
std::vector<double> threatWeights(const std::vector<double>& F) {
  const std::size_t K = F.size();
  std::vector<double> w(K, 1.0);
  if (K <= 1) return w;
  double sum = 0.0;
  for (std::size_t k = 0; k < K; ++k) {
    const double fk = std::max(F[k] - 1.0, 0.0);
    for (std::size_t i = 0; i < K; ++i) {
      if (i == k) continue;
      const double fi = std::max(F[i] - 1.0, 0.0);
      w[k] *= (fi + fk) > 0.0 ? fi / (fi + fk) : 0.5;
    }
    sum += w[k];
  }
  for (double& v : w) v = sum > 0.0 ? v / sum : 1.0 / static_cast<double>(K);
  return w;
}

// Eq 3 (interpreted)
Eigen::Vector3d groundDisturbanceVelocity(double h, const Eigen::Vector3d& ground_normal,
                                          double beta, double cruise_speed,
                                          const FluidFieldConfig& config) {
  const double height = std::max(h, config.min_height_m);
  const double strength =
      std::log1p(beta * config.safe_height_m / height) - std::log(2.0);
  return config.ground_gain * cruise_speed * strength * ground_normal;
}

Eigen::Vector3d nominalFlow(const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                            double cruise_speed) {
  const Eigen::Vector3d d = goal - p;
  const double len = d.norm();
  if (len < 1e-9) return Eigen::Vector3d::Zero();
  return d * (cruise_speed / len);
}

// Eq 7 (with Eq 1-6)
Eigen::Vector3d fieldVelocity(const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                              const std::vector<ThreatSample>& threats, const Terrain& terrain,
                              const FieldAction& action, double cruise_speed,
                              const FluidFieldConfig& config) {
  Eigen::Vector3d flow = nominalFlow(p, goal, cruise_speed);
  if (terrain.contains(p.x(), p.y())) {
    const double h = p.z() - terrain.heightClamped(p.x(), p.y());
    flow += groundDisturbanceVelocity(h, terrain.normal(p.x(), p.y()), action.beta, cruise_speed,
                                      config);
  }
  // Threats within R_conf.
  thread_local std::vector<double> F;
  thread_local std::vector<Eigen::Vector3d> normals, velocities;
  F.clear();
  normals.clear();
  velocities.clear();
  const double r2 = config.influence_radius_m * config.influence_radius_m;
  for (const ThreatSample& k : threats) {
    if ((k.center - p).squaredNorm() > r2) continue;
    F.push_back(threatFunction(k, p));
    normals.push_back(threatNormal(k, p));
    velocities.push_back(k.velocity);
  }
  if (F.empty()) return flow;
  const std::vector<double> w = threatWeights(F);
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  Eigen::Vector3d v_bar = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < F.size(); ++k) {
    const Eigen::Vector3d& n = normals[k];
    const Eigen::Vector3d t = tangentialDirection(n, action.theta);
    M += w[k] * (Eigen::Matrix3d::Identity() + repulsiveTerm(n, F[k], action.rho) +
                 tangentialTerm(n, t, F[k], action.sigma));
    v_bar += w[k] * std::exp(-(std::max(F[k], 1.0) - 1.0) / config.moving_lambda) * velocities[k];
  }
  return M * (flow - v_bar) + v_bar;
}

}  // namespace rfppo
