// Typed writers and readers of ROS 2 topics (topics.h: names and QoS profiles) on a cimarl
// participant (common/dds/participant.h: the loopback-bound configuration unless told).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include <dds/dds.h>

#include "common/dds/participant.h"
#include "ros2/messages.h"
#include "ros2/topics.h"

namespace cimarl::ros2 {

class TopicWriterBase {
 public:
  TopicWriterBase(const dds::Participant& participant, const std::string& topic,
                  const dds_topic_descriptor_t* type, QosProfile profile);
  ~TopicWriterBase();
  TopicWriterBase(const TopicWriterBase&) = delete;
  TopicWriterBase& operator=(const TopicWriterBase&) = delete;

  void write_untyped(const void* sample);  // throws DdsError naming the topic
  uint32_t matched_readers() const;
  // Waits (waitset) until at least `count` readers match; false on timeout.
  bool wait_for_readers(uint32_t count, std::chrono::nanoseconds timeout) const;
  // Waits until every matched reliable reader acknowledged what was written; false on timeout.
  bool wait_for_acks(std::chrono::nanoseconds timeout) const;
  const std::string& topic() const { return topic_name_; }
  dds_entity_t handle() const { return writer_; }

 private:
  std::string topic_name_;
  dds_entity_t participant_ = 0;
  dds_entity_t topic_ = 0;
  dds_entity_t writer_ = 0;
};

template <class T>
class TopicWriter : public TopicWriterBase {
 public:
  TopicWriter(const dds::Participant& participant, const std::string& topic, QosProfile profile)
      : TopicWriterBase(participant, topic, MessageTraits<T>::descriptor(), profile) {}
  void write(const T& sample) { write_untyped(&sample); }
};

class TopicReaderBase {
 public:
  TopicReaderBase(const dds::Participant& participant, const std::string& topic,
                  const dds_topic_descriptor_t* type, QosProfile profile);
  ~TopicReaderBase();
  TopicReaderBase(const TopicReaderBase&) = delete;
  TopicReaderBase& operator=(const TopicReaderBase&) = delete;

  uint32_t matched_writers() const;
  bool wait_for_writers(uint32_t count, std::chrono::nanoseconds timeout) const;
  const std::string& topic() const { return topic_name_; }
  dds_entity_t handle() const { return reader_; }
  // The read condition (data available), for a caller's waitset.
  dds_entity_t read_condition() const { return read_condition_; }

 protected:
  int32_t take_loaned();
  void return_loan(int32_t n);
  static constexpr int32_t kMaxTake = 16;
  void* samples_[kMaxTake] = {};
  dds_sample_info_t infos_[kMaxTake];

 private:
  std::string topic_name_;
  dds_entity_t participant_ = 0;
  dds_entity_t topic_ = 0;
  dds_entity_t reader_ = 0;
  dds_entity_t read_condition_ = 0;
};

template <class T>
class TopicReader : public TopicReaderBase {
 public:
  TopicReader(const dds::Participant& participant, const std::string& topic, QosProfile profile)
      : TopicReaderBase(participant, topic, MessageTraits<T>::descriptor(), profile) {}

  // Calls on_sample(const T&, const dds_sample_info_t&) for each valid sample available now
  // (a loan: copy what you keep); returns how many. Does not wait.
  template <class OnSample>
  size_t take(OnSample&& on_sample) {
    size_t delivered = 0;
    for (;;) {
      const int32_t n = take_loaned();
      try {
        for (int32_t i = 0; i < n; ++i) {
          if (!infos_[i].valid_data) continue;
          on_sample(*static_cast<const T*>(samples_[i]), infos_[i]);
          ++delivered;
        }
      } catch (...) {
        return_loan(n);
        throw;
      }
      return_loan(n);
      if (n < kMaxTake) return delivered;
    }
  }
};

}  // namespace cimarl::ros2
