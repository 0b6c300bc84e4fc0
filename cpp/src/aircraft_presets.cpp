// The aircraft presets. Performance numbers fitted to JSBSim 1.3.3's own models of the same
// aircraft (tools/calibrate_aircraft.py: trimmed drag and full-throttle thrust over a grid of
// speeds and altitudes), limits from public operating data; sources in docs/model.md 2b.
#include <stdexcept>

#include "rfppo/aircraft.hpp"

namespace rfppo {

namespace {

constexpr double kDegree = 0.017453292519943295;

AircraftConfig largeTransport() {  // Boeing 747 class; JSBSim "B747" at its own loading
  AircraftConfig a;
  a.preset = "large-transport";
  a.cruise_speed_m_s = 150.0;    // 290 kt: low-level transit speed, alpha 2.2 deg in JSBSim
  a.max_bank_rad = 25.0 * kDegree;  // airline autopilot practice; the judge's autopilot may bank 35
  a.max_climb_rad = 25.0 * kDegree;  // cap only: the planned climb binds (13 deg at 1 km)
  a.max_dive_rad = 25.0 * kDegree;   // cap only: the planned descent binds (5.5 deg)
  a.max_load_factor = 1.3;  // +0.3 g pull-up: an airliner's comfort limit (1.1 deg/s at 150 m/s)
  a.min_load_factor = 0.7;  // -0.3 g push-over
  a.max_roll_rate_rad_s = 5.0 * kDegree;  // autopilot roll rate (the 747's full-aileron rate is ~15 deg/s)
  a.turning_escape = true;  // its 10-14 deg climb cannot out-climb every ridge ahead: turn away too
  a.min_clearance_m = 150.0;
  a.safety_horizon_s = 60.0;  // 40 s let the 6-14 deg climbs meet ridges beyond it too late (docs/model.md 4)
  PerformanceModel& p = a.performance;
  p.enabled = true;
  p.mass_kg = 249974.0;        // JSBSim B747: 523 816 lb empty + 27 282 lb fuel
  p.wing_area_m2 = 524.72;     // 5 648 ft^2
  p.zero_lift_drag = 0.017391;
  p.induced_drag_factor = 0.08199;  // fit; includes the trim (elevator) drag
  p.speedbrake_drag = 0.017;   // JSBSim B747 CDsb
  p.max_lift_coefficient = 1.2;  // JSBSim B747 CLalpha table peak (alpha 13.2 deg)
  p.thrust_sea_level_n = 850674.0;  // 4 x GE CF6-80C2 (58 000 lbf static each)
  p.thrust_mach_slope_n = 243012.0;
  p.thrust_density_exponent = 0.90;
  p.idle_thrust_fraction = 0.02;
  p.planning_margin = 0.8;  // 20 % of the excess power (descent: of the drag) kept for corrections
  return a;
}

AircraftConfig mediumTransport() {  // Lockheed C-130 class; JSBSim "C130" (direct thrusters)
  AircraftConfig a;
  a.preset = "medium-transport";
  a.cruise_speed_m_s = 110.0;   // 214 kt: C-130 low-level speed
  a.max_bank_rad = 40.0 * kDegree;  // tactical airlift; the judge's autopilot may bank 50
  a.max_climb_rad = 25.0 * kDegree;
  a.max_dive_rad = 25.0 * kDegree;
  a.max_load_factor = 1.5;  // +-0.5 g: tactical low-level flying
  a.min_load_factor = 0.5;
  a.max_roll_rate_rad_s = 10.0 * kDegree;
  a.turning_escape = true;  // its 6-7 deg climb cannot out-climb every ridge ahead: turn away too
  a.min_clearance_m = 150.0;
  a.safety_horizon_s = 60.0;  // 40 s let the 6-14 deg climbs meet ridges beyond it too late (docs/model.md 4)
  PerformanceModel& p = a.performance;
  p.enabled = true;
  p.mass_kg = 49832.0;        // JSBSim C130: 105 000 lb empty + 4 861 lb fuel
  p.wing_area_m2 = 285.23;    // JSBSim's 3 070 ft^2 (the real C-130: 162.1 m^2)
  p.zero_lift_drag = 0.025276;
  p.induced_drag_factor = 0.05505;
  p.speedbrake_drag = 0.025;  // JSBSim C130 CDsb
  p.max_lift_coefficient = 1.4;
  p.thrust_sea_level_n = 199260.0;  // 4 x T56 (10 080 lbf each in JSBSim's table)
  p.thrust_mach_slope_n = -192080.0;
  p.thrust_density_exponent = 0.59;
  p.idle_thrust_fraction = 0.02;
  p.planning_margin = 0.8;  // 20 % of the excess power (descent: of the drag) kept for corrections
  return a;
}

}  // namespace

const std::vector<std::string>& aircraftPresetNames() {
  static const std::vector<std::string> names{"paper", "large-transport", "medium-transport"};
  return names;
}

AircraftConfig aircraftPreset(const std::string& name) {
  if (name == "paper") return AircraftConfig{};
  if (name == "large-transport") return largeTransport();
  if (name == "medium-transport") return mediumTransport();
  std::string known;
  for (const std::string& n : aircraftPresetNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown aircraft preset '" + name + "' (known: " + known + ")");
}

}  // namespace rfppo
