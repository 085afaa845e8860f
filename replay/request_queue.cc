#include "replay/request_queue.h"

#include <iterator>
#include <stdexcept>
#include <string>

namespace cimarl {

RequestQueue::RequestQueue(size_t max_total, size_t max_per_learner)
    : max_total_(max_total), max_per_learner_(max_per_learner) {
  if (max_per_learner_ < 1 || max_per_learner_ > max_total_) {
    throw std::invalid_argument("RequestQueue: max_per_learner must be in 1..max_total (" +
                                std::to_string(max_total_) + "), got " +
                                std::to_string(max_per_learner_));
  }
}

int RequestQueue::push(const PendingRequest& request) {
  const size_t mine = waiting_of(request.learner_id);
  if (mine >= max_per_learner_) return 1;
  int refused = 0;
  if (size_ >= max_total_) {
    // The learner holding the most (the lowest id of those holding as many) gives up its
    // newest request, if it holds more than this one's learner.
    auto most = queues_.end();
    for (auto q = queues_.begin(); q != queues_.end(); ++q) {
      if (most == queues_.end() || q->second.size() > most->second.size()) most = q;
    }
    if (most == queues_.end() || most->second.size() <= mine) return 1;
    most->second.pop_back();
    --size_;
    if (most->second.empty()) queues_.erase(most);
    refused = 1;
  }
  queues_[request.learner_id].push_back(request);
  ++size_;
  return refused;
}

std::map<uint32_t, std::deque<PendingRequest>>::iterator RequestQueue::in_turn() {
  auto it = queues_.lower_bound(turn_);  // the learner in turn, or the next one by id
  if (it == queues_.end()) it = queues_.begin();
  turn_ = it->first;
  return it;
}

PendingRequest* RequestQueue::front() {
  if (queues_.empty()) return nullptr;
  return &in_turn()->second.front();
}

void RequestQueue::pop_front() {
  if (queues_.empty()) return;
  const auto it = in_turn();
  it->second.pop_front();
  --size_;
  const auto next = std::next(it);
  const uint32_t next_turn = next != queues_.end() ? next->first : queues_.begin()->first;
  if (it->second.empty()) queues_.erase(it);
  turn_ = next_turn;
}

size_t RequestQueue::waiting_of(uint32_t learner_id) const {
  const auto it = queues_.find(learner_id);
  return it == queues_.end() ? 0 : it->second.size();
}

uint64_t RequestQueue::pending_batches() const {
  uint64_t n = 0;
  for (const auto& [learner, requests] : queues_) {
    for (const PendingRequest& r : requests) n += r.n_batches - r.next_batch;
  }
  return n;
}

}  // namespace cimarl
