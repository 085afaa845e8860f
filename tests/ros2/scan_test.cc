// Scan resampling (ros2/scan.h) and the observation of a ROS 2 robot (ros2/observation.h):
// any beam count and angular range to the simulator's 24 beams by angle, invalid readings to
// the limits, and the observation identical to the simulator's for the same scan and pose.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "ros2/messages.h"
#include "ros2/observation.h"
#include "ros2/scan.h"
#include "sim/turtlebot3/nav_env.h"
#include "sim/turtlebot3/nav_world.h"

namespace cimarl::ros2 {
namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr float kInf = std::numeric_limits<float>::infinity();

ScanView view(const std::vector<float>& ranges, float angle_min, float increment,
              float range_min = 0.12f, float range_max = 3.5f) {
  ScanView v;
  v.angle_min = angle_min;
  v.angle_increment = increment;
  v.range_min = range_min;
  v.range_max = range_max;
  v.ranges = ranges.data();
  v.count = ranges.size();
  return v;
}

std::vector<float> ramp(size_t n) {
  std::vector<float> r(n);
  for (size_t i = 0; i < n; ++i) r[i] = 0.2f + 3.0f * static_cast<float>(i) / static_cast<float>(n);
  return r;
}

// The reading nearest in angle to `angle`, by brute force over every reading.
size_t nearest(double angle, float angle_min, float increment, size_t n) {
  size_t best = 0;
  double best_d = 1e9;
  for (size_t i = 0; i < n; ++i) {
    double d = std::fmod(angle - (angle_min + static_cast<double>(increment) * i), kTwoPi);
    if (d < 0) d += kTwoPi;
    d = std::min(d, kTwoPi - d);
    if (d < best_d - 1e-12) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

const tb3::NavParams kParams;

TEST(Ros2Scan, A360BeamScanGivesEveryFifteenthReading) {
  const std::vector<float> r = ramp(360);
  const ResampledScan s = resample_scan(view(r, 0.0f, static_cast<float>(kTwoPi / 360)), kParams);
  for (int k = 0; k < tb3::kBeams; ++k) EXPECT_EQ(s.ranges[k], r[15 * k]) << k;
  EXPECT_EQ(s.uncovered, 0);
  EXPECT_EQ(s.invalid, 0);
  EXPECT_EQ(s.min_range, r[0]);
}

TEST(Ros2Scan, AnyBeamCountTakesTheReadingNearestInAngle) {
  for (const size_t n : {230u, 24u, 359u, 361u, 1000u, 7u}) {
    const std::vector<float> r = ramp(n);
    const float inc = static_cast<float>(kTwoPi / static_cast<double>(n));
    const ResampledScan s = resample_scan(view(r, 0.0f, inc), kParams);
    for (int k = 0; k < tb3::kBeams; ++k) {
      EXPECT_EQ(s.ranges[k], r[nearest(kTwoPi * k / tb3::kBeams, 0.0f, inc, n)])
          << n << " beams, beam " << k;
    }
    EXPECT_EQ(s.uncovered, 0) << n;
  }
}

TEST(Ros2Scan, AnglesFromMinusPiAndClockwiseScansAreResampledByAngle) {
  const std::vector<float> r = ramp(360);
  const float inc = static_cast<float>(kTwoPi / 360);
  const ResampledScan centred =
      resample_scan(view(r, static_cast<float>(-kTwoPi / 2), inc), kParams);
  for (int k = 0; k < tb3::kBeams; ++k) EXPECT_EQ(centred.ranges[k], r[(180 + 15 * k) % 360]) << k;
  // Clockwise: reading i at -i degrees, so beam k (15k degrees) is reading 360 - 15k.
  const ResampledScan cw = resample_scan(view(r, 0.0f, -inc), kParams);
  for (int k = 0; k < tb3::kBeams; ++k) EXPECT_EQ(cw.ranges[k], r[(360 - 15 * k) % 360]) << k;
}

TEST(Ros2Scan, InvalidAndOutOfRangeReadingsGoToTheLimits) {
  std::vector<float> r(360, 1.0f);
  r[0] = kInf;                                      // no return
  r[15] = -kInf;                                    // too close
  r[30] = std::numeric_limits<float>::quiet_NaN();  // erroneous
  r[45] = 0.0f;                                     // the LDS-01's "no return"
  r[60] = 5.0f;                                     // above the scan's range_max
  r[75] = 0.05f;                                    // below its range_min
  r[90] = 0.121f;                                   // valid
  const ResampledScan s = resample_scan(view(r, 0.0f, static_cast<float>(kTwoPi / 360)), kParams);
  const float max = static_cast<float>(kParams.range_max),
              min = static_cast<float>(kParams.range_min);
  EXPECT_EQ(s.ranges[0], max);
  EXPECT_EQ(s.ranges[1], min);
  EXPECT_EQ(s.ranges[2], max);
  EXPECT_EQ(s.ranges[3], max);
  EXPECT_EQ(s.ranges[4], max);
  EXPECT_EQ(s.ranges[5], max);
  EXPECT_EQ(s.ranges[6], 0.121f);
  EXPECT_EQ(s.ranges[7], 1.0f);
  EXPECT_EQ(s.invalid, 6);
  EXPECT_EQ(s.min_range, min);
  // A longer-range lidar: valid readings beyond the simulator's 3.5 m read 3.5, and one
  // closer than the simulator's range_min reads range_min.
  std::vector<float> far(360, 8.0f);
  far[15] = 0.05f;
  const ResampledScan l =
      resample_scan(view(far, 0.0f, static_cast<float>(kTwoPi / 360), 0.02f, 12.0f), kParams);
  EXPECT_EQ(l.ranges[0], max);
  EXPECT_EQ(l.ranges[1], min);
  EXPECT_EQ(l.invalid, 0);
}

TEST(Ros2Scan, BeamsOutsideAPartialScanReadTheMaximumAndAreCounted) {
  // 181 readings over the front half, -90..90 degrees.
  const std::vector<float> r(181, 1.0f);
  const ResampledScan s = resample_scan(
      view(r, static_cast<float>(-kTwoPi / 4), static_cast<float>(kTwoPi / 360)), kParams);
  for (int k = 0; k < tb3::kBeams; ++k) {
    const bool behind = k >= 7 && k <= 17;  // 105..255 degrees
    EXPECT_EQ(s.ranges[k], behind ? static_cast<float>(kParams.range_max) : 1.0f) << k;
  }
  EXPECT_EQ(s.uncovered, 11);
}

TEST(Ros2Scan, MalformedScansAreRefusedNamingTheField) {
  const std::vector<float> r(10, 1.0f);
  EXPECT_THROW(resample_scan(view(r, 0.0f, 0.0f), kParams), std::invalid_argument);
  EXPECT_THROW(resample_scan(view(r, 0.0f, std::nanf("")), kParams), std::invalid_argument);
  EXPECT_THROW(resample_scan(view({}, 0.0f, 0.1f), kParams), std::invalid_argument);
  try {
    resample_scan(view(r, 0.0f, 0.1f, 3.5f, 3.5f), kParams);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("range_max"), std::string::npos) << e.what();
  }
}

// The observation from a 360-beam ROS 2 scan and odometry equals the simulator's for the
// same world state: the same function builds both.
TEST(Ros2Observation, EqualsTheSimulatorsForTheSameScanAndPose) {
  sim::EnvOptions options;
  options.scenario = tb3::kScenarioName;
  tb3::NavEnv env(options);
  const tb3::Pose2 poses[tb3::kRobots] = {{-1.0, -0.5, 0.3}, {0.8, -1.1, 2.0}, {0.1, 1.4, -2.5}};
  const double goals[tb3::kRobots][2] = {{1.0, 1.0}, {-1.2, 0.4}, {0.9, -0.2}};
  env.set_state(0, poses, goals);
  tb3::NavWorld world(kParams, tb3::Fidelity::kPlanar);
  world.set_poses(poses);
  for (int r = 0; r < tb3::kRobots; ++r) {
    float beams[tb3::kBeams];
    world.scan(r, beams);
    // A TurtleBot3 scan: 360 readings from the heading counter-clockwise; only every 15th
    // is at a simulator beam's angle, the others are decoys.
    std::vector<float> ranges(360, 0.33f);
    for (int k = 0; k < tb3::kBeams; ++k) {
      ranges[static_cast<size_t>(15) * static_cast<size_t>(k)] = beams[k];
    }
    LaserScan scan{};
    scan.angle_min = 0.0f;
    scan.angle_max = static_cast<float>(kTwoPi * 359 / 360);
    scan.angle_increment = static_cast<float>(kTwoPi / 360);
    scan.range_min = 0.12f;
    scan.range_max = 3.5f;
    scan.ranges._buffer = ranges.data();
    scan.ranges._length = scan.ranges._maximum = 360;
    Odometry odom{};
    odom.pose.pose.position.x = poses[r].x;
    odom.pose.pose.position.y = poses[r].y;
    odom.pose.pose.orientation = yaw_quaternion(poses[r].yaw);
    const tb3::Pose2 pose = odometry_pose(odom);
    EXPECT_NEAR(pose.yaw, poses[r].yaw, 1e-12);
    float obs[tb3::kObsDim];
    robot_observation(kParams, resample_scan(scan, kParams), pose, goals[r], 0.0, 0.0, obs);
    const float* want = env.observations() + static_cast<size_t>(r) * tb3::kObsDim;
    for (int b = 0; b <= tb3::kBeams; ++b) EXPECT_EQ(obs[b], want[b]) << "robot " << r << " " << b;
    for (int b = tb3::kBeams + 1; b < tb3::kObsDim; ++b) {
      EXPECT_FLOAT_EQ(obs[b], want[b]) << "robot " << r << " " << b;
    }
  }
}

}  // namespace
}  // namespace cimarl::ros2
