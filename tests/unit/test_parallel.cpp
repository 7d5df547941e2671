// The parallel loop (rtw/parallel.hpp): every index once, the documented work division, and a
// job's exception carried to the caller after every job has returned.
#include "rtw/parallel.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace {

TEST(Parallel, ForVisitsEveryIndexOnceAndStridesByThread) {
  for (int threads : {1, 2, 3, 8})
    for (std::size_t n : {0u, 1u, 2u, 7u, 100u}) {
      std::vector<int> count(n, 0);
      std::vector<std::thread::id> who(n);
      rtw::parallel_for(n, threads, [&](std::size_t i) {
        ++count[i];
        who[i] = std::this_thread::get_id();
      });
      for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(count[i], 1) << threads << " " << n;
      // Thread t takes t, t + T, ...: indices with one residue share a thread, and the T
      // residues run on T different threads.
      const std::size_t T = std::min<std::size_t>(static_cast<std::size_t>(threads), n);
      for (std::size_t i = T; i < n; ++i) EXPECT_EQ(who[i], who[i % T]);
      for (std::size_t a = 0; a < T; ++a)
        for (std::size_t b = a + 1; b < T; ++b) EXPECT_NE(who[a], who[b]);
    }
}

TEST(Parallel, RangesAreTheDocumentedContiguousParts) {
  std::mutex m;
  std::map<std::size_t, std::size_t> got;
  rtw::parallel_ranges(10, 3, [&](std::size_t lo, std::size_t hi) {
    std::lock_guard lock(m);
    got[lo] = hi;
  });
  EXPECT_EQ(got, (std::map<std::size_t, std::size_t>{{0, 3}, {3, 6}, {6, 10}}));
  got.clear();
  rtw::parallel_ranges(5, 0, [&](std::size_t lo, std::size_t hi) { got[lo] = hi; });
  EXPECT_EQ(got, (std::map<std::size_t, std::size_t>{{0, 5}}));
}

TEST(Parallel, QueueVisitsEveryIndexOnceWithWorkersInRange) {
  for (int threads : {1, 2, 4}) {
    const std::size_t n = 50;
    std::vector<std::atomic<int>> count(n);
    std::vector<std::size_t> worker(n);
    rtw::parallel_queue(n, threads, [&](std::size_t i, std::size_t w) {
      ++count[i];
      worker[i] = w;
    });
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_EQ(count[i].load(), 1);
      EXPECT_LT(worker[i], static_cast<std::size_t>(threads));
    }
  }
}

TEST(Parallel, ExceptionIsRethrownAfterEveryJobHasReturned) {
  // Jobs 1 and 3 throw; job 2 is slow. The caller must see job 1's exception, and only after job
  // 2 has finished (nothing is left running on data the caller is about to free).
  for (int round = 0; round < 3; ++round) {
    std::vector<std::atomic<bool>> done(4);
    try {
      rtw::parallel_jobs(4, [&](std::size_t t) {
        if (t == 2) std::this_thread::sleep_for(std::chrono::milliseconds(50));
        done[t] = true;
        if (t == 1) throw std::runtime_error("one");
        if (t == 3) throw std::runtime_error("three");
      });
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "one");
    }
    for (std::size_t t = 0; t < 4; ++t) EXPECT_TRUE(done[t]) << t;
  }
  // The caller's own job (0) throwing waits for the others too.
  std::atomic<bool> other{false};
  EXPECT_THROW(rtw::parallel_jobs(2,
                                  [&](std::size_t t) {
                                    if (t == 0) throw std::logic_error("zero");
                                    std::this_thread::sleep_for(std::chrono::milliseconds(50));
                                    other = true;
                                  }),
               std::logic_error);
  EXPECT_TRUE(other.load());
  // The pool still works.
  std::atomic<int> sum{0};
  rtw::parallel_for(100, 2, [&](std::size_t i) { sum += static_cast<int>(i); });
  EXPECT_EQ(sum.load(), 4950);
}

TEST(Parallel, ForAndQueueCarryExceptions) {
  EXPECT_THROW(rtw::parallel_for(10, 2,
                                 [](std::size_t i) {
                                   if (i == 7) throw std::out_of_range("seven");
                                 }),
               std::out_of_range);
  EXPECT_THROW(rtw::parallel_queue(10, 2,
                                   [](std::size_t i, std::size_t) {
                                     if (i == 3) throw std::out_of_range("three");
                                   }),
               std::out_of_range);
}

TEST(Parallel, NestedCallsRunInlineInsteadOfDeadlocking) {
  std::vector<std::atomic<int>> count(4 * 6);
  rtw::parallel_for(4, 2, [&](std::size_t i) {
    rtw::parallel_for(6, 2, [&](std::size_t j) { ++count[i * 6 + j]; });
  });
  for (auto& c : count) EXPECT_EQ(c.load(), 1);
}

}  // namespace
