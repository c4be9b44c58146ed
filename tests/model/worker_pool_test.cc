#include "model/worker_pool.h"

#include <atomic>
#include <set>
#include <thread>
#include <vector>

#include "absl/synchronization/mutex.h"
#include "gtest/gtest.h"

namespace mugl {
namespace {

TEST(WorkerPoolTest, RunsEveryChunkOnce) {
  for (int threads : {1, 2, 4}) {
    WorkerPool pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    for (int chunks : {0, 1, 3, 17}) {
      std::vector<std::atomic<int>> runs(chunks);
      pool.ParallelFor(chunks, [&](int i) { runs[i]++; });
      for (int i = 0; i < chunks; ++i) EXPECT_EQ(runs[i], 1) << i;
    }
  }
}

TEST(WorkerPoolTest, UsesSeveralThreads) {
  WorkerPool pool(2);
  absl::Mutex mu;
  std::set<std::thread::id> ids;
  std::atomic<int> arrived{0};
  pool.ParallelFor(2, [&](int) {
    {
      absl::MutexLock lock(&mu);
      ids.insert(std::this_thread::get_id());
    }
    // Each chunk waits (bounded) for the other, so both must run at once.
    arrived++;
    for (int i = 0; i < 2000 && arrived < 2; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  EXPECT_EQ(ids.size(), 2u);
}

TEST(WorkerPoolTest, ConcurrentCallersAreSerialised) {
  WorkerPool pool(2);
  std::atomic<int> total{0};
  std::vector<std::thread> callers;
  for (int c = 0; c < 4; ++c) {
    callers.emplace_back([&] {
      for (int r = 0; r < 50; ++r) pool.ParallelFor(5, [&](int) { total++; });
    });
  }
  for (auto& t : callers) t.join();
  EXPECT_EQ(total, 4 * 50 * 5);
}

}  // namespace
}  // namespace mugl
