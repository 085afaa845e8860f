// The ROS 2 wire types (idl/ros2/ros2.idl) against an independent ROS 2 CDR codec: every
// message type's bytes as Cyclone writes them decode with Foxglove's ROS 2 codec
// (@foxglove/rosmsg2-serialization, definitions of @foxglove/rosmsg-msgs-common) to the same
// field values, and Foxglove's bytes decode in ours. Our serialize() is what Cyclone puts
// in a DATA submessage (compared with the bytes a reader takes from a writer). Type and
// topic names as rmw_cyclonedds_cpp forms them.
#include <dds/ddsi/ddsi_serdata.h>
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/participant.h"
#include "ros2/cdr.h"
#include "ros2/endpoint.h"
#include "ros2/messages.h"
#include "ros2/topics.h"
#include "tests/ros2/node_codec.h"
#include "tests/ros2/ros2_json.h"
#include "tests/support/test_domains.h"

namespace cimarl::ros2 {
namespace {

using nlohmann::json;
using testing::from_hex;
using testing::to_hex;

// The bytes a reader takes (dds_takecdr) for `sample` written on a local topic.
std::vector<uint8_t> bytes_on_the_wire(const dds::Participant& participant,
                                       const dds_topic_descriptor_t* type, const void* sample) {
  std::string name = std::string("cimarl_wire_test/") + type->m_typename;
  for (char& ch : name) ch = ch == ':' ? '_' : ch;  // "::" is not allowed in a topic name
  const QosPtr qos = make_qos(QosProfile::kDefault);
  const dds_entity_t topic =
      dds_create_topic(participant.handle(), type, name.c_str(), qos.get(), nullptr);
  EXPECT_GT(topic, 0) << name;
  const dds_entity_t reader = dds_create_reader(participant.handle(), topic, qos.get(), nullptr);
  const dds_entity_t writer = dds_create_writer(participant.handle(), topic, qos.get(), nullptr);
  EXPECT_GT(reader, 0);
  EXPECT_GT(writer, 0);
  EXPECT_EQ(dds_write(writer, sample), DDS_RETCODE_OK);
  std::vector<uint8_t> bytes;
  struct ddsi_serdata* sd = nullptr;
  dds_sample_info_t info;
  // Local delivery is synchronous; the loop only bounds a surprise.
  for (int attempt = 0; attempt < 500 && bytes.empty(); ++attempt) {
    if (dds_takecdr(reader, &sd, 1, &info, DDS_ANY_STATE) == 1) {
      bytes.resize(ddsi_serdata_size(sd));
      ddsi_serdata_to_ser(sd, 0, bytes.size(), bytes.data());
      ddsi_serdata_unref(sd);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  dds_delete(writer);
  dds_delete(reader);
  dds_delete(topic);
  return bytes;
}

struct TypeCase {
  std::string ros_name;
  const dds_topic_descriptor_t* descriptor;
  std::function<json(const std::vector<uint8_t>&)> decode;  // our codec
  std::function<std::vector<uint8_t>(const json&)> encode;  // our codec
  std::function<std::vector<uint8_t>(const dds::Participant&, const json&)> wire;
};

template <class T>
TypeCase type_case() {
  TypeCase c;
  c.ros_name = MessageTraits<T>::kRosName;
  c.descriptor = MessageTraits<T>::descriptor();
  c.decode = [](const std::vector<uint8_t>& bytes) {
    OwnedSample<T> sample;
    sample.read(bytes);
    return json(sample.get());
  };
  c.encode = [](const json& value) {
    OwnedSample<T> sample;
    value.get_to(sample.get());
    return serialize(sample.get());
  };
  c.wire = [](const dds::Participant& participant, const json& value) {
    OwnedSample<T> sample;
    value.get_to(sample.get());
    return bytes_on_the_wire(participant, MessageTraits<T>::descriptor(), &sample.get());
  };
  return c;
}

const std::vector<TypeCase>& all_types() {
  static const std::vector<TypeCase> kTypes = {
      type_case<builtin_interfaces_msg_dds__Time_>(),
      type_case<builtin_interfaces_msg_dds__Duration_>(),
      type_case<std_msgs_msg_dds__Header_>(),
      type_case<std_msgs_msg_dds__ColorRGBA_>(),
      type_case<geometry_msgs_msg_dds__Vector3_>(),
      type_case<geometry_msgs_msg_dds__Point_>(),
      type_case<geometry_msgs_msg_dds__Quaternion_>(),
      type_case<geometry_msgs_msg_dds__Pose_>(),
      type_case<geometry_msgs_msg_dds__PoseStamped_>(),
      type_case<geometry_msgs_msg_dds__PoseWithCovariance_>(),
      type_case<geometry_msgs_msg_dds__Twist_>(),
      type_case<geometry_msgs_msg_dds__TwistStamped_>(),
      type_case<geometry_msgs_msg_dds__TwistWithCovariance_>(),
      type_case<geometry_msgs_msg_dds__Transform_>(),
      type_case<geometry_msgs_msg_dds__TransformStamped_>(),
      type_case<nav_msgs_msg_dds__Odometry_>(),
      type_case<sensor_msgs_msg_dds__LaserScan_>(),
      type_case<sensor_msgs_msg_dds__CompressedImage_>(),
      type_case<tf2_msgs_msg_dds__TFMessage_>(),
      type_case<visualization_msgs_msg_dds__UVCoordinate_>(),
      type_case<visualization_msgs_msg_dds__MeshFile_>(),
      type_case<visualization_msgs_msg_dds__Marker_>(),
      type_case<visualization_msgs_msg_dds__MarkerArray_>(),
  };
  return kTypes;
}

const TypeCase& find_type(const std::string& ros_name) {
  for (const TypeCase& c : all_types()) {
    if (c.ros_name == ros_name) return c;
  }
  throw std::runtime_error("no type " + ros_name);
}

// Foxglove's cases (values and its bytes) of every type, generated once per process.
class Ros2Wire : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    missing_ = testing::node_missing();
    if (!missing_.empty()) return;
    dir_ = testing::temp_dir("wire");
    std::string types;
    for (const TypeCase& c : all_types()) types += " " + c.ros_name;
    const auto r = testing::run_node("ros2_codec.js", "gen " + dir_ + "/foxglove.json" + types);
    gen_output_ = r.output;
    if (r.exit_code == 0) cases_ = testing::read_json(dir_ + "/foxglove.json").at("cases");
  }
  static void TearDownTestSuite() {
    if (!dir_.empty()) std::system(("rm -rf " + dir_).c_str());
  }
  void SetUp() override {
    ASSERT_EQ(missing_, "");
    ASSERT_EQ(cases_.size(), 2 * all_types().size()) << gen_output_;
  }

  static std::string missing_, dir_, gen_output_;
  static json cases_;
};
std::string Ros2Wire::missing_, Ros2Wire::dir_, Ros2Wire::gen_output_;
json Ros2Wire::cases_;

TEST_F(Ros2Wire, TypeNamesAreThoseOfRmwCyclonedds) {
  for (const TypeCase& c : all_types()) {
    EXPECT_EQ(std::string(c.descriptor->m_typename), dds_type_name(c.ros_name));
  }
  EXPECT_EQ(dds_type_name("geometry_msgs/msg/Twist"), "geometry_msgs::msg::dds_::Twist_");
  EXPECT_EQ(dds_type_name("sensor_msgs/msg/LaserScan"), "sensor_msgs::msg::dds_::LaserScan_");
  EXPECT_EQ(short_type_name("nav_msgs/msg/Odometry"), "nav_msgs/Odometry");
  EXPECT_THROW(dds_type_name("geometry_msgs/Twist"), std::invalid_argument);
  EXPECT_THROW(dds_type_name("/msg/Twist"), std::invalid_argument);
  // Keyless: one instance per topic, as ROS 2 topics are.
  for (const TypeCase& c : all_types()) EXPECT_EQ(c.descriptor->m_nkeys, 0u) << c.ros_name;
}

TEST_F(Ros2Wire, TopicNamesHaveTheRtPrefix) {
  EXPECT_EQ(topic_name("tb3_0", "scan"), "rt/tb3_0/scan");
  EXPECT_EQ(topic_name("tb3_1", "cmd_vel"), "rt/tb3_1/cmd_vel");
  EXPECT_EQ(topic_name("", "tf"), "rt/tf");
  EXPECT_EQ(topic_name("fleet/tb3_2", "odom"), "rt/fleet/tb3_2/odom");
  EXPECT_THROW(topic_name("tb3 0", "scan"), std::invalid_argument);
  EXPECT_THROW(topic_name("/tb3_0", "scan"), std::invalid_argument);
  EXPECT_THROW(topic_name("tb3_0/", "scan"), std::invalid_argument);
  EXPECT_THROW(topic_name("0tb3", "scan"), std::invalid_argument);
  EXPECT_THROW(topic_name("tb3_0", ""), std::invalid_argument);
  try {
    topic_name("tb3-0", "scan");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("namespace 'tb3-0'"), std::string::npos) << e.what();
  }
}

TEST_F(Ros2Wire, ForeignBytesDecodeInOursToTheSameValues) {
  for (const json& c : cases_) {
    const TypeCase& type = find_type(c.at("type"));
    const json got = type.decode(from_hex(c.at("hex")));
    EXPECT_EQ(got, c.at("value")) << type.ros_name << " filled=" << c.at("filled")
                                  << "\n ours: " << got.dump()
                                  << "\n want: " << c.at("value").dump();
  }
}

TEST_F(Ros2Wire, OurBytesDecodeInTheForeignCodecToTheSameValues) {
  json ours = json::array();
  for (const json& c : cases_) {
    const TypeCase& type = find_type(c.at("type"));
    json out = c;
    out["hex"] = to_hex(type.encode(c.at("value")));
    ours.push_back(out);
  }
  const std::string file = dir_ + "/ours.json";
  std::ofstream(file) << json{{"cases", ours}}.dump();
  const auto r = testing::run_node("ros2_codec.js", "check " + file);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(std::to_string(ours.size()) + " of " + std::to_string(ours.size())),
            std::string::npos)
      << r.output;
}

