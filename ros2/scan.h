// A robot's lidar scan (sensor_msgs/LaserScan: any beam count and angular range, either
// direction) resampled by angle to the simulator's kBeams beams (beam k at 2*pi*k/kBeams
// counter-clockwise from the heading, sim/turtlebot3/nav_world.h).
//
// Beam k takes the reading nearest in angle (angles wrap at 2*pi). Readings become metres
// within the simulator's [range_min, range_max] as its lidar reads them:
//   +inf, or above the scan's range_max        -> range_max (no return, REP 117)
//   -inf                                       -> range_min (too close, REP 117)
//   NaN, or below the scan's range_min (e.g. 0) -> range_max: no valid return (the LDS-01
//                                                 driver of TurtleBot3 reports 0 for those)
//   finite values                              -> clamped to [range_min, range_max]
// A beam whose angle the scan does not cover (more than half an increment outside it)
// reads range_max and is counted in `uncovered`.
#pragma once

#include <cstddef>
#include <string>

#include "sim/turtlebot3/nav_spec.h"

namespace cimarl::ros2 {

namespace tb3 = sim::turtlebot3;

// The parts of a LaserScan resampling needs.
struct ScanView {
  float angle_min = 0, angle_increment = 0;
  float range_min = 0, range_max = 0;
  const float* ranges = nullptr;
  size_t count = 0;

  // Throws std::invalid_argument naming the field and value: count 0, increment 0 or not
  // finite, angle_min not finite, range_max not above range_min.
  void validate() const;
};

struct ResampledScan {
  float ranges[tb3::kBeams];  // metres
  int uncovered = 0;          // beams without a reading at their angle
  int invalid = 0;            // beams whose reading was NaN, +-inf or out of the scan's range
  float min_range = 0;        // the smallest of `ranges`
};

ResampledScan resample_scan(const ScanView& scan, const tb3::NavParams& params);

}  // namespace cimarl::ros2
