// StageWorker<T>: one pipeline stage on its own thread behind a bounded FIFO queue (System's
// real-time mode). Push blocks while the queue holds `capacity` items (back-pressure on the
// producer, never a drop). A handler exception stops the worker: error() holds it (wrapped in a
// std::runtime_error naming the stage) and Push returns false from then on. Stop() lets the
// worker drain the queue and joins it (idempotent; the destructor calls it).
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

namespace cairn::system {

template <typename T>
class StageWorker {
 public:
  using Handler = std::function<void(T item)>;

  StageWorker(std::string name, int capacity, Handler handler)
      : name_(std::move(name)), capacity_(capacity), handler_(std::move(handler)) {
    thread_ = std::thread([this] { Loop(); });
  }
  ~StageWorker() { Stop(); }
  StageWorker(const StageWorker&) = delete;
  StageWorker& operator=(const StageWorker&) = delete;

  // Queues `item`, waiting while the queue is full; false (item dropped) once the stage failed.
  bool Push(T item) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [&] { return static_cast<int>(queue_.size()) < capacity_ || error_; });
    if (error_) return false;
    queue_.push_back(std::move(item));
    cv_.notify_all();
    return true;
  }

  // Drains the queue and joins the thread.
  void Stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

  // Nothing queued and no item being handled.
  bool idle() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return queue_.empty() && !busy_;
  }

  std::exception_ptr error() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return error_;
  }

 private:
  void Loop() {
    for (;;) {
      T item;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
        if (queue_.empty()) return;  // stopped and drained
        item = std::move(queue_.front());
        queue_.pop_front();
        busy_ = true;
        cv_.notify_all();
      }
      try {
        handler_(std::move(item));
        std::lock_guard<std::mutex> lock(mutex_);
        busy_ = false;
      } catch (const std::exception& e) {
        Fail(std::make_exception_ptr(std::runtime_error(name_ + ": " + e.what())));
        return;
      } catch (...) {
        Fail(std::make_exception_ptr(std::runtime_error(name_ + ": unknown error")));
        return;
      }
    }
  }

  void Fail(std::exception_ptr error) {
    std::lock_guard<std::mutex> lock(mutex_);
    error_ = std::move(error);
    queue_.clear();
    cv_.notify_all();
  }

  const std::string name_;
  const int capacity_;
  Handler handler_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<T> queue_;
  bool stop_ = false;
  bool busy_ = false;  // the handler runs
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace cairn::system
