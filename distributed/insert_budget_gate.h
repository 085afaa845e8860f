// Which Status may set a worker's insert budget: only one written by the replay service this
// worker sends its transitions to, told by DDS discovery, not by what the message says. The
// Status writer's participant must have a reader matched with this worker's transitions
// writer (under --secure only the replay role may read cimarl/transitions, so a member of
// another role cannot pass). The role field alone would not do: any participant of the run
// can write role "replay" with any instance id.
//
// Discovery announces a participant's readers and writers separately, so the replay's first
// Status can arrive before its transitions reader matched: such a Status is held (the latest
// per writer, for at most kMaxHeldWriters writers) for up to `grace` and applied once the
// match shows; if it does not within the grace, every Status held of that writer is refused
// and counted as not_replay (so is a writer's when more writers are held). A Status of
// another role that carries a budget is refused at once.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "common/dds/endpoint.h"
#include "common/dds/validation.h"
#include "idl/cimarl.h"

namespace cimarl {

class InsertBudgetGate {
 public:
  // `status_reader` and `transitions_writer` are the worker's; refusals go into `drops`.
  InsertBudgetGate(const dds::ReaderBase& status_reader, const dds::WriterBase& transitions_writer,
                   dds::DropCounter& drops, double grace_s);

  // A validated Status and the info of its sample; returns the insert budget to use now, if it
  // is the replay's (or a held one that has just been verified).
  std::optional<uint64_t> offer(const cimarl_msg_Status& msg, const dds_sample_info_t& info,
                                double now_s);
  // Re-checks the held Status when the transitions writer matched another reader, and
  // refuses it once the grace has passed; returns its budget if it is now verified.
  std::optional<uint64_t> recheck(double now_s);

  static constexpr size_t kMaxHeldWriters = 4;
  static constexpr size_t kMaxTrustedWriters = 8;  // a restarted replay has a new writer

  bool holding() const { return !held_.empty(); }
  size_t trusted_writers() const { return trusted_.size(); }

 private:
  struct Held {
    dds_instance_handle_t publication = 0;
    uint64_t budget = 0;
    double since_s = 0;
    uint64_t statuses = 0;  // held from this writer, refused together if it is not the replay's
  };
  bool from_replay(dds_instance_handle_t publication) const;
  void trust(dds_instance_handle_t publication);
  void refuse(const Held& held, const char* why);

  const dds::ReaderBase& status_reader_;
  const dds::WriterBase& transitions_writer_;
  dds::DropCounter& drops_;
  double grace_s_;
  std::vector<dds_instance_handle_t> trusted_;  // verified status writers (a few: one per replay)
  size_t next_trusted_ = 0;
  std::vector<Held> held_;     // oldest first
  uint32_t readers_seen_ = 0;  // total readers the transitions writer had matched at the last check
};

}  // namespace cimarl
