// One TurtleBot3 arena as a DART world: three robots, four walls, a lidar per robot.
//
// planar:  each robot one body on a PlanarJoint whose three DOFs are VELOCITY actuated;
//          the body-frame command (v, w) becomes, per physics step, the world-frame
//          velocity of the exact arc (chord over the step), so poses follow the commanded
//          motion to rounding. The robots carry no collision aspect: the world steps
//          kinematics only; wall contact and lidar use the query detector below.
// dynamic: chassis on a FreeJoint, two VELOCITY-actuated revolute wheels (spheres of the
//          wheel radius, friction 1) and a frictionless caster, on a floor with gravity,
//          contact and friction through DART's Bullet detector. Contacts are filtered to
//          wheels and caster on the floor and bodies on the walls: no robot-robot contact,
//          so both fidelities detect robot collisions alike (centres closer than 0.2 m,
//          before bodies of radius 0.105 would hold them apart).
// Time steps (NavParams): planar 0.04 s (the integration is exact for any step);
// dynamic 0.01 s: within 3 mm and 0.013 rad of the commanded motion over 2 s, as at
// 0.002 s, tilt below 0.006 rad under random commands; 0.02 s tilts three times more.
//
// Queries (both fidelities) run on a separate Bullet detector: per robot a lidar group
// of the walls and the other robots' bodies (the own body is never in it), and a group
// of walls and bodies for wall contact.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "sim/turtlebot3/nav_spec.h"

namespace cimarl::sim::turtlebot3 {

class NavWorld {
 public:
  NavWorld(const NavParams& params, Fidelity fidelity);
  ~NavWorld();
  NavWorld(const NavWorld&) = delete;
  NavWorld& operator=(const NavWorld&) = delete;

  Fidelity fidelity() const { return fidelity_; }

  // Puts the robots at rest at `poses` (on the floor for dynamic) and releases them.
  void set_poses(const Pose2 poses[kRobots]);
  Pose2 pose(int robot) const;
  // Angle between the robot's up axis and the world's (0 in planar), for stability checks.
  double tilt(int robot) const;

  // Advances one control period. Robots with held[r] set stay exactly where they are;
  // the others follow body-frame commands (v[r] m/s, w[r] rad/s), clamped to the limits.
  void advance(const double v[kRobots], const double w[kRobots], const uint8_t held[kRobots]);

  // The kBeams lidar ranges of `robot` in metres, beam k at angle 2*pi*k/kBeams
  // counter-clockwise from the robot's heading; range_min..range_max, no hit reads
  // range_max, closer than range_min reads range_min.
  void scan(int robot, float ranges[kBeams]) const;
  // The same lidar with `beams` rays (beam k at 2*pi*k/beams), e.g. a real TurtleBot3's 360
  // (cimarl sim-robots).
  void scan_beams(int robot, int beams, float* ranges) const;

  // touching[r] = 1 where robot r's body touches a wall (Bullet contact).
  void wall_contacts(uint8_t touching[kRobots]) const;

  int physics_steps_per_control() const { return substeps_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Fidelity fidelity_;
  int substeps_;
};

}  // namespace cimarl::sim::turtlebot3
