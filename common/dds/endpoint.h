// Typed writers and readers over the idlc-generated types, with the QoS of topics.h.
//
// Writing: fill a message whose sequences point at your own memory (_release = false, see
// messages.h: borrow_sequence); nothing is copied before serialisation.
// Reading: take() hands out loaned samples; they are valid only inside the callback.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <dds/dds.h>

#include "common/dds/participant.h"
#include "common/dds/topics.h"

namespace cimarl::dds {

enum class WriteResult { kWritten, kTimedOut };

// Untyped part of a writer: topic, writer, matching and the timeout count.
class WriterBase {
 public:
  WriterBase(const Participant& participant, TopicKind kind, const dds_topic_descriptor_t* type,
             const EndpointOptions& options);
  ~WriterBase();
  WriterBase(const WriterBase&) = delete;
  WriterBase& operator=(const WriterBase&) = delete;

  // kTimedOut when readers did not make room within max_blocking_time (KEEP_ALL back
  // pressure; the sample was not sent and is counted); throws DdsError on any other failure.
  WriteResult write_untyped(const void* sample);
  // Retries timed-out writes up to `max_attempts` times; false if every attempt timed out.
  bool write_untyped_retrying(const void* sample, int max_attempts);

  uint64_t timeouts() const { return timeouts_; }  // timed-out attempts so far
  uint32_t matched_readers() const;
  uint32_t total_matched_readers() const;  // ever matched (grows when a reader appears)
  // Waits (on a waitset, no spinning) until at least `count` readers match; false on timeout.
  bool wait_for_readers(uint32_t count, std::chrono::nanoseconds timeout) const;
  // Waits until every matched reader acknowledged everything written; false on timeout.
  bool wait_for_acks(std::chrono::nanoseconds timeout) const;

  dds_entity_t handle() const { return writer_; }
  TopicKind kind() const { return kind_; }

 private:
  TopicKind kind_;
  dds_entity_t topic_ = 0;
  dds_entity_t writer_ = 0;
  uint64_t timeouts_ = 0;
};

template <class T>
class Writer : public WriterBase {
 public:
  explicit Writer(const Participant& participant, const EndpointOptions& options = {})
      : WriterBase(participant, TopicTraits<T>::kKind, TopicTraits<T>::descriptor(), options) {}

  WriteResult write(const T& sample) { return write_untyped(&sample); }
  bool write_retrying(const T& sample, int max_attempts) {
    return write_untyped_retrying(&sample, max_attempts);
  }
};

// Untyped part of a reader: topic, reader, read condition and waitset, loan arrays.
class ReaderBase {
 public:
  ReaderBase(const Participant& participant, TopicKind kind, const dds_topic_descriptor_t* type,
             const EndpointOptions& options);
  ~ReaderBase();
  ReaderBase(const ReaderBase&) = delete;
  ReaderBase& operator=(const ReaderBase&) = delete;

  // Waits until a sample is available; false on timeout.
  bool wait(std::chrono::nanoseconds timeout);
  uint32_t matched_writers() const;
  bool wait_for_writers(uint32_t count, std::chrono::nanoseconds timeout) const;

  dds_entity_t handle() const { return reader_; }
  TopicKind kind() const { return kind_; }

 protected:
  // Takes up to max_samples_per_take samples on loan into samples_/infos_; returns how many.
  int32_t take_loaned();
  void return_loan(int32_t n);

  std::vector<void*> samples_;
  std::vector<dds_sample_info_t> infos_;

 private:
  TopicKind kind_;
  dds_entity_t topic_ = 0;
  dds_entity_t reader_ = 0;
  dds_entity_t read_condition_ = 0;
  dds_entity_t waitset_ = 0;
};

template <class T>
class Reader : public ReaderBase {
 public:
  explicit Reader(const Participant& participant, const EndpointOptions& options = {})
      : ReaderBase(participant, TopicTraits<T>::kKind, TopicTraits<T>::descriptor(), options) {}

  // Takes what is available (at most max_samples_per_take) and calls on_sample(const T&) for
  // each sample with data (or on_sample(const T&, const dds_sample_info_t&), with its source
  // timestamp and publication_handle: the writer that sent it); returns the number of such
  // samples. The reference is a loan: copy what you keep. Does not wait.
  template <class OnSample>
  size_t take(OnSample&& on_sample) {
    const int32_t n = take_loaned();
    size_t delivered = 0;
    try {
      for (int32_t i = 0; i < n; ++i) {
        if (!infos_[i].valid_data) continue;  // dispose / unregister notifications
        if constexpr (std::is_invocable_v<OnSample, const T&, const dds_sample_info_t&>) {
          on_sample(*static_cast<const T*>(samples_[i]), infos_[i]);
        } else {
          on_sample(*static_cast<const T*>(samples_[i]));
        }
        ++delivered;
      }
    } catch (...) {
      return_loan(n);
      throw;
    }
    return_loan(n);
    return delivered;
  }

  // Waits up to `timeout` for data, then take(); returns 0 on timeout.
  template <class OnSample>
  size_t take_wait(OnSample&& on_sample, std::chrono::nanoseconds timeout) {
    if (!wait(timeout)) return 0;
    return take(on_sample);
  }
};

// Who a matched endpoint belongs to: the GUID of its participant (DDS discovery data, which a
// peer cannot set for another participant's endpoints).
using ParticipantGuid = std::array<uint8_t, 16>;
// The participant of the writer `publication` (a sample's info.publication_handle) matched by
// `reader`; nullopt if it is not (or no longer) matched.
std::optional<ParticipantGuid> writer_participant(const ReaderBase& reader,
                                                  dds_instance_handle_t publication);
// The participants of the readers `writer` is matched with now.
std::vector<ParticipantGuid> reader_participants(const WriterBase& writer);

}  // namespace cimarl::dds
