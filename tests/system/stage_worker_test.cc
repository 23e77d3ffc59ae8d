// StageWorker (system/src/stage_worker.h), the bounded-queue thread of each real-time stage:
// items are handled in order on the worker thread, Push blocks while the queue is full (never
// drops), Stop drains the queue, idle() tells whether anything is queued or running, a handler
// exception is kept and stops the stage.
#include "stage_worker.h"

#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace cairn::system {
namespace {

TEST(StageWorkerTest, HandlesEveryItemInOrderAndStopDrains) {
  std::vector<int> seen;
  std::thread::id worker_id;
  {
    StageWorker<int> worker("test stage", 2, [&](int i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      worker_id = std::this_thread::get_id();
      seen.push_back(i);
    });
    for (int i = 0; i < 50; ++i) ASSERT_TRUE(worker.Push(i));
    worker.Stop();  // drains: every pushed item is handled before the join
    EXPECT_EQ(worker.error(), nullptr);
  }
  ASSERT_EQ(seen.size(), 50u);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(seen[i], i);
  EXPECT_NE(worker_id, std::this_thread::get_id());
}

TEST(StageWorkerTest, PushWaitsWhileTheQueueIsFull) {
  std::mutex gate;
  gate.lock();  // the handler blocks until released
  std::atomic<int> handled{0};
  StageWorker<int> worker("test stage", 2, [&](int) {
    std::lock_guard<std::mutex> lock(gate);
    ++handled;
  });
  ASSERT_TRUE(worker.Push(0));  // taken by the worker, which then blocks
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(worker.Push(1));
  ASSERT_TRUE(worker.Push(2));  // the queue is full now
  std::atomic<bool> pushed{false};
  std::thread producer([&] {
    worker.Push(3);
    pushed = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(pushed.load()) << "Push returned while the queue was full";
  gate.unlock();
  producer.join();
  EXPECT_TRUE(pushed.load());
  worker.Stop();
  EXPECT_EQ(handled.load(), 4);
}

// idle(): false from the moment an item is queued until its handler returned.
TEST(StageWorkerTest, IsIdleOnlyWithNothingQueuedOrRunning) {
  std::mutex gate;
  gate.lock();
  std::atomic<bool> started{false};
  StageWorker<int> worker("test stage", 2, [&](int) {
    started = true;
    std::lock_guard<std::mutex> lock(gate);
  });
  EXPECT_TRUE(worker.idle());
  ASSERT_TRUE(worker.Push(0));
  EXPECT_FALSE(worker.idle());  // queued or already running
  while (!started) std::this_thread::yield();
  EXPECT_FALSE(worker.idle());  // running, queue empty
  gate.unlock();
  for (int i = 0; i < 1000 && !worker.idle(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_TRUE(worker.idle());
  worker.Stop();
}

TEST(StageWorkerTest, AHandlerErrorIsKeptAndStopsTheStage) {
  StageWorker<int> worker("mapping stage", 4, [](int i) {
    if (i == 1) throw std::runtime_error("bad keyframe");
  });
  EXPECT_TRUE(worker.Push(0));
  worker.Push(1);
  for (int k = 0; k < 200 && worker.error() == nullptr; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_NE(worker.error(), nullptr);
  EXPECT_FALSE(worker.Push(2));
  try {
    std::rethrow_exception(worker.error());
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "mapping stage: bad keyframe");
  }
  worker.Stop();
}

}  // namespace
}  // namespace cairn::system
