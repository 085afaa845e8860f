// The sample requests replay has accepted and not yet served, bounded in all and per learner,
// served in turn across learners (docs/distributed.md, Integrity).
//
// Bounds: a learner with max_per_learner requests waiting is refused another. When all
// max_total places are taken, a request from a learner holding fewer than the learner that
// holds the most takes the place of that learner's newest request; otherwise it is refused.
// So a peer that floods requests under many learner ids cannot push out a learner that
// asks for what it needs (2-3 requests), and nothing depends on arrival timing but order.
// Service: the front request of one learner is served to its end, then the next learner
// (by id, cyclically) has its turn; with one learner this is first come, first served.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>

namespace cimarl {

struct PendingRequest {
  uint64_t request_id = 0;
  uint32_t learner_id = 0;
  uint32_t batch_size = 0;
  uint32_t n_batches = 0;
  uint32_t next_batch = 0;  // batches of it served so far
};

class RequestQueue {
 public:
  RequestQueue(size_t max_total, size_t max_per_learner);

  // Queues `request`; returns the number of requests refused by it: 0, or 1 (`request`
  // itself, or the request it displaced).
  int push(const PendingRequest& request);
  // The request to serve next (the front of the learner whose turn it is); null when empty.
  // Valid until the next push or pop_front.
  PendingRequest* front();
  // Removes front() (served to its end, or abandoned) and passes the turn on.
  void pop_front();

  bool empty() const { return size_ == 0; }
  size_t size() const { return size_; }  // requests waiting
  size_t learners() const { return queues_.size(); }
  size_t waiting_of(uint32_t learner_id) const;
  uint64_t pending_batches() const;  // batches still to serve
  size_t max_total() const { return max_total_; }
  size_t max_per_learner() const { return max_per_learner_; }

 private:
  // The queue of the learner whose turn it is (turn_ moves to it); queues_ must not be empty.
  std::map<uint32_t, std::deque<PendingRequest>>::iterator in_turn();

  size_t max_total_, max_per_learner_;
  std::map<uint32_t, std::deque<PendingRequest>> queues_;  // by learner id, each in arrival order
  size_t size_ = 0;
  uint32_t turn_ = 0;  // learner being served; the next one by id when it has nothing waiting
};

}  // namespace cimarl
