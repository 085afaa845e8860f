#include "sim/turtlebot3/nav_world.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <btBulletCollisionCommon.h>
#include <dart/collision/CollisionFilter.hpp>
#include <dart/collision/CollisionGroup.hpp>
#include <dart/collision/CollisionObject.hpp>
#include <dart/collision/bullet/BulletCollisionDetector.hpp>
#include <dart/collision/bullet/BulletCollisionGroup.hpp>
#include <dart/constraint/ConstraintSolver.hpp>
#include <dart/dynamics/BodyNode.hpp>
#include <dart/dynamics/CylinderShape.hpp>
#include <dart/dynamics/FreeJoint.hpp>
#include <dart/dynamics/PlanarJoint.hpp>
#include <dart/dynamics/PlaneShape.hpp>
#include <dart/dynamics/RevoluteJoint.hpp>
#include <dart/dynamics/ShapeNode.hpp>
#include <dart/dynamics/Skeleton.hpp>
#include <dart/dynamics/SphereShape.hpp>
#include <dart/dynamics/WeldJoint.hpp>
#include <dart/simulation/World.hpp>

namespace cimarl::sim::turtlebot3 {

namespace {

namespace dd = dart::dynamics;
namespace dc = dart::collision;

constexpr double kTwoPi = 6.283185307179586;

// Ignores every pair except (one of `bodies`, anything else): wall contact only.
class BodyVersusRestFilter final : public dc::CollisionFilter {
 public:
  explicit BodyVersusRestFilter(std::array<const dd::ShapeFrame*, kRobots> bodies)
      : bodies_(bodies) {}
  bool ignoresCollision(const dc::CollisionObject* a, const dc::CollisionObject* b) const override {
    return is_body(a->getShapeFrame()) == is_body(b->getShapeFrame());
  }

 private:
  bool is_body(const dd::ShapeFrame* frame) const {
    return std::find(bodies_.begin(), bodies_.end(), frame) != bodies_.end();
  }
  std::array<const dd::ShapeFrame*, kRobots> bodies_;
};

// The dynamic world's contacts: wheels and caster on the floor, bodies against walls,
// and nothing else (no robot-robot contact, nothing a robot cannot touch): the other
// pairs never reach Bullet's narrow phase.
class ContactPairFilter final : public dc::CollisionFilter {
 public:
  enum Kind : uint8_t { kOther, kFloor, kWall, kBody, kFoot };
  void add(const dd::ShapeFrame* frame, Kind kind) { kinds_.emplace_back(frame, kind); }
  bool ignoresCollision(const dc::CollisionObject* a, const dc::CollisionObject* b) const override {
    const Kind ka = kind(a->getShapeFrame()), kb = kind(b->getShapeFrame());
    const bool foot_floor = (ka == kFoot && kb == kFloor) || (ka == kFloor && kb == kFoot);
    const bool body_wall = (ka == kBody && kb == kWall) || (ka == kWall && kb == kBody);
    return !(foot_floor || body_wall);
  }

