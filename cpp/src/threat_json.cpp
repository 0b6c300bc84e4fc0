#include "rfppo/threat_json.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "json_parse.hpp"
#include "rfppo/geo_frame.hpp"

namespace rfppo {

namespace {

using json = nlohmann::json;

Eigen::Vector3d vec3(const json& j, const std::string& what) {
  if (!j.is_array() || j.size() != 3) throw std::invalid_argument(what + " must be a list of 3 numbers");
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

Eigen::Vector2d vec2(const json& j, const std::string& what) {
  if (!j.is_array() || j.size() != 2) throw std::invalid_argument(what + " must be a list of 2 numbers");
  return {j.at(0).get<double>(), j.at(1).get<double>()};
}

Eigen::Vector2d lonLatToXY(const Eigen::Vector2d& ll, const Terrain* terrain, const std::string& what) {
  if (!terrain || !terrain->frame()) throw std::invalid_argument(what + " is in lon/lat, but the terrain has no geographic frame");
  Eigen::Vector2d xy;
  terrain->frame()->toXY(&ll.x(), &ll.y(), &xy.x(), &xy.y(), 1);
  return xy;
}

const json& required(const json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw std::invalid_argument(where + " is missing the key '" + key + "'");
  return j.at(key);
}

Motion motionFromJson(const json& m, const Terrain* terrain, const std::string& where) {
  if (!m.is_object()) throw std::invalid_argument(where + " motion must be an object");
  const std::string kind = m.value("kind", "static");
  const std::string w = where + " " + kind + " motion";
  auto number = [&](const char* key) { return required(m, key, w).get<double>(); };
  if (kind == "static") return Motion::still();
  if (kind == "straight") return Motion::straight(vec3(required(m, "velocity", w), w + " velocity"));
  if (kind == "circular") {
    const Eigen::Vector2d c = m.contains("center_lonlat")
                                  ? lonLatToXY(vec2(m.at("center_lonlat"), w + " center_lonlat"), terrain, w + " centre")
                                  : vec2(required(m, "center", w), w + " center");
    return Motion::circular(c, number("radius"), number("angular_speed"));
  }
  if (kind == "sine")
    return Motion::sine(vec2(required(m, "direction", w), w + " direction"), number("amplitude"), number("period"),
                        number("speed"));
  if (kind == "tangent")
    return Motion::tangent(vec2(required(m, "direction", w), w + " direction"), number("amplitude"), number("period"),
                           number("speed"), m.value("max_angle", 1.2));
  throw std::invalid_argument(where + " has an unknown motion kind '" + kind +
                              "' (one of circular, sine, static, straight, tangent)");
}

Threat fromJson(const json& j, const Terrain* terrain, std::size_t index) {
  const std::string where = "threat " + std::to_string(index);
  if (!j.is_object()) throw std::invalid_argument(where + " must be an object");
  try {
    Eigen::Vector3d center;
    if (j.contains("center_lonlat")) {
      const Eigen::Vector3d ll = vec3(j.at("center_lonlat"), where + " center_lonlat");
      const Eigen::Vector2d xy = lonLatToXY(ll.head<2>(), terrain, where + " centre");
      center = {xy.x(), xy.y(), ll.z()};
    } else if (j.contains("center")) {
      center = vec3(j.at("center"), where + " center");
    } else {
      throw std::invalid_argument(where + " is missing the key 'center' (or 'center_lonlat')");
    }
    const Eigen::Vector3d axes = vec3(required(j, "semi_axes", where), where + " semi_axes");
    const Eigen::Vector3d exponents =
        j.contains("exponents") ? vec3(j.at("exponents"), where + " exponents") : Eigen::Vector3d::Ones();
    auto optional = [&](const char* key) {
      return j.contains(key) && !j.at(key).is_null() ? std::optional<double>(j.at(key).get<double>()) : std::nullopt;
    };
    const Motion motion = j.contains("motion") ? motionFromJson(j.at("motion"), terrain, where) : Motion{};
    return Threat::make(center, axes, exponents, optional("r_obs"), optional("r_threat"), motion,
                        optional("radar_range").value_or(0.0),
                        optional("radar_height").value_or(std::numeric_limits<double>::quiet_NaN()));
  } catch (const json::exception& e) {
    throw std::invalid_argument(where + " has a bad value: " + e.what());
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    throw std::invalid_argument(message.rfind(where, 0) == 0 ? message : where + ": " + message);
  }
}

json toArray(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }
json toArray(const Eigen::Vector2d& v) { return json::array({v.x(), v.y()}); }

}  // namespace

Threat threatFromJson(const std::string& text, const Terrain* terrain, std::size_t index) {
  return fromJson(detail::parseJson(text, "threat " + std::to_string(index)), terrain, index);
}

namespace {

/// The threats' list of the document (moved out, not copied: a copy recurses through the value).
json threatList(const std::string& text) {
  json j = detail::parseJson(text, "the threats JSON");
  if (j.is_object() && j.contains("threats")) {
    json list = std::move(j["threats"]);
    j = std::move(list);
  }
  if (!j.is_array()) throw std::invalid_argument("threats must be a list (or an object with \"threats\")");
  if (j.size() > 10000) throw std::invalid_argument("more than 10000 threats");
  for (std::size_t k = 0; k < j.size(); ++k)
    if (!j[k].is_object()) throw std::invalid_argument("threat " + std::to_string(k) + " must be an object");
  return j;
}

}  // namespace

void checkThreatsJson(const std::string& text) { threatList(text); }

std::vector<Threat> threatsFromJson(const std::string& text, const Terrain* terrain) {
  const json j = threatList(text);
  std::vector<Threat> out;
  for (std::size_t k = 0; k < j.size(); ++k) out.push_back(fromJson(j[k], terrain, k));
  return out;
}

std::string threatToJson(const Threat& t) {
  json motion = {{"kind", t.motion.name()}};
  const Motion& m = t.motion;
  switch (m.kind) {
    case MotionKind::Static: break;
    case MotionKind::Straight: motion["velocity"] = toArray(m.velocity_m_s); break;
    case MotionKind::Circular:
      motion["center"] = toArray(m.circle_center_m);
      motion["radius"] = m.radius_m;
      motion["angular_speed"] = m.angular_speed_rad_s;
      break;
    case MotionKind::Tangent: motion["max_angle"] = m.max_angle_rad; [[fallthrough]];
    case MotionKind::Sine:
      motion["direction"] = toArray(m.direction);
      motion["amplitude"] = m.amplitude_m;
      motion["period"] = m.period_s;
      motion["speed"] = m.speed_m_s;
      break;
  }
  json j = {{"center", toArray(t.center_m)}, {"semi_axes", toArray(t.semi_axes_m)},
                  {"exponents", toArray(t.exponents)}, {"r_obs", t.r_obs_m}, {"r_threat", t.r_threaten_m},
                  {"radar_range", t.radar_range_m}, {"motion", motion}};
  if (!std::isnan(t.radar_height_m)) j["radar_height"] = t.radar_height_m;
  return j.dump();
}

}  // namespace rfppo
