// The air mass: a steady wind drifts every step by wind x dt, the turn limits stay air-relative
// (a full turn in wind closes over the air, not over the ground), the wind triangle makes good
// the field's direction, the gusts have their RMS and correlation time, bad winds are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "rfppo/aircraft.hpp"
#include "rfppo/flight.hpp"
#include "rfppo/wind.hpp"
#include "test_terrains.hpp"

using namespace rfppo;

TEST(Wind, AStepHoldingItsHeadingDriftsExactlyWindTimesTime) {
  AircraftConfig still, windy;
  windy.wind_m_s = {12.0, -9.0, 0.0};
  AircraftState a{{0, 0, 1000}, 0.3, 0.0}, b = a;
  for (int k = 0; k < 600; ++k) {
    a = flyStep(a, 0.0, 0.0, 1.0, still);
    b = flyStep(b, 0.0, 0.0, 1.0, windy);
  }
  EXPECT_LT((b.position - a.position - windy.wind_m_s * 600.0).norm(), 1e-6);
  EXPECT_EQ(a.track_rad, b.track_rad);  // the heading is the air's: the wind does not turn it
}

TEST(Wind, AFullTurnClosesOverTheAirAndDriftsOverTheGround) {
  AircraftConfig ac;
  ac.wind_m_s = {0.0, 20.0, 0.0};  // a crosswind to the initial heading (east)
  const double rate = ac.maxTurnRate(), period = 2.0 * M_PI / rate;
  const int steps = 2000;
  const double dt = period / steps;
  AircraftState s{{0, 0, 1000}, 0.0, 0.0};
  std::vector<Eigen::Vector3d> path{s.position};
  for (int k = 0; k < steps; ++k) {
    s = flyStep(s, rate * dt, 0.0, dt, ac);
    path.push_back(s.position);
  }
  // after a full circle through the air the aircraft is where the air mass took the start
  EXPECT_LT((s.position - path.front() - ac.wind_m_s * period).norm(), 1e-6);
  // over the ground the turn is a trochoid: tightest with the wind behind the turn's inside,
  // ground speed from V - w to V + w
  double slowest = INFINITY, fastest = 0;
  for (std::size_t k = 1; k < path.size(); ++k) {
    const double v = (path[k] - path[k - 1]).norm() / dt;
    slowest = std::min(slowest, v), fastest = std::max(fastest, v);
  }
  EXPECT_NEAR(slowest, ac.cruise_speed_m_s - 20.0, 0.1);
  EXPECT_NEAR(fastest, ac.cruise_speed_m_s + 20.0, 0.1);
}

TEST(Wind, TheCorrectionCrabsIntoACrosswindToHoldTheFieldsDirection) {
  const auto terrain = test_terrains::flat(0.0, 200000.0, 500.0);
  AircraftConfig ac;
  ac.wind_m_s = {0.0, 15.0, 0.0};
  AircraftState s{{0, 0, 1000}, 0.0, 0.0};
  for (int k = 0; k < 30; ++k)  // the field asks for due east every step
    s = kinematicCorrection(s, s.position + Eigen::Vector3d(150.0, 0.0, 0.0), 1.0, ac, terrain.get()).next;
  const AircraftState next = kinematicCorrection(s, s.position + Eigen::Vector3d(150.0, 0.0, 0.0), 1.0, ac, terrain.get()).next;
  const Eigen::Vector3d ground = next.position - s.position;
  EXPECT_NEAR(ground.y(), 0.0, 1e-6);                                 // the track over the ground is east
  EXPECT_NEAR(s.track_rad, -std::asin(15.0 / 150.0), 1e-6);           // headed into the wind
  EXPECT_NEAR(ground.x(), std::sqrt(150.0 * 150.0 - 15.0 * 15.0), 1e-6);  // at the triangle's ground speed
}

TEST(Wind, TheGustsHaveTheirRmsAndCorrelationTime) {
  Scenario s;
  s.terrain = test_terrains::flat();
  s.start = {-20000, 0, 500};
  s.goal = {20000, 0, 500};
  s.wind_east_m_s = 5.0;
  s.gust_sigma_m_s = 3.0;
  s.gust_length_m = 600.0;  // T = L / V = 4 s
  WindModel wind(s);
  const int n = 400000;
  std::vector<double> x(n);
  for (int k = 0; k < n; ++k) {
    x[k] = wind.now().x() - 5.0;
    wind.advance(0.5);
  }
  const double mean = std::accumulate(x.begin(), x.end(), 0.0) / n;
  double var = 0, lag = 0;
  for (int k = 0; k < n; ++k) var += (x[k] - mean) * (x[k] - mean);
  for (int k = 0; k + 8 < n; ++k) lag += (x[k] - mean) * (x[k + 8] - mean);  // 4 s later
  var /= n, lag /= (n - 8);
  EXPECT_NEAR(mean, 0.0, 0.1);
  EXPECT_NEAR(std::sqrt(var), 3.0, 0.1);
  EXPECT_NEAR(lag / var, std::exp(-1.0), 0.03);
  EXPECT_DOUBLE_EQ(gustSigmaOfSeverity("moderate"), 3.0);
  EXPECT_THROW(gustSigmaOfSeverity("violent"), std::invalid_argument);
}