 private:
  Kind kind(const dd::ShapeFrame* frame) const {
    for (const auto& [f, k] : kinds_) {
      if (f == frame) return k;
    }
    return kOther;
  }
  std::vector<std::pair<const dd::ShapeFrame*, Kind>> kinds_;
};

// DART's raycast updates the whole group for every ray; a scan needs one update for its
// 24 rays (0.86 instead of 1.41 us per ray). DART 6.12 keeps the group's Bullet world
// and its update protected: pointers to member named through a derived class reach them.
struct BulletGroupAccess : dc::BulletCollisionGroup {
  static btCollisionWorld* world(dc::CollisionGroup& group) {
    btCollisionWorld* (dc::BulletCollisionGroup::*get)() =
        &BulletGroupAccess::getBulletCollisionWorld;
    return (static_cast<dc::BulletCollisionGroup&>(group).*get)();
  }
  static void update(dc::CollisionGroup& group) {
    void (dc::CollisionGroup::*update)() = &BulletGroupAccess::updateEngineData;
    (group.*update)();
  }
};

dd::Inertia cylinder_inertia(double mass, double radius, double height,
                             const Eigen::Vector3d& com) {
  dd::Inertia inertia;
  inertia.setMass(mass);
  inertia.setMoment(dd::CylinderShape::computeInertia(radius, height, mass));
  inertia.setLocalCOM(com);
  return inertia;
}

Eigen::Isometry3d planar_transform(double x, double y, double z, double yaw) {
  Eigen::Isometry3d tf = Eigen::Isometry3d::Identity();
  tf.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  tf.translation() = Eigen::Vector3d(x, y, z);
  return tf;
}

}  // namespace

struct NavWorld::Impl {
  NavParams params;
  dart::simulation::WorldPtr world;
  dd::SkeletonPtr walls, floor;
  std::array<dd::SkeletonPtr, kRobots> robots;
  std::array<dd::ShapeNode*, kRobots> bodies{};  // the robot cylinders (lidar, wall contact)
  std::array<dd::Joint*, kRobots> root{};        // PlanarJoint or FreeJoint
  std::array<dd::RevoluteJoint*, kRobots> wheel_left{}, wheel_right{};
  std::vector<const dd::ShapeFrame*> feet;  // wheels and casters (dynamic)
  double lidar_z = 0.0;                     // lidar height in the body frame
  // Query detectors: one per group, so no Bullet object is shared between groups.
  std::array<std::shared_ptr<dc::CollisionDetector>, kRobots> lidar_detectors;
  std::array<std::shared_ptr<dc::CollisionGroup>, kRobots> lidar_groups;
  std::shared_ptr<dc::CollisionDetector> contact_detector;
  std::shared_ptr<dc::CollisionGroup> contact_group;
  dc::CollisionOption contact_option;
  mutable dc::CollisionResult contact_result;
  std::array<btCollisionWorld*, kRobots> lidar_worlds{};
  std::array<double, kBeams> beam_cos{}, beam_sin{};

  void build_walls(bool physical);
  void build_floor();
  void build_planar_robot(int r);
  void build_dynamic_robot(int r);
  void build_queries();
};

void NavWorld::Impl::build_walls(bool physical) {
  // Half-spaces: Bullet casts rays on planes exactly (on large boxes its convex cast is
  // off by up to a centimetre) and the four planes close the square arena.
  walls = dd::Skeleton::create("walls");
  auto* base = walls->createJointAndBodyNodePair<dd::WeldJoint>().second;
  const double a = params.arena_half;
  const Eigen::Vector3d inward[4] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}};
  for (const Eigen::Vector3d& normal : inward) {
    auto shape = std::make_shared<dd::PlaneShape>(normal, -a);  // normal . p = -a
    if (physical) {
      base->createShapeNodeWith<dd::CollisionAspect, dd::DynamicsAspect>(shape);
    } else {
      base->createShapeNode(shape);
    }
  }
  walls->setMobile(false);
}

void NavWorld::Impl::build_floor() {
  floor = dd::Skeleton::create("floor");
  auto* base = floor->createJointAndBodyNodePair<dd::WeldJoint>().second;
  auto* node = base->createShapeNodeWith<dd::CollisionAspect, dd::DynamicsAspect>(
      std::make_shared<dd::PlaneShape>(Eigen::Vector3d::UnitZ(), 0.0));
  node->getDynamicsAspect()->setFrictionCoeff(1.0);
  floor->setMobile(false);
}

