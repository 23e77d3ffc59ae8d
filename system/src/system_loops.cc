// The loop-closer stage of the System and the loop correction (system_impl.h).
//
// Order of events for one loop: the loop closer (its thread, or inline) verifies a loop and hands
// it to OnLoop; the mapping thread applies it before its next keyframe update (ApplyLoop:
// backend::CorrectLoop, the smoother's marginalisation priors reset, map_version bumped so the
// tracker syncs); keyframe updates the tracker made before it synced the corrected map are moved
// by the correction of the newest keyframe (CorrectQueuedUpdate). Deterministic mode applies the
// loop at once, inline, where no update can be in flight.
#include <cmath>
#include <map>
#include <utility>

#include "cairn/core/stopwatch.h"

#include "system_impl.h"

namespace cairn::system {
namespace {

// p -> delta * p for a keyframe pose (scale applied to what the keyframe carries, not the pose).
factors::SE3d Moved(const factors::Sim3d& delta, const factors::SE3d& world_from_body) {
  const factors::Sim3d S = delta * factors::Sim3d(world_from_body);
  return factors::SE3d(S.rotation(), S.translation());
}

// Merges `optimized` (a global BA of an earlier copy of `map`) into `map`, under its write lock:
// keyframes and landmarks it holds take its values; keyframes added since move with their
// spanning-tree parent's correction (ORB-SLAM's RunGlobalBundleAdjustment), landmarks added since
// with their smallest-id observer's.
void MergeGlobalBA(const backend::Map& optimized, backend::Map* map) {
  auto lock = map->WriteLock();
  std::map<backend::KeyframeId, factors::SE3d> correction;  // new * old
  for (backend::KeyframeId id : map->KeyframeIds()) {
    const factors::SE3d before = map->keyframe(id).WorldFromBody();
    if (optimized.HasKeyframe(id)) {
      const backend::Keyframe& kf = optimized.keyframe(id);
      map->SetKeyframePose(id, kf.WorldFromBody());
      map->SetKeyframeVelocityAndBias(id, kf.velocity, kf.bias);
      correction[id] = kf.WorldFromBody() * before.Inverse();
    } else {
      const backend::KeyframeId parent = map->Parent(id);
      const auto it = correction.find(parent);
      correction[id] = it == correction.end() ? factors::SE3d() : it->second;
      map->SetKeyframePose(id, correction[id] * before);
    }
  }
  for (backend::LandmarkId id : map->LandmarkIds()) {
    if (optimized.HasLandmark(id)) {
      map->SetLandmarkPoint(id, optimized.landmark(id).point_in_world);
      continue;
    }
    const backend::Landmark& l = map->landmark(id);
    if (l.parameterization == backend::LandmarkParameterization::kInverseDepth) continue;
    backend::KeyframeId ref = -1;
    for (const backend::ObservationRef& o : l.observations) {
      if (ref < 0 || o.keyframe_id < ref) ref = o.keyframe_id;
    }
    if (ref >= 0) map->SetLandmarkPoint(id, correction.at(ref) * l.point_in_world);
  }
}

// Inertial maps: a loop correction moves each keyframe by new * old^-1; its world-frame velocity
// turns with it (the correction is SE(3): scale 1).
void RotateVelocities(const std::map<backend::KeyframeId, factors::Sim3d>& corrections,
                      backend::Map* map) {
  const auto lock = map->WriteLock();
  for (const auto& [id, delta] : corrections) {
    if (!map->HasKeyframe(id)) continue;
    const backend::Keyframe& kf = map->keyframe(id);
    map->SetKeyframeVelocityAndBias(id, delta.rotation() * kf.velocity, kf.bias);
  }
}

}  // namespace

void System::Impl::MakeLoopCloser(const factors::CameraRig& tracking_rig,
                                  const frontend::PluginRegistry& plugins) {
  if (!place_recognizer || !options.loop_closing.enabled) return;
  const frontend::TrackerOptions& t = options.tracker;
  loop_detector = std::make_unique<frontend::LoopCloser>(
      options.loop_closing, t.mode != frontend::SensorMode::kMono, tracking_rig,
      place_recognizer.get(), &keyframe_features, &smoother->map(),
      plugins.CreateMatcher(t.features, t.matcher_options),
      [this](frontend::LoopClosure closure) { OnLoop(std::move(closure)); });
}

void System::Impl::ConsumeKeyframe(backend::KeyframeId id) {
  loop_closer.Consume(id);
  if (loop_detector) {
    loop_detector->Consume(id);  // adds the keyframe to the recognizer's database
  } else {
    AddToPlaceDatabase(id);
  }
}

void System::Impl::OnLoop(frontend::LoopClosure closure) {
  if (!mapper_worker) {
    ApplyLoop(closure);
    return;
  }
  std::lock_guard<std::mutex> lock(loop_mutex);
  pending_loop = std::move(closure);  // a newer loop replaces one not applied yet
}

void System::Impl::ApplyPendingLoop() {
  std::optional<frontend::LoopClosure> closure;
  {
    std::lock_guard<std::mutex> lock(loop_mutex);
    closure.swap(pending_loop);
  }
  if (closure) ApplyLoop(*closure);
}

void System::Impl::ApplyLoop(const frontend::LoopClosure& closure) {
  backend::Map* map = smoother->mutable_map();
  backend::KeyframeId newest = -1;
  factors::SE3d query_before;
  {
    auto lock = map->ReadLock();
    if (!map->HasKeyframe(closure.constraint.query) ||
        !map->HasKeyframe(closure.constraint.match)) {
      return;  // culled since it was verified
    }
    newest = map->KeyframeIds().back();
    query_before = map->keyframe(closure.constraint.query).WorldFromBody();
  }
  backend::LoopCorrectionOptions o = options.loop_correction;
  o.fix_scale = options.tracker.mode != frontend::SensorMode::kMono;
  LoopRecord record;
  record.event = closure.event;
  record.correction =
      backend::CorrectLoop(closure.constraint, loop_constraints, closure.fuse, o, map);
  if (!record.correction.pose_graph.usable) {
    // The pose graph failed (non-finite cost): the Map is as it was; the loop is recorded but
    // not kept as a constraint, and no global BA runs.
    std::lock_guard<std::mutex> lock(records_mutex);
    loops.push_back(record);
    return;
  }
  smoother->ResetMarginalization();
  if (inertial) {
    RotateVelocities(record.correction.corrections, map);
    // The window's gravity turns with its keyframes (an SE(3) correction, not 4-DoF yet).
    const auto moved_newest = record.correction.corrections.find(newest);
    if (inertial->initialized() && moved_newest != record.correction.corrections.end()) {
      smoother->SetImuFactors(true, moved_newest->second.rotation() * smoother->gravity());
    }
  }
  factors::SE3d query_after;
  {
    auto lock = map->ReadLock();
    query_after = map->keyframe(closure.constraint.query).WorldFromBody();
  }
  const factors::SE3d moved = query_after * query_before.Inverse();
  record.query_translation_correction =
      (query_after.translation() - query_before.translation()).norm();
  record.query_rotation_correction_deg = moved.rotation().Log().norm() * 180.0 / M_PI;
  loop_constraints.push_back(closure.constraint);
  // The newest keyframe's correction, for updates still in flight.
  const auto it = record.correction.corrections.find(newest);
  if (it != record.correction.corrections.end()) last_loop_delta = it->second;
  {
    std::lock_guard<std::mutex> lock(records_mutex);
    loops.push_back(record);
  }
  last_loop_version = ++map_version;
  if (options.global_ba_after_loop) StartGlobalBA();
}

void System::Impl::StartGlobalBA() {
  StopGlobalBA(/*abort=*/true);  // a newer loop makes a running one stale
  const core::SteadyClock::time_point start = core::SteadyClock::now();
  if (!mapper_worker) {  // deterministic: inline, on the Map itself
    const backend::GlobalBundleAdjustmentSummary s = backend::GlobalBundleAdjustment(
        smoother->rig(), smoother->mutable_map(), GlobalBAOptions());
    smoother->ResetMarginalization();
    std::lock_guard<std::mutex> lock(records_mutex);
    loops.back().global_ba_run = true;
    loops.back().global_ba = s;
    loops.back().global_ba_seconds = core::SecondsSince(start);
    ++map_version;
    return;
  }
  backend::Map copy;
  {
    auto lock = smoother->map().ReadLock();
    copy = smoother->map();
  }
  gba_abort = false;
  gba_thread = std::thread([this, copy = std::move(copy), start, o = GlobalBAOptions()]() mutable {
    o.should_stop = [this] { return gba_abort.load(); };
    const backend::GlobalBundleAdjustmentSummary s =
        backend::GlobalBundleAdjustment(smoother->rig(), &copy, o);
    if (s.interrupted) return;
    std::lock_guard<std::mutex> lock(gba_mutex);
    gba_result = std::move(copy);
    gba_summary = s;
    gba_seconds = core::SecondsSince(start);
  });
}

backend::GlobalBundleAdjustmentOptions System::Impl::GlobalBAOptions() const {
  backend::GlobalBundleAdjustmentOptions o = options.global_ba;
  // IMU factors only once the IMU is initialised, with the smoother's gravity.
  o.use_imu = inertial != nullptr && inertial->initialized();
  o.gravity = smoother->gravity();
  return o;
}

void System::Impl::StopGlobalBA(bool abort) {
  if (!gba_thread.joinable()) return;
  if (abort) gba_abort = true;
  gba_thread.join();
  if (abort) {
    std::lock_guard<std::mutex> lock(gba_mutex);
    gba_result.reset();
  }
}

void System::Impl::ApplyFinishedGlobalBA() {
  std::optional<backend::Map> result;
  {
    std::lock_guard<std::mutex> lock(gba_mutex);
    result.swap(gba_result);
  }
  if (!result) return;
  if (gba_thread.joinable()) gba_thread.join();  // it has finished: the result is set last
  MergeGlobalBA(*result, smoother->mutable_map());
  smoother->ResetMarginalization();
  {
    std::lock_guard<std::mutex> lock(records_mutex);
    loops.back().global_ba_run = true;
    loops.back().global_ba = gba_summary;
    loops.back().global_ba_seconds = gba_seconds;
  }
  ++map_version;
}

void System::Impl::CorrectQueuedUpdate(MapperJob* job) const {
  if (last_loop_version == 0 || job->synced_version >= last_loop_version) return;
  for (backend::Keyframe& kf : job->update.keyframes) {
    kf.SetWorldFromBody(Moved(last_loop_delta, kf.WorldFromBody()));
  }
  for (backend::Landmark& l : job->update.landmarks.added) {
    l.point_in_world = last_loop_delta * l.point_in_world;
  }
}

std::vector<LoopRecord> System::Loops() const {
  std::lock_guard<std::mutex> lock(impl_->records_mutex);
  return impl_->loops;
}

std::vector<frontend::LoopEvent> System::LoopEvents() const {
  return impl_->loop_detector ? impl_->loop_detector->events() : std::vector<frontend::LoopEvent>();
}

frontend::LoopCloserSummary System::LoopSummary() const {
  return impl_->loop_detector ? impl_->loop_detector->summary() : frontend::LoopCloserSummary();
}

}  // namespace cairn::system
