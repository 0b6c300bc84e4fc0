// Multi-leg routes: a flight that starts in a carried state (time, climb, bank), the legs joined
// from state to state, the turn points checked, route files read (.plan, .waypoints, CSV) with
// their altitude frames, terrain-frame missions.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "rfppo/flight.hpp"
#include "rfppo/mission.hpp"
#include "rfppo/route_file.hpp"
#include "rfppo/route_plan.hpp"
#include "test_terrains.hpp"

using namespace rfppo;

namespace {

const char* kWgs84 =
    "GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],"
    "PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433],AUTHORITY[\"EPSG\",\"4326\"]]";

/// The hills of test_terrains with a geographic frame centred on (1.5 E, 42 N).
std::shared_ptr<Terrain> geoHills() {
  const auto hills = test_terrains::hills();
  return std::make_shared<Terrain>(hills->grid(), hills->heights(), GeoFrame::transverseMercator(kWgs84, 1.5, 42.0));
}

std::vector<TurnPoint> threeLegs(const Terrain& t) {
  std::vector<TurnPoint> p = {{{-50000, -50000, 0}, "A"}, {{-10000, -20000, 0}, "B"}, {{-30000, 20000, 0}, "C"},
                              {{20000, 40000, 0}, "D"}};
  for (TurnPoint& q : p) q.position.z() = t.height(q.position.x(), q.position.y()) + 500.0;
  return p;
}

}  // namespace

TEST(Routes, AFlightStartsInTheCarriedStateAndTime) {
  Scenario s;
  s.terrain = test_terrains::flat(0.0, 200000.0, 500.0);
  s.start = {-20000, 0, 800};
  s.goal = {20000, 0, 800};
  s.threats = {Threat::make({0, 3000, 800}, {1000, 1000, 1000}, {1, 1, 1})};
  s.threats[0].motion = Motion::straight({0, -20, 0});
  s.start_time_s = 250.0;
  s.initial_climb_rad = 0.1;
  s.initial_turn_rate_rad_s = 0.05;
  FlightSimulator sim(s);
  EXPECT_EQ(sim.time(), 250.0);
  EXPECT_EQ(sim.state().climb_rad, 0.1);
  EXPECT_EQ(sim.lastTurnRate(), 0.05);
  EXPECT_TRUE(sim.threatStates()[0].center.isApprox(s.threats[0].centerAt(250.0)));
  sim.run(FieldAction{}, 10);
  EXPECT_EQ(sim.flight().times.front(), 250.0);
  EXPECT_DOUBLE_EQ(computeMetrics(sim.flight(), s).flight_time_s, 10.0);  // time flown, not the clock
  s.initial_climb_rad = 2.0;
  EXPECT_THROW(s.validate(), std::invalid_argument);
}

TEST(Routes, EveryLegStartsWhereAndWhenTheLastEnded) {
  const auto terrain = test_terrains::hills();
  const std::vector<TurnPoint> points = threeLegs(*terrain);
  for (RoutePlanner planner : {RoutePlanner::Ifds, RoutePlanner::MdRrt}) {
    RoutePlanConfig config;
    config.planner = planner;
    config.time_limit_s = 0.5;
    const RoutePlan plan = planRoute(terrain, AircraftConfig{}, points, {}, {}, config);
    ASSERT_TRUE(plan.complete) << routePlannerName(planner) << ": " << plan.reason;
    ASSERT_EQ(plan.legs.size(), 3u);
    std::size_t joined = 0;
    for (std::size_t k = 0; k < plan.legs.size(); ++k) {
      const Flight& f = plan.legs[k].flight;
      joined += f.positions.size() - (k > 0);
      EXPECT_LE((f.positions.back() - points[k + 1].position).norm(), 1500.0 + 250.0);
      if (k == 0) continue;
      const Flight& before = plan.legs[k - 1].flight;
      EXPECT_EQ(f.positions.front(), before.positions.back());
      EXPECT_EQ(f.times.front(), before.times.back());
      EXPECT_EQ(f.track_angles.front(), before.track_angles.back());
      EXPECT_EQ(f.climb_angles.front(), before.climb_angles.back());
    }
    EXPECT_EQ(plan.flight.positions.size(), joined);
    EXPECT_EQ(plan.flight.times.size(), joined);
    // one step of flight between any two points of the joined route
    for (std::size_t k = 1; k < plan.flight.positions.size(); ++k)
      ASSERT_LE((plan.flight.positions[k] - plan.flight.positions[k - 1]).norm(), AircraftConfig{}.cruise_speed_m_s + 1e-6);
  }
}