void NavWorld::Impl::build_planar_robot(int r) {
  auto skel = dd::Skeleton::create("robot" + std::to_string(r));
  auto [joint, body] = skel->createJointAndBodyNodePair<dd::PlanarJoint>();
  joint->setXYPlane();
  joint->setActuatorType(dd::Joint::VELOCITY);
  body->setInertia(cylinder_inertia(params.mass, params.body_radius, params.body_height,
                                    Eigen::Vector3d(0, 0, params.body_height / 2)));
  // No collision aspect: the world steps kinematics only; queries add the node themselves.
  dd::ShapeNode* node = body->createShapeNode(
      std::make_shared<dd::CylinderShape>(params.body_radius, params.body_height));
  node->setRelativeTranslation(Eigen::Vector3d(0, 0, params.body_height / 2));
  robots[static_cast<size_t>(r)] = skel;
  bodies[static_cast<size_t>(r)] = node;
  root[static_cast<size_t>(r)] = joint;
}

void NavWorld::Impl::build_dynamic_robot(int r) {
  const double wr = params.wheel_radius, half_track = params.wheel_separation / 2;
  const double wheel_mass = 0.05, chassis_mass = params.mass - 2 * wheel_mass;
  auto skel = dd::Skeleton::create("robot" + std::to_string(r));
  // Chassis frame: on the axle, midway between the wheels; x forward, z up.
  auto [free, chassis] = skel->createJointAndBodyNodePair<dd::FreeJoint>();
  const double bottom = 0.01;  // chassis clearance above the floor
  const double height = params.body_height - bottom;
  // The mass sits low and behind the axle, over the caster side, as on the Burger.
  chassis->setInertia(
      cylinder_inertia(chassis_mass, params.body_radius, height, Eigen::Vector3d(-0.03, 0, 0.02)));
  auto* body_node = chassis->createShapeNodeWith<dd::CollisionAspect, dd::DynamicsAspect>(
      std::make_shared<dd::CylinderShape>(params.body_radius, height));
  body_node->setRelativeTranslation(Eigen::Vector3d(0, 0, bottom + height / 2 - wr));
  body_node->getDynamicsAspect()->setFrictionCoeff(0.3);
  const double caster_radius = 0.01;
  auto* caster = chassis->createShapeNodeWith<dd::CollisionAspect, dd::DynamicsAspect>(
      std::make_shared<dd::SphereShape>(caster_radius));
  caster->setRelativeTranslation(Eigen::Vector3d(-0.08, 0, caster_radius - wr));
  caster->getDynamicsAspect()->setFrictionCoeff(0.0);
  feet.push_back(caster);
  for (int side = 0; side < 2; ++side) {
    dd::RevoluteJoint::Properties joint;
    joint.mName = side == 0 ? "wheel_left" : "wheel_right";
    joint.mAxis = Eigen::Vector3d::UnitY();
    joint.mT_ParentBodyToJoint.translation() =
        Eigen::Vector3d(0, side == 0 ? half_track : -half_track, 0);
    dd::BodyNode::Properties link;
    link.mName = side == 0 ? "left" : "right";
    link.mInertia.setMass(wheel_mass);
    link.mInertia.setMoment(dd::CylinderShape::computeInertia(wr, 0.018, wheel_mass));
    auto [wheel_joint, wheel] =
        skel->createJointAndBodyNodePair<dd::RevoluteJoint>(chassis, joint, link);
    wheel_joint->setActuatorType(dd::Joint::VELOCITY);
    // A sphere of the wheel radius touches the floor in one point: stable contact.
    auto* tyre = wheel->createShapeNodeWith<dd::CollisionAspect, dd::DynamicsAspect>(
        std::make_shared<dd::SphereShape>(wr));
    tyre->getDynamicsAspect()->setFrictionCoeff(1.0);
    feet.push_back(tyre);
    (side == 0 ? wheel_left : wheel_right)[static_cast<size_t>(r)] = wheel_joint;
  }
  robots[static_cast<size_t>(r)] = skel;
  bodies[static_cast<size_t>(r)] = body_node;
  root[static_cast<size_t>(r)] = free;
}