TEST_F(Ros2Wire, SerializeGivesTheBytesCycloneSends) {
  dds::ParticipantOptions options;
  options.domain_id = test_support::test_domain(1);
  const dds::Participant participant(options);
  for (const json& c : cases_) {
    const TypeCase& type = find_type(c.at("type"));
    const std::vector<uint8_t> wire = type.wire(participant, c.at("value"));
    ASSERT_FALSE(wire.empty()) << type.ros_name;
    EXPECT_EQ(to_hex(wire), to_hex(type.encode(c.at("value")))) << type.ros_name;
    // Plain CDR, little endian (XCDR1): what ROS 2 readers take.
    EXPECT_EQ(wire[0], 0x00);
    EXPECT_EQ(wire[1], 0x01) << type.ros_name;
  }
}

TEST(Ros2Cdr, MalformedBytesAreRefusedNamingTheType) {
  const std::vector<uint8_t> twist = serialize(geometry_msgs_msg_dds__Twist_{});
  OwnedSample<geometry_msgs_msg_dds__Twist_> sample;
  const std::vector<uint8_t> cut(twist.begin(), twist.end() - 8);
  try {
    sample.read(cut);
    FAIL() << "a truncated Twist was read";
  } catch (const CdrError& e) {
    EXPECT_NE(std::string(e.what()).find("geometry_msgs::msg::dds_::Twist_"), std::string::npos);
  }
  std::vector<uint8_t> xcdr2 = twist;
  xcdr2[1] = 0x07;  // CDR2_LE
  EXPECT_THROW(sample.read(xcdr2), CdrError);
  EXPECT_THROW(sample.read(twist.data(), 3), CdrError);
  // A sequence length beyond the buffer.
  OwnedSample<sensor_msgs_msg_dds__LaserScan_> scan;
  std::vector<uint8_t> bytes = serialize(sensor_msgs_msg_dds__LaserScan_{});
  bytes[bytes.size() - 8] = 0xff;
  EXPECT_THROW(scan.read(bytes), CdrError);
}

TEST(Ros2Cdr, BigEndianBytesAreRead) {
  // geometry_msgs/Vector3 {1, 2, 3} as a big-endian writer sends it.
  std::vector<uint8_t> be = {0x00, 0x00, 0x00, 0x00};
  for (double v : {1.0, 2.0, 3.0}) {
    uint64_t bits;
    std::memcpy(&bits, &v, 8);
    for (int k = 7; k >= 0; --k) be.push_back(static_cast<uint8_t>(bits >> (8 * k)));
  }
  OwnedSample<geometry_msgs_msg_dds__Vector3_> v;
  v.read(be);
  EXPECT_EQ(v.get().x, 1.0);
  EXPECT_EQ(v.get().y, 2.0);
  EXPECT_EQ(v.get().z, 3.0);
}

}  // namespace
}  // namespace cimarl::ros2
