// Bindings of threats, the fluid field, the aircraft, scenarios and the flight simulator.
// Degrees appear only here, at the edge; the core is in radians.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "flight_dicts.hpp"
#include "settings_dict.hpp"
#include "rfppo/aircraft.hpp"
#include "rfppo/flight.hpp"
#include "rfppo/radar.hpp"
#include "rfppo/safety_filter.hpp"
#include "rfppo/step_timing.hpp"
#include "rfppo/threat_json.hpp"
#include "rfppo/wind.hpp"
#include "rfppo/fluid_field.hpp"
#include "rfppo/scenario.hpp"
#include "rfppo/lowest_profile.hpp"
#include "rfppo/threat.hpp"
#include "rfppo/site_corridor.hpp"
#include "rfppo/terrain_corridor.hpp"

namespace py = pybind11;
using namespace rfppo;

namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Vector3d vec3(const std::vector<double>& v, const char* name) {
  if (v.size() != 3)
    throw std::invalid_argument(std::string(name) + " must have 3 components, got " + std::to_string(v.size()));
  return {v[0], v[1], v[2]};
}

Eigen::Vector2d vec2(const std::vector<double>& v, const char* name) {
  if (v.size() != 2 && v.size() != 3)
    throw std::invalid_argument(std::string(name) + " must have 2 components, got " + std::to_string(v.size()));
  return {v[0], v[1]};
}

FieldAction makeAction(double beta, double rho, double sigma, double theta) {
  FieldAction a{beta, rho, sigma, theta};
  a.validate();
  return a;
}

using bindings::toArray;

/// The earlier Python names (without their unit) of the settings, read from the tables.
const bindings::SettingAliases kAircraftAliases = bindings::earlierNames(aircraftSettings());
const bindings::SettingAliases kFieldAliases = bindings::earlierNames(fluidFieldSettings());
const bindings::SettingAliases kScenarioAliases = bindings::earlierNames(scenarioSettings());


SafetyFilterConfig safetyFilterFromDict(const py::dict& d) {
  return bindings::configFromDict(safetyFilterSettings(), d, "safety filter setting");
}

}  // namespace

