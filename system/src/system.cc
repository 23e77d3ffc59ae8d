#include "cairn/system/system.h"

#include <set>
#include <stdexcept>
#include <utility>

namespace cairn::system {

void SystemOptions::Check() const {
  tracker.Check();
  smoother.Check();
  if (queue_capacity < 1) throw std::invalid_argument("queue_capacity must be >= 1");
}

System::System(SystemOptions options, const factors::CameraRig& rig,
               const frontend::PluginRegistry& plugins)
    : options_(std::move(options)) {
  options_.Check();
  tracker_ = std::make_unique<frontend::Tracker>(options_.tracker, rig, plugins);
  smoother_ = std::make_unique<backend::Smoother>(options_.smoother, tracker_->tracking_rig());
  tracker_->SetMap(&smoother_->map());
  tracker_->SetKeyframeSink([this](frontend::KeyframeMessage m) { OnKeyframe(std::move(m)); });
  if (!options_.deterministic) worker_ = std::thread([this] { WorkerLoop(); });
}

System::~System() {
  try {
    Shutdown();
  } catch (...) {
  }
}

frontend::FrameResult System::TrackMono(double timestamp, const cv::Mat& image) {
  if (options_.tracker.mode != frontend::SensorMode::kMono) {
    throw std::invalid_argument("TrackMono called on a system in mode " +
                                std::string(frontend::ToString(options_.tracker.mode)));
  }
  return Track(timestamp, {image}, cv::Mat());
}

frontend::FrameResult System::TrackStereo(double timestamp, const cv::Mat& left,
                                          const cv::Mat& right) {
  if (options_.tracker.mode != frontend::SensorMode::kStereo) {
    throw std::invalid_argument("TrackStereo called on a system in mode " +
                                std::string(frontend::ToString(options_.tracker.mode)));
  }
  return Track(timestamp, {left, right}, cv::Mat());
}

frontend::FrameResult System::TrackRgbd(double timestamp, const cv::Mat& image,
                                        const cv::Mat& depth) {
  if (options_.tracker.mode != frontend::SensorMode::kRgbd) {
    throw std::invalid_argument("TrackRgbd called on a system in mode " +
                                std::string(frontend::ToString(options_.tracker.mode)));
  }
  return Track(timestamp, {image}, depth);
}

void System::RecordUnreadableFrame(double timestamp) {
  FrameRecord record;
  record.result.timestamp = timestamp;
  record.result.state = frontend::TrackingState::kLost;
  frames_.push_back(record);
}

frontend::FrameResult System::Track(double timestamp, const std::vector<cv::Mat>& images,
                                    const cv::Mat& depth) {
  if (shut_down_) throw std::invalid_argument("System: Track called after Shutdown()");
  RethrowWorkerError();
  const std::uint64_t version = map_version_.load();
  if (version != synced_version_) {
    tracker_->SyncFromMap();
    synced_version_ = version;
  }
  frontend::FrameResult result = tracker_->Track(timestamp, images, depth);
  if (options_.deterministic && map_version_.load() != synced_version_) {
    tracker_->SyncFromMap();
    synced_version_ = map_version_.load();
  }
  FrameRecord record;
  record.result = result;
  record.has_pose = result.has_pose;
  frames_.push_back(record);
  return result;
}

void System::OnKeyframe(frontend::KeyframeMessage message) {
  if (options_.deterministic) {
    Apply(std::move(message));
    return;
  }
  std::unique_lock<std::mutex> lock(queue_mutex_);
  queue_cv_.wait(lock, [&] {
    return static_cast<int>(queue_.size()) < options_.queue_capacity || worker_error_ != nullptr;
  });
  if (worker_error_) return;  // rethrown by the next Track call
  queue_.push_back(std::move(message));
  queue_cv_.notify_all();
}

void System::Apply(frontend::KeyframeMessage message) {
  backend::Map* map = smoother_->mutable_map();
  {
    auto lock = map->WriteLock();
    for (backend::LandmarkId id : message.culled_landmarks) {
      if (map->HasLandmark(id)) map->RemoveLandmark(id);
    }
    for (backend::Landmark& l : message.new_landmarks) map->AddLandmark(std::move(l));
  }
  // This thread is the only writer: reads without the lock are safe here.
  auto filter = [&](backend::Keyframe* kf) {
    std::set<backend::LandmarkId> seen;
    auto& obs = kf->observations;
    std::vector<backend::Observation> kept;
    kept.reserve(obs.size());
    for (backend::Observation& o : obs) {
      if (map->HasLandmark(o.landmark_id) && seen.insert(o.landmark_id).second) {
        kept.push_back(std::move(o));
      }
    }
    obs = std::move(kept);
  };
  auto insert = [&](backend::Keyframe kf) {
    filter(&kf);
    const backend::KeyframeId id = kf.id;
    const double timestamp = kf.timestamp;
    backend::SmootherSummary summary = smoother_->InsertKeyframe(std::move(kf));
    {
      std::lock_guard<std::mutex> lock(records_mutex_);
      keyframe_records_.push_back({id, timestamp, std::move(summary)});
    }
    ++map_version_;
  };
  if (message.previous_keyframe) insert(std::move(*message.previous_keyframe));
  if (!message.earlier_observations.empty()) {
    auto lock = map->WriteLock();
    for (const backend::Observation& o : message.earlier_observations) {
      if (!map->HasKeyframe(o.keyframe_id) || !map->HasLandmark(o.landmark_id)) continue;
      if (map->keyframe(o.keyframe_id).FindObservation(o.camera_index, o.landmark_id)) continue;
      map->AddObservation(o);
    }
  }
  insert(std::move(message.keyframe));
}

void System::WorkerLoop() {
  for (;;) {
    frontend::KeyframeMessage message;
    {
      std::unique_lock<std::mutex> lock(queue_mutex_);
      queue_cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stop_ and drained
      message = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
      queue_cv_.notify_all();
    }
    try {
      Apply(std::move(message));
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      worker_error_ =
          std::make_exception_ptr(std::runtime_error(std::string("smoother worker: ") + e.what()));
      busy_ = false;
      queue_cv_.notify_all();
      return;
    }
    std::lock_guard<std::mutex> lock(queue_mutex_);
    busy_ = false;
    queue_cv_.notify_all();
  }
}

void System::RethrowWorkerError() {
  std::lock_guard<std::mutex> lock(queue_mutex_);
  if (worker_error_) {
    std::exception_ptr e = worker_error_;
    std::rethrow_exception(e);
  }
}

void System::Shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  if (worker_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      stop_ = true;
    }
    queue_cv_.notify_all();
    worker_.join();
  }
  if (map_version_.load() != synced_version_) {
    tracker_->SyncFromMap();
    synced_version_ = map_version_.load();
  }
  RethrowWorkerError();
}

