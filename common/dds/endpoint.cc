#include "common/dds/endpoint.h"

#include <cstring>
#include <string>

#include "common/dds/error.h"

namespace cimarl::dds {
namespace {

dds_duration_t to_dds_duration(std::chrono::nanoseconds d) {
  return d.count() < 0 ? 0 : static_cast<dds_duration_t>(d.count());
}

dds_entity_t create_topic(const Participant& participant, TopicKind kind,
                          const dds_topic_descriptor_t* type, const dds_qos_t* qos) {
  return check_entity(dds_create_topic(participant.handle(), type, topic_name(kind), qos, nullptr),
                      std::string("creating topic ") + topic_name(kind));
}

// Waits on a fresh waitset until `satisfied()` holds, woken by `status` changes of `entity`.
template <class Satisfied>
bool wait_for_status(dds_entity_t participant, dds_entity_t entity, uint32_t status,
                     std::chrono::nanoseconds timeout, const std::string& doing,
                     Satisfied&& satisfied) {
  if (satisfied()) return true;
  const dds_entity_t waitset = check_entity(dds_create_waitset(participant), doing);
  const dds_time_t deadline = dds_time() + to_dds_duration(timeout);
  bool ok = false;
  try {
    check_return(dds_set_status_mask(entity, status), doing);
    check_return(dds_waitset_attach(waitset, entity, entity), doing);
    while (!(ok = satisfied())) {
      const dds_return_t r = dds_waitset_wait_until(waitset, nullptr, 0, deadline);
      check_return(r, doing);
      if (r == 0 && dds_time() >= deadline) {
        ok = satisfied();
        break;
      }
    }
  } catch (...) {
    dds_delete(waitset);
    throw;
  }
  dds_delete(waitset);
  return ok;
}

}  // namespace

WriterBase::WriterBase(const Participant& participant, TopicKind kind,
                       const dds_topic_descriptor_t* type, const EndpointOptions& options)
    : kind_(kind) {
  options.validate();
  const QosPtr qos = make_qos(kind, options);
  topic_ = create_topic(participant, kind, type, qos.get());
  writer_ = dds_create_writer(participant.handle(), topic_, qos.get(), nullptr);
  if (writer_ < 0) {
    const dds_return_t code = writer_;
    dds_delete(topic_);
    throw DdsError(std::string("creating a writer of ") + topic_name(kind), code);
  }
}

WriterBase::~WriterBase() {
  dds_delete(writer_);
  dds_delete(topic_);
}

WriteResult WriterBase::write_untyped(const void* sample) {
  const dds_return_t r = dds_write(writer_, sample);
  if (r == DDS_RETCODE_TIMEOUT) {
    ++timeouts_;
    return WriteResult::kTimedOut;
  }
  check_return(r, std::string("writing to ") + topic_name(kind_));
  return WriteResult::kWritten;
}

bool WriterBase::write_untyped_retrying(const void* sample, int max_attempts) {
  for (int attempt = 0; attempt < max_attempts; ++attempt) {
    if (write_untyped(sample) == WriteResult::kWritten) return true;
  }
  return false;
}

uint32_t WriterBase::matched_readers() const {
  dds_publication_matched_status_t status;
  check_return(dds_get_publication_matched_status(writer_, &status),
               std::string("reading the match status of the writer of ") + topic_name(kind_));
  return status.current_count;
}

uint32_t WriterBase::total_matched_readers() const {
  dds_publication_matched_status_t status;
  check_return(dds_get_publication_matched_status(writer_, &status),
               std::string("reading the match status of the writer of ") + topic_name(kind_));
  return status.total_count;
}

bool WriterBase::wait_for_readers(uint32_t count, std::chrono::nanoseconds timeout) const {
  return wait_for_status(dds_get_participant(writer_), writer_, DDS_PUBLICATION_MATCHED_STATUS,
                         timeout, std::string("waiting for readers of ") + topic_name(kind_),
                         [&] { return matched_readers() >= count; });
}

bool WriterBase::wait_for_acks(std::chrono::nanoseconds timeout) const {
  const dds_return_t r = dds_wait_for_acks(writer_, to_dds_duration(timeout));
  if (r == DDS_RETCODE_TIMEOUT) return false;
  check_return(r, std::string("waiting for acknowledgements on ") + topic_name(kind_));
  return true;
}

ReaderBase::ReaderBase(const Participant& participant, TopicKind kind,
                       const dds_topic_descriptor_t* type, const EndpointOptions& options)
    : kind_(kind) {
  options.validate();
  samples_.assign(options.max_samples_per_take, nullptr);
  infos_.resize(options.max_samples_per_take);
  const QosPtr qos = make_qos(kind, options);
  const QosPtr reader_qos = make_reader_qos(kind, options);
  const std::string what = std::string(" of ") + topic_name(kind);
  topic_ = create_topic(participant, kind, type, qos.get());
  try {
    reader_ =
        check_entity(dds_create_reader(participant.handle(), topic_, reader_qos.get(), nullptr),
                     "creating a reader" + what);
    read_condition_ = check_entity(dds_create_readcondition(reader_, DDS_ANY_STATE),
                                   "creating a read condition" + what);
    waitset_ = check_entity(dds_create_waitset(participant.handle()), "creating a waitset" + what);
    check_return(dds_waitset_attach(waitset_, read_condition_, reader_),
                 "attaching the read condition" + what);
  } catch (...) {
    if (waitset_ > 0) dds_delete(waitset_);
    if (reader_ > 0) dds_delete(reader_);
    dds_delete(topic_);
    throw;
  }
}

ReaderBase::~ReaderBase() {
  dds_delete(waitset_);
  dds_delete(reader_);  // deletes the read condition too
  dds_delete(topic_);
}

bool ReaderBase::wait(std::chrono::nanoseconds timeout) {
  const dds_return_t r = dds_waitset_wait(waitset_, nullptr, 0, to_dds_duration(timeout));
  check_return(r, std::string("waiting for data on ") + topic_name(kind_));
  return r > 0;
}

int32_t ReaderBase::take_loaned() {
  samples_[0] = nullptr;  // null first pointer: Cyclone lends its own samples
  const dds_return_t n = dds_take(reader_, samples_.data(), infos_.data(), samples_.size(),
                                  static_cast<uint32_t>(samples_.size()));
  check_return(n, std::string("taking from ") + topic_name(kind_));
  return n;
}

void ReaderBase::return_loan(int32_t n) {
  if (n <= 0) return;
  check_return(dds_return_loan(reader_, samples_.data(), n),
               std::string("returning a loan to the reader of ") + topic_name(kind_));
}

uint32_t ReaderBase::matched_writers() const {
  dds_subscription_matched_status_t status;
  check_return(dds_get_subscription_matched_status(reader_, &status),
               std::string("reading the match status of the reader of ") + topic_name(kind_));
  return status.current_count;
}

bool ReaderBase::wait_for_writers(uint32_t count, std::chrono::nanoseconds timeout) const {
  return wait_for_status(dds_get_participant(reader_), reader_, DDS_SUBSCRIPTION_MATCHED_STATUS,
                         timeout, std::string("waiting for writers of ") + topic_name(kind_),
                         [&] { return matched_writers() >= count; });
}

namespace {

ParticipantGuid guid_of(const dds_builtintopic_endpoint_t& endpoint) {
  ParticipantGuid g;
  std::memcpy(g.data(), endpoint.participant_key.v, g.size());
  return g;
}

}  // namespace

std::optional<ParticipantGuid> writer_participant(const ReaderBase& reader,
                                                  dds_instance_handle_t publication) {
  dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader.handle(), publication);
  if (e == nullptr) return std::nullopt;
  const ParticipantGuid g = guid_of(*e);
  dds_builtintopic_free_endpoint(e);
  return g;
}

std::vector<ParticipantGuid> reader_participants(const WriterBase& writer) {
  std::vector<dds_instance_handle_t> handles(8);
  for (;;) {
    const dds_return_t n =
        dds_get_matched_subscriptions(writer.handle(), handles.data(), handles.size());
    check_return(n, std::string("listing the readers matched by the writer of ") +
                        topic_name(writer.kind()));
    if (static_cast<size_t>(n) <= handles.size()) {
      handles.resize(static_cast<size_t>(n));
      break;
    }
    handles.resize(static_cast<size_t>(n));  // more matched than room: again with room for all
  }
  std::vector<ParticipantGuid> out;
  out.reserve(handles.size());
  for (const dds_instance_handle_t h : handles) {
    dds_builtintopic_endpoint_t* e = dds_get_matched_subscription_data(writer.handle(), h);
    if (e == nullptr) continue;  // unmatched meanwhile
    out.push_back(guid_of(*e));
    dds_builtintopic_free_endpoint(e);
  }
  return out;
}

}  // namespace cimarl::dds