TEST(Routes, BadTurnPointsAreNamed) {
  const auto terrain = test_terrains::hills();
  std::vector<TurnPoint> points = threeLegs(*terrain);
  auto message = [&](const std::vector<TurnPoint>& p, const std::vector<Threat>& threats = {}) {
    try {
      checkTurnPoints(p, *terrain, threats, 0.0, 1500.0);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({points[0]}).find("at least 2 turn points"), std::string::npos);
  auto off = points;
  off[2].position.x() = 1e6;
  EXPECT_NE(message(off).find("turn point 2 (C) lies outside the terrain"), std::string::npos);
  auto under = points;
  under[1].position.z() = 0.0;
  EXPECT_NE(message(under).find("turn point 1 (B) is under the ground"), std::string::npos);
  auto close = points;
  close[3].position = close[2].position + Eigen::Vector3d(800, 0, 0);
  EXPECT_NE(message(close).find("turn point 3 (D) lies within the goal radius"), std::string::npos);
  std::vector<Threat> threats = {Threat::make(points[2].position, {3000, 3000, 3000}, {1, 1, 1})};
  EXPECT_NE(message(points, threats).find("turn point 2 (C) lies inside static threat 0"), std::string::npos);
  // a moving threat may be elsewhere when the aircraft is there
  threats[0].motion = Motion::circular(points[2].position.head<2>(), 5000.0, 0.01);
  EXPECT_EQ(message(points, threats), "no error");
}

TEST(RouteFiles, QgcPlanFramesHomeAndSkippedCommands) {
  const auto terrain = geoHills();
  const std::string plan = R"({"fileType": "Plan", "version": 1, "mission": {
    "plannedHomePosition": [42.0, 1.5, 1500.0],
    "items": [
      {"type": "SimpleItem", "command": 22, "frame": 3, "params": [0, 0, 0, null, null, null, 100]},
      {"type": "SimpleItem", "command": 16, "frame": 0, "doJumpId": 2, "params": [0, 0, 0, null, 42.1, 1.6, 1800]},
      {"type": "SimpleItem", "command": 178, "frame": 2, "params": [1, 120, -1, 0, 0, 0, 0]},
      {"type": "SimpleItem", "command": 16, "frame": 3, "doJumpId": 4, "params": [0, 0, 0, null, 42.2, 1.4, 300]},
      {"type": "SimpleItem", "command": 16, "frame": 10, "doJumpId": 5, "params": [0, 0, 0, null, 42.3, 1.5, 450]}]}})";
  const auto p = turnPointsFromText(plan, "plan", "test.plan", *terrain);
  ASSERT_EQ(p.size(), 4u);  // home + three positions (the take-off at home and the speed change skipped)
  EXPECT_EQ(p[0].name, "home");
  EXPECT_DOUBLE_EQ(p[0].position.z(), 1500.0);
  EXPECT_EQ(p[1].name, "WP 2");
  EXPECT_DOUBLE_EQ(p[1].position.z(), 1800.0);                       // frame 0: above sea level
  EXPECT_DOUBLE_EQ(p[2].position.z(), 1800.0);                       // frame 3: 300 m above home
  EXPECT_NEAR(p[3].position.z() - terrain->height(p[3].position.x(), p[3].position.y()), 450.0, 1e-9);  // frame 10
  double lon = 0, lat = 0;
  terrain->frame()->toLonLat(&p[1].position.x(), &p[1].position.y(), &lon, &lat, 1);
  EXPECT_NEAR(lon, 1.6, 1e-9);
  EXPECT_NEAR(lat, 42.1, 1e-9);
  EXPECT_THROW(turnPointsFromText(R"({"fileType": "Plan", "mission": {"plannedHomePosition": [42, 1.5, 1500],
    "items": [{"type": "ComplexItem", "complexItemType": "survey"}]}})", "plan", "s.plan", *terrain), std::invalid_argument);
  EXPECT_THROW(turnPointsFromText("{\"fileType\": \"Plan\"}", "plan", "s.plan", *terrain), std::invalid_argument);
}