namespace {

void bindMotion(py::module_& m) {
  py::class_<Motion> motion(m, "Motion", "How a threat's centre moves (analytic in time).");
  motion.def_static("static", &Motion::still, "A threat that does not move.")
      .def_static("straight", [](const std::vector<double>& v) { return Motion::straight(vec3(v, "velocity")); },
                  py::arg("velocity"), "Constant velocity (m/s, 3 components).")
      .def_static("circular",
                  [](const std::vector<double>& c, double r, double w) { return Motion::circular(vec2(c, "center"), r, w); },
                  py::arg("center"), py::arg("radius"), py::arg("angular_speed"),
                  "Horizontal circle around `center` (x, y in m) of `radius` (m) at `angular_speed` "
                  "(rad/s, > 0 counter-clockwise), starting at the angle of the threat's centre.")
      .def_static("sine",
                  [](const std::vector<double>& d, double a, double p, double s) { return Motion::sine(vec2(d, "direction"), a, p, s); },
                  py::arg("direction"), py::arg("amplitude"), py::arg("period"), py::arg("speed"),
                  "Advance along `direction` at `speed` (m/s) while oscillating sideways: "
                  "amplitude * sin(2 pi t / period).")
      .def_static("tangent",
                  [](const std::vector<double>& d, double a, double p, double s, double mx) {
                    return Motion::tangent(vec2(d, "direction"), a, p, s, mx);
                  },
                  py::arg("direction"), py::arg("amplitude"), py::arg("period"), py::arg("speed"),
                  py::arg("max_angle") = 1.2,
                  "Like sine, with the sideways offset amplitude * tan(max_angle sin(2 pi t / period)) "
                  "/ tan(max_angle): slow near the middle, sharp turns at the extremes.")
      .def_property_readonly("kind", &Motion::name)
      .def_property_readonly("velocity", [](const Motion& mo) { return mo.velocity_m_s; })
      .def_property_readonly("center", [](const Motion& mo) { return mo.circle_center_m; })
      .def_property_readonly("radius", [](const Motion& mo) { return mo.radius_m; })
      .def_property_readonly("angular_speed", [](const Motion& mo) { return mo.angular_speed_rad_s; })
      .def_property_readonly("direction", [](const Motion& mo) { return mo.direction; })
      .def_property_readonly("amplitude", [](const Motion& mo) { return mo.amplitude_m; })
      .def_property_readonly("period", [](const Motion& mo) { return mo.period_s; })
      .def_property_readonly("speed", [](const Motion& mo) { return mo.speed_m_s; })
      .def_property_readonly("max_angle", [](const Motion& mo) { return mo.max_angle_rad; })
      .def("__repr__", [](const Motion& mo) { return std::string("Motion.") + mo.name() + "(...)"; });

}

void bindThreats(py::module_& m) {
  py::class_<Threat>(m, "Threat", "A super-ellipsoid threat (Eq 1) with radii and motion.")
      .def(py::init([](const std::vector<double>& center, const std::vector<double>& semi_axes,
                       const std::vector<double>& exponents, std::optional<double> r_obs,
                       std::optional<double> r_threat, std::optional<Motion> mo, double radar_range,
                       std::optional<double> radar_height) {
             return Threat::make(vec3(center, "center"), vec3(semi_axes, "semi_axes"), vec3(exponents, "exponents"),
                                 r_obs, r_threat, mo.value_or(Motion{}), radar_range,
                                 radar_height.value_or(std::numeric_limits<double>::quiet_NaN()));
           }),
           py::arg("center"), py::arg("semi_axes"), py::arg("exponents") = std::vector<double>{1, 1, 1},
           py::arg("r_obs") = py::none(), py::arg("r_threat") = py::none(), py::arg("motion") = py::none(),
           py::arg("radar_range") = 0.0, py::arg("radar_height") = py::none(),
           "center (m), semi_axes a, b, c (m), exponents d, e, f (>= 1; 1 = ellipsoid), r_obs: "
           "fire-control radius (default: the largest semi-axis), r_threat: warning band beyond it "
           "(default r_obs), motion (default static), radar_range: detection range (m) of the radar "
           "at the centre, seeing the aircraft when the terrain does not mask it (0: no radar), radar_height: "
           "the radar's antenna this high above the ground under the centre (default: at the centre).")
      .def_property_readonly("center", [](const Threat& t) { return t.center_m; })
      .def_property_readonly("semi_axes", [](const Threat& t) { return t.semi_axes_m; })
      .def_property_readonly("exponents", [](const Threat& t) { return t.exponents; })
      .def_property_readonly("r_obs", [](const Threat& t) { return t.r_obs_m; })
      .def_property_readonly("r_threat", [](const Threat& t) { return t.r_threaten_m; })
      .def_property_readonly("radar_range", [](const Threat& t) { return t.radar_range_m; })
      .def_property_readonly("radar_height", [](const Threat& t) -> std::optional<double> {
        return std::isnan(t.radar_height_m) ? std::nullopt : std::optional<double>(t.radar_height_m);
      })
      .def_property_readonly("motion", [](const Threat& t) { return t.motion; })
      .def("center_at", &Threat::centerAt, py::arg("t"))
      .def("velocity_at", &Threat::velocityAt, py::arg("t"))
      .def("threat_function", [](const Threat& t, const Eigen::Vector3d& p, double time) {
             return threatFunction(sampleThreat(t, time), p);
           }, py::arg("p"), py::arg("t") = 0.0, "Eq 1 at point p and time t (F = 1 on the surface).")
      .def("normal", [](const Threat& t, const Eigen::Vector3d& p, double time) {
             return threatNormal(sampleThreat(t, time), p);
           }, py::arg("p"), py::arg("t") = 0.0, "grad F (Eq 2's n_k).")
      .def("__repr__", [](const Threat& t) {
        return "Threat(center=(" + std::to_string(t.center_m.x()) + ", " + std::to_string(t.center_m.y()) +
               ", " + std::to_string(t.center_m.z()) + "), r_obs=" + std::to_string(t.r_obs_m) +
               ", motion=" + t.motion.name() + ")";
      });

  m.def("threat_from_json",
        [](const std::string& text, const Terrain* terrain, std::size_t index) { return threatFromJson(text, terrain, index); },
        py::arg("text"), py::arg("terrain") = nullptr, py::arg("index") = 0,
        "A threat from its JSON object (rfppo/threat_json.hpp); lon/lat need a geographic terrain.");
  m.def("threats_from_json",
        [](const std::string& text, const Terrain* terrain) { return threatsFromJson(text, terrain); },
        py::arg("text"), py::arg("terrain") = nullptr, "A list of threats (or {\"threats\": [...]}) from JSON.");
  m.def("threat_to_json", &threatToJson, py::arg("threat"), "The threat's JSON object, read back exactly.");
  m.def("flight_metric_table", &bindings::metricTableInfo,
        "Every flight metric once (rfppo/flight_metric_table.hpp): [{key, kind, unit, doc, aggregated}, ...].");

}

void bindAircraft(py::module_& m) {
  py::class_<AircraftConfig> cls(m, "Aircraft",
                                 "Aircraft limits (paper defaults: climb and dive within 25 deg); Aircraft.preset(name) "
                                 "for the large and medium transports with their performance model.");
  cls.def(py::init([](const py::kwargs& settings) {
            AircraftConfig a = bindings::configFromKeywords(aircraftSettings(), settings, "Aircraft", kAircraftAliases);
            a.preset = presetNameOf(a);
            return a;
          }),
          bindings::settingsDoc(aircraftSettings(), "An aircraft from its limits (the rest: the paper's).",
                                kAircraftAliases).c_str());
  bindings::addSettingProperties(cls, aircraftSettings(), kAircraftAliases);
  cls.def_static("preset", &aircraftPreset, py::arg("name"),
                 "The named aircraft: 'paper', 'large-transport' (Boeing 747 class) or 'medium-transport' "
                 "(C-130 class).")
      .def_static("presets", &aircraftPresetNames, "The preset names.")
      .def_property_readonly("name", [](const AircraftConfig& a) { return a.preset; },
                             "The preset it was made from, or 'custom'.")
      .def_property_readonly("has_performance_model", [](const AircraftConfig& a) { return a.performance.enabled; })
      .def_property_readonly("max_roll_rate_deg_s", [](const AircraftConfig& a) { return a.max_roll_rate_rad_s / kDeg; },
                             "Bank-angle rate limit (deg/s); 0: none (the paper's kinematics).")
      .def_property_readonly("mass_kg", [](const AircraftConfig& a) {
        return a.performance.enabled ? py::object(py::float_(a.performance.mass_kg)) : py::object(py::none());
      })
      .def("climb_limit_deg", [](const AircraftConfig& a, double altitude, double load_factor) {
             return a.climbAngleLimit(altitude, load_factor) / kDeg;
           }, py::arg("altitude_m"), py::arg("load_factor") = 1.0,
           "Largest climb angle at this altitude (the sustained climb under the performance model).")
      .def("dive_limit_deg", [](const AircraftConfig& a, double altitude) { return a.diveAngleLimit(altitude) / kDeg; },
           py::arg("altitude_m"), "Steepest dive angle at this altitude (positive).")
      .def("sustained_climb_rate", [](const AircraftConfig& a, double altitude, std::optional<double> speed) {
             if (!a.performance.enabled)
               throw std::invalid_argument("aircraft '" + a.preset + "' has no performance model (a preset: " +
                                           "large-transport, medium-transport)");
             const double v = speed.value_or(a.cruise_speed_m_s);
             if (!(v > 0) || !std::isfinite(v)) throw std::invalid_argument("speed must be > 0, got " + std::to_string(v));
             return v * std::sin(a.performance.sustainedClimbAngle(v, altitude));
           }, py::arg("altitude_m"), py::arg("speed") = py::none(),
           "Climb rate (m/s) at full thrust with the speed held (default: cruise speed), from the "
           "performance model; the planner uses planning_margin of it (climb_limit_deg).")
      .def("turn_radius", [](const AircraftConfig&, double speed, double bank_deg) {
             return levelTurnRadius(speed, bank_deg * kDeg);
           }, py::arg("speed"), py::arg("bank_deg"), "Level-turn radius v^2 / (g tan bank) (m).")
      .def("__repr__", [](const AircraftConfig& a) {
        return "Aircraft('" + a.preset + "', cruise_speed=" + std::to_string(a.cruise_speed_m_s) + ")";
      })
      .def_property_readonly("min_turn_radius", &AircraftConfig::minTurnRadius)
      .def_property_readonly("max_turn_rate_deg_s", [](const AircraftConfig& a) { return a.maxTurnRate() / kDeg; })
      .def("max_climb_rate_deg_s", [](const AircraftConfig& a, double gamma_deg) {
             return py::make_tuple(a.maxClimbRateDown(gamma_deg * kDeg) / kDeg, a.maxClimbRateUp(gamma_deg * kDeg) / kDeg);
           }, py::arg("climb_deg"), "(lowest, highest) climb-angle rate at this climb angle (Eq 9).")
      .def("max_climb_rate_deg_s", [](const AircraftConfig& a, double gamma_deg, double altitude) {
             return py::make_tuple(a.maxClimbRateDown(gamma_deg * kDeg, altitude) / kDeg,
                                   a.maxClimbRateUp(gamma_deg * kDeg, altitude) / kDeg);
           }, py::arg("climb_deg"), py::arg("altitude_m"), "The same at an altitude (the lift limit).");

}

void bindFieldConfig(py::module_& m) {
  py::class_<FluidFieldConfig> cls(m, "FieldConfig", "Constants of the fluid field (Eq 3, 6, 7).");
  cls.def(py::init([](const py::kwargs& settings) {
            return bindings::configFromKeywords(fluidFieldSettings(), settings, "FieldConfig", kFieldAliases);
          }),
          bindings::settingsDoc(fluidFieldSettings(), "A field configuration (the rest: the paper's).", kFieldAliases)
              .c_str());
  bindings::addSettingProperties(cls, fluidFieldSettings(), kFieldAliases);
  m.def("field_settings", [] { return bindings::settingsInfo(fluidFieldSettings()); },
        "The schema of FieldConfig (fluidFieldSettings).");
  m.def("aircraft_settings", [] { return bindings::settingsInfo(aircraftSettings()); },
        "The schema of Aircraft's limits (aircraftSettings).");
}

void bindFieldFunctions(py::module_& m) {
  m.def("look_ahead_floor",
        [](const Terrain& terrain, const Eigen::Vector2d& p, const Eigen::Vector2d& direction, double range,
           double step, double climb_gradient, double slope_baseline) {
          if (!p.allFinite() || !direction.allFinite() || !(direction.norm() > 0))
            throw std::invalid_argument("look_ahead_floor needs a finite point and a non-zero direction");
          if (!(step > 0) || !(range >= 0) || !std::isfinite(range) || !(climb_gradient >= 0) || !std::isfinite(climb_gradient))
            throw std::invalid_argument("look_ahead_floor needs range >= 0, step > 0 and climb_gradient >= 0");
          if (!(slope_baseline >= 1.0) || !std::isfinite(slope_baseline))
            throw std::invalid_argument("look_ahead_floor needs slope_baseline >= 1 m, got " + std::to_string(slope_baseline));
          const LookAheadFloor f = lookAheadFloor(terrain, p, direction.normalized(), range, step, climb_gradient,
                                                  slope_baseline);
          return py::make_tuple(f.floor_m, f.slope);
        },
        py::arg("terrain"), py::arg("p"), py::arg("direction"), py::arg("range"), py::arg("step"),
        py::arg("climb_gradient"), py::arg("slope_baseline") = FluidFieldConfig{}.lookahead_slope_baseline_m,
        "(floor, slope): the look-ahead ground field's floor at p and its slope along direction "
        "(docs/model.md 3.2).");

  m.def("radar_coverage",
        [](const Terrain& terrain, const std::vector<Threat>& threats, double t,
           const py::array_t<double, py::array::c_style | py::array::forcecast>& points) {
          if (points.ndim() != 2 || points.shape(1) != 3)
            throw std::invalid_argument("radar_coverage needs points of shape (N, 3), got ndim " +
                                        std::to_string(points.ndim()));
          if (!std::isfinite(t)) throw std::invalid_argument("radar_coverage needs a finite time, got " + std::to_string(t));
          const auto n = points.shape(0);
          const double* xyz = points.data();
          for (py::ssize_t i = 0; i < 3 * n; ++i)
            if (!std::isfinite(xyz[i])) throw std::invalid_argument("radar_coverage: point " + std::to_string(i / 3) + " is not finite");
          py::array_t<std::int32_t> out(n);
          std::int32_t* seen = out.mutable_data();
          {
            py::gil_scoped_release release;
            for (py::ssize_t i = 0; i < n; ++i)
              seen[i] = radarsSeeing(terrain, threats, t, Eigen::Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]));
          }
          return out;
        },
        py::arg("terrain"), py::arg("threats"), py::arg("t"), py::arg("points"),
        "How many of the threats' radars see each point (N, 3) at time t (terrain masking, docs/model.md 2.1).");

  m.def("field_velocity",
        [](const Eigen::Vector3d& p, const Eigen::Vector3d& goal, const std::vector<Threat>& threats, double t,
           const Terrain& terrain, double beta, double rho, double sigma, double theta, double speed,
           const FluidFieldConfig& config, std::optional<AircraftConfig> aircraft) {
          if (!p.allFinite() || !goal.allFinite()) throw std::invalid_argument("position and goal must be finite");
          const FieldAction a = makeAction(beta, rho, sigma, theta);
          std::vector<ThreatSample> samples;
          for (const Threat& th : threats) samples.push_back(sampleThreat(th, t));
          AircraftConfig flying = aircraft.value_or(AircraftConfig{});
          flying.cruise_speed_m_s = speed;
          flying.validate();
          return fieldVelocity(p, goal, samples, terrain, a, flying, config);
        },
        py::arg("p"), py::arg("goal"), py::arg("threats"), py::arg("t"), py::arg("terrain"), py::arg("beta"),
        py::arg("rho"), py::arg("sigma"), py::arg("theta"), py::arg("cruise_speed"), py::arg("config"),
        py::arg("aircraft") = py::none(),
        "Eq 7: the field velocity at p (all given threats perceived); `aircraft` (default: the paper's) "
        "gives the look-ahead ground field its climb limit.");
  m.def("threat_weights", py::overload_cast<const std::vector<double>&>(&threatWeights), py::arg("F"),
        "Eq 6, normalised.");
  m.def("ground_velocity",
        [](double h, const Eigen::Vector3d& n, double beta, double speed, const FluidFieldConfig& c) {
          return groundDisturbanceVelocity(h, n, beta, speed, c);
        },
        py::arg("height_above_ground"), py::arg("normal"), py::arg("beta"), py::arg("cruise_speed"),
        py::arg("config"), "Eq 3 as interpreted (docs/model.md).");
}

