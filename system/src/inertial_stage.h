// InertialStage: the IMU half of the visual-inertial System (system/inertial.h has the data flow).
// Threads: Add, Predict, PrepareKeyframes and SyncFromMap run in the caller's (tracking) thread;
// Initialize runs where the smoother runs (the mapping thread, or inline). The state they share
// (initialised flag, gravity, bias, status) is guarded by one mutex.
#pragma once

#include <atomic>
#include <mutex>
#include <optional>
#include <vector>

#include "cairn/backend/map.h"
#include "cairn/backend/smoother.h"
#include "cairn/factors/se3.h"
#include "cairn/frontend/imu_buffer.h"
#include "cairn/frontend/local_mapper.h"
#include "cairn/system/inertial.h"

namespace cairn::system {

class InertialStage {
 public:
  explicit InertialStage(InertialOptions options);

  frontend::ImuSampleStatus Add(const frontend::ImuMeasurement& sample);
  // The IMU prediction of the body pose at `timestamp` from the reference keyframe state, or
  // nullopt before initialisation or when the stream does not cover the interval.
  std::optional<factors::SE3d> Predict(double timestamp) const;
  // Gives each keyframe of `update` its preintegration from the previous keyframe, and (once
  // initialised) its predicted velocity and the current bias; the newest becomes the reference.
  void PrepareKeyframes(frontend::KeyframeUpdate* update);
  // After a smoother update: the reference takes the newest optimised keyframe's state.
  void SyncFromMap(const backend::Map& map);
  // Mapping stage, after each smoother update: initialises when possible (static at the first
  // keyframe, else dynamic), writing velocities and biases into the Map and enabling the
  // smoother's IMU factors, or refines when a refinement is due. Returns true when it changed
  // the Map.
  bool Update(backend::Smoother* smoother);

  InertialStatus status() const;
  bool initialized() const;

 private:
  struct Reference {
    double timestamp = 0.0;
    factors::NavState state;
    factors::ImuBias bias;
  };
  // Caller thread: runs the standstill test once the first keyframe's window has passed.
  void DecideRest();
  bool InitializeStatic(backend::Smoother* smoother, const frontend::StaticInitialization& rest);
  // The inertial-only MAP estimate over the Map's linked keyframes, applied when it succeeds.
  bool InitializeDynamic(backend::Smoother* smoother, const factors::ImuBias& prior_bias,
                         const char* method);
  // Writes velocities and biases into the Map (re-integrating its preintegrations at the bias)
  // and gravity into the smoother, and marks the stage initialised.
  void Apply(backend::Smoother* smoother, const Eigen::Vector3d& gravity,
             const factors::ImuBias& bias, const std::vector<backend::KeyframeId>& ids,
             const std::vector<Eigen::Vector3d>& velocities, const char* method, double scale);

  InertialOptions options_;
  frontend::ImuBuffer buffer_;  // caller thread
  mutable std::mutex mutex_;
  InertialStatus status_;
  std::optional<Reference> reference_;  // caller thread
  double first_keyframe_time_ = -1.0;   // caller thread
  double last_keyframe_time_ = -1.0;    // caller thread
  // The standstill test has run (written by the caller thread, read by Update).
  std::atomic<bool> static_tried_{false};
  factors::SE3d first_keyframe_pose_;  // caller thread
  // Largest visual motion of the keyframes inside the standstill window from the first one.
  double rest_translation_ = 0.0, rest_rotation_deg_ = 0.0;
  // A standstill found by DecideRest, waiting for Initialize (mutex_).
  std::optional<frontend::StaticInitialization> rest_;
  std::size_t refinements_due_ = 0;  // mapping thread: index into options_.refine_after
};

}  // namespace cairn::system
