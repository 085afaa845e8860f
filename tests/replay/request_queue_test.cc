// Replay's bounded queue of sample requests: limits per learner and in all, the place a
// learner that holds fewer takes from the one that holds the most, service in turn.
#include "replay/request_queue.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace cimarl {
namespace {

PendingRequest request(uint32_t learner, uint64_t id, uint32_t n_batches = 3) {
  return PendingRequest{id, learner, 64, n_batches, 0};
}

// Serves every request to its end; returns (learner, request id) in the order served.
std::vector<std::pair<uint32_t, uint64_t>> drain(RequestQueue& q) {
  std::vector<std::pair<uint32_t, uint64_t>> order;
  while (PendingRequest* r = q.front()) {
    order.emplace_back(r->learner_id, r->request_id);
    q.pop_front();
  }
  return order;
}

TEST(RequestQueue, OneLearnerIsServedFirstComeFirstServed) {
  RequestQueue q(8, 4);
  for (uint64_t id = 1; id <= 3; ++id) EXPECT_EQ(q.push(request(5, id)), 0);
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.pending_batches(), 9u);
  q.front()->next_batch = 2;  // partly served: what is left counts
  EXPECT_EQ(q.pending_batches(), 7u);
  const auto order = drain(q);
  ASSERT_EQ(order.size(), 3u);
  EXPECT_EQ(order[0].second, 1u);
  EXPECT_EQ(order[1].second, 2u);
  EXPECT_EQ(order[2].second, 3u);
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.front(), nullptr);
}

TEST(RequestQueue, RefusesBeyondTheLimitPerLearner) {
  RequestQueue q(100, 4);
  int refused = 0;
  for (uint64_t id = 1; id <= 10; ++id) refused += q.push(request(7, id));
  EXPECT_EQ(refused, 6);
  EXPECT_EQ(q.size(), 4u);
  EXPECT_EQ(q.waiting_of(7), 4u);
  EXPECT_EQ(q.push(request(8, 1)), 0);  // another learner still has room
  q.pop_front();                        // one of learner 7's served: room again
  EXPECT_EQ(q.push(request(7, 11)), 0);
}

TEST(RequestQueue, LearnersTakeTurns) {
  RequestQueue q(16, 4);
  for (uint64_t id = 1; id <= 3; ++id) q.push(request(1, id));
  q.push(request(2, 10));
  q.push(request(3, 20));
  q.push(request(3, 21));
  const auto order = drain(q);
  const std::vector<std::pair<uint32_t, uint64_t>> expected = {{1, 1}, {2, 10}, {3, 20},
                                                               {1, 2}, {3, 21}, {1, 3}};
  EXPECT_EQ(order, expected);
}

// A flood under many learner ids fills the queue; a learner that holds fewer than the
// largest holder still gets a place (the largest holder's newest request gives way).
TEST(RequestQueue, AFullQueueMakesRoomForALearnerThatHoldsLess) {
  RequestQueue q(8, 4);
  int refused = 0;
  for (uint64_t id = 0; id < 8; ++id) refused += q.push(request(100 + id % 2, id));
  EXPECT_EQ(refused, 0);
  EXPECT_EQ(q.waiting_of(100), 4u);
  EXPECT_EQ(q.waiting_of(101), 4u);
  // Learner 5 holds nothing: learner 100 (lowest id of the largest) gives up its newest.
  EXPECT_EQ(q.push(request(5, 50)), 1);
  EXPECT_EQ(q.size(), 8u);
  EXPECT_EQ(q.waiting_of(5), 1u);
  EXPECT_EQ(q.waiting_of(100), 3u);
  EXPECT_EQ(q.push(request(5, 51)), 1);  // now learner 101 holds the most
  EXPECT_EQ(q.waiting_of(101), 3u);
  EXPECT_EQ(q.push(request(5, 52)), 1);
  EXPECT_EQ(q.push(request(5, 53)), 1);
  EXPECT_EQ(q.waiting_of(5), 3u);  // 3 each is as fair as 8 places among 3 learners get
  EXPECT_EQ(q.waiting_of(100) + q.waiting_of(101), 5u);
  // A learner that holds as many as the largest holder is refused.
  EXPECT_EQ(q.push(request(101, 9)), 1);
  EXPECT_EQ(q.waiting_of(101), 3u);
  EXPECT_EQ(q.waiting_of(5), 3u);
  EXPECT_EQ(q.size(), 8u);
  // Which requests were given up is fixed by the order of arrival: the newest of each.
  std::vector<uint64_t> of_100;
  for (const auto& [learner, id] : drain(q)) {
    if (learner == 100) of_100.push_back(id);
  }
  EXPECT_EQ(of_100, (std::vector<uint64_t>{0, 2}));
}

TEST(RequestQueue, ManyLearnerIdsStayWithinTheTotal) {
  RequestQueue q(16, 4);
  int refused = 0;
  for (uint32_t learner = 0; learner < 1000; ++learner) refused += q.push(request(learner, 1));
  EXPECT_EQ(q.size(), 16u);
  EXPECT_EQ(q.learners(), 16u);
  EXPECT_EQ(refused, 1000 - 16);
}

TEST(RequestQueue, LimitsMustBeConsistent) {
  EXPECT_THROW(RequestQueue(4, 0), std::invalid_argument);
  EXPECT_THROW(RequestQueue(4, 5), std::invalid_argument);
}

}  // namespace
}  // namespace cimarl