TEST(RouteFiles, WaypointsAndCsv) {
  const auto terrain = geoHills();
  const std::string wpl =
      "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t42.0\t1.5\t1500\t1\n"
      "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t100\t1\n"
      "2\t0\t10\t16\t0\t0\t0\t0\t42.1\t1.6\t400\t1\n";
  const auto w = turnPointsFromText(wpl, "waypoints", "m.waypoints", *terrain);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_NEAR(w[1].position.z() - terrain->height(w[1].position.x(), w[1].position.y()), 400.0, 1e-9);
  EXPECT_THROW(turnPointsFromText("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t42.0\t1.5\t1500\t1\n1\t0\t7\t16\t0\t0\t0\t0\t42.1\t1.6\t4\t1\n",
                                  "waypoints", "m.waypoints", *terrain),
               std::invalid_argument);
  EXPECT_THROW(turnPointsFromText("1.5,42.0\n", "waypoints", "m.waypoints", *terrain), std::invalid_argument);

  const auto agl = turnPointsFromText("lon,lat,agl_m,name\n1.5,42.0,300,TO\n1.6,42.1,600,DZ\n", "csv", "r.csv", *terrain);
  ASSERT_EQ(agl.size(), 2u);
  EXPECT_EQ(agl[1].name, "DZ");
  EXPECT_NEAR(agl[1].position.z() - terrain->height(agl[1].position.x(), agl[1].position.y()), 600.0, 1e-9);
  const auto bare = turnPointsFromText("1.5,42.0\n1.6,42.1,2100\n", "csv", "r.csv", *terrain);
  EXPECT_NEAR(bare[0].position.z() - terrain->height(bare[0].position.x(), bare[0].position.y()), 500.0, 1e-9);
  EXPECT_DOUBLE_EQ(bare[1].position.z(), 2100.0);
  try {
    turnPointsFromText("1.5,42.0\n3.5,42.0\n", "csv", "r.csv", *terrain);
    FAIL() << "off the map";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("r.csv line 2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(turnPointsFromText("1.5,42.0\nx,42.0\n", "csv", "r.csv", *terrain), std::invalid_argument);
  EXPECT_THROW(turnPointsFromText("lon,lat,speed\n1.5,42.0,3\n", "csv", "r.csv", *terrain), std::invalid_argument);
}

TEST(Missions, TerrainFrameItemsHoldThePlannedHeightAboveTheDem) {
  const auto terrain = geoHills();
  Scenario s;
  s.terrain = terrain;
  s.start = {-40000, -40000, terrain->height(-40000, -40000) + 500};
  s.goal = {30000, 20000, terrain->height(30000, 20000) + 500};
  FlightSimulator sim(s);
  sim.run(FieldAction{}, s.stepLimit());
  ASSERT_EQ(sim.status(), FlightStatus::ReachedGoal);
  const std::vector<Eigen::Vector3d>& route = sim.flight().positions;
  MissionOptions o;
  o.altitude_frame = MissionAltitudeFrame::Terrain;
  const Mission m = thinRoute(route, *terrain, AircraftConfig{}, o);
  ASSERT_EQ(m.heights_above_ground_m.size(), m.waypoints.size());
  for (std::size_t k = 0; k < m.waypoints.size(); ++k)
    EXPECT_NEAR(m.heights_above_ground_m[k], m.waypoints[k].z() - terrain->height(m.waypoints[k].x(), m.waypoints[k].y()), 1e-6);
  // the profile a vehicle following terrain flies (the DEM plus the interpolated height) stays
  // within the vertical tolerance of the planned one at every flown point
  EXPECT_LE(m.check.max_vertical_m, o.vertical_tolerance_m);
  EXPECT_EQ(m.check.climb_failures, 0u);
  const std::string wpl = ardupilotWaypoints(m, *terrain);
  EXPECT_NE(wpl.find("\t10\t16\t"), std::string::npos);
  EXPECT_NE(qgcPlanJson(m, *terrain, 250.0).find("\"AltitudeMode\": 4"), std::string::npos);
}
