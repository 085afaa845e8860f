// Our ROS 2 endpoints match those of ROS 2 nodes with the QoS TurtleBot3 uses: a lidar
// driver's BEST_EFFORT scan writer (the sensor-data profile) and a RELIABLE cmd_vel
// subscription (the default profile), each created here with raw Cyclone calls as a ROS 2
// participant's would be, on a second participant of the loopback domain.
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "common/dds/participant.h"
#include "ros2/endpoint.h"
#include "ros2/messages.h"
#include "ros2/topics.h"
#include "tests/support/test_domains.h"

namespace cimarl::ros2 {
namespace {

using std::chrono::seconds;

// The QoS rclcpp asks for: `reliable` RELIABLE or BEST_EFFORT, KEEP_LAST depth, VOLATILE; the
// data representation left to Cyclone's default unless `xcdr1` (newer rmw_cyclonedds sets it).
QosPtr ros_qos(bool reliable, int depth, bool xcdr1) {
  QosPtr qos(dds_create_qos());
  dds_qset_reliability(qos.get(), reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       DDS_MSECS(100));
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, depth);
  dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
  if (xcdr1) {
    const dds_data_representation_id_t r = DDS_DATA_REPRESENTATION_XCDR1;
    dds_qset_data_representation(qos.get(), 1, &r);
  }
  return qos;
}

struct RosEndpoint {
  dds_entity_t topic = 0, entity = 0;
  ~RosEndpoint() {
    dds_delete(entity);
    dds_delete(topic);
  }
};

void make_ros_endpoint(RosEndpoint* e, const dds::Participant& p, const std::string& name,
                       const dds_topic_descriptor_t* type, const dds_qos_t* qos, bool writer) {
  e->topic = dds_create_topic(p.handle(), type, name.c_str(), qos, nullptr);
  ASSERT_GT(e->topic, 0) << name;
  e->entity = writer ? dds_create_writer(p.handle(), e->topic, qos, nullptr)
                     : dds_create_reader(p.handle(), e->topic, qos, nullptr);
  ASSERT_GT(e->entity, 0) << name;
}

dds::ParticipantOptions loopback(int key) {
  dds::ParticipantOptions options;
  options.domain_id = test_support::test_domain(key);
  return options;
}

TEST(Ros2Qos, LidarDriversBestEffortScanMatchesOurScanReader) {
  const dds::Participant ours(loopback(2));
  const dds::Participant robot(loopback(2));
  const std::string topic = topic_name("tb3_0", "scan");
  for (const bool xcdr1 : {false, true}) {
    RosEndpoint lidar;
    const QosPtr qos = ros_qos(false, 5, xcdr1);
    make_ros_endpoint(&lidar, robot, topic, MessageTraits<LaserScan>::descriptor(), qos.get(),
                      true);
    TopicReader<LaserScan> reader(ours, topic, QosProfile::kSensorData);
    EXPECT_TRUE(reader.wait_for_writers(1, seconds(10))) << "xcdr1=" << xcdr1;
  }
}

TEST(Ros2Qos, ARobotsReliableCmdVelSubscriptionMatchesOurWriter) {
  const dds::Participant ours(loopback(3));
  const dds::Participant robot(loopback(3));
  const std::string topic = topic_name("tb3_1", "cmd_vel");
  for (const bool xcdr1 : {false, true}) {
    RosEndpoint subscription;
    const QosPtr qos = ros_qos(true, 10, xcdr1);
    make_ros_endpoint(&subscription, robot, topic, MessageTraits<Twist>::descriptor(), qos.get(),
                      false);
    TopicWriter<Twist> writer(ours, topic, QosProfile::kDefault);
    ASSERT_TRUE(writer.wait_for_readers(1, seconds(10))) << "xcdr1=" << xcdr1;
    Twist t{};
    t.linear.x = 0.15;
    t.angular.z = -0.75;
    writer.write(t);
    // The RELIABLE reader gets it (bounded wait on its data).
    const dds_entity_t ws = dds_create_waitset(robot.handle());
    const dds_entity_t rc = dds_create_readcondition(subscription.entity, DDS_ANY_STATE);
    dds_waitset_attach(ws, rc, 0);
    dds_waitset_wait(ws, nullptr, 0, DDS_SECS(10));
    void* samples[1] = {nullptr};
    dds_sample_info_t info;
    ASSERT_EQ(dds_take(subscription.entity, samples, &info, 1, 1), 1);
    const auto* got = static_cast<const Twist*>(samples[0]);
    EXPECT_EQ(got->linear.x, 0.15);
    EXPECT_EQ(got->angular.z, -0.75);
    dds_return_loan(subscription.entity, samples, 1);
    dds_delete(rc);
    dds_delete(ws);
  }
}

TEST(Ros2Qos, OdomIsReliableAndAReliableScanReaderWouldNotMatchTheLidar) {
  const dds::Participant ours(loopback(4));
  const dds::Participant robot(loopback(4));
  // turtlebot3_node's odom: RELIABLE, KEEP_LAST 10.
  RosEndpoint odom;
  const QosPtr reliable = ros_qos(true, 10, false);
  make_ros_endpoint(&odom, robot, topic_name("tb3_2", "odom"),
                    MessageTraits<Odometry>::descriptor(), reliable.get(), true);
  TopicReader<Odometry> odom_reader(ours, topic_name("tb3_2", "odom"), QosProfile::kDefault);
  EXPECT_TRUE(odom_reader.wait_for_writers(1, seconds(10)));
  // Why scan is BEST_EFFORT here: a RELIABLE reader does not match a BEST_EFFORT writer.
  RosEndpoint lidar;
  const QosPtr sensor = ros_qos(false, 5, false);
  make_ros_endpoint(&lidar, robot, topic_name("tb3_2", "scan"),
                    MessageTraits<LaserScan>::descriptor(), sensor.get(), true);
  TopicReader<LaserScan> ours_best_effort(ours, topic_name("tb3_2", "scan"),
                                          QosProfile::kSensorData);
  ASSERT_TRUE(ours_best_effort.wait_for_writers(1, seconds(10)));
  TopicReader<LaserScan> wrong(ours, topic_name("tb3_2", "scan"), QosProfile::kDefault);
  // The lidar is known to the participant already: matching (and refusing) happens as the
  // reader is created, and is recorded as an incompatible QoS (reliability).
  dds_requested_incompatible_qos_status_t st;
  ASSERT_EQ(dds_get_requested_incompatible_qos_status(wrong.handle(), &st), DDS_RETCODE_OK);
  EXPECT_GE(st.total_count, 1u);
  EXPECT_EQ(st.last_policy_id, static_cast<uint32_t>(DDS_RELIABILITY_QOS_POLICY_ID));
  EXPECT_EQ(wrong.matched_writers(), 0u);
}

}  // namespace
}  // namespace cimarl::ros2
