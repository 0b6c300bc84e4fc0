#include "rfppo/fluid_field.hpp"

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <stdexcept>

#include "validate.hpp"

namespace rfppo {

void FieldAction::validate() const {
  detail::requirePositive(beta, "beta");
  detail::requirePositive(rho, "rho");
  detail::requirePositive(sigma, "sigma");
  detail::requireFinite(theta, "theta");
}

const char* groundFieldName(GroundField field) { return field == GroundField::Paper ? "paper" : "look-ahead"; }

GroundField parseGroundField(const std::string& name) {
  if (name == "paper") return GroundField::Paper;
  if (name == "look-ahead") return GroundField::LookAhead;
  throw std::invalid_argument("unknown ground field '" + name + "' (one of look-ahead, paper)");
}

const SettingTable<FluidFieldConfig>& fluidFieldSettings() {
  using C = FluidFieldConfig;
  namespace st = settings;
  constexpr double kPositive = std::numeric_limits<double>::denorm_min();  // validate(): > 0
  constexpr double kFinite = std::numeric_limits<double>::max();  // validate(): finite
  static const SettingTable<C> table = [] {
    SettingTable<C> t = {
        st::earlierName(st::real<C>("influence_radius_m", "m", kPositive, kFinite, "R_conf: threats farther than this are ignored",
                    [](C& c) -> double& { return c.influence_radius_m; }), "influence_radius"),
        st::real<C>("moving_lambda", "", kPositive, kFinite, "lambda_k of Eq 7 (the same for every threat)",
                    [](C& c) -> double& { return c.moving_lambda; }),
        st::earlierName(st::real<C>("safe_height_m", "m", kPositive, kFinite, "height_safe of Eq 3: the equilibrium clearance at beta = 1",
                    [](C& c) -> double& { return c.safe_height_m; }), "safe_height"),
        st::real<C>("ground_gain", "", 0.0, kFinite, "scale of the ground disturbance velocity",
                    [](C& c) -> double& { return c.ground_gain; }),
        st::earlierName(st::real<C>("min_height_m", "m", kPositive, kFinite, "heights below this count as this in Eq 3",
                    [](C& c) -> double& { return c.min_height_m; }), "min_height"),
    };
    Setting<C> ground{"ground_field", SettingKind::Text, "", "paper (Eq 3 on the height above the terrain below) or "
                      "look-ahead (on the height above the climb-limited floor of the terrain ahead, docs/model.md 3.2)",
                      0, 0, 0, {}, {}, {groundFieldName(GroundField::Paper), groundFieldName(GroundField::LookAhead)}};
    ground.get = [](const C& c) { return SettingValue(std::string(groundFieldName(c.ground_field))); };
    ground.put = [](C& c, const SettingValue& v) { c.ground_field = parseGroundField(std::get<std::string>(v)); };
    t.push_back(std::move(ground));
    t.push_back(st::earlierName(st::real<C>("lookahead_m", "m", 0.0, 1e6, "look-ahead: how far ahead the terrain is read",
                            [](C& c) -> double& { return c.lookahead_m; }), "lookahead"));
    t.push_back(st::earlierName(st::real<C>("lookahead_step_m", "m", 1.0, 1e5, "look-ahead: spacing of the terrain samples",
                            [](C& c) -> double& { return c.lookahead_step_m; }), "lookahead_step"));
    t.push_back(st::real<C>("lookahead_climb_share", "", 1e-3, 1.0, "look-ahead: the floor assumes this share of the "
                            "climb-angle limit", [](C& c) -> double& { return c.lookahead_climb_share; }));
    t.push_back(st::earlierName(st::real<C>("lookahead_slope_baseline_m", "m", 1.0, 1e5, "look-ahead: the floor's slope is taken "
                            "over this", [](C& c) -> double& { return c.lookahead_slope_baseline_m; }), "lookahead_slope_baseline"));
    t.push_back(st::real<C>("lookahead_ground_gain", "", 0.0, 1e3, "look-ahead: Eq 3's strength times this",
                            [](C& c) -> double& { return c.lookahead_ground_gain; }));
    t.push_back(st::earlierName(st::real<C>("edge_margin_m", "m", 0.0, 1e6, "within this distance of the map's edge the flow turns "
                            "along it (0: off; docs/model.md 3.3)", [](C& c) -> double& { return c.edge_margin_m; }), "edge_margin"));
    return t;
  }();
  return table;
}

void FluidFieldConfig::validate() const {
  detail::requirePositive(influence_radius_m, "influence_radius_m");
  detail::requirePositive(moving_lambda, "moving_lambda");
  detail::requirePositive(safe_height_m, "safe_height_m");
  detail::requireNonNegative(ground_gain, "ground_gain");
  detail::requirePositive(min_height_m, "min_height_m");
  detail::requireRange(lookahead_m, 0.0, 1e6, "lookahead_m");
  detail::requireRange(lookahead_step_m, 1.0, 1e5, "lookahead_step_m");
  detail::requireRange(lookahead_climb_share, 1e-3, 1.0, "lookahead_climb_share");
  detail::requireRange(lookahead_slope_baseline_m, 1.0, 1e5, "lookahead_slope_baseline_m");
  detail::requireRange(lookahead_ground_gain, 0.0, 1e3, "lookahead_ground_gain");
  detail::requireRange(edge_margin_m, 0.0, 1e6, "edge_margin_m");
}

ThreatSample sampleThreat(const Threat& threat, double t_s) {
  ThreatSample k;
  threat.stateAt(t_s, k.center, k.velocity);
  k.semi_axes = threat.semi_axes_m;
  k.exponents = threat.exponents;
  return k;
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

// Eq 2 (standard IFDS form): R x = -c (n^T x) n
double repulsiveCoefficient(double log_F, double inv_rho, double nn) { return std::exp(-log_F * inv_rho) / nn; }

// Eq 5
Eigen::Vector3d tangentialDirection(const Eigen::Vector3d& n, double theta) {
  return tangentialDirection(n, std::cos(theta), std::sin(theta));
}

Eigen::Vector3d tangentialDirection(const Eigen::Vector3d& n, double cos_theta, double sin_theta) {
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
  return cos_theta * t1 + sin_theta * t2;
}

// Eq 4: T x = c (n^T x) t, |t| = 1
double tangentialCoefficient(double log_F, double inv_sigma, double nn) {
  return std::exp(-log_F * inv_sigma) / std::sqrt(nn);
}

// Eq 7: v_bar
Eigen::Vector3d movingThreatVelocity(const double* F, const Eigen::Vector3d* const* velocities, const double* w,
                                     std::size_t K, double lambda) {
  Eigen::Vector3d v_bar = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < K; ++k) v_bar += w[k] * std::exp(-(std::max(F[k], 1.0) - 1.0) / lambda) * *velocities[k];
  return v_bar;
}

// Eq 6
void threatWeights(const double* F, std::size_t K, double* w) {
  if (K == 0) return;
  if (K == 1) {
    w[0] = 1.0;
    return;
  }
  double sum = 0.0;
  for (std::size_t k = 0; k < K; ++k) {
    const double fk = std::max(F[k] - 1.0, 0.0);
    double wk = 1.0;
    for (std::size_t i = 0; i < K; ++i) {
      if (i == k) continue;
      const double fi = std::max(F[i] - 1.0, 0.0);
      wk *= (fi + fk) > 0.0 ? fi / (fi + fk) : 0.5;
    }
    w[k] = wk;
    sum += wk;
  }
  for (std::size_t k = 0; k < K; ++k) w[k] = sum > 0.0 ? w[k] / sum : 1.0 / static_cast<double>(K);
}

std::vector<double> threatWeights(const std::vector<double>& F) {
  std::vector<double> w(F.size());
  threatWeights(F.data(), F.size(), w.data());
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

// Look-ahead ground field (ours)
LookAheadFloor lookAheadFloor(const Terrain& terrain, const Eigen::Vector2d& p, const Eigen::Vector2d& direction,
                              double range_m, double step_m, double climb_gradient, double slope_baseline_m) {
  const double baseline = slope_baseline_m;
  const Bounds b = terrain.bounds();
  // No sample can raise either floor once the map's highest point, that far ahead, cannot.
  const double highest = terrain.maxHeightInBox(b.xmin, b.xmax, b.ymin, b.ymax);
  // here = max over d in [0, range] of ground(d) - d g; ahead (from p + baseline) = max over
  // d in [baseline, range + baseline] of ground(d) - (d - baseline) g.
  double here = -INFINITY, ahead = -INFINITY;
  auto sample = [&](double d) {
    const Eigen::Vector2d q = p + d * direction;
    const double lowered = terrain.heightClamped(q.x(), q.y()) - d * climb_gradient;
    if (d <= range_m) here = std::max(here, lowered);
    if (d >= baseline) ahead = std::max(ahead, lowered + baseline * climb_gradient);
  };
  sample(0.0);       // the ground under the aircraft
  sample(baseline);  // ... and under the point the slope is taken to
  // The other samples sit at fixed places along the line (multiples of step_m of the distance
  // along `direction` from the map's origin), so that they do not slide over the terrain as the
  // aircraft moves: moving samples alias narrow peaks and the floor jitters from step to step.
  const double phase = std::fmod(std::fmod(p.dot(direction), step_m) + step_m, step_m);
  for (long i = 1;; ++i) {
    const double d = static_cast<double>(i) * step_m - phase;
    if (d <= 0.0) continue;
    if (d > range_m + baseline) break;
    if (d > baseline && highest - d * climb_gradient <= std::min(here, ahead - baseline * climb_gradient)) break;
    sample(d);
  }
  return {here, (ahead - here) / baseline};
}

Eigen::Vector3d nominalFlow(const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                            double cruise_speed) {
  const Eigen::Vector3d d = goal - p;
  const double len = d.norm();
  if (len < 1e-9) return Eigen::Vector3d::Zero();
  return d * (cruise_speed / len);
}

namespace {

/// One threat within R_conf, with what Eq 2, 4 and 5 give at the point.
struct NearThreat {
  double F, log_F;
  Eigen::Vector3d n, velocity;
};

/// The ground disturbance of the look-ahead field along the horizontal direction of `flow`.
Eigen::Vector3d lookAheadGroundVelocity(const Eigen::Vector3d& p, const Eigen::Vector3d& flow, const Terrain& terrain,
                                        double beta, const AircraftConfig& aircraft, const FluidFieldConfig& config) {
  Eigen::Vector2d direction = flow.head<2>();
  const double len = direction.norm();
  const double ground = terrain.heightClamped(p.x(), p.y());
  double floor = ground, slope = 0.0;
  if (len > 1e-9) {
    direction /= len;
    const double gradient = std::tan(config.lookahead_climb_share * aircraft.climbAngleLimit(p.z()));
    const LookAheadFloor f = lookAheadFloor(terrain, p.head<2>(), direction, config.lookahead_m,
                                            config.lookahead_step_m, gradient, config.lookahead_slope_baseline_m);
    floor = f.floor_m;
    slope = f.slope;
  }
  // Upward, not along the terrain's normal under the aircraft: the floor is a virtual surface
  // shaped by the terrain ahead, and the local normal of a 90 m DEM swings from cell to cell.
  return config.lookahead_ground_gain *
             groundDisturbanceVelocity(p.z() - floor, Eigen::Vector3d::UnitZ(), beta, aircraft.cruise_speed_m_s, config) +
         Eigen::Vector3d(0.0, 0.0, aircraft.cruise_speed_m_s * slope);
}

}  // namespace

Eigen::Vector3d mapEdgeDeflection(const Eigen::Vector3d& velocity, const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                                  const Bounds& box, double margin_m) {
  if (!(margin_m > 0.0) || !box.contains(p.x(), p.y())) return velocity;
  Eigen::Vector2d h = velocity.head<2>();
  const double speed = h.norm();
  if (speed == 0.0) return velocity;
  const Eigen::Vector2d to_goal = goal.head<2>() - p.head<2>();
  struct Edge {
    double distance;
    Eigen::Vector2d outward;
  };
  const Edge edges[4] = {{box.xmax - p.x(), {1.0, 0.0}}, {p.x() - box.xmin, {-1.0, 0.0}},
                         {box.ymax - p.y(), {0.0, 1.0}}, {p.y() - box.ymin, {0.0, -1.0}}};
  bool turned = false;
  for (const Edge& e : edges) {
    const double out = h.dot(e.outward);
    if (e.distance >= margin_m || out <= 0.0) continue;
    Eigen::Vector2d tangent(-e.outward.y(), e.outward.x());
    if (tangent.dot(to_goal) < 0.0) tangent = -tangent;
    const double share = 1.0 - e.distance / margin_m;
    h += share * out * (tangent - e.outward);  // the outward part turned into the tangent
    turned = true;
  }
  if (!turned) return velocity;
  const double norm = h.norm();
  if (norm > 0.0) h *= speed / norm;
  return Eigen::Vector3d(h.x(), h.y(), velocity.z());
}

namespace {

// Eq 7 (with Eq 1-6), before the map-edge deflection
Eigen::Vector3d threatAndGroundVelocity(const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                                        const std::vector<ThreatSample>& threats, const Terrain& terrain,
                                        const FieldAction& action, const AircraftConfig& aircraft,
                                        const FluidFieldConfig& config) {
  const double cruise_speed = aircraft.cruise_speed_m_s;
  const bool look_ahead = config.ground_field == GroundField::LookAhead;
  const bool on_map = terrain.contains(p.x(), p.y());
  Eigen::Vector3d flow = nominalFlow(p, goal, cruise_speed);
  if (on_map && !look_ahead) {
    const double h = p.z() - terrain.heightClamped(p.x(), p.y());
    flow += groundDisturbanceVelocity(h, terrain.normal(p.x(), p.y()), action.beta, cruise_speed, config);  // Eq 3
  }
  // Threats within R_conf (a stack buffer for the usual few, the heap beyond 32).
  constexpr std::size_t kStack = 32;
  std::array<NearThreat, kStack> near_stack;
  std::array<double, kStack> F_stack, w_stack;
  std::vector<NearThreat> near_heap;
  std::vector<double> F_heap, w_heap;
  if (threats.size() > kStack) {
    near_heap.resize(threats.size());
    F_heap.resize(threats.size());
    w_heap.resize(threats.size());
  }
  NearThreat* near = threats.size() > kStack ? near_heap.data() : near_stack.data();
  double* F = threats.size() > kStack ? F_heap.data() : F_stack.data();
  double* w = threats.size() > kStack ? w_heap.data() : w_stack.data();
  std::size_t K = 0;
  const double r2 = config.influence_radius_m * config.influence_radius_m;
  for (const ThreatSample& k : threats) {
    if ((k.center - p).squaredNorm() > r2) continue;
    const double f = threatFunction(k, p);
    near[K] = {f, std::log(std::max(f, 1e-300)), threatNormal(k, p), k.velocity};
    F[K] = f;
    ++K;
  }
  auto withGround = [&](const Eigen::Vector3d& without_ground) {
    return on_map ? lookAheadGroundVelocity(p, without_ground, terrain, action.beta, aircraft, config)
                  : Eigen::Vector3d::Zero().eval();
  };
  if (K == 0) return look_ahead ? Eigen::Vector3d(flow + withGround(flow)) : flow;
  threatWeights(F, K, w);  // Eq 6
  std::array<const Eigen::Vector3d*, kStack> v_stack;
  std::vector<const Eigen::Vector3d*> v_heap(K > kStack ? K : 0);
  const Eigen::Vector3d** velocities = K > kStack ? v_heap.data() : v_stack.data();
  for (std::size_t k = 0; k < K; ++k) velocities[k] = &near[k].velocity;
  const Eigen::Vector3d v_bar = movingThreatVelocity(F, velocities, w, K, config.moving_lambda);
  const double cos_theta = std::cos(action.theta), sin_theta = std::sin(action.theta);
  const double inv_rho = 1.0 / action.rho, inv_sigma = 1.0 / action.sigma;
  // M_bar x + offset (the identity part first: the weights sum to 1).
  auto modulate = [&](const Eigen::Vector3d& x, const Eigen::Vector3d& offset) {
    Eigen::Vector3d out = x + offset;
    for (std::size_t k = 0; k < K; ++k) {
      const Eigen::Vector3d& n = near[k].n;
      const double nn = n.squaredNorm();
      if (nn == 0.0) continue;
      const double nx = n.dot(x);
      const double repulse = repulsiveCoefficient(near[k].log_F, inv_rho, nn);     // Eq 2
      const double tangent = tangentialCoefficient(near[k].log_F, inv_sigma, nn);  // Eq 4
      out += w[k] * nx * (tangent * tangentialDirection(n, cos_theta, sin_theta) - repulse * n);  // Eq 7
    }
    return out;
  };
  if (!look_ahead) return modulate(flow - v_bar, v_bar);  // Eq 7
  const Eigen::Vector3d without_ground = modulate(flow - v_bar, v_bar);
  return modulate(withGround(without_ground), without_ground);
}

}  // namespace

// Eq 7 (with Eq 1-6), then the map-edge deflection when it is on
Eigen::Vector3d fieldVelocity(const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                              const std::vector<ThreatSample>& threats, const Terrain& terrain,
                              const FieldAction& action, const AircraftConfig& aircraft,
                              const FluidFieldConfig& config) {
  return mapEdgeDeflection(threatAndGroundVelocity(p, goal, threats, terrain, action, aircraft, config), p, goal,
                           terrain.bounds(), config.edge_margin_m);
}

}  // namespace rfppo