io::Trajectory System::Trajectory() const {
  io::Trajectory trajectory;
  const backend::Map& m = smoother_->map();
  auto lock = m.ReadLock();
  for (const FrameRecord& f : frames_) {
    if (!f.has_pose) continue;
    io::StampedPose pose;
    pose.timestamp = f.result.timestamp;
    pose.world_from_body = f.result.world_from_body;
    if (f.result.reference_keyframe >= 0 && m.HasKeyframe(f.result.reference_keyframe)) {
      pose.world_from_body =
          m.keyframe(f.result.reference_keyframe).WorldFromBody() * f.result.reference_from_body;
    }
    trajectory.push_back(pose);
  }
  return trajectory;
}

io::Trajectory System::KeyframeTrajectory() const {
  io::Trajectory trajectory;
  const backend::Map& m = smoother_->map();
  auto lock = m.ReadLock();
  for (backend::KeyframeId id : m.KeyframeIds()) {
    const backend::Keyframe& kf = m.keyframe(id);
    trajectory.push_back({kf.timestamp, kf.WorldFromBody()});
  }
  return trajectory;
}

std::vector<KeyframeRecord> System::KeyframeRecords() const {
  std::lock_guard<std::mutex> lock(records_mutex_);
  return keyframe_records_;
}

}  // namespace cairn::system
