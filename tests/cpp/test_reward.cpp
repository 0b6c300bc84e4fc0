// Each reward term of Eq 10-13 (and our shaping and terminal terms): its sign, and where it is zero.
#include <gtest/gtest.h>

#include <cmath>

#include "rfppo/reward.hpp"

using namespace rfppo;

TEST(Reward, TerrainFollowingIsZeroInTheBandAndNegativeOutsideGrowingWithTheExcess) {
  RewardConfig rw;
  rw.progress_weight = 0.0;
  EXPECT_EQ(terrainFollowingReward(500.0, 450.0, 550.0, 5e4, 1e5, rw), 0.0);
  EXPECT_EQ(terrainFollowingReward(450.0, 450.0, 550.0, 5e4, 1e5, rw), 0.0);
  EXPECT_LT(terrainFollowingReward(300.0, 450.0, 550.0, 5e4, 1e5, rw), 0.0);  // too low
  EXPECT_LT(terrainFollowingReward(100.0, 450.0, 550.0, 5e4, 1e5, rw), terrainFollowingReward(300.0, 450.0, 550.0, 5e4, 1e5, rw));
  EXPECT_LT(terrainFollowingReward(800.0, 450.0, 550.0, 5e4, 1e5, rw), 0.0);  // too high
  EXPECT_DOUBLE_EQ(terrainFollowingReward(800.0, 450.0, 550.0, 5e4, 1e5, rw), -250.0 / 800.0);
  EXPECT_TRUE(std::isfinite(terrainFollowingReward(-20.0, 450.0, 550.0, 5e4, 1e5, rw)));  // h guarded at 1 m
  rw.progress_weight = 1.0;  // the progress part: -d_now / d_all, zero at the goal
  EXPECT_DOUBLE_EQ(terrainFollowingReward(500.0, 450.0, 550.0, 25e3, 1e5, rw), -0.25);
  EXPECT_EQ(terrainFollowingReward(500.0, 450.0, 550.0, 0.0, 1e5, rw), 0.0);
}

TEST(Reward, ThreatPenaltyIsZeroOutsideTheWarningZoneAndLargestAtTheCentre) {
  RewardConfig rw;
  EXPECT_EQ(threatPenalty(7000.0, 4000.0, 3000.0, rw), 0.0);  // at the warning zone's edge
  EXPECT_EQ(threatPenalty(9000.0, 4000.0, 3000.0, rw), 0.0);
  EXPECT_GT(threatPenalty(6000.0, 4000.0, 3000.0, rw), 0.0);  // warning zone only
  EXPECT_DOUBLE_EQ(threatPenalty(6000.0, 4000.0, 3000.0, rw), 1000.0 / 7000.0);
  EXPECT_GT(threatPenalty(2000.0, 4000.0, 3000.0, rw), threatPenalty(6000.0, 4000.0, 3000.0, rw));  // kill zone adds
  EXPECT_DOUBLE_EQ(threatPenalty(0.0, 4000.0, 3000.0, rw), 2.0);  // alpha + beta_obs at the centre
  rw.alpha = rw.beta_obs = 0.0;
  EXPECT_EQ(threatPenalty(0.0, 4000.0, 3000.0, rw), 0.0);
}

TEST(Reward, AttitudeIsZeroWithinTheGoodAnglesAndNegativeBeyond) {
  RewardConfig rw;  // good: 15 deg climb, 60 deg deviation
  EXPECT_EQ(attitudeReward(0.1, 0.5, rw), 0.0);
  EXPECT_EQ(attitudeReward(-rw.good_climb_rad, -rw.good_track_rad, rw), 0.0);
  EXPECT_LT(attitudeReward(0.4, 0.0, rw), 0.0);
  EXPECT_LT(attitudeReward(-0.4, 0.0, rw), 0.0);  // a dive counts like a climb
  EXPECT_LT(attitudeReward(0.0, 2.0, rw), 0.0);
  EXPECT_DOUBLE_EQ(attitudeReward(2.0 * rw.good_climb_rad, 0.0, rw), -std::log(2.0));
}

TEST(Reward, ShapingPaysProgressChargesTurnsAndTheTerminalTermsFollowTheStatus) {
  RewardConfig rw;
  rw.progress_gain = 100.0;
  rw.step_cost = 0.1;
  EXPECT_DOUBLE_EQ(progressShaping(1000.0, 850.0, 1e5, rw), 0.15 - 0.1);
  EXPECT_LT(progressShaping(850.0, 1000.0, 1e5, rw), 0.0);  // flying away
  rw.step_cost = 0.0;
  EXPECT_EQ(progressShaping(1000.0, 1000.0, 1e5, rw), 0.0);
  rw.turn_weight = 40.0;
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY();
  EXPECT_EQ(turnPenalty(x, x, rw), 0.0);
  EXPECT_NEAR(turnPenalty(x, y, rw), 40.0 * M_PI * M_PI / 4.0, 1e-12);
  EXPECT_EQ(terminalReward(FlightStatus::ReachedGoal, rw), rw.goal_reward);
  EXPECT_EQ(terminalReward(FlightStatus::ThreatCollision, rw), rw.crash_reward);
  EXPECT_EQ(terminalReward(FlightStatus::TerrainCollision, rw), rw.crash_reward);
  EXPECT_EQ(terminalReward(FlightStatus::LeftMap, rw), rw.crash_reward);
  EXPECT_EQ(terminalReward(FlightStatus::Flying, rw), 0.0);
  EXPECT_EQ(terminalReward(FlightStatus::StepLimit, rw), 0.0);  // truncation is not a crash
}

TEST(Reward, TotalWeighsEachPaperTermAndAddsShapingAndTerminal) {
  RewardConfig rw;
  rw.w_h = 2.0, rw.w_o = 3.0, rw.w_p = 5.0, rw.w_r = 7.0;
  RewardTerms t;
  EXPECT_EQ(totalReward(t, rw), 0.0);
  t.r_h = -1.0, t.r_obs = -1.0, t.r_p = -1.0, t.r_rrt = -1.0, t.r_shaping = 0.5, t.r_terminal = 100.0;
  EXPECT_DOUBLE_EQ(totalReward(t, rw), -17.0 + 0.5 + 100.0);
}