void bindKinematics(py::module_& m) {
  m.def("kinematic_correction",
        [](const Eigen::Vector3d& position, double track, double climb, const Eigen::Vector3d& unrestricted,
           double dt, const AircraftConfig& aircraft, const Terrain* terrain) {
          if (!position.allFinite() || !unrestricted.allFinite() || !std::isfinite(track) || !std::isfinite(climb))
            throw std::invalid_argument("kinematic correction needs finite positions and angles");
          if (!(dt > 0) || !std::isfinite(dt)) throw std::invalid_argument("dt must be positive");
          const AircraftState s{position, track, climb};
          const CorrectionResult r = kinematicCorrection(s, unrestricted, dt, aircraft, terrain);
          py::dict d;
          d["position"] = r.next.position;
          d["track"] = r.next.track_rad;
          d["climb"] = r.next.climb_rad;
          d["turn"] = r.turn_rad;
          d["turn_limited"] = r.turn_limited;
          d["climb_limited"] = r.climb_limited;
          d["ground_safety"] = r.ground_safety;
          return d;
        },
        py::arg("position"), py::arg("track"), py::arg("climb"), py::arg("unrestricted_next"), py::arg("dt"),
        py::arg("aircraft"), py::arg("terrain") = nullptr,
        "Eq 8-9: the restricted next state from the unrestricted next point (angles in rad).");

  m.def("time_field_step",
        [](const Eigen::Vector3d& p, double track, double climb, const Eigen::Vector3d& goal,
           const std::vector<Threat>& threats, double t, const Terrain& terrain, double beta, double rho,
           double sigma, double theta, const AircraftConfig& aircraft, const FluidFieldConfig& field, double dt,
           bool ground_safety, int samples, int repeats) {
          const FieldAction a = makeAction(beta, rho, sigma, theta);
          py::gil_scoped_release release;
          return timeDecisionStep({p, track, climb}, goal, threats, t, terrain, a, aircraft, field, dt, ground_safety,
                                  samples, repeats);
        },
        py::arg("p"), py::arg("track"), py::arg("climb"), py::arg("goal"), py::arg("threats"), py::arg("t"),
        py::arg("terrain"), py::arg("beta"), py::arg("rho"), py::arg("sigma"), py::arg("theta"),
        py::arg("aircraft"), py::arg("field"), py::arg("dt"), py::arg("ground_safety") = true,
        py::arg("samples") = 31, py::arg("repeats") = 2000,
        "Benchmark harness: median seconds of one field + kinematics step, timed in C++.");

}

