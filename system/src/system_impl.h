// System::Impl: the stages of the System and their wiring (system.cc; the loop-closer stage and
// the loop correction in system_loops.cc).
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "cairn/backend/loop_correction.h"
#include "cairn/frontend/keyframe_consumer.h"
#include "cairn/frontend/keyframe_features.h"
#include "cairn/frontend/local_mapper.h"
#include "cairn/frontend/loop_closer.h"
#include "cairn/system/system.h"
#include "inertial_stage.h"
#include "stage_worker.h"

namespace cairn::system {

// A keyframe update on its way to the mapping thread, with the Map version the tracker had synced
// when it made it (a loop corrected after that moves it, see CorrectQueuedUpdate).
struct MapperJob {
  frontend::KeyframeUpdate update;
  std::uint64_t synced_version = 0;
};

// The stages and their wiring. Impl is the LocalMapper's KeyframeOptimizer (backend::Smoother).
struct System::Impl final : frontend::KeyframeOptimizer {
  Impl(SystemOptions o, const factors::CameraRig& rig, const frontend::PluginRegistry& plugins);
  ~Impl() override { StopGlobalBA(/*abort=*/true); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  frontend::KeyframeOptimizerSummary InsertAndOptimize(backend::Keyframe keyframe) override;
  // The mapping stage: a pending loop correction, LocalMapper::Process, then the finished
  // keyframes to the loop closer.
  void RunMapper(MapperJob job);
  // The tracker's KeyframeSink: inline (deterministic) or into the mapping queue.
  void OnKeyframe(frontend::KeyframeUpdate update);
  void SyncIfChanged();
  void RethrowWorkerError() const;
  void Shutdown();

  // ---- loop closing (system_loops.cc) ----
  // Creates the LoopCloser when a place recognizer is configured and loop closing is enabled.
  void MakeLoopCloser(const factors::CameraRig& tracking_rig,
                      const frontend::PluginRegistry& plugins);
  // The loop-closer stage for one finished keyframe.
  void ConsumeKeyframe(backend::KeyframeId id);
  // Without a loop closer (relocalisation only): describes keyframe `id`'s stored features and
  // adds them to the recognizer's database; skipped when the keyframe is gone or already there.
  void AddToPlaceDatabase(backend::KeyframeId id);
  // The LoopCloser's sink: applied at once (deterministic) or left for the mapping thread.
  void OnLoop(frontend::LoopClosure closure);
  // Applies the pending loop, if any (mapping thread, or the caller once the workers stopped).
  void ApplyPendingLoop();
  void ApplyLoop(const frontend::LoopClosure& closure);
  // Moves an update made before the tracker saw the last loop correction onto the corrected map.
  void CorrectQueuedUpdate(MapperJob* job) const;
  // Global BA after a loop: inline (deterministic) or started on a copy of the Map.
  void StartGlobalBA();
  // options.global_ba with the IMU factors (once initialised) at the smoother's gravity.
  backend::GlobalBundleAdjustmentOptions GlobalBAOptions() const;
  // Abandons (abort = true) or waits for the running global BA; joins its thread.
  void StopGlobalBA(bool abort);
  // Merges a finished global BA into the Map (mapping thread, or the caller once stopped).
  void ApplyFinishedGlobalBA();

  SystemOptions options;
  std::unique_ptr<frontend::Tracker> tracker;
  std::unique_ptr<backend::Smoother> smoother;
  frontend::KeyframeRecorder loop_closer;            // ids the loop-closer stage received
  frontend::KeyframeFeatureStore keyframe_features;  // of the keyframes in the Map
  std::unique_ptr<frontend::PlaceRecognizer> place_recognizer;  // null: none configured
  std::unique_ptr<frontend::LoopCloser> loop_detector;          // null: no loop closing
  std::unique_ptr<InertialStage> inertial;                      // null: visual only
  std::vector<FrameRecord> frames;
  std::atomic<std::uint64_t> map_version{0};
  std::atomic<std::uint64_t> synced_version{0};
  bool shut_down = false;

  mutable std::mutex records_mutex;
  std::vector<KeyframeRecord> keyframe_records;
  std::vector<frontend::RemovedKeyframe> removed_keyframes;
  std::map<backend::KeyframeId, frontend::RemovedKeyframe> removed_by_id;

  // Loop closing. The pending loop is guarded by loop_mutex; the rest is written by the thread
  // that applies loops (the mapping thread) and read under records_mutex.
  std::mutex loop_mutex;
  std::optional<frontend::LoopClosure> pending_loop;
  std::vector<LoopRecord> loops;                          // applied, in order (records_mutex)
  std::vector<backend::LoopConstraint> loop_constraints;  // every applied loop
  factors::Sim3d last_loop_delta;                         // new * old of the newest keyframe
  std::uint64_t last_loop_version = 0;                    // map_version after the last loop

  // Global BA in real-time mode: the thread, its abort flag, its finished result.
  std::thread gba_thread;
  std::atomic<bool> gba_abort{false};
  std::mutex gba_mutex;
  std::optional<backend::Map> gba_result;
  backend::GlobalBundleAdjustmentSummary gba_summary;
  double gba_seconds = 0.0;

  // Real-time mode only. Declared last, mapper after loop: destroyed (drained, joined) first.
  std::unique_ptr<StageWorker<backend::KeyframeId>> loop_worker;
  std::unique_ptr<StageWorker<MapperJob>> mapper_worker;
};

}  // namespace cairn::system
