// The loop-closer stage of the System and the loop correction (system_impl.h).
//
// Order of events for one loop: the loop closer (its thread, or inline) verifies a loop and hands
// it to OnLoop; the mapping thread applies it before its next keyframe update (ApplyLoop:
// backend::CorrectLoop, the smoother's marginalisation priors reset, map_version bumped so the
// tracker syncs); keyframe updates the tracker made before it synced the corrected map are moved
// by the correction of the newest keyframe (CorrectQueuedUpdate). Deterministic mode applies the
// loop at once, inline, where no update can be in flight.
#include <cmath>
#include <utility>

#include "system_impl.h"

namespace cairn::system {
namespace {

// p -> delta * p for a keyframe pose (scale applied to what the keyframe carries, not the pose).
factors::SE3d Moved(const factors::Sim3d& delta, const factors::SE3d& world_from_body) {
  const factors::Sim3d S = delta * factors::Sim3d(world_from_body);
  return factors::SE3d(S.rotation(), S.translation());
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
  if (loop_detector) loop_detector->Consume(id);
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
  smoother->ResetMarginalization();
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