/// The scenario's real-world conditions (docs/model.md 1.4, 4.4, 5.2): wind, the DEM it plans on, navigation error.
void bindScenarioConditions(py::class_<Scenario>& cls) {
  cls      .def("with_planning_terrain", [](Scenario s, std::shared_ptr<Terrain> planning, double margin, const std::string& recipe) {
             if (!s.truth_terrain) s.truth_terrain = s.terrain;  // the scenario's own DEM stays the truth
             s.terrain = planning;
             s.terrain_margin_m = margin;
             s.terrain_error = recipe;
             s.validate();
             return s;
           }, py::arg("planning"), py::arg("margin_m") = 0.0, py::arg("recipe") = "",
           "The same scenario planned on another DEM and judged on its own (docs/model.md 1.4).")
      .def_property_readonly("truth_terrain", [](const Scenario& s) { return std::const_pointer_cast<Terrain>(s.truth_terrain); })
      .def_property_readonly("terrain_margin_m", [](const Scenario& s) { return s.terrain_margin_m; })
      .def_property_readonly("terrain_error", [](const Scenario& s) { return s.terrain_error; })
      .def("with_terrain_margin", [](Scenario s, double margin) {
             s.terrain_margin_m = margin;
             s.validate();
             return s;
           }, py::arg("margin_m"), "The same scenario keeping this much more clearance (docs/model.md 1.4).")
      .def("with_nav_error", [](Scenario s, double horizontal, double vertical, double correlation) {
             s.nav_horizontal_sigma_m = horizontal, s.nav_vertical_sigma_m = vertical, s.nav_correlation_s = correlation;
             s.validate();
             return s;
           }, py::arg("horizontal_sigma_m"), py::arg("vertical_sigma_m"), py::arg("correlation_s") = 120.0,
           "The same scenario with navigation error of these RMS (docs/model.md 5.2).")
      .def("with_wind", [](Scenario s, double east, double north, double gust_sigma, double gust_length) {
             s.wind_east_m_s = east, s.wind_north_m_s = north, s.gust_sigma_m_s = gust_sigma, s.gust_length_m = gust_length;
             s.validate();
             return s;
           }, py::arg("east_m_s"), py::arg("north_m_s"), py::arg("gust_sigma_m_s") = 0.0, py::arg("gust_length_m") = 533.4,
           "The same scenario in a steady wind (m/s toward the east and north) with gusts of this RMS (docs/model.md 4.4).");
}

