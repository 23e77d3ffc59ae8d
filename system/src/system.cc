#include "cairn/system/system.h"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <stdexcept>
#include <utility>

#include "cairn/frontend/local_mapper.h"
#include "system_impl.h"

namespace cairn::system {

void SystemOptions::Check() const {
  tracker.Check();
  smoother.Check();
  loop_closing.Check();
  loop_correction.Check();
  global_ba.Check();
  relocalization.Check();
  if (queue_capacity < 1) throw std::invalid_argument("queue_capacity must be >= 1");
  if (loop_queue_capacity < 1) throw std::invalid_argument("loop_queue_capacity must be >= 1");
  if (inertial.enabled) {
    inertial.Check();
    if (tracker.mode == frontend::SensorMode::kMono) {
      throw std::invalid_argument(
          "mode mono-inertial is not available yet (its IMU initialisation has to rescale the "
          "map); use stereo-inertial or rgbd-inertial");
    }
    if (tracker.cull_redundant_keyframes) {
      throw std::invalid_argument(
          "tracker.cull_redundant_keyframes must be false in an inertial mode (IMU factors link "
          "consecutive keyframes)");
    }
  }
}

System::Impl::Impl(SystemOptions o, const factors::CameraRig& rig,
                   const frontend::PluginRegistry& plugins)
    : options(std::move(o)) {
  options.Check();
  frontend::TrackerOptions tracker_options = options.tracker;
  if (options.inertial.enabled) {
    tracker_options.forced_keyframe_interval =
        tracker_options.forced_keyframe_interval > 0
            ? std::min(tracker_options.forced_keyframe_interval, options.inertial.keyframe_interval)
            : options.inertial.keyframe_interval;
  }
  tracker = std::make_unique<frontend::Tracker>(tracker_options, rig, plugins);
  if (!options.place_recognition.plugin.empty()) {
    place_recognizer = plugins.Create<frontend::PlaceRecognizer>(options.place_recognition.plugin,
                                                                 options.place_recognition.options);
  }
  backend::SmootherOptions smoother_options = options.smoother;
  // Visual-inertial with kFix: the window keeps refining the gravity of the visual world.
  if (options.inertial.enabled && smoother_options.leave_policy == backend::LeavePolicy::kFix) {
    smoother_options.estimate_gravity = options.inertial.refine_gravity_in_window;
  }
  smoother = std::make_unique<backend::Smoother>(smoother_options, tracker->tracking_rig());
  if (options.inertial.enabled) {
    InertialOptions inertial_options = options.inertial;
    // Mono maps are up to scale; stereo and RGB-D maps are metric.
    inertial_options.dynamic_init.estimate_scale =
        options.tracker.mode == frontend::SensorMode::kMono;
    inertial = std::make_unique<InertialStage>(std::move(inertial_options));
    smoother->SetImuFactors(false, options.smoother.gravity);  // until the IMU is initialised
    tracker->SetMotionPriorHook([this](double, const factors::SE3d&, double timestamp) {
      return inertial->Predict(timestamp);
    });
  }
  tracker->SetMap(&smoother->map());
  tracker->local_mapper().SetBackend(smoother->mutable_map(), this);
  tracker->SetKeyframeSink([this](frontend::KeyframeUpdate u) { OnKeyframe(std::move(u)); });
  MakeLoopCloser(tracker->tracking_rig(), plugins);
  if (place_recognizer && options.relocalization.enabled) {
    tracker->EnableRelocalization(options.relocalization, place_recognizer.get(),
                                  &keyframe_features);
  }
  if (!options.deterministic) {
    loop_worker = std::make_unique<StageWorker<backend::KeyframeId>>(
        "loop closer worker", options.loop_queue_capacity,
        [this](backend::KeyframeId id) { ConsumeKeyframe(id); });
    mapper_worker = std::make_unique<StageWorker<MapperJob>>(
        "smoother worker", options.queue_capacity,
        [this](MapperJob job) { RunMapper(std::move(job)); });
    tracker->SetMapperIdleHook([this] { return mapper_worker->idle(); });
  }
}

frontend::KeyframeOptimizerSummary System::Impl::InsertAndOptimize(backend::Keyframe keyframe) {
  const backend::KeyframeId id = keyframe.id;
  const double timestamp = keyframe.timestamp;
  backend::SmootherSummary summary = smoother->InsertKeyframe(std::move(keyframe));
  frontend::KeyframeOptimizerSummary out;
  out.keyframe_id = id;
  out.iterations = summary.iterations;
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.outliers_removed = summary.outliers_removed;
  out.left_window = summary.left_window;
  out.seconds = summary.total_seconds;
  {
    std::lock_guard<std::mutex> lock(records_mutex);
    keyframe_records.push_back({id, timestamp, std::move(summary)});
  }
  ++map_version;
  return out;
}

void System::Impl::RunMapper(MapperJob job) {
  ApplyPendingLoop();
  ApplyFinishedGlobalBA();
  CorrectQueuedUpdate(&job);
  frontend::KeyframeUpdate& update = job.update;
  std::vector<backend::KeyframeId> ids;
  for (const backend::Keyframe& kf : update.keyframes) ids.push_back(kf.id);
  const std::vector<std::shared_ptr<const frontend::FeatureSet>> features = update.features;
  const frontend::LocalMapperSummary summary = tracker->local_mapper().Process(std::move(update));
  for (std::size_t k = 0; k < ids.size() && k < features.size(); ++k) {
    keyframe_features.Add(ids[k], features[k]);
  }
  if (inertial && inertial->Update(smoother.get())) ++map_version;
  for (const frontend::RemovedKeyframe& r : summary.removed_keyframes) {
    keyframe_features.Erase(r.id);
    if (place_recognizer) place_recognizer->Erase(r.id);
  }
  if (!summary.removed_keyframes.empty()) {
    {
      std::lock_guard<std::mutex> lock(records_mutex);
      for (const frontend::RemovedKeyframe& r : summary.removed_keyframes) {
        removed_keyframes.push_back(r);
        removed_by_id[r.id] = r;
      }
    }
    ++map_version;
  }
  for (backend::KeyframeId id : summary.KeyframeIds()) {
    if (loop_worker) {
      if (!loop_worker->Push(id)) return;  // its error is rethrown by the next Track call
    } else {
      ConsumeKeyframe(id);
    }
  }
}

void System::Impl::AddToPlaceDatabase(backend::KeyframeId id) {
  if (!place_recognizer) return;
  const std::shared_ptr<const frontend::FeatureSet> features = keyframe_features.Find(id);
  if (!features || place_recognizer->Find(id)) return;  // culled meanwhile, or already there
  place_recognizer->Add(id, place_recognizer->Describe(*features));
}

void System::Impl::OnKeyframe(frontend::KeyframeUpdate update) {
  if (inertial) inertial->PrepareKeyframes(&update);
  MapperJob job{std::move(update), synced_version.load()};
  if (!mapper_worker) {
    RunMapper(std::move(job));
    return;
  }
  mapper_worker->Push(std::move(job));  // false: rethrown by the next Track call
}

void System::Impl::SyncIfChanged() {
  const std::uint64_t version = map_version.load();
  if (version == synced_version) return;
  tracker->SyncFromMap();
  if (inertial) inertial->SyncFromMap(smoother->map());
  synced_version = version;
}

void System::Impl::RethrowWorkerError() const {
  if (mapper_worker && mapper_worker->error()) std::rethrow_exception(mapper_worker->error());
  if (loop_worker && loop_worker->error()) std::rethrow_exception(loop_worker->error());
}

void System::Impl::Shutdown() {
  if (shut_down) return;
  shut_down = true;
  if (mapper_worker) mapper_worker->Stop();  // drains the mapping queue (feeding the loop one)
  if (loop_worker) loop_worker->Stop();
  ApplyPendingLoop();  // found by the last keyframes: no mapping thread left to apply it
  StopGlobalBA(/*abort=*/false);
  ApplyFinishedGlobalBA();
  SyncIfChanged();
  RethrowWorkerError();
}

// ---- System ---------------------------------------------------------------------------------

System::System(SystemOptions options, const factors::CameraRig& rig,
               const frontend::PluginRegistry& plugins)
    : impl_(std::make_unique<Impl>(std::move(options), rig, plugins)) {}

System::~System() {
  try {
    Shutdown();
  } catch (...) {
  }
}

frontend::FrameResult System::TrackMono(double timestamp, const cv::Mat& image) {
  if (impl_->options.tracker.mode != frontend::SensorMode::kMono) {
    throw std::invalid_argument("TrackMono called on a system in mode " +
                                std::string(frontend::ToString(impl_->options.tracker.mode)));
  }
  return Track(timestamp, {image}, cv::Mat());
}

frontend::FrameResult System::TrackStereo(double timestamp, const cv::Mat& left,
                                          const cv::Mat& right) {
  if (impl_->options.tracker.mode != frontend::SensorMode::kStereo) {
    throw std::invalid_argument("TrackStereo called on a system in mode " +
                                std::string(frontend::ToString(impl_->options.tracker.mode)));
  }
  return Track(timestamp, {left, right}, cv::Mat());
}

frontend::FrameResult System::TrackRgbd(double timestamp, const cv::Mat& image,
                                        const cv::Mat& depth) {
  if (impl_->options.tracker.mode != frontend::SensorMode::kRgbd) {
    throw std::invalid_argument("TrackRgbd called on a system in mode " +
                                std::string(frontend::ToString(impl_->options.tracker.mode)));
  }
  return Track(timestamp, {image}, depth);
}

void System::RecordUnreadableFrame(double timestamp) {
  FrameRecord record;
  record.result.timestamp = timestamp;
  record.result.state = frontend::TrackingState::kLost;
  impl_->frames.push_back(record);
}

frontend::ImuSampleStatus System::AddImu(double timestamp, const Eigen::Vector3d& gyro,
                                         const Eigen::Vector3d& accel) {
  if (!impl_->inertial) {
    throw std::invalid_argument("System::AddImu: the system is not in an inertial mode");
  }
  return impl_->inertial->Add({timestamp, gyro, accel});
}

InertialStatus System::Inertial() const {
  return impl_->inertial ? impl_->inertial->status() : InertialStatus();
}

frontend::FrameResult System::Track(double timestamp, const std::vector<cv::Mat>& images,
                                    const cv::Mat& depth) {
  if (impl_->shut_down) throw std::invalid_argument("System: Track called after Shutdown()");
  impl_->RethrowWorkerError();
  impl_->SyncIfChanged();
  frontend::FrameResult result = impl_->tracker->Track(timestamp, images, depth);
  if (impl_->options.deterministic) impl_->SyncIfChanged();
  FrameRecord record;
  record.result = result;
  record.has_pose = result.has_pose;
  impl_->frames.push_back(record);
  return result;
}

void System::Shutdown() { impl_->Shutdown(); }

io::Trajectory System::Trajectory() const {
  io::Trajectory trajectory;
  const backend::Map& m = impl_->smoother->map();
  // The removals copied first: the records lock is never held together with the Map's lock.
  std::map<backend::KeyframeId, frontend::RemovedKeyframe> removed_by_id;
  {
    std::lock_guard<std::mutex> records_lock(impl_->records_mutex);
    removed_by_id = impl_->removed_by_id;
  }
  auto lock = m.ReadLock();
  for (const FrameRecord& f : impl_->frames) {
    if (!f.has_pose) continue;
    io::StampedPose pose;
    pose.timestamp = f.result.timestamp;
    pose.world_from_body = f.result.world_from_body;
    // A reference removed by keyframe culling: its parent at removal, and so on.
    backend::KeyframeId reference = f.result.reference_keyframe;
    factors::SE3d reference_from_body = f.result.reference_from_body;
    while (reference >= 0 && !m.HasKeyframe(reference)) {
      auto it = removed_by_id.find(reference);
      if (it == removed_by_id.end()) break;
      reference_from_body = it->second.parent_from_removed * reference_from_body;
      reference = it->second.parent;
    }
    if (reference >= 0 && m.HasKeyframe(reference)) {
      pose.world_from_body = m.keyframe(reference).WorldFromBody() * reference_from_body;
    }
    trajectory.push_back(pose);
  }
  return trajectory;
}

io::Trajectory System::KeyframeTrajectory() const {
  io::Trajectory trajectory;
  const backend::Map& m = impl_->smoother->map();
  auto lock = m.ReadLock();
  for (backend::KeyframeId id : m.KeyframeIds()) {
    const backend::Keyframe& kf = m.keyframe(id);
    trajectory.push_back({kf.timestamp, kf.WorldFromBody()});
  }
  return trajectory;
}

const std::vector<FrameRecord>& System::frames() const { return impl_->frames; }

std::vector<KeyframeRecord> System::KeyframeRecords() const {
  std::lock_guard<std::mutex> lock(impl_->records_mutex);
  return impl_->keyframe_records;
}

std::vector<frontend::RemovedKeyframe> System::RemovedKeyframes() const {
  std::lock_guard<std::mutex> lock(impl_->records_mutex);
  return impl_->removed_keyframes;
}

const frontend::PlaceRecognizer* System::place_recognizer() const {
  return impl_->place_recognizer.get();
}

const frontend::KeyframeFeatureStore& System::keyframe_features() const {
  return impl_->keyframe_features;
}

std::vector<backend::KeyframeId> System::LoopCloserKeyframes() const {
  return impl_->loop_closer.ids();
}

const backend::Map& System::map() const { return impl_->smoother->map(); }
const frontend::Tracker& System::tracker() const { return *impl_->tracker; }

void System::SetDatasetMasks(std::vector<cv::Mat> masks) {
  impl_->tracker->SetDatasetMasks(std::move(masks));
}
const SystemOptions& System::options() const { return impl_->options; }

}  // namespace cairn::system
