#include "distributed/insert_budget_gate.h"

#include <algorithm>
#include <cstring>
#include <iterator>
#include <string>

namespace cimarl {
InsertBudgetGate::InsertBudgetGate(const dds::ReaderBase& status_reader,
                                   const dds::WriterBase& transitions_writer,
                                   dds::DropCounter& drops, double grace_s)
    : status_reader_(status_reader),
      transitions_writer_(transitions_writer),
      drops_(drops),
      grace_s_(grace_s) {}

bool InsertBudgetGate::from_replay(dds_instance_handle_t publication) const {
  const std::optional<dds::ParticipantGuid> writer =
      dds::writer_participant(status_reader_, publication);
  if (!writer) return false;
  const std::vector<dds::ParticipantGuid> readers = dds::reader_participants(transitions_writer_);
  return std::find(readers.begin(), readers.end(), *writer) != readers.end();
}

void InsertBudgetGate::trust(dds_instance_handle_t publication) {
  if (trusted_.size() < kMaxTrustedWriters) {
    trusted_.push_back(publication);
  } else {  // the oldest replay's writer is forgotten
    trusted_[next_trusted_] = publication;
    next_trusted_ = (next_trusted_ + 1) % kMaxTrustedWriters;
  }
}

void InsertBudgetGate::refuse(const Held& held, const char* why) {
  for (uint64_t i = 0; i < held.statuses; ++i) {
    drops_.count(dds::DropReason::kNotReplay, std::string("topic cimarl/status, role replay: ") +
                                                  why + "; its insert budget is not used");
  }
}

std::optional<uint64_t> InsertBudgetGate::offer(const cimarl_msg_Status& msg,
                                                const dds_sample_info_t& info, double now_s) {
  if (std::strcmp(msg.role, "replay") != 0) {
    if (msg.insert_budget != 0) {
      drops_.count(dds::DropReason::kNotReplay,
                   std::string("topic cimarl/status, role ") + msg.role + " instance " +
                       std::to_string(msg.instance_id) + ": an insert budget " +
                       std::to_string(msg.insert_budget) + " from a role other than replay");
    }
    return std::nullopt;
  }
  const dds_instance_handle_t publication = info.publication_handle;
  auto held = std::find_if(held_.begin(), held_.end(),
                           [&](const Held& h) { return h.publication == publication; });
  const bool trusted = std::find(trusted_.begin(), trusted_.end(), publication) != trusted_.end();
  if (trusted || from_replay(publication)) {
    if (!trusted) trust(publication);
    if (held != held_.end()) held_.erase(held);  // superseded by this one
    return msg.insert_budget;
  }
  if (held == held_.end()) {
    if (held_.size() == kMaxHeldWriters) {
      refuse(held_.front(), "more writers claim to be replay than are held for discovery");
      held_.erase(held_.begin());
    }
    held_.push_back(Held{publication, 0, now_s, 0});
    held = std::prev(held_.end());
  }
  held->budget = msg.insert_budget;
  ++held->statuses;
  readers_seen_ = transitions_writer_.total_matched_readers();
  return std::nullopt;
}

std::optional<uint64_t> InsertBudgetGate::recheck(double now_s) {
  if (held_.empty()) return std::nullopt;
  std::optional<uint64_t> budget;
  const uint32_t seen = transitions_writer_.total_matched_readers();
  const bool matched_more = seen != readers_seen_;
  readers_seen_ = seen;
  for (auto h = held_.begin(); h != held_.end();) {
    if (matched_more && from_replay(h->publication)) {
      trust(h->publication);
      budget = h->budget;
      h = held_.erase(h);
    } else if (now_s - h->since_s > grace_s_) {
      refuse(*h,
             "its writer's participant reads none of this worker's transitions (not the "
             "replay service it sends to)");
      h = held_.erase(h);
    } else {
      ++h;
    }
  }
  return budget;
}

}  // namespace cimarl
