// KeyframeConsumer: the stage after the LocalMapper in the pipeline (DESIGN.md, "Data flow"). In
// real-time mode the System runs it on its own thread behind a bounded queue; it receives the id
// of every keyframe the LocalMapper has finished (inserted and optimised), in order.
//
// Implementations: LoopCloser (loop_closer.h: place recognition, geometric verification) and
// KeyframeRecorder (records the ids; the System keeps one to report what the stage received).
#pragma once

#include <mutex>
#include <vector>

#include "cairn/backend/map.h"

namespace cairn::frontend {

class KeyframeConsumer {
 public:
  virtual ~KeyframeConsumer() = default;
  // Called once per finished keyframe, from one thread at a time. May throw; the System rethrows
  // the error from the next Track call or Shutdown().
  virtual void Consume(backend::KeyframeId id) = 0;
};

// Records the ids it receives (thread-safe); no loop detection.
class KeyframeRecorder final : public KeyframeConsumer {
 public:
  void Consume(backend::KeyframeId id) override {
    std::lock_guard<std::mutex> lock(mutex_);
    ids_.push_back(id);
  }
  std::vector<backend::KeyframeId> ids() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return ids_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<backend::KeyframeId> ids_;
};

}  // namespace cairn::frontend
