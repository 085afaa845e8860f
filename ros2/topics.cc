#include "ros2/topics.h"

#include <cctype>
#include <stdexcept>

#include "common/dds/error.h"

namespace cimarl::ros2 {

QosPtr make_qos(QosProfile profile) {
  QosPtr qos(dds_create_qos());
  if (!qos) throw dds::DdsError("creating a QoS object", DDS_RETCODE_OUT_OF_RESOURCES);
  switch (profile) {
    case QosProfile::kSensorData:
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 5);
      break;
    case QosProfile::kDefault:
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 10);
      break;
    case QosProfile::kTf:
      dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 100);
      break;
  }
  dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(qos.get(), 1, &xcdr1);
  return qos;
}

const char* profile_name(QosProfile profile) {
  switch (profile) {
    case QosProfile::kSensorData:
      return "sensor data (BEST_EFFORT, KEEP_LAST 5, VOLATILE)";
    case QosProfile::kDefault:
      return "default (RELIABLE, KEEP_LAST 10, VOLATILE)";
    case QosProfile::kTf:
      return "tf (RELIABLE, KEEP_LAST 100, VOLATILE)";
  }
  return "unknown";
}

void check_name(const std::string& what, const std::string& value) {
  const auto bad = [&](const std::string& why) {
    throw std::invalid_argument(what + " '" + value + "': " + why);
  };
  if (value.empty()) bad("empty");
  if (value.front() == '/' || value.back() == '/') bad("starts or ends with '/'");
  if (std::isdigit(static_cast<unsigned char>(value.front()))) bad("starts with a digit");
  for (size_t i = 0; i < value.size(); ++i) {
    const char c = value[i];
    if (c == '/') {
      if (value[i + 1] == '/') bad("has '//'");
      if (std::isdigit(static_cast<unsigned char>(value[i + 1]))) bad("a part starts with a digit");
      continue;
    }
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') {
      bad("only letters, digits, '_' and '/' are allowed in ROS 2 names");
    }
  }
}

std::string topic_name(const std::string& ns, const std::string& name) {
  check_name("topic name", name);
  if (ns.empty()) return "rt/" + name;
  check_name("namespace", ns);
  return "rt/" + ns + "/" + name;
}

}  // namespace cimarl::ros2
