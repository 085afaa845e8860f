// Topic names, types and QoS of the wire protocol (docs/dds.md, docs/spec/system.md).
//
// | topic                  | type            | QoS (writer and reader)                          |
// |------------------------|-----------------|--------------------------------------------------|
// | cimarl/transitions     | TransitionBatch | reliable, KEEP_ALL, volatile                     |
// | cimarl/sample_requests | SampleRequest   | reliable, KEEP_ALL, volatile                     |
// | cimarl/sample_batches  | SampleBatch     | reliable, KEEP_ALL, volatile                     |
// | cimarl/policy_weights  | PolicyWeights   | reliable, KEEP_LAST 1, TRANSIENT_LOCAL           |
// | cimarl/status          | Status          | reliable, KEEP_LAST status_depth per (role, id)  |
// | cimarl/insert_budget   | InsertBudget    | reliable, KEEP_LAST 1, TRANSIENT_LOCAL           |
// | cimarl/worker_progress | WorkerProgress  | reliable, KEEP_LAST 1 per (worker id, pid)       |
// Status is telemetry; insert_budget (written by replay) and worker_progress (by the workers)
// are control, each of one writing role.
// KEEP_ALL writers block up to max_blocking_time when readers lag, then report a timeout.
// Readers have resource limits (EndpointOptions): a KEEP_ALL reader holds at most
// reader_max_samples untaken samples (beyond, reliable writers wait: back pressure), a status
// or progress reader at most reader_max_instances instances.
// Names carry nothing machine-specific; runs sharing a domain are told apart by run_id.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>

#include <dds/dds.h>

#include "idl/cimarl.h"

namespace cimarl::dds {

enum class TopicKind {
  kTransitions,
  kSampleRequests,
  kSampleBatches,
  kPolicyWeights,
  kStatus,
  kInsertBudget,
  kWorkerProgress,
};

const char* topic_name(TopicKind kind);

// Endpoint settings; the defaults suit training.
struct EndpointOptions {
  std::chrono::milliseconds max_blocking_time{1000};  // KEEP_ALL and reliable writers
  int32_t status_depth = 4;                           // KEEP_LAST depth of the status topic
  uint32_t max_samples_per_take = 64;                 // loan array size of a reader
  // Reader resource limits: untaken samples of a KEEP_ALL topic, and instances of the status
  // topic (each holding status_depth samples). Peers cannot make a reader hold more.
  int32_t reader_max_samples = 4096;
  int32_t reader_max_instances = 1024;

  void validate() const;  // throws DdsError naming the field and value
};

struct QosDeleter {
  void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

// The QoS of `kind` (identical for topic, writer and reader so that they always match).
QosPtr make_qos(TopicKind kind, const EndpointOptions& options);
// make_qos and the reader's resource limits (not matched against writers: RxO does not apply).
QosPtr make_reader_qos(TopicKind kind, const EndpointOptions& options);

// C type -> topic. Specialised for each message type of idl/cimarl.idl.
template <class T>
struct TopicTraits;

template <>
struct TopicTraits<cimarl_msg_TransitionBatch> {
  static constexpr TopicKind kKind = TopicKind::kTransitions;
  static const dds_topic_descriptor_t* descriptor() { return &cimarl_msg_TransitionBatch_desc; }
};
template <>
struct TopicTraits<cimarl_msg_SampleRequest> {
  static constexpr TopicKind kKind = TopicKind::kSampleRequests;
  static const dds_topic_descriptor_t* descriptor() { return &cimarl_msg_SampleRequest_desc; }
};
template <>
struct TopicTraits<cimarl_msg_SampleBatch> {
  static constexpr TopicKind kKind = TopicKind::kSampleBatches;
  static const dds_topic_descriptor_t* descriptor() { return &cimarl_msg_SampleBatch_desc; }
};
template <>
struct TopicTraits<cimarl_msg_PolicyWeights> {
  static constexpr TopicKind kKind = TopicKind::kPolicyWeights;
  static const dds_topic_descriptor_t* descriptor() { return &cimarl_msg_PolicyWeights_desc; }
};
template <>
struct TopicTraits<cimarl_msg_Status> {
  static constexpr TopicKind kKind = TopicKind::kStatus;
  static const dds_topic_descriptor_t* descriptor() { return &cimarl_msg_Status_desc; }
};
template <>
struct TopicTraits<cimarl_msg_InsertBudget> {
  static constexpr TopicKind kKind = TopicKind::kInsertBudget;
  static const dds_topic_descriptor_t* descriptor() { return &cimarl_msg_InsertBudget_desc; }
};
template <>
struct TopicTraits<cimarl_msg_WorkerProgress> {
  static constexpr TopicKind kKind = TopicKind::kWorkerProgress;
  static const dds_topic_descriptor_t* descriptor() { return &cimarl_msg_WorkerProgress_desc; }
};

}  // namespace cimarl::dds
