// The editor's kept answer buffers (src/cli/edit/float_buffers.hpp): reused once dropped, never
// handed to two holders at once.
#include <algorithm>
#include <cstddef>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "cli/edit/float_buffers.hpp"

namespace probedeform::testing {
namespace {

TEST(FloatBuffers, ADroppedBufferIsTheNextOneTaken) {
  edit::FloatBuffers buffers;
  auto first = buffers.take(1000);
  ASSERT_EQ(first->size(), 1000u);
  const float* memory = first->data();
  first.reset();
  // The same memory again, no allocation: what the server's next answer writes into.
  const auto again = buffers.take(1000);
  EXPECT_EQ(again->data(), memory);
  EXPECT_EQ(again->size(), 1000u);
  // Another size is given too (the buffer resized).
  const auto other = buffers.take(10);
  EXPECT_EQ(other->size(), 10u);
}

TEST(FloatBuffers, BuffersHeldAtOnceAreDistinctAndAllKept) {
  edit::FloatBuffers buffers;
  auto a = buffers.take(100), b = buffers.take(100);
  ASSERT_NE(a->data(), b->data());  // an answer still being sent is never written by the next
  std::vector<const float*> held = {a->data(), b->data()};
  auto copy = a;  // the server's copy: a stays held while either is
  a.reset();
  b.reset();
  auto c = buffers.take(100);
  EXPECT_EQ(c->data(), held[1]);  // b came back; a is still held by its copy
  copy.reset();
  c.reset();
  auto d = buffers.take(100), e = buffers.take(100);
  std::vector<const float*> again = {d->data(), e->data()};
  std::sort(held.begin(), held.end());
  std::sort(again.begin(), again.end());
  EXPECT_EQ(again, held);  // both kept, both reused
}

TEST(FloatBuffers, ThreadsNeverShareABuffer) {
  // Each thread fills its buffer with its own number and finds it unchanged before dropping it:
  // a buffer handed to two holders at once would show the other's number.
  edit::FloatBuffers buffers;
  constexpr int kThreads = 4, kRounds = 2000;
  constexpr std::size_t kSize = 256;
  std::vector<int> clashes(kThreads, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < kRounds; ++round) {
        const auto buffer = buffers.take(kSize);
        std::fill(buffer->begin(), buffer->end(), static_cast<float>(t));
        std::this_thread::yield();
        if (std::any_of(buffer->begin(), buffer->end(), [&](float v) { return v != static_cast<float>(t); }))
          ++clashes[static_cast<std::size_t>(t)];
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(clashes, std::vector<int>(kThreads, 0));
}

}  // namespace
}  // namespace probedeform::testing