void bindScenarioCorridors(py::class_<Scenario>& cls) {
  cls.def("with_site_corridor", [](Scenario s, bool on) {
             s.site_corridor = on;
             s.corridor.clear();
             s.validate();
             return s;
           }, py::arg("on") = true, "The same scenario flying (or not) the corridor through the known sites' coverage.")
      .def("with_terrain_corridor", [](Scenario s, bool on) {
             s.terrain_corridor = on;
             s.corridor.clear();
             s.validate();
             return s;
           }, py::arg("on") = true, "The same scenario flying (or not) the valley corridor (docs/model.md 2.5).")
      .def("lowest_terrain_corridor", [](const Scenario& s) { return lowestTerrainCorridor(s, terrainCorridorConfigOf(s)); },
           "The corridor a flight of this scenario with terrain_corridor plans at take-off.")
      .def_property_readonly("terrain_corridor", [](const Scenario& s) { return s.terrain_corridor; })
      .def("known_site_corridor", [](const Scenario& s) { return knownSiteCorridor(s, knownCoverages(s.terrain, s.radar_sites), corridorConfigOf(s)); }, "The corridor a flight of this scenario with site_corridor plans at take-off (empty without known sites).");
}

void bindScenarios(py::module_& m) {
  py::class_<Scenario> cls(m, "Scenario");
  cls.def(py::init([](std::shared_ptr<Terrain> terrain, const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                       const std::vector<Threat>& threats, const AircraftConfig& aircraft,
                       const FluidFieldConfig& field, const py::dict& settings, std::uint64_t seed) {
            Scenario s;
            s.terrain = terrain;
            s.start = start;
            s.goal = goal;
            s.threats = threats;
            s.aircraft = aircraft;
            s.field = field;
            s.seed = seed;
            return bindings::configFromKeywords(scenarioSettings(), settings, "scenario", kScenarioAliases, s);
          }),
          py::arg("terrain"), py::arg("start"), py::arg("goal"), py::arg("threats"), py::arg("aircraft"),
          py::arg("field"), py::arg("settings"), py::arg("seed"),
          bindings::settingsDoc(scenarioSettings(), "A scenario; settings: by name (the rest: the defaults).",
                                kScenarioAliases).c_str());
  bindings::addSettingProperties(cls, scenarioSettings(), kScenarioAliases);
  m.def("scenario_settings", [] { return bindings::settingsInfo(scenarioSettings()); },
        "The schema of a scenario's settings (scenarioSettings).");
  cls.def_property_readonly("terrain", [](const Scenario& s) { return std::const_pointer_cast<Terrain>(s.terrain); })
      .def_property_readonly("start", [](const Scenario& s) { return s.start; })
      .def_property_readonly("goal", [](const Scenario& s) { return s.goal; })
      .def_property_readonly("threats", [](const Scenario& s) { return s.threats; })
      .def_property_readonly("aircraft", [](const Scenario& s) { return s.aircraft; })
      .def_property_readonly("field", [](const Scenario& s) { return s.field; })
      .def_property_readonly("band_m", [](const Scenario& s) { return py::make_tuple(s.band_low_m, s.band_high_m); },
                             "(band_low_m, band_high_m).")
      .def_property_readonly("band", [](const Scenario& s) { return py::make_tuple(s.band_low_m, s.band_high_m); },
                             "Earlier name of band_m.")
      .def_property_readonly("step_limit", &Scenario::stepLimit)
      .def_property_readonly("seed", [](const Scenario& s) { return s.seed; })
      .def("with_aircraft", [](Scenario s, const AircraftConfig& aircraft) {
             s.aircraft = aircraft;
             s.validate();
             return s;
           }, py::arg("aircraft"), "The same scenario flown by another aircraft.")
      .def_property_readonly("radar_sites", [](const Scenario& s) { return s.radar_sites; })
      .def("with_settings", [](Scenario s, const py::dict& settings) {
             s = bindings::configFromKeywords(scenarioSettings(), settings, "scenario", kScenarioAliases, s);
             s.corridor.clear();
             return s;
           }, py::arg("settings"), "The same scenario with these settings (scenario_settings() names) changed.")
      .def("with_radar_sites", [](Scenario s, const std::vector<RadarSite>& sites) {
             s.radar_sites = sites;
             s.validate();
             return s;
           }, py::arg("sites"), "The same scenario with these radar sites (replacing its own).")
      .def("with_field", [](Scenario s, const FluidFieldConfig& field) {
             s.field = field;
             s.validate();
             return s;
           }, py::arg("field"), "The same scenario with another field configuration.");
  bindScenarioConditions(cls);
  bindScenarioCorridors(cls);

  m.def("gust_sigma_of_severity", &gustSigmaOfSeverity, py::arg("severity"),
        "The gusts' RMS (m/s) of a severity: none, light, moderate, severe (rfppo/wind.hpp).");
  m.def("paper_scenario",
        [](std::shared_ptr<Terrain> terrain, std::uint64_t seed, const py::dict& generator) {
          const PaperScenarioConfig c = bindings::configFromDict(paperScenarioSettings(), generator, "paper scenario setting");
          py::gil_scoped_release release;
          return paperScenario(terrain, seed, c);
        },
        py::arg("terrain"), py::arg("seed"), py::arg("generator") = py::dict(),
        "The paper's scenario of `seed`; generator: PaperScenarioConfig settings by name.");
  m.def("lowest_profile",
        [](const std::vector<double>& ground, const std::vector<double>& distance, double clearance,
           const AircraftConfig& aircraft) { return lowestProfile(ground, distance, clearance, aircraft); },
        py::arg("ground"), py::arg("distance"), py::arg("clearance"), py::arg("aircraft"),
        "The slope-limited lowest profile along a track under the aircraft's own climb and dive limits at each "
        "altitude (rfppo/lowest_profile.hpp, docs/model.md 9.2).");
  m.def("class_scenario",
        [](std::shared_ptr<Terrain> terrain, std::uint64_t seed, const AircraftConfig& aircraft, const py::dict& generator) {
          const PaperScenarioConfig c =
              bindings::configFromDict(paperScenarioSettings(), generator, "scenario generator setting", classScenarioConfig(aircraft));
          py::gil_scoped_release release;
          return classScenario(terrain, seed, aircraft, c);
        },
        py::arg("terrain"), py::arg("seed"), py::arg("aircraft"), py::arg("generator") = py::dict(),
        "The aircraft class's scenario of `seed`: the paper's for the paper preset, else the paper's route with "
        "the class's air-defence sites (docs/model.md 2.2).");
  m.def("class_scenario_settings", [](const AircraftConfig& aircraft) {
          return bindings::settingsDict(paperScenarioSettings(), classScenarioConfig(aircraft));
        }, py::arg("aircraft"), "The generator settings of the aircraft class's scenarios.");
  m.def("paper_scenario_settings", [] { return bindings::settingsInfo(paperScenarioSettings()); },
        "The schema of the paper scenario generator's settings.");

}