void NavWorld::Impl::build_queries() {
  // Walls' shape nodes, whatever their aspects.
  std::vector<const dd::ShapeFrame*> wall_frames;
  const dd::BodyNode* wall_body = walls->getBodyNode(0);
  for (size_t s = 0; s < wall_body->getNumShapeNodes(); ++s) {
    wall_frames.push_back(wall_body->getShapeNode(s));
  }
  for (int r = 0; r < kRobots; ++r) {
    auto detector = dc::BulletCollisionDetector::create();
    std::shared_ptr<dc::CollisionGroup> group = detector->createCollisionGroupAsSharedPtr();
    for (const auto* frame : wall_frames) group->addShapeFrame(frame);
    for (int o = 0; o < kRobots; ++o) {
      if (o != r) group->addShapeFrame(bodies[static_cast<size_t>(o)]);
    }
    lidar_detectors[static_cast<size_t>(r)] = detector;
    lidar_groups[static_cast<size_t>(r)] = group;
    lidar_worlds[static_cast<size_t>(r)] = BulletGroupAccess::world(*group);
  }
  contact_detector = dc::BulletCollisionDetector::create();
  contact_group = contact_detector->createCollisionGroupAsSharedPtr();
  for (const auto* frame : wall_frames) contact_group->addShapeFrame(frame);
  std::array<const dd::ShapeFrame*, kRobots> body_frames{};
  for (int r = 0; r < kRobots; ++r) {
    contact_group->addShapeFrame(bodies[static_cast<size_t>(r)]);
    body_frames[static_cast<size_t>(r)] = bodies[static_cast<size_t>(r)];
  }
  contact_option.enableContact = true;
  contact_option.maxNumContacts = 64;
  contact_option.collisionFilter = std::make_shared<BodyVersusRestFilter>(body_frames);
  for (int k = 0; k < kBeams; ++k) {
    const double angle = kTwoPi * k / kBeams;
    beam_cos[static_cast<size_t>(k)] = std::cos(angle);
    beam_sin[static_cast<size_t>(k)] = std::sin(angle);
  }
}

NavWorld::NavWorld(const NavParams& params, Fidelity fidelity)
    : impl_(std::make_unique<Impl>()), fidelity_(fidelity) {
  Impl& m = *impl_;
  m.params = params;
  m.world = dart::simulation::World::create("turtlebot3_nav");
  const bool dynamic = fidelity == Fidelity::kDynamic;
  const double dt = dynamic ? params.dynamic_time_step : params.planar_time_step;
  substeps_ = static_cast<int>(std::lround(params.control_period / dt));
  m.world->setTimeStep(params.control_period / substeps_);
  m.build_walls(dynamic);
  if (dynamic) {
    m.world->setGravity(Eigen::Vector3d(0, 0, -9.81));
    m.world->getConstraintSolver()->setCollisionDetector(dc::BulletCollisionDetector::create());
    m.build_floor();
    m.world->addSkeleton(m.floor);
    m.world->addSkeleton(m.walls);
    for (int r = 0; r < kRobots; ++r) m.build_dynamic_robot(r);
    m.lidar_z = params.lidar_height - params.wheel_radius;
  } else {
    m.world->setGravity(Eigen::Vector3d::Zero());
    for (int r = 0; r < kRobots; ++r) m.build_planar_robot(r);
    m.lidar_z = params.lidar_height;
  }
  for (int r = 0; r < kRobots; ++r) m.world->addSkeleton(m.robots[static_cast<size_t>(r)]);
  if (dynamic) {
    auto filter = std::make_shared<ContactPairFilter>();
    filter->add(m.floor->getBodyNode(0)->getShapeNode(0), ContactPairFilter::kFloor);
    const dd::BodyNode* wall_body = m.walls->getBodyNode(0);
    for (size_t s = 0; s < wall_body->getNumShapeNodes(); ++s) {
      filter->add(wall_body->getShapeNode(s), ContactPairFilter::kWall);
    }
    for (const dd::ShapeNode* body : m.bodies) filter->add(body, ContactPairFilter::kBody);
    for (const dd::ShapeFrame* foot : m.feet) filter->add(foot, ContactPairFilter::kFoot);
    m.world->getConstraintSolver()->getCollisionOption().collisionFilter = filter;
  }
  m.build_queries();
  set_poses(params.starts.data());
}