TEST(Wind, StillAirLeavesAFlightExactlyAsItWas) {
  Scenario s;
  s.terrain = test_terrains::hills();
  s.start = {-40000, -40000, s.terrain->height(-40000, -40000) + 500};
  s.goal = {30000, 20000, s.terrain->height(30000, 20000) + 500};
  FlightSimulator a(s);
  a.run(FieldAction{}, 400);
  s.wind_east_m_s = 0.0;  // explicitly calm
  s.gust_sigma_m_s = 0.0;
  FlightSimulator b(s);
  b.run(FieldAction{}, 400);
  ASSERT_EQ(a.flight().positions.size(), b.flight().positions.size());
  for (std::size_t k = 0; k < a.flight().positions.size(); ++k) ASSERT_EQ(a.flight().positions[k], b.flight().positions[k]);
  // and in wind it is another flight that still reaches the goal, drifting less than the wind
  s.wind_north_m_s = 20.0;
  FlightSimulator c(s);
  c.run(FieldAction{}, s.stepLimit());
  EXPECT_EQ(c.status(), FlightStatus::ReachedGoal);
  EXPECT_NE(c.flight().positions[50], a.flight().positions[50]);
  EXPECT_EQ(c.wind(), Eigen::Vector3d(0.0, 20.0, 0.0));
}

TEST(Wind, BadWindsAreRefusedNamingTheValue) {
  Scenario s;
  s.terrain = test_terrains::flat();
  s.start = {-20000, 0, 500};
  s.goal = {20000, 0, 500};
  auto message = [&](auto change) {
    Scenario t = s;
    change(t);
    try {
      t.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([](Scenario& t) { t.wind_east_m_s = NAN; }).find("wind east"), std::string::npos);
  EXPECT_NE(message([](Scenario& t) { t.wind_north_m_s = 150.0; }).find("wind north"), std::string::npos);
  EXPECT_NE(message([](Scenario& t) { t.wind_east_m_s = 80.0, t.wind_north_m_s = 80.0; }).find("faster than 100"),
            std::string::npos);
  EXPECT_NE(message([](Scenario& t) { t.gust_sigma_m_s = -1.0; }).find("gust RMS"), std::string::npos);
  EXPECT_NE(message([](Scenario& t) { t.wind_east_m_s = 90.0, t.gust_sigma_m_s = 10.0; }).find("0.8 x the cruise speed"),
            std::string::npos);
  AircraftConfig ac;
  ac.wind_m_s = {200.0, 0.0, 0.0};
  EXPECT_THROW(ac.validate(), std::invalid_argument);
}

TEST(Wind, TrainingEpisodesDrawTheirWindFromTheirSeedAlone) {
  Scenario s;
  s.terrain = test_terrains::flat();
  s.start = {-20000, 0, 500};
  s.goal = {20000, 0, 500};
  Scenario calm = s;
  drawTrainingWind(calm, 0.0, 0.0, 7);
  EXPECT_EQ(calm.wind_east_m_s, 0.0);
  EXPECT_EQ(calm.gust_sigma_m_s, 0.0);
  double fastest = 0.0, east = 0.0, north = 0.0;
  for (std::uint64_t seed = 0; seed < 2000; ++seed) {
    Scenario a = s, b = s;
    drawTrainingWind(a, 20.0, 1.5, seed);
    drawTrainingWind(b, 20.0, 1.5, seed);
    ASSERT_EQ(a.wind_east_m_s, b.wind_east_m_s);  // the same seed, the same wind
    const double speed = std::hypot(a.wind_east_m_s, a.wind_north_m_s);
    ASSERT_LE(speed, 20.0);
    fastest = std::max(fastest, speed), east += a.wind_east_m_s, north += a.wind_north_m_s;
    EXPECT_EQ(a.gust_sigma_m_s, 1.5);
  }
  EXPECT_GT(fastest, 19.5);
  EXPECT_LT(std::abs(east / 2000), 1.0);  // every direction: no bias
  EXPECT_LT(std::abs(north / 2000), 1.0);
}
