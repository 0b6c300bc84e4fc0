#pragma once
// Threats as JSON, the one reader and writer (rfppo-plan's --threats files, rfppo.Scenario's
// JSON, the Python Threat dicts):
//   {"center": [x, y, z] | "center_lonlat": [lon, lat, z], "semi_axes": [a, b, c],
//    "exponents": [d, e, f] (default 1, 1, 1), "r_obs": m (default max semi-axis),
//    "r_threat": m (default r_obs), "motion": {"kind": "static" | "straight" | "circular" | "sine" |
//    "tangent", ...}}  with, per kind: straight {velocity: [vx, vy, vz]}; circular {center: [x, y]
//    | center_lonlat: [lon, lat], radius, angular_speed}; sine {direction: [dx, dy], amplitude,
//    period, speed}; tangent {the same and max_angle (default 1.2)}. SI units, lon/lat in degrees.
#include <string>
#include <vector>

#include "rfppo/terrain.hpp"
#include "rfppo/threat.hpp"

namespace rfppo {

/// One threat from its JSON text; `terrain` (may be null) converts lon/lat to its frame. Errors
/// throw std::invalid_argument naming "threat <index>" and the key.
Threat threatFromJson(const std::string& text, const Terrain* terrain, std::size_t index = 0);
/// A list of threats (or an object with "threats": [...]), at most 10000.
std::vector<Threat> threatsFromJson(const std::string& text, const Terrain* terrain);

/// The checks of threatsFromJson that need no terrain — valid JSON within the nesting bound, a
/// list (or an object with "threats") of at most 10 000 objects — so that a reader can refuse a
/// bad file before loading a DEM. Throws std::invalid_argument like threatsFromJson.
void checkThreatsJson(const std::string& text);
/// The JSON object of a threat (metric centre), read back exactly by threatFromJson.
std::string threatToJson(const Threat& threat);

}  // namespace rfppo