void bindSimulator(py::module_& m) {
  py::class_<FlightSimulator>(m, "FlightSimulator")
      .def(py::init([](Scenario scenario, const py::object& safety_filter) {
             auto sim = std::make_unique<FlightSimulator>(std::move(scenario));
             if (!safety_filter.is_none()) {
               if (!py::isinstance<py::dict>(safety_filter))
                 throw std::invalid_argument("safety_filter must be None or a dict of settings");
               sim->setSafetyFilter(safetyFilterFromDict(safety_filter.cast<py::dict>()));
             }
             return sim;
           }),
           py::arg("scenario"), py::arg("safety_filter") = py::none(),
           "safety_filter: None (off) or a dict of SafetyFilterConfig settings (horizon_steps, margin_m; "
           "{} for the defaults).")
      .def("step",
           [](FlightSimulator& sim, double beta, double rho, double sigma, double theta, double extra) {
             return std::string(statusName(sim.step(makeAction(beta, rho, sigma, theta), extra)));
           },
           py::arg("beta"), py::arg("rho"), py::arg("sigma"), py::arg("theta"), py::arg("extra_decision_s") = 0.0)
      .def("run",
           [](FlightSimulator& sim, double beta, double rho, double sigma, double theta, std::size_t max_steps) {
             const FieldAction a = makeAction(beta, rho, sigma, theta);
             FlightStatus st;
             {
               py::gil_scoped_release release;
               st = sim.run(a, max_steps);
             }
             return std::string(statusName(st));
           },
           py::arg("beta"), py::arg("rho"), py::arg("sigma"), py::arg("theta"), py::arg("max_steps"))
      .def("run_path",
           [](FlightSimulator& sim, const py::array_t<double, py::array::c_style | py::array::forcecast>& path,
              std::size_t lookahead, std::size_t max_steps, double first_decision_s) {
             if (path.ndim() != 2 || path.shape(1) != 3) throw std::invalid_argument("path must be an (n, 3) array");
             if (!(first_decision_s >= 0) || !std::isfinite(first_decision_s))
               throw std::invalid_argument("first_decision_s must be >= 0");
             std::vector<Eigen::Vector3d> points(static_cast<std::size_t>(path.shape(0)));
             for (std::size_t k = 0; k < points.size(); ++k)
               points[k] = {path.at(k, 0), path.at(k, 1), path.at(k, 2)};
             FlightStatus st;
             {
               py::gil_scoped_release release;
               st = sim.runPath(points, lookahead, max_steps, first_decision_s);
             }
             return std::string(statusName(st));
           },
           py::arg("path"), py::arg("lookahead"), py::arg("max_steps"), py::arg("first_decision_s") = 0.0)
      .def_property_readonly("done", &FlightSimulator::done)
      .def_property_readonly("status", [](const FlightSimulator& s) { return statusName(s.flight().status); })
      .def_property_readonly("steps", &FlightSimulator::steps)
      .def_property_readonly("time", &FlightSimulator::time)
      .def_property_readonly("position", [](const FlightSimulator& s) { return s.state().position; })
      .def_property_readonly("track", [](const FlightSimulator& s) { return s.state().track_rad; })
      .def_property_readonly("climb", [](const FlightSimulator& s) { return s.state().climb_rad; })
      .def_property_readonly("perceived_threats", &FlightSimulator::perceivedThreats)
      .def("arrays", [](const FlightSimulator& sim) { return bindings::flightArrays(sim.flight()); })
      .def("metrics", [](const FlightSimulator& sim) { return bindings::metricsDict(computeMetrics(sim.flight(), sim.scenario())); });
}

}  // namespace

void bindPhysics(py::module_& m) {
  bindMotion(m);
  bindThreats(m);
  bindAircraft(m);
  bindFieldConfig(m);
  bindFieldFunctions(m);
  bindKinematics(m);
  bindScenarios(m);
  bindSimulator(m);
}