NavWorld::~NavWorld() = default;

void NavWorld::set_poses(const Pose2 poses[kRobots]) {
  Impl& m = *impl_;
  for (int r = 0; r < kRobots; ++r) {
    const size_t i = static_cast<size_t>(r);
    const Pose2& p = poses[r];
    dd::Skeleton& skel = *m.robots[i];
    skel.resetVelocities();
    skel.resetAccelerations();
    skel.resetCommands();
    if (fidelity_ == Fidelity::kPlanar) {
      skel.setPositions(Eigen::Vector3d(p.x, p.y, p.yaw));
    } else {
      m.root[i]->setActuatorType(dd::Joint::PASSIVE);
      m.root[i]->setPositions(dd::FreeJoint::convertToPositions(
          planar_transform(p.x, p.y, m.params.wheel_radius, p.yaw)));
      m.wheel_left[i]->setPosition(0, 0.0);
      m.wheel_right[i]->setPosition(0, 0.0);
    }
  }
}

Pose2 NavWorld::pose(int robot) const {
  const Impl& m = *impl_;
  const size_t i = static_cast<size_t>(robot);
  if (fidelity_ == Fidelity::kPlanar) {
    const Eigen::VectorXd q = m.robots[i]->getPositions();
    return Pose2{q[0], q[1], q[2]};
  }
  const Eigen::Isometry3d& tf = m.root[i]->getChildBodyNode()->getWorldTransform();
  return Pose2{tf.translation().x(), tf.translation().y(),
               std::atan2(tf.linear()(1, 0), tf.linear()(0, 0))};
}

double NavWorld::tilt(int robot) const {
  const Eigen::Isometry3d& tf = impl_->bodies[static_cast<size_t>(robot)]->getWorldTransform();
  return std::acos(std::clamp(tf.linear()(2, 2), -1.0, 1.0));
}

void NavWorld::advance(const double v[kRobots], const double w[kRobots],
                       const uint8_t held[kRobots]) {
  Impl& m = *impl_;
  const NavParams& p = m.params;
  std::array<double, kRobots> lin{}, ang{};
  for (int r = 0; r < kRobots; ++r) {
    const size_t i = static_cast<size_t>(r);
    lin[i] = held[r] ? 0.0 : std::clamp(v[r], -p.max_linear, p.max_linear);
    ang[i] = held[r] ? 0.0 : std::clamp(w[r], -p.max_angular, p.max_angular);
  }
  const double dt = m.world->getTimeStep();
  if (fidelity_ == Fidelity::kDynamic) {
    for (int r = 0; r < kRobots; ++r) {
      const size_t i = static_cast<size_t>(r);
      // A held robot is locked in place (its root joint becomes kinematic with zero velocity).
      m.root[i]->setActuatorType(held[r] ? dd::Joint::LOCKED : dd::Joint::PASSIVE);
      if (held[r]) m.root[i]->setVelocities(Eigen::Vector6d::Zero());
    }
  }
  for (int s = 0; s < substeps_; ++s) {
    for (int r = 0; r < kRobots; ++r) {
      const size_t i = static_cast<size_t>(r);
      if (fidelity_ == Fidelity::kPlanar) {
        // World-frame velocity of the chord of the arc over this step: exact poses.
        const double yaw = m.root[i]->getPosition(2);
        const double turn = ang[i] * dt;
        double vx, vy;
        if (std::abs(turn) > 1e-9) {
          vx = lin[i] * (std::sin(yaw + turn) - std::sin(yaw)) / turn;
          vy = lin[i] * (std::cos(yaw) - std::cos(yaw + turn)) / turn;
        } else {
          vx = lin[i] * std::cos(yaw + 0.5 * turn);
          vy = lin[i] * std::sin(yaw + 0.5 * turn);
        }
        m.root[i]->setCommand(0, vx);
        m.root[i]->setCommand(1, vy);
        m.root[i]->setCommand(2, ang[i]);
      } else {
        const double half_track = p.wheel_separation / 2;
        m.wheel_left[i]->setCommand(0, (lin[i] - ang[i] * half_track) / p.wheel_radius);
        m.wheel_right[i]->setCommand(0, (lin[i] + ang[i] * half_track) / p.wheel_radius);
      }
    }
    m.world->step();
  }
}

