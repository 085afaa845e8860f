#include "common/dds/topics.h"

#include <string>

#include "common/dds/error.h"

namespace cimarl::dds {

const char* topic_name(TopicKind kind) {
  switch (kind) {
    case TopicKind::kTransitions:
      return "cimarl/transitions";
    case TopicKind::kSampleRequests:
      return "cimarl/sample_requests";
    case TopicKind::kSampleBatches:
      return "cimarl/sample_batches";
    case TopicKind::kPolicyWeights:
      return "cimarl/policy_weights";
    case TopicKind::kStatus:
      return "cimarl/status";
    case TopicKind::kInsertBudget:
      return "cimarl/insert_budget";
    case TopicKind::kWorkerProgress:
      return "cimarl/worker_progress";
  }
  return "cimarl/unknown";
}

void EndpointOptions::validate() const {
  if (max_blocking_time.count() <= 0) {
    throw DdsError("max_blocking_time must be > 0 ms, got " +
                   std::to_string(max_blocking_time.count()));
  }
  if (status_depth < 1 || status_depth > 1000) {
    throw DdsError("status_depth must be in 1..1000, got " + std::to_string(status_depth));
  }
  if (max_samples_per_take < 1 || max_samples_per_take > 4096) {
    throw DdsError("max_samples_per_take must be in 1..4096, got " +
                   std::to_string(max_samples_per_take));
  }
  if (reader_max_samples < 1) {
    throw DdsError("reader_max_samples must be >= 1, got " + std::to_string(reader_max_samples));
  }
  if (reader_max_instances < 1 || reader_max_instances > (1 << 20)) {
    throw DdsError("reader_max_instances must be in 1..1048576, got " +
                   std::to_string(reader_max_instances));
  }
}

QosPtr make_qos(TopicKind kind, const EndpointOptions& options) {
  QosPtr qos(dds_create_qos());
  if (!qos) throw DdsError("creating a QoS object", DDS_RETCODE_OUT_OF_RESOURCES);
  const dds_duration_t blocking = DDS_MSECS(options.max_blocking_time.count());
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, blocking);
  switch (kind) {
    case TopicKind::kTransitions:
    case TopicKind::kSampleRequests:
    case TopicKind::kSampleBatches:
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
      dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
      break;
    case TopicKind::kPolicyWeights:
    case TopicKind::kInsertBudget:  // the latest value; a worker that joins gets it at once
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(qos.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
    case TopicKind::kWorkerProgress:  // the latest per worker process
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
      break;
    case TopicKind::kStatus:
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, options.status_depth);
      dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
      break;
  }
  return qos;
}

QosPtr make_reader_qos(TopicKind kind, const EndpointOptions& options) {
  QosPtr qos = make_qos(kind, options);
  switch (kind) {
    case TopicKind::kTransitions:
    case TopicKind::kSampleRequests:
    case TopicKind::kSampleBatches:  // keyless: one instance
      dds_qset_resource_limits(qos.get(), options.reader_max_samples, DDS_LENGTH_UNLIMITED,
                               options.reader_max_samples);
      break;
    case TopicKind::kStatus:
      dds_qset_resource_limits(qos.get(), options.reader_max_instances * options.status_depth,
                               options.reader_max_instances, options.status_depth);
      break;
    case TopicKind::kWorkerProgress:
      dds_qset_resource_limits(qos.get(), options.reader_max_instances,
                               options.reader_max_instances, 1);
      break;
    case TopicKind::kPolicyWeights:  // keyless KEEP_LAST 1: one sample
    case TopicKind::kInsertBudget:
      break;
  }
  return qos;
}

}  // namespace cimarl::dds
