// What one environment of a batch looks like at one instant, in world coordinates
// (metres, x right, y up), for drawing it. Plain data, no simulator types: a renderer reads
// it through VectorEnv::scene() and never names a simulator. Filled only when asked, never
// on the step path.
#pragma once

#include <cstdint>
#include <vector>

namespace cimarl::sim {

struct ScenePoint {
  double x = 0.0, y = 0.0;
};

// What became of an agent in its episode so far.
enum class SceneEvent : uint8_t { kNone, kReached, kCollided };

struct SceneAgent {
  ScenePoint position;
  double radius = 0.0;
  bool has_heading = false;  // yaw is meaningful (robots; particles have none)
  double yaw = 0.0;          // radians, counter-clockwise from +x
  SceneEvent event = SceneEvent::kNone;
  // Where each lidar beam ends (the hit or the range limit); empty without a lidar.
  std::vector<ScenePoint> ray_ends;
};

// Something agents go to: a landmark to cover, a target area to share, or one agent's goal.
struct SceneTarget {
  enum class Kind : uint8_t { kLandmark, kArea, kGoal };
  Kind kind = Kind::kLandmark;
  ScenePoint position;
  double radius = 0.0;        // drawn size of the target itself
  double reach_radius = 0.0;  // within this of its centre counts as there; 0: same as radius
  int agent = -1;             // kGoal: the agent it belongs to; -1: any agent
};

struct SceneFrame {
  // The region episodes are laid out in; with `walls` the arena's boundary, which nothing
  // leaves, otherwise a nominal view that agents may leave.
  double x_min = -1.0, x_max = 1.0, y_min = -1.0, y_max = 1.0;
  bool walls = false;
  std::vector<SceneAgent> agents;
  std::vector<SceneTarget> targets;
  int step = 0;  // steps taken in the episode
};

}  // namespace cimarl::sim