void NavWorld::scan(int robot, float ranges[kBeams]) const {
  const Impl& m = *impl_;
  const size_t i = static_cast<size_t>(robot);
  const NavParams& p = m.params;
  const Eigen::Isometry3d& tf = m.bodies[i]->getBodyNodePtr()->getWorldTransform();
  const Eigen::Vector3d from = tf * Eigen::Vector3d(0, 0, m.lidar_z);
  BulletGroupAccess::update(*m.lidar_groups[i]);  // the group's poses, once per scan
  const btCollisionWorld& world = *m.lidar_worlds[i];
  const btVector3 origin(from.x(), from.y(), from.z());
  for (int k = 0; k < kBeams; ++k) {
    const size_t b = static_cast<size_t>(k);
    const Eigen::Vector3d dir = tf.linear() * Eigen::Vector3d(m.beam_cos[b], m.beam_sin[b], 0.0);
    const Eigen::Vector3d to = from + p.range_max * dir;
    const btVector3 end(to.x(), to.y(), to.z());
    btCollisionWorld::ClosestRayResultCallback hit(origin, end);
    world.rayTest(origin, end, hit);
    double range = p.range_max;
    if (hit.hasHit()) {
      range = std::clamp(static_cast<double>(hit.m_closestHitFraction) * p.range_max, p.range_min,
                         p.range_max);
    }
    ranges[k] = static_cast<float>(range);
  }
}

void NavWorld::scan_beams(int robot, int beams, float* ranges) const {
  const Impl& m = *impl_;
  const size_t i = static_cast<size_t>(robot);
  const NavParams& p = m.params;
  const Eigen::Isometry3d& tf = m.bodies[i]->getBodyNodePtr()->getWorldTransform();
  const Eigen::Vector3d from = tf * Eigen::Vector3d(0, 0, m.lidar_z);
  BulletGroupAccess::update(*m.lidar_groups[i]);
  const btCollisionWorld& world = *m.lidar_worlds[i];
  const btVector3 origin(from.x(), from.y(), from.z());
  constexpr double kTwoPi = 6.283185307179586;
  for (int k = 0; k < beams; ++k) {
    const double angle = kTwoPi * k / beams;
    const Eigen::Vector3d dir =
        tf.linear() * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.0);
    const Eigen::Vector3d to = from + p.range_max * dir;
    const btVector3 end(to.x(), to.y(), to.z());
    btCollisionWorld::ClosestRayResultCallback hit(origin, end);
    world.rayTest(origin, end, hit);
    double range = p.range_max;
    if (hit.hasHit()) {
      range = std::clamp(static_cast<double>(hit.m_closestHitFraction) * p.range_max, p.range_min,
                         p.range_max);
    }
    ranges[k] = static_cast<float>(range);
  }
}

void NavWorld::wall_contacts(uint8_t touching[kRobots]) const {
  const Impl& m = *impl_;
  for (int r = 0; r < kRobots; ++r) touching[r] = 0;
  m.contact_result.clear();
  if (!m.contact_group->collide(m.contact_option, &m.contact_result)) return;
  for (size_t c = 0; c < m.contact_result.getNumContacts(); ++c) {
    const dc::Contact& contact = m.contact_result.getContact(c);
    for (int r = 0; r < kRobots; ++r) {
      const dd::ShapeFrame* body = m.bodies[static_cast<size_t>(r)];
      if (contact.collisionObject1->getShapeFrame() == body ||
          contact.collisionObject2->getShapeFrame() == body) {
        touching[r] = 1;
      }
    }
  }
}

}  // namespace cimarl::sim::turtlebot3
