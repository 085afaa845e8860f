// ROS 2 messages as CDR bytes: what Cyclone puts in a DATA submessage for the types of
// idl/ros2/ (a 4-byte encapsulation header, CDR_LE or CDR_BE, then XCDR1), produced and
// read by Cyclone's own serializer (dds_stream_write / dds_stream_read over the type's ops).
// Used for MCAP recordings (message encoding "cdr") and by the layout tests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <dds/dds.h>

#include "ros2/messages.h"

namespace cimarl::ros2 {

class CdrError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Header + little-endian XCDR1 body of `sample` (a C sample of `type`).
std::vector<uint8_t> serialize(const dds_topic_descriptor_t* type, const void* sample);

// Reads CDR bytes (either byte order) into `sample`, which must be zero-initialised or a
// sample this function filled before (its sequences are reused or reallocated); free it
// with dds_sample_free(sample, type, DDS_FREE_CONTENTS). Throws CdrError naming the type
// on a wrong header, an XCDR2 encapsulation, or a body that does not fit the type.
void deserialize(const dds_topic_descriptor_t* type, const uint8_t* data, size_t size,
                 void* sample);

template <class T>
std::vector<uint8_t> serialize(const T& sample) {
  return serialize(MessageTraits<T>::descriptor(), &sample);
}

// A C sample that owns what deserialize allocated.
template <class T>
class OwnedSample {
 public:
  OwnedSample() = default;
  ~OwnedSample() { dds_sample_free(&sample_, MessageTraits<T>::descriptor(), DDS_FREE_CONTENTS); }
  OwnedSample(const OwnedSample&) = delete;
  OwnedSample& operator=(const OwnedSample&) = delete;

  void read(const uint8_t* data, size_t size) {
    deserialize(MessageTraits<T>::descriptor(), data, size, &sample_);
  }
  void read(const std::vector<uint8_t>& bytes) { read(bytes.data(), bytes.size()); }
  T& get() { return sample_; }
  const T& get() const { return sample_; }

 private:
  T sample_{};
};

}  // namespace cimarl::ros2
