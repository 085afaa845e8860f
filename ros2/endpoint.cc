#include "ros2/endpoint.h"

#include "common/dds/error.h"

namespace cimarl::ros2 {
namespace {

using dds::check_entity;
using dds::check_return;

// The topic with default topic QoS: a topic of one name is shared by every endpoint of the
// participant (e.g. a BEST_EFFORT and a RELIABLE reader), each with its own endpoint QoS.
dds_entity_t find_or_create_topic(dds_entity_t participant, const std::string& name,
                                  const dds_topic_descriptor_t* type) {
  return check_entity(dds_create_topic(participant, type, name.c_str(), nullptr, nullptr),
                      "creating topic " + name + " (" + type->m_typename + ")");
}

template <class Satisfied>
bool wait_matched(dds_entity_t participant, dds_entity_t entity, uint32_t status,
                  std::chrono::nanoseconds timeout, const std::string& doing,
                  Satisfied&& satisfied) {
  if (satisfied()) return true;
  const dds_entity_t waitset = check_entity(dds_create_waitset(participant), doing);
  const dds_time_t deadline = dds_time() + (timeout.count() < 0 ? 0 : timeout.count());
  bool ok = false;
  try {
    check_return(dds_set_status_mask(entity, status), doing);
    check_return(dds_waitset_attach(waitset, entity, entity), doing);
    while (!(ok = satisfied()) && dds_time() < deadline) {
      check_return(dds_waitset_wait_until(waitset, nullptr, 0, deadline), doing);
    }
  } catch (...) {
    dds_delete(waitset);
    throw;
  }
  dds_delete(waitset);
  return ok;
}

}  // namespace

TopicWriterBase::TopicWriterBase(const dds::Participant& participant, const std::string& topic,
                                 const dds_topic_descriptor_t* type, QosProfile profile)
    : topic_name_(topic), participant_(participant.handle()) {
  const QosPtr qos = make_qos(profile);
  topic_ = find_or_create_topic(participant_, topic, type);
  writer_ = dds_create_writer(participant_, topic_, qos.get(), nullptr);
  if (writer_ < 0) {
    const dds_return_t code = writer_;
    dds_delete(topic_);
    throw dds::DdsError("creating the writer of " + topic, code);
  }
}

TopicWriterBase::~TopicWriterBase() {
  dds_delete(writer_);
  dds_delete(topic_);
}

void TopicWriterBase::write_untyped(const void* sample) {
  check_return(dds_write(writer_, sample), "writing " + topic_name_);
}

uint32_t TopicWriterBase::matched_readers() const {
  dds_publication_matched_status_t st;
  check_return(dds_get_publication_matched_status(writer_, &st),
               "matched readers of " + topic_name_);
  return st.current_count;
}

bool TopicWriterBase::wait_for_readers(uint32_t count, std::chrono::nanoseconds timeout) const {
  return wait_matched(participant_, writer_, DDS_PUBLICATION_MATCHED_STATUS, timeout,
                      "waiting for readers of " + topic_name_,
                      [&] { return matched_readers() >= count; });
}

bool TopicWriterBase::wait_for_acks(std::chrono::nanoseconds timeout) const {
  const dds_return_t r = dds_wait_for_acks(writer_, timeout.count() < 0 ? 0 : timeout.count());
  if (r == DDS_RETCODE_TIMEOUT) return false;
  check_return(r, "waiting for acknowledgements on " + topic_name_);
  return true;
}

TopicReaderBase::TopicReaderBase(const dds::Participant& participant, const std::string& topic,
                                 const dds_topic_descriptor_t* type, QosProfile profile)
    : topic_name_(topic), participant_(participant.handle()) {
  const QosPtr qos = make_qos(profile);
  topic_ = find_or_create_topic(participant_, topic, type);
  reader_ = dds_create_reader(participant_, topic_, qos.get(), nullptr);
  if (reader_ < 0) {
    const dds_return_t code = reader_;
    dds_delete(topic_);
    throw dds::DdsError("creating the reader of " + topic, code);
  }
  read_condition_ = dds_create_readcondition(reader_, DDS_ANY_STATE);
  if (read_condition_ < 0) {
    const dds_return_t code = read_condition_;
    dds_delete(reader_);
    dds_delete(topic_);
    throw dds::DdsError("creating the read condition of " + topic, code);
  }
}

TopicReaderBase::~TopicReaderBase() {
  dds_delete(read_condition_);
  dds_delete(reader_);
  dds_delete(topic_);
}

int32_t TopicReaderBase::take_loaned() {
  for (auto& s : samples_) s = nullptr;
  const dds_return_t n = dds_take(reader_, samples_, infos_, kMaxTake, kMaxTake);
  return check_return(n, "taking from " + topic_name_);
}

void TopicReaderBase::return_loan(int32_t n) {
  if (n > 0) dds_return_loan(reader_, samples_, n);
}

uint32_t TopicReaderBase::matched_writers() const {
  dds_subscription_matched_status_t st;
  check_return(dds_get_subscription_matched_status(reader_, &st),
               "matched writers of " + topic_name_);
  return st.current_count;
}

bool TopicReaderBase::wait_for_writers(uint32_t count, std::chrono::nanoseconds timeout) const {
  return wait_matched(participant_, reader_, DDS_SUBSCRIPTION_MATCHED_STATUS, timeout,
                      "waiting for writers of " + topic_name_,
                      [&] { return matched_writers() >= count; });
}

}  // namespace cimarl::ros2
