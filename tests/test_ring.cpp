// The FIFO queue the filter keeps its history in: order through wrap-around and growth.
#include <gtest/gtest.h>

#include <deque>
#include <random>

#include "colibri/core/ring.hpp"

namespace colibri {
namespace {

TEST(Ring, KeepsTheOrderOfAQueueThroughWrapAroundAndGrowth) {
  // Random pushes and pops against std::deque: the ring wraps many times and grows past 16, 32, 64.
  Ring<int> ring;
  std::deque<int> ref;
  std::mt19937 rng(3);
  int next = 0;
  for (int step = 0; step < 20000; ++step) {
    const bool grow_phase = (step / 2000) % 2 == 0;
    if (ref.empty() || rng() % 100 < (grow_phase ? 60u : 40u)) {
      // Half the pushes through the slot append() returns, assigned as the filter does.
      if (next % 2 == 0) ring.push_back(next);
      else ring.append() = next;
      ref.push_back(next++);
    } else {
      ring.pop_front();
      ref.pop_front();
    }
    ASSERT_EQ(ring.size(), ref.size());
    if (!ref.empty()) {
      ASSERT_EQ(ring.front(), ref.front());
      ASSERT_EQ(ring.back(), ref.back());
      const std::size_t i = rng() % ref.size();
      ASSERT_EQ(ring[i], ref[i]) << "step " << step << ", element " << i;
    }
  }
  EXPECT_GT(next, 10000);
  ring.clear();
  EXPECT_TRUE(ring.empty());
  ring.push_back(7);
  EXPECT_EQ(ring.front(), 7);
  EXPECT_EQ(ring.size(), 1u);
}

}  // namespace
}  // namespace colibri
