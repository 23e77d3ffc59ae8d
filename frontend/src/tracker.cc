#include "cairn/frontend/tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "cairn/frontend/descriptor_distance.h"
#include "cairn/frontend/triangulation.h"

namespace cairn::frontend {

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

constexpr double kChi2Mono = 5.991;

cv::Mat ToGray(const cv::Mat& image, const std::string& what) {
  if (image.empty()) throw std::invalid_argument("Tracker: " + what + " is empty");
  if (image.type() == CV_8UC1) return image;
  if (image.type() == CV_8UC3) {
    cv::Mat gray;
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
    return gray;
  }
  if (image.type() == CV_8UC4) {
    cv::Mat gray;
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
    return gray;
  }
  throw std::invalid_argument("Tracker: " + what + " must be CV_8UC1 or CV_8UC3");
}

// The features `indices` of `set` as a new set.
FeatureSet Subset(const FeatureSet& set, const std::vector<int>& indices) {
  FeatureSet out;
  out.metric = set.metric;
  out.descriptor_type = set.descriptor_type;
  out.has_orientation = set.has_orientation;
  out.image_size = set.image_size;
  out.level_scales = set.level_scales;
  out.keypoints.reserve(indices.size());
  out.descriptors.create(static_cast<int>(indices.size()), set.descriptors.cols,
                         set.descriptors.type());
  for (int k = 0; k < static_cast<int>(indices.size()); ++k) {
    out.keypoints.push_back(set.keypoints[indices[k]]);
    set.descriptors.row(indices[k]).copyTo(out.descriptors.row(k));
  }
  return out;
}

float LevelScale(const FeatureSet& set, int octave) {
  if (set.level_scales.empty()) return 1.0f;
  octave = std::clamp(octave, 0, static_cast<int>(set.level_scales.size()) - 1);
  return set.level_scales[octave];
}

}  // namespace

// ---- enums ----------------------------------------------------------------------------------

const char* ToString(SensorMode mode) {
  switch (mode) {
    case SensorMode::kMono:
      return "mono";
    case SensorMode::kStereo:
      return "stereo";
    case SensorMode::kRgbd:
      return "rgbd";
  }
  return "unknown";
}

SensorMode SensorModeFromString(const std::string& name) {
  if (name == "mono") return SensorMode::kMono;
  if (name == "stereo") return SensorMode::kStereo;
  if (name == "rgbd") return SensorMode::kRgbd;
  throw std::invalid_argument("unknown sensor mode '" + name + "' (known: mono, stereo, rgbd)");
}

const char* ToString(FrameMatching matching) {
  return matching == FrameMatching::kMatcher ? "matcher" : "projection";
}

FrameMatching FrameMatchingFromString(const std::string& name) {
  if (name == "projection") return FrameMatching::kProjection;
  if (name == "matcher") return FrameMatching::kMatcher;
  throw std::invalid_argument("unknown frame_matching '" + name + "' (known: projection, matcher)");
}

factors::SE3d TrackedBodyOffset(SensorMode mode, const factors::CameraRig& rig) {
  if (mode != SensorMode::kMono) return factors::SE3d();
  return factors::SE3d(factors::SO3d(), rig.body_from_cam(0).translation());
}

const char* ToString(TrackingState state) {
  switch (state) {
    case TrackingState::kNotInitialized:
      return "not_initialized";
    case TrackingState::kOk:
      return "ok";
    case TrackingState::kLost:
      return "lost";
  }
  return "unknown";
}

int Frame::NumTracked() const {
  int n = 0;
  for (std::size_t i = 0; i < landmarks.size(); ++i) {
    if (landmarks[i] >= 0 && !outliers[i]) ++n;
  }
  return n;
}

void Frame::ResetAssociations() {
  const int n = num_features();
  right_u.assign(n, -1.0f);
  depth.assign(n, -1.0f);
  landmarks.assign(n, -1);
  outliers.assign(n, false);
}

void TrackerOptions::Check() const {
  auto fail = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument("tracker." + field + " " + what);
  };
  if (features.empty()) fail("features", "must name a plugin");
  if (!(pixel_sigma > 0)) fail("pixel_sigma", "must be > 0");
  if (!(last_frame_radius > 0)) fail("last_frame_radius", "must be > 0");
  if (!(local_map_radius > 0)) fail("local_map_radius", "must be > 0");
  if (min_last_frame_matches < 3) fail("min_last_frame_matches", "must be >= 3");
  if (min_inliers < 3) fail("min_inliers", "must be >= 3");
  pose.Check();
  if (min_frames_between_keyframes < 0) fail("min_frames_between_keyframes", "must be >= 0");
  if (max_frames_between_keyframes < 1 ||
      max_frames_between_keyframes < min_frames_between_keyframes) {
    fail("max_frames_between_keyframes", "must be >= max(1, min_frames_between_keyframes)");
  }
  if (!(max_keyframe_interval > 0)) fail("max_keyframe_interval", "must be > 0");
  if (!(keyframe_tracked_ratio > 0 && keyframe_tracked_ratio <= 1)) {
    fail("keyframe_tracked_ratio", "must be in (0, 1]");
  }
  if (local_keyframes < 1) fail("local_keyframes", "must be >= 1");
  if (triangulation_keyframes < 1) fail("triangulation_keyframes", "must be >= 1");
  if (map_reuse_keyframes < 0) fail("map_reuse_keyframes", "must be >= 0");
  stereo.Check();
  if (!(max_depth_baselines > 0)) fail("max_depth_baselines", "must be > 0");
  if (!(min_depth >= 0)) fail("min_depth", "must be >= 0");
  if (!(max_depth > min_depth)) fail("max_depth", "must be > min_depth");
  if (!(depth_sigma_factor > 0)) fail("depth_sigma_factor", "must be > 0");
  if (min_init_points < 3) fail("min_init_points", "must be >= 3");
  if (max_new_landmarks < 1) fail("max_new_landmarks", "must be >= 1");
  initializer.Check();
  if (!(min_parallax_degrees > 0)) fail("min_parallax_degrees", "must be > 0");
  if (max_init_frames < 1) fail("max_init_frames", "must be >= 1");
  if (!(min_found_ratio >= 0 && min_found_ratio <= 1)) fail("min_found_ratio", "must be in [0, 1]");
  if (max_lost_frames < 1) fail("max_lost_frames", "must be >= 1");
}

// ---- extraction worker ----------------------------------------------------------------------

class Tracker::ExtractionWorker {
 public:
  ExtractionWorker() : thread_([this] { Loop(); }) {}
  ~ExtractionWorker() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  // Runs extractor->Extract(image) in the worker; Wait() returns the result.
  void Submit(FeatureExtractor* extractor, const cv::Mat& image) {
    std::lock_guard<std::mutex> lock(mutex_);
    extractor_ = extractor;
    image_ = image;
    error_ = nullptr;
    pending_ = true;
    done_ = false;
    cv_.notify_all();
  }
  FeatureSet Wait() {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [&] { return done_; });
    if (error_) std::rethrow_exception(error_);
    return std::move(result_);
  }

 private:
  void Loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      cv_.wait(lock, [&] { return stop_ || pending_; });
      if (stop_) return;
      pending_ = false;
      FeatureExtractor* extractor = extractor_;
      const cv::Mat image = image_;
      lock.unlock();
      FeatureSet result;
      std::exception_ptr error;
      try {
        result = extractor->Extract(image);
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      result_ = std::move(result);
      error_ = error;
      done_ = true;
      cv_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable cv_;
  FeatureExtractor* extractor_ = nullptr;
  cv::Mat image_;
  FeatureSet result_;
  std::exception_ptr error_;
  bool pending_ = false;
  bool done_ = false;
  bool stop_ = false;
  std::thread thread_;
};

// ---- local map ------------------------------------------------------------------------------

struct Tracker::LocalLandmark {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  cv::Mat descriptor;  // one row
  int octave = 0;
  float angle = 0.0f;
  double creation_distance = 1.0;  // from the creating camera (m)
  backend::KeyframeId created_by = -1;
  int created_at_keyframe_count = 0;  // num_keyframes() when created
  int visible = 1;
  int found = 1;
  int keyframe_observations = 1;
  backend::KeyframeId last_keyframe = -1;
  bool revived = false;  // brought back from the archive: forgotten again, never culled
};

struct Tracker::LocalKeyframe {
  backend::KeyframeId id = -1;
  factors::SE3d world_from_body;
  Frame frame;  // features and associations (images dropped)
  int tracked = 0;
};

Tracker::Tracker(TrackerOptions options, const factors::CameraRig& rig,
                 const PluginRegistry& plugins)
    : options_(std::move(options)), input_rig_(rig) {
  options_.Check();
  const int needed = options_.mode == SensorMode::kStereo ? 2 : 1;
  if (rig.num_cameras() < needed) {
    throw std::invalid_argument(std::string("Tracker: ") + ToString(options_.mode) + " needs " +
                                std::to_string(needed) + " camera(s), the rig has " +
                                std::to_string(rig.num_cameras()));
  }
  if (options_.mode == SensorMode::kStereo) {
    rectifier_ = std::make_unique<StereoRectifier>(rig, 0, 1);
    tracking_rig_ = rectifier_->rectified_rig();
    if (options_.stereo.max_disparity <= options_.stereo.min_disparity) {
      throw std::invalid_argument("tracker.stereo.max_disparity must be > min_disparity");
    }
  } else {
    // Mono: the body frame sits at the camera centre (its orientation kept). The lever arm's
    // metric length has no meaning at the map's unknown scale, and a rotating metric offset in a
    // map of another unit would bend the trajectory.
    tracking_rig_.AddCamera(rig.name(0), rig.camera(0),
                            TrackedBodyOffset(options_.mode, rig).Inverse() * rig.body_from_cam(0));
  }
  extractor_ = plugins.CreateFeatureExtractor(options_.features, options_.extractor_options);
  if (options_.mode == SensorMode::kStereo) {
    right_extractor_ =
        plugins.CreateFeatureExtractor(options_.features, options_.extractor_options);
    if (options_.stereo_every_frame && options_.parallel_extraction) {
      // Two extractions at once: one thread each.
      right_worker_ = std::make_unique<ExtractionWorker>();
      extractor_->SetMaxThreads(1);
      right_extractor_->SetMaxThreads(1);
    }
  }
  matcher_ = plugins.CreateMatcher(options_.features, options_.matcher_options);
}

Tracker::~Tracker() = default;

// ---- frame construction -----------------------------------------------------------------------

void Tracker::BuildFrame(double timestamp, const std::vector<cv::Mat>& images, const cv::Mat& depth,
                         Frame* frame) {
  frame->id = next_frame_id_++;
  frame->timestamp = timestamp;
  const factors::Camera& cam0 = input_rig_.camera(0);
  auto check_size = [&](const cv::Mat& m, int camera, const std::string& what) {
    const factors::Camera& c = input_rig_.camera(camera);
    if (m.cols != c.width() || m.rows != c.height()) {
      throw std::invalid_argument("Tracker: " + what + " is " + std::to_string(m.cols) + "x" +
                                  std::to_string(m.rows) + ", the calibration says " +
                                  std::to_string(c.width()) + "x" + std::to_string(c.height()));
    }
  };
  if (options_.mode == SensorMode::kStereo) {
    const cv::Mat left = ToGray(images[0], "the left image");
    const cv::Mat right = ToGray(images[1], "the right image");
    check_size(left, 0, "the left image");
    check_size(right, 1, "the right image");
    cv::Mat left_rect;
    rectifier_->RectifyOne(0, left, &left_rect);
    frame->images = {left_rect};
    frame->pending_right = right;
    if (options_.stereo_every_frame && options_.parallel_extraction) {
      cv::Mat right_rect;
      rectifier_->RectifyOne(1, right, &right_rect);
      right_worker_->Submit(right_extractor_.get(), right_rect);
      frame->features = {extractor_->Extract(left_rect)};
      FeatureSet right_features = right_worker_->Wait();
      frame->ResetAssociations();
      MatchStereo(right_rect, std::move(right_features), frame);
    } else {
      frame->features = {extractor_->Extract(left_rect)};
      frame->ResetAssociations();
      if (options_.stereo_every_frame) CompleteStereo(frame);
    }
  } else {
    const cv::Mat gray = ToGray(images[0], "the image");
    check_size(gray, 0, "the image");
    frame->images = {gray};
    frame->features = {extractor_->Extract(gray)};
    frame->ResetAssociations();
    if (options_.mode == SensorMode::kRgbd) {
      if (depth.empty()) throw std::invalid_argument("Tracker: RGB-D mode needs a depth image");
      if (depth.type() != CV_32FC1) {
        throw std::invalid_argument("Tracker: the depth image must be CV_32FC1 (metres)");
      }
      if (depth.cols != cam0.width() || depth.rows != cam0.height()) {
        throw std::invalid_argument("Tracker: the depth image size differs from the image");
      }
      for (int i = 0; i < frame->num_features(); ++i) {
        const Keypoint& kp = frame->features[0].keypoints[i];
        const int x = std::clamp(static_cast<int>(std::lround(kp.x)), 0, depth.cols - 1);
        const int y = std::clamp(static_cast<int>(std::lround(kp.y)), 0, depth.rows - 1);
        const float z = depth.at<float>(y, x);
        if (std::isfinite(z) && z > options_.min_depth && z < options_.max_depth) {
          frame->depth[i] = z;
        }
      }
    }
  }
}

void Tracker::MatchStereo(const cv::Mat& right_rect, FeatureSet right_features, Frame* frame) {
  frame->images.resize(1);
  frame->images.push_back(right_rect);
  frame->features.resize(1);
  frame->features.push_back(std::move(right_features));
  frame->pending_right.release();
  frame->right_u = ComputeStereoMatches(frame->features[0], frame->features[1], frame->images[0],
                                        right_rect, options_.stereo);
  const double bf = rectifier_->fx() * rectifier_->baseline();
  for (int i = 0; i < frame->num_features(); ++i) {
    if (frame->right_u[i] < 0) continue;
    const double d = frame->features[0].keypoints[i].x - frame->right_u[i];
    frame->depth[i] = d > 0 ? static_cast<float>(bf / d) : -1.0f;
    if (d <= 0) frame->right_u[i] = -1.0f;
  }
}

void Tracker::CompleteStereo(Frame* frame, double* extraction_ms) {
  if (options_.mode != SensorMode::kStereo || frame->pending_right.empty()) return;
  const Clock::time_point t = Clock::now();
  cv::Mat right_rect;
  rectifier_->RectifyOne(1, frame->pending_right, &right_rect);
  MatchStereo(right_rect, right_extractor_->Extract(right_rect), frame);
  if (extraction_ms) *extraction_ms += Ms(t, Clock::now());
}

// ---- public entry ------------------------------------------------------------------------------

FrameResult Tracker::Track(double timestamp, const std::vector<cv::Mat>& images,
                           const cv::Mat& depth) {
  const int needed = options_.mode == SensorMode::kStereo ? 2 : 1;
  if (static_cast<int>(images.size()) != needed) {
    throw std::invalid_argument(std::string("Tracker: ") + ToString(options_.mode) + " takes " +
                                std::to_string(needed) + " image(s), got " +
                                std::to_string(images.size()));
  }
  if (!std::isfinite(timestamp)) throw std::invalid_argument("Tracker: non-finite timestamp");
  return TrackInternal(timestamp, images, depth);
}

FrameResult Tracker::TrackInternal(double timestamp, const std::vector<cv::Mat>& images,
                                   const cv::Mat& depth) {
  const Clock::time_point t0 = Clock::now();
  Frame frame;
  BuildFrame(timestamp, images, depth, &frame);
  FrameResult result;
  result.frame_id = frame.id;
  result.timestamp = timestamp;
  result.num_features = frame.num_features();
  result.timing.extraction = Ms(t0, Clock::now());

  bool keyframe_made = false;
  if (state_ == TrackingState::kNotInitialized) {
    CompleteStereo(&frame, &result.timing.extraction);
    const Clock::time_point tm = Clock::now();
    const bool ok =
        options_.mode == SensorMode::kMono ? InitializeMono(&frame) : InitializeStereoRgbd(&frame);
    result.timing.mapping = Ms(tm, Clock::now());
    if (ok) {
      state_ = TrackingState::kOk;
      keyframe_made = true;
    }
  } else {
    int num_matches = 0;
    bool ok = TrackFrame(&frame, &result.timing, &num_matches);
    result.num_matches = num_matches;
    if (!ok) CompleteStereo(&frame, &result.timing.extraction);
    if (!ok && lost_hook_) {
      if (std::optional<factors::SE3d> pose = lost_hook_(frame)) {
        frame.world_from_body = *pose;
        // Drop the failed attempt's associations; the stereo/depth data stay.
        frame.landmarks.assign(frame.num_features(), -1);
        frame.outliers.assign(frame.num_features(), false);
        ok = TrackFrame(&frame, &result.timing, &num_matches);
      }
    }
    if (ok) {
      state_ = TrackingState::kOk;
      consecutive_lost_ = 0;
      for (int i = 0; i < frame.num_features(); ++i) {
        if (frame.landmarks[i] < 0 || frame.outliers[i]) continue;
        auto it = landmarks_.find(frame.landmarks[i]);
        if (it != landmarks_.end()) ++it->second->found;
      }
      if (NeedKeyframe(&frame, &result.timing.extraction)) {
        CompleteStereo(&frame, &result.timing.extraction);
        const Clock::time_point tm = Clock::now();
        CreateKeyframe(&frame);
        keyframe_made = true;
        result.timing.mapping = Ms(tm, Clock::now());
      }
    } else {
      state_ = TrackingState::kLost;
      ++num_lost_frames_;
      ++consecutive_lost_;
      if (consecutive_lost_ >= options_.max_lost_frames) {
        const Clock::time_point tm = Clock::now();
        if (options_.mode == SensorMode::kMono) {
          ResetMap();
        } else if (InitializeStereoRgbd(&frame)) {
          // Re-initialised at the predicted pose: tracking continues from a fresh local map.
          state_ = TrackingState::kOk;
          consecutive_lost_ = 0;
          keyframe_made = true;
        }
        result.timing.mapping = Ms(tm, Clock::now());
      }
    }
  }

  if (state_ == TrackingState::kLost && frame.has_pose) {
    // Keep the predicted pose but drop the velocity, so a failure does not extrapolate forever.
    velocity_.reset();
  } else if (frame.has_pose && last_frame_.has_pose && !keyframe_made) {
    velocity_ = last_frame_.world_from_body.Inverse() * frame.world_from_body;
  } else if (frame.has_pose && last_frame_.has_pose) {
    velocity_ = last_frame_.world_from_body.Inverse() * frame.world_from_body;
  }

  result.state = state_;
  result.has_pose = frame.has_pose;
  result.world_from_body = frame.world_from_body;
  result.is_keyframe = keyframe_made;
  result.num_inliers = frame.NumTracked();
  result.reference_keyframe = frame.reference_keyframe;
  if (frame.reference_keyframe >= 0) {
    auto it = keyframes_.find(frame.reference_keyframe);
    if (it != keyframes_.end()) {
      result.reference_from_body = it->second->world_from_body.Inverse() * frame.world_from_body;
    }
    last_reference_from_body_ = result.reference_from_body;
  }
  if (frame.has_pose || state_ == TrackingState::kNotInitialized) {
    frame.images.clear();
    frame.pending_right.release();
    last_frame_ = std::move(frame);
  }
  result.timing.total = Ms(t0, Clock::now());
  return result;
}

// ---- initialisation ---------------------------------------------------------------------------

bool Tracker::InitializeStereoRgbd(Frame* frame) {
  CompleteStereo(frame);
  int with_depth = 0;
  for (float d : frame->depth) with_depth += d > 0 ? 1 : 0;
  if (with_depth < options_.min_init_points) return false;
  if (!frame->has_pose) {
    frame->world_from_body = options_.initial_world_from_body;
    frame->has_pose = true;
  }
  // Drop the associations a failed tracking attempt left.
  frame->landmarks.assign(frame->num_features(), -1);
  frame->outliers.assign(frame->num_features(), false);
  CreateKeyframe(frame);
  return true;
}

bool Tracker::InitializeMono(Frame* frame) {
  const int kMinFeatures = 100;
  if (frame->num_features() < kMinFeatures) {
    mono_reference_ = Frame();
    return false;
  }
  if (mono_reference_.num_features() < kMinFeatures ||
      frame->id - mono_reference_.id > options_.max_init_frames) {
    mono_reference_ = *frame;
    mono_reference_.images.clear();
    return false;
  }
  const std::vector<FeatureMatch> matches =
      matcher_->Match(mono_reference_.features[0], frame->features[0]);
  if (static_cast<int>(matches.size()) < options_.initializer.min_triangulated) {
    if (matches.size() < 30) {
      mono_reference_ = *frame;
      mono_reference_.images.clear();
    }
    return false;
  }
  std::vector<Eigen::Vector2d> uv1, uv2;
  for (const FeatureMatch& m : matches) {
    const Keypoint& a = mono_reference_.features[0].keypoints[m.index_a];
    const Keypoint& b = frame->features[0].keypoints[m.index_b];
    uv1.emplace_back(a.x, a.y);
    uv2.emplace_back(b.x, b.y);
  }
  const TwoViewResult two_view =
      InitializeTwoView(tracking_rig_.camera(0), uv1, uv2, options_.initializer);
  if (!two_view.success) return false;

  const factors::SE3d& body_from_cam = tracking_rig_.body_from_cam(0);
  const factors::SE3d world_from_body0 = options_.initial_world_from_body;
  const factors::SE3d world_from_cam1 = world_from_body0 * body_from_cam;
  const factors::SE3d world_from_cam2 = world_from_cam1 * two_view.cam1_from_cam2;
  const factors::SE3d world_from_body1 = world_from_cam2 * body_from_cam.Inverse();

  Frame& ref = mono_reference_;
  ref.ResetAssociations();
  ref.world_from_body = world_from_body0;
  ref.has_pose = true;
  frame->world_from_body = world_from_body1;
  frame->has_pose = true;

  KeyframeMessage message;
  const backend::KeyframeId id0 = next_keyframe_id_++;
  const backend::KeyframeId id1 = next_keyframe_id_++;
  backend::Keyframe kf0, kf1;
  kf0.id = id0;
  kf0.timestamp = ref.timestamp;
  kf0.SetWorldFromBody(world_from_body0);
  kf1.id = id1;
  kf1.timestamp = frame->timestamp;
  kf1.SetWorldFromBody(world_from_body1);
  for (std::size_t k = 0; k < matches.size(); ++k) {
    if (!two_view.points_in_cam1[k]) continue;
    const int ia = matches[k].index_a, ib = matches[k].index_b;
    const backend::LandmarkId lid = next_landmark_id_++;
    const Eigen::Vector3d p = world_from_cam1 * *two_view.points_in_cam1[k];
    backend::Landmark landmark;
    landmark.id = lid;
    landmark.point_in_world = p;
    message.new_landmarks.push_back(landmark);
    const Keypoint& ka = ref.features[0].keypoints[ia];
    const Keypoint& kb = frame->features[0].keypoints[ib];
    backend::Observation o0;
    o0.keyframe_id = id0;
    o0.landmark_id = lid;
    o0.uv = Eigen::Vector2d(ka.x, ka.y);
    o0.sigma = options_.pixel_sigma * ka.scale;
    kf0.observations.push_back(o0);
    backend::Observation o1 = o0;
    o1.keyframe_id = id1;
    o1.uv = Eigen::Vector2d(kb.x, kb.y);
    o1.sigma = options_.pixel_sigma * kb.scale;
    kf1.observations.push_back(o1);
    ref.landmarks[ia] = lid;
    frame->landmarks[ib] = lid;
    auto local = std::make_unique<LocalLandmark>();
    local->point = p;
    local->descriptor = frame->features[0].descriptors.row(ib).clone();
    local->octave = kb.octave;
    local->angle = kb.angle;
    local->creation_distance = (p - world_from_cam2.translation()).norm();
    local->created_by = id1;
    local->created_at_keyframe_count = 2;
    local->keyframe_observations = 2;
    local->last_keyframe = id1;
    landmarks_[lid] = std::move(local);
  }
  for (backend::KeyframeId id : {id0, id1}) {
    auto local = std::make_unique<LocalKeyframe>();
    local->id = id;
    local->world_from_body = id == id0 ? world_from_body0 : world_from_body1;
    local->frame = id == id0 ? ref : *frame;
    local->frame.images.clear();
    local->frame.reference_keyframe = id;
    local->tracked = two_view.num_triangulated;
    keyframes_[id] = std::move(local);
    keyframe_order_.push_back(id);
  }
  frame->reference_keyframe = id1;
  last_keyframe_frame_id_ = frame->id;
  last_keyframe_timestamp_ = frame->timestamp;
  last_keyframe_tracked_ = two_view.num_triangulated;
  message.previous_keyframe = std::move(kf0);
  message.keyframe = std::move(kf1);
  velocity_.reset();
  if (keyframe_callback_) {
    keyframe_callback_(keyframes_[id0]->frame, id0);
    keyframe_callback_(*frame, id1);
  }
  if (sink_) sink_(std::move(message));
  mono_reference_ = Frame();
  return true;
}

void Tracker::ResetMap() {
  landmarks_.clear();
  archived_landmarks_.clear();
  last_revival_keyframe_ = -1;
  keyframes_.clear();
  keyframe_order_.clear();
  pending_culled_.clear();
  velocity_.reset();
  mono_reference_ = Frame();
  state_ = TrackingState::kNotInitialized;
  consecutive_lost_ = 0;
  last_frame_ = Frame();
}

// ---- tracking ---------------------------------------------------------------------------------

int Tracker::MatchByProjection(const std::vector<backend::LandmarkId>& ids,
                               const factors::SE3d& pose, float radius, bool check_orientation,
                               Frame* frame) {
  const FeatureSet& features = frame->features[0];
  if (ids.empty() || features.empty()) return 0;
  const factors::Camera& camera = tracking_rig_.camera(0);
  const factors::SE3d cam_from_world = (pose * tracking_rig_.body_from_cam(0)).Inverse();
  const float log_scale =
      features.level_scales.size() > 1 ? std::log(features.level_scales[1]) : std::log(1.2f);
  const int num_levels = static_cast<int>(features.level_scales.size());
  std::set<backend::LandmarkId> present;
  for (backend::LandmarkId id : frame->landmarks) {
    if (id >= 0) present.insert(id);
  }
  std::vector<int> rows;
  std::vector<backend::LandmarkId> candidates;
  FeatureSet a;
  a.metric = features.metric;
  a.descriptor_type = features.descriptor_type;
  a.has_orientation = features.has_orientation;
  a.image_size = features.image_size;
  a.level_scales = features.level_scales;
  MatchOptions options;
  std::vector<cv::Mat> descriptor_rows;
  for (backend::LandmarkId id : ids) {
    if (present.count(id)) continue;
    auto it = landmarks_.find(id);
    if (it == landmarks_.end()) continue;
    const LocalLandmark& l = *it->second;
    const Eigen::Vector3d p = cam_from_world * l.point;
    if (p.z() <= 0.05) continue;
    Eigen::Vector2d uv;
    if (!camera.Project(p, &uv) || !camera.IsInImage(uv, 1.0)) continue;
    const double distance = p.norm();
    int octave = l.octave + static_cast<int>(
                                std::lround(std::log(l.creation_distance / distance) / log_scale));
    octave = std::clamp(octave, 0, std::max(0, num_levels - 1));
    ++it->second->visible;
    Keypoint kp;
    kp.x = static_cast<float>(uv.x());
    kp.y = static_cast<float>(uv.y());
    kp.octave = octave;
    kp.scale = LevelScale(features, octave);
    kp.angle = l.angle;
    a.keypoints.push_back(kp);
    descriptor_rows.push_back(l.descriptor);
    options.predicted_in_b.emplace_back(kp.x, kp.y);
    options.search_radii.push_back(radius * kp.scale);
    options.predicted_octaves.push_back(octave);
    candidates.push_back(id);
  }
  if (candidates.empty()) return 0;
  cv::vconcat(descriptor_rows, a.descriptors);
  options.octave_window = 1;
  options.check_orientation = check_orientation && features.has_orientation;
  const std::vector<FeatureMatch> matches = matcher_->Match(a, features, options);
  int added = 0;
  for (const FeatureMatch& m : matches) {
    if (frame->landmarks[m.index_b] >= 0) continue;
    frame->landmarks[m.index_b] = candidates[m.index_a];
    frame->outliers[m.index_b] = false;
    ++added;
  }
  return added;
}

int Tracker::MatchLastKeyframe(Frame* frame) {
  if (keyframe_order_.empty()) return 0;
  return MatchTrackedLandmarks(keyframes_.at(keyframe_order_.back())->frame, frame);
}

int Tracker::MatchTrackedLandmarks(const Frame& reference, Frame* frame) {
  std::vector<int> with_landmark;
  for (int i = 0; i < reference.num_features(); ++i) {
    const backend::LandmarkId id = reference.landmarks[i];
    if (id >= 0 && !reference.outliers[i] && landmarks_.count(id)) with_landmark.push_back(i);
  }
  if (with_landmark.empty() || frame->features[0].empty()) return 0;
  const FeatureSet a = Subset(reference.features[0], with_landmark);
  const std::vector<FeatureMatch> matches = matcher_->Match(a, frame->features[0]);
  int added = 0;
  for (const FeatureMatch& m : matches) {
    if (frame->landmarks[m.index_b] >= 0) continue;
    frame->landmarks[m.index_b] = reference.landmarks[with_landmark[m.index_a]];
    frame->outliers[m.index_b] = false;
    ++added;
  }
  return added;
}

int Tracker::OptimizeFramePose(Frame* frame) {
  std::vector<PoseObservation> observations;
  std::vector<int> feature_of;
  const FeatureSet& features = frame->features[0];
  for (int i = 0; i < frame->num_features(); ++i) {
    if (frame->landmarks[i] < 0) continue;
    auto it = landmarks_.find(frame->landmarks[i]);
    if (it == landmarks_.end()) {
      frame->landmarks[i] = -1;
      continue;
    }
    const Keypoint& kp = features.keypoints[i];
    PoseObservation o;
    o.camera_index = 0;
    o.uv = Eigen::Vector2d(kp.x, kp.y);
    o.sigma = options_.pixel_sigma * kp.scale;
    if (options_.mode == SensorMode::kStereo && frame->right_u[i] >= 0) {
      o.uv_right = Eigen::Vector2d(frame->right_u[i], kp.y);
      o.right_camera_index = 1;
    } else if (options_.mode == SensorMode::kRgbd && frame->depth[i] > 0) {
      o.depth = frame->depth[i];
      o.depth_sigma = options_.depth_sigma_factor * frame->depth[i] * frame->depth[i];
    }
    o.point_in_world = it->second->point;
    observations.push_back(o);
    feature_of.push_back(i);
  }
  if (static_cast<int>(observations.size()) < 3) return 0;
  std::vector<bool> inliers;
  factors::SE3d pose = frame->world_from_body;
  const PoseOptimizerSummary summary =
      OptimizePose(tracking_rig_, observations, options_.pose, &pose, &inliers);
  if (!summary.success) return 0;
  frame->world_from_body = pose;
  int n = 0;
  for (std::size_t k = 0; k < feature_of.size(); ++k) {
    const int i = feature_of[k];
    if (inliers[k]) {
      frame->outliers[i] = false;
      ++n;
    } else {
      frame->landmarks[i] = -1;  // drop the association (ORB-SLAM discards outliers)
      frame->outliers[i] = false;
    }
  }
  return n;
}

std::vector<backend::LandmarkId> Tracker::LocalLandmarkIds(const Frame& frame) {
  ReviveCovisibleLandmarks(frame);
  std::vector<backend::LandmarkId> ids;
  ids.reserve(landmarks_.size());
  for (const auto& [id, l] : landmarks_) ids.push_back(id);
  return ids;
}

void Tracker::ReviveCovisibleLandmarks(const Frame& frame) {
  if (map_ == nullptr || options_.map_reuse_keyframes <= 0 || archived_landmarks_.empty() ||
      frame.reference_keyframe < 0) {
    return;
  }
  // Once per reference keyframe: revived landmarks stay in the local map until it moves on.
  if (frame.reference_keyframe == last_revival_keyframe_) return;
  auto lock = map_->ReadLock();
  if (!map_->HasKeyframe(frame.reference_keyframe)) return;
  last_revival_keyframe_ = frame.reference_keyframe;
  // ORB-SLAM's local map reaches the keyframes covisible with the reference one; those that left
  // the tracker's window bring their landmarks back, at the back-end's latest positions.
  std::vector<backend::KeyframeId> sources =
      map_->BestCovisible(frame.reference_keyframe, options_.map_reuse_keyframes);
  // A place seen long ago shares no landmark with the window: also the keyframes that look at it
  // from nearby (camera centres within half the frame's median scene depth, optical axes within
  // 30 degrees), nearest first.
  std::vector<double> depths;
  const factors::SE3d cam_from_world =
      (frame.world_from_body * tracking_rig_.body_from_cam(0)).Inverse();
  for (backend::LandmarkId lid : frame.landmarks) {
    auto it = lid >= 0 ? landmarks_.find(lid) : landmarks_.end();
    if (it != landmarks_.end()) depths.push_back((cam_from_world * it->second->point).z());
  }
  if (!depths.empty()) {
    std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
    const double radius = 0.5 * depths[depths.size() / 2];
    const factors::SE3d world_from_cam = cam_from_world.Inverse();
    const Eigen::Vector3d axis = world_from_cam.rotation() * Eigen::Vector3d::UnitZ();
    std::vector<std::pair<double, backend::KeyframeId>> nearby;
    for (backend::KeyframeId k : map_->KeyframeIds()) {
      if (keyframes_.count(k) > 0) continue;
      const factors::SE3d kf_world_from_cam =
          map_->keyframe(k).WorldFromBody() * tracking_rig_.body_from_cam(0);
      const double distance =
          (kf_world_from_cam.translation() - world_from_cam.translation()).norm();
      const Eigen::Vector3d kf_axis = kf_world_from_cam.rotation() * Eigen::Vector3d::UnitZ();
      if (distance < radius && kf_axis.dot(axis) > std::cos(M_PI / 6)) {
        nearby.emplace_back(distance, k);
      }
    }
    std::sort(nearby.begin(), nearby.end());
    for (std::size_t i = 0; i < nearby.size() && static_cast<int>(i) < options_.map_reuse_keyframes;
         ++i) {
      sources.push_back(nearby[i].second);
    }
  }
  for (backend::KeyframeId k : sources) {
    if (keyframes_.count(k) > 0) continue;
    for (const backend::Observation& o : map_->keyframe(k).observations) {
      auto it = archived_landmarks_.find(o.landmark_id);
      if (it == archived_landmarks_.end()) continue;
      if (map_->HasLandmark(o.landmark_id)) {
        it->second->point = map_->landmark(o.landmark_id).point_in_world;
        it->second->revived = true;
        it->second->last_keyframe = keyframe_order_.empty() ? -1 : keyframe_order_.back();
        landmarks_[o.landmark_id] = std::move(it->second);
      }
      archived_landmarks_.erase(it);
    }
  }
}

bool Tracker::TrackFrame(Frame* frame, FrameTiming* timing, int* num_matches) {
  if (!last_frame_.has_pose) return false;
  // Motion prior.
  factors::SE3d prior = last_frame_.world_from_body;
  std::optional<factors::SE3d> hooked;
  if (motion_prior_hook_) {
    hooked =
        motion_prior_hook_(last_frame_.timestamp, last_frame_.world_from_body, frame->timestamp);
  }
  if (hooked) {
    prior = *hooked;
  } else if (velocity_) {
    prior = last_frame_.world_from_body * *velocity_;
  }
  frame->world_from_body = prior;
  frame->has_pose = true;
  frame->reference_keyframe = keyframe_order_.empty() ? -1 : keyframe_order_.back();
  if (frame->features[0].empty()) return false;

  // 1. Against the last frame.
  Clock::time_point t = Clock::now();
  std::vector<backend::LandmarkId> last_ids;
  for (int i = 0; i < last_frame_.num_features(); ++i) {
    if (last_frame_.landmarks[i] >= 0 && !last_frame_.outliers[i]) {
      last_ids.push_back(last_frame_.landmarks[i]);
    }
  }
  int matched = 0;
  if (options_.frame_matching == FrameMatching::kMatcher) {
    matched = MatchTrackedLandmarks(last_frame_, frame);
  } else {
    matched = MatchByProjection(last_ids, prior, options_.last_frame_radius, true, frame);
    if (matched < options_.min_last_frame_matches) {
      frame->landmarks.assign(frame->num_features(), -1);
      matched = MatchByProjection(last_ids, prior, 2.0f * options_.last_frame_radius, true, frame);
    }
  }
  timing->matching += Ms(t, Clock::now());
  int inliers = 0;
  if (matched >= options_.min_last_frame_matches) {
    t = Clock::now();
    inliers = OptimizeFramePose(frame);
    timing->pose_optimization += Ms(t, Clock::now());
  }
  // 2. Fallback: descriptor matching against the last keyframe.
  if (inliers < options_.min_last_frame_matches) {
    t = Clock::now();
    frame->landmarks.assign(frame->num_features(), -1);
    frame->outliers.assign(frame->num_features(), false);
    frame->world_from_body = prior;
    matched = MatchLastKeyframe(frame);
    timing->matching += Ms(t, Clock::now());
    if (matched < 3) return false;
    t = Clock::now();
    inliers = OptimizeFramePose(frame);
    timing->pose_optimization += Ms(t, Clock::now());
    if (inliers < 3) return false;
  }
  // 3. Local map.
  t = Clock::now();
  const std::vector<backend::LandmarkId> local = LocalLandmarkIds(*frame);
  MatchByProjection(local, frame->world_from_body, options_.local_map_radius, false, frame);
  *num_matches = 0;
  for (backend::LandmarkId id : frame->landmarks) *num_matches += id >= 0 ? 1 : 0;
  timing->matching += Ms(t, Clock::now());
  t = Clock::now();
  inliers = OptimizeFramePose(frame);
  timing->pose_optimization += Ms(t, Clock::now());
  return inliers >= options_.min_inliers;
}

// ---- keyframes --------------------------------------------------------------------------------

bool Tracker::NeedKeyframe(Frame* frame_in, double* extraction_ms) {
  const Frame& frame = *frame_in;
  const std::int64_t since = frame.id - last_keyframe_frame_id_;
  if (since < options_.min_frames_between_keyframes) return false;
  if (since >= options_.max_frames_between_keyframes) return true;
  if (frame.timestamp - last_keyframe_timestamp_ >= options_.max_keyframe_interval) return true;
  const int tracked = frame.NumTracked();
  if (tracked < options_.keyframe_tracked_ratio * last_keyframe_tracked_) return true;
  if (options_.mode != SensorMode::kMono) {
    const double max_depth = options_.mode == SensorMode::kStereo
                                 ? options_.max_depth_baselines * rectifier_->baseline()
                                 : options_.max_depth;
    const factors::SE3d cam_from_world =
        (frame.world_from_body * tracking_rig_.body_from_cam(0)).Inverse();
    int close_tracked = 0;
    for (int i = 0; i < frame.num_features(); ++i) {
      if (frame.landmarks[i] < 0 || frame.outliers[i]) continue;
      double z = frame.depth[i];
      if (z <= 0) {
        auto it = landmarks_.find(frame.landmarks[i]);
        if (it == landmarks_.end()) continue;
        z = (cam_from_world * it->second->point).z();
      }
      if (z > 0 && z <= max_depth) ++close_tracked;
    }
    if (close_tracked >= 100) return false;
    CompleteStereo(frame_in, extraction_ms);
    int close_untracked = 0;
    for (int i = 0; i < frame.num_features(); ++i) {
      const bool tracked = frame.landmarks[i] >= 0 && !frame.outliers[i];
      if (!tracked && frame.depth[i] > 0 && frame.depth[i] <= max_depth) ++close_untracked;
    }
    if (close_untracked > 70) return true;
  }
  return false;
}

std::vector<backend::LandmarkId> Tracker::CullLandmarks() {
  std::vector<backend::LandmarkId> culled;
  const int count = num_keyframes();
  const backend::KeyframeId oldest = keyframe_order_.empty() ? 0 : keyframe_order_.front();
  for (auto it = landmarks_.begin(); it != landmarks_.end();) {
    const LocalLandmark& l = *it->second;
    const int age = count - l.created_at_keyframe_count;
    bool cull = false;
    bool forget = false;
    if (!l.revived && age >= 2 && l.visible > 0 &&
        static_cast<double>(l.found) / l.visible < options_.min_found_ratio) {
      cull = true;
    } else if (!l.revived && age >= 2 && l.keyframe_observations < 2) {
      cull = true;
    } else if (l.last_keyframe < oldest) {
      forget = true;  // out of the local window: stays in the Map (and the archive)
    }
    if (cull) culled.push_back(it->first);
    if (forget && options_.map_reuse_keyframes > 0) {
      archived_landmarks_[it->first] = std::move(it->second);
    }
    if (cull || forget) {
      it = landmarks_.erase(it);
    } else {
      ++it;
    }
  }
  return culled;
}

void Tracker::CreateKeyframe(Frame* frame) {
  CompleteStereo(frame);
  const backend::KeyframeId id = next_keyframe_id_++;
  const FeatureSet& features = frame->features[0];
  const factors::SE3d& body_from_cam = tracking_rig_.body_from_cam(0);
  const factors::SE3d world_from_cam = frame->world_from_body * body_from_cam;
  const factors::Camera& camera = tracking_rig_.camera(0);

  KeyframeMessage message;
  backend::Keyframe& kf = message.keyframe;
  kf.id = id;
  kf.timestamp = frame->timestamp;
  kf.SetWorldFromBody(frame->world_from_body);

  auto make_observation = [&](int i, backend::LandmarkId lid) {
    const Keypoint& kp = features.keypoints[i];
    backend::Observation o;
    o.keyframe_id = id;
    o.camera_index = 0;
    o.landmark_id = lid;
    o.uv = Eigen::Vector2d(kp.x, kp.y);
    o.sigma = options_.pixel_sigma * kp.scale;
    if (options_.mode == SensorMode::kStereo && frame->right_u[i] >= 0) {
      o.uv_right = Eigen::Vector2d(frame->right_u[i], kp.y);
      o.right_camera_index = 1;
    } else if (options_.mode == SensorMode::kRgbd && frame->depth[i] > 0) {
      o.depth = frame->depth[i];
      o.depth_sigma = options_.depth_sigma_factor * frame->depth[i] * frame->depth[i];
    }
    return o;
  };

  // Observations of tracked landmarks.
  std::set<backend::LandmarkId> observed;
  int tracked = 0;
  for (int i = 0; i < frame->num_features(); ++i) {
    const backend::LandmarkId lid = frame->landmarks[i];
    if (lid < 0 || frame->outliers[i]) continue;
    auto it = landmarks_.find(lid);
    if (it == landmarks_.end() || !observed.insert(lid).second) {
      frame->landmarks[i] = -1;
      continue;
    }
    kf.observations.push_back(make_observation(i, lid));
    ++it->second->keyframe_observations;
    it->second->last_keyframe = id;
    ++tracked;
  }

  auto add_landmark = [&](int i, const Eigen::Vector3d& p) {
    const backend::LandmarkId lid = next_landmark_id_++;
    backend::Landmark landmark;
    landmark.id = lid;
    landmark.point_in_world = p;
    message.new_landmarks.push_back(landmark);
    kf.observations.push_back(make_observation(i, lid));
    frame->landmarks[i] = lid;
    frame->outliers[i] = false;
    const Keypoint& kp = features.keypoints[i];
    auto local = std::make_unique<LocalLandmark>();
    local->point = p;
    local->descriptor = features.descriptors.row(i).clone();
    local->octave = kp.octave;
    local->angle = kp.angle;
    local->creation_distance = std::max(1e-3, (p - world_from_cam.translation()).norm());
    local->created_by = id;
    local->created_at_keyframe_count = num_keyframes() + 1;
    local->keyframe_observations = 1;
    local->last_keyframe = id;
    landmarks_[lid] = std::move(local);
    return lid;
  };

  // New landmarks.
  if (options_.mode != SensorMode::kMono) {
    const double max_depth = options_.mode == SensorMode::kStereo
                                 ? options_.max_depth_baselines * rectifier_->baseline()
                                 : options_.max_depth;
    std::vector<std::pair<float, int>> by_depth;
    for (int i = 0; i < frame->num_features(); ++i) {
      if (frame->landmarks[i] >= 0 || frame->depth[i] <= 0 || frame->depth[i] > max_depth) {
        continue;
      }
      by_depth.emplace_back(frame->depth[i], i);
    }
    std::sort(by_depth.begin(), by_depth.end());
    int created = 0;
    for (const auto& [z, i] : by_depth) {
      if (created >= options_.max_new_landmarks) break;
      const Keypoint& kp = features.keypoints[i];
      Eigen::Vector3d f;
      if (!camera.Unproject(Eigen::Vector2d(kp.x, kp.y), &f) || f.z() <= 0) continue;
      const Eigen::Vector3d p_cam = f / f.z() * z;
      add_landmark(i, world_from_cam * p_cam);
      ++created;
    }
  } else {
    // Mono: triangulate the free features against the last keyframes, newest first (ORB-SLAM
    // searches its covisible keyframes; older ones add baseline).
    int created = 0;
    const int num_partners =
        std::min<int>(options_.triangulation_keyframes, keyframe_order_.size());
    for (int k = 0; k < num_partners; ++k) {
      const LocalKeyframe& prev = *keyframes_.at(keyframe_order_[keyframe_order_.size() - 1 - k]);
      const factors::SE3d prev_world_from_cam = prev.world_from_body * body_from_cam;
      std::vector<int> free_prev, free_cur;
      for (int i = 0; i < prev.frame.num_features(); ++i) {
        if (prev.frame.landmarks[i] < 0) free_prev.push_back(i);
      }
      for (int i = 0; i < frame->num_features(); ++i) {
        if (frame->landmarks[i] < 0) free_cur.push_back(i);
      }
      const double baseline =
          (prev_world_from_cam.translation() - world_from_cam.translation()).norm();
      if (!free_prev.empty() && !free_cur.empty() && baseline > 0) {
        const FeatureSet a = Subset(prev.frame.features[0], free_prev);
        const FeatureSet b = Subset(features, free_cur);
        const std::vector<FeatureMatch> matches = matcher_->Match(a, b);
        const double cos_min = std::cos(options_.min_parallax_degrees * M_PI / 180.0);
        for (const FeatureMatch& m : matches) {
          if (created >= options_.max_new_landmarks) break;
          const int ip = free_prev[m.index_a];
          const int ic = free_cur[m.index_b];
          const Keypoint& kp1 = prev.frame.features[0].keypoints[ip];
          const Keypoint& kp2 = features.keypoints[ic];
          Eigen::Vector3d f1, f2;
          if (!camera.Unproject(Eigen::Vector2d(kp1.x, kp1.y), &f1) ||
              !camera.Unproject(Eigen::Vector2d(kp2.x, kp2.y), &f2)) {
            continue;
          }
          const Eigen::Vector3d r1 = prev_world_from_cam.rotation() * f1;
          const Eigen::Vector3d r2 = world_from_cam.rotation() * f2;
          if (r1.normalized().dot(r2.normalized()) > cos_min) continue;
          const std::optional<Eigen::Vector3d> p =
              TriangulateDlt(prev_world_from_cam, f1, world_from_cam, f2);
          if (!p) continue;
          if (ParallaxCosine(*p, prev_world_from_cam.translation(), world_from_cam.translation()) >
              cos_min) {
            continue;
          }
          const Eigen::Vector3d p1 = prev_world_from_cam.Inverse() * *p;
          const Eigen::Vector3d p2 = world_from_cam.Inverse() * *p;
          if (p1.z() <= 0 || p2.z() <= 0) continue;
          Eigen::Vector2d uv1, uv2;
          if (!camera.Project(p1, &uv1) || !camera.Project(p2, &uv2)) continue;
          const double s1 = options_.pixel_sigma * kp1.scale, s2 = options_.pixel_sigma * kp2.scale;
          if ((uv1 - Eigen::Vector2d(kp1.x, kp1.y)).squaredNorm() > kChi2Mono * s1 * s1) continue;
          if ((uv2 - Eigen::Vector2d(kp2.x, kp2.y)).squaredNorm() > kChi2Mono * s2 * s2) continue;
          const backend::LandmarkId lid = add_landmark(ic, *p);
          landmarks_[lid]->keyframe_observations = 2;
          backend::Observation o;
          o.keyframe_id = prev.id;
          o.camera_index = 0;
          o.landmark_id = lid;
          o.uv = Eigen::Vector2d(kp1.x, kp1.y);
          o.sigma = s1;
          message.earlier_observations.push_back(o);
          keyframes_.at(prev.id)->frame.landmarks[ip] = lid;
          ++created;
        }
      }
    }
  }

  // Book-keeping.
  auto local_kf = std::make_unique<LocalKeyframe>();
  local_kf->id = id;
  local_kf->world_from_body = frame->world_from_body;
  local_kf->frame = *frame;
  local_kf->frame.images.clear();
  local_kf->frame.reference_keyframe = id;
  local_kf->tracked = frame->NumTracked();
  keyframes_[id] = std::move(local_kf);
  keyframe_order_.push_back(id);
  while (static_cast<int>(keyframe_order_.size()) > options_.local_keyframes) {
    keyframes_.erase(keyframe_order_.front());
    keyframe_order_.erase(keyframe_order_.begin());
  }
  frame->reference_keyframe = id;
  last_keyframe_frame_id_ = frame->id;
  last_keyframe_timestamp_ = frame->timestamp;
  last_keyframe_tracked_ = std::max(tracked, frame->NumTracked());

  std::vector<backend::LandmarkId> culled = CullLandmarks();
  // A culled landmark may be observed by this keyframe: drop those observations.
  if (!culled.empty()) {
    const std::set<backend::LandmarkId> culled_set(culled.begin(), culled.end());
    auto& obs = kf.observations;
    obs.erase(std::remove_if(obs.begin(), obs.end(),
                             [&](const backend::Observation& o) {
                               return culled_set.count(o.landmark_id) > 0;
                             }),
              obs.end());
    for (auto& lid : frame->landmarks) {
      if (lid >= 0 && culled_set.count(lid)) lid = -1;
    }
    for (auto& lid : keyframes_.at(id)->frame.landmarks) {
      if (lid >= 0 && culled_set.count(lid)) lid = -1;
    }
  }
  message.culled_landmarks = std::move(culled);
  if (keyframe_callback_) keyframe_callback_(*frame, id);
  if (sink_) sink_(std::move(message));
}

// ---- back-end results --------------------------------------------------------------------------

void Tracker::SyncFromMap() {
  if (map_ == nullptr) return;
  std::vector<backend::LandmarkId> removed;
  {
    auto lock = map_->ReadLock();
    for (auto& [id, kf] : keyframes_) {
      if (map_->HasKeyframe(id)) kf->world_from_body = map_->keyframe(id).WorldFromBody();
    }
    for (auto& [id, l] : landmarks_) {
      if (map_->HasLandmark(id)) {
        l->point = map_->landmark(id).point_in_world;
      } else if (map_->HasKeyframe(l->created_by)) {
        removed.push_back(id);
      }
    }
  }
  if (!removed.empty()) {
    const std::set<backend::LandmarkId> removed_set(removed.begin(), removed.end());
    for (backend::LandmarkId id : removed) landmarks_.erase(id);
    for (auto& lid : last_frame_.landmarks) {
      if (lid >= 0 && removed_set.count(lid)) lid = -1;
    }
  }
  if (last_frame_.has_pose && last_frame_.reference_keyframe >= 0) {
    auto it = keyframes_.find(last_frame_.reference_keyframe);
    if (it != keyframes_.end()) {
      last_frame_.world_from_body = it->second->world_from_body * last_reference_from_body_;
    }
  }
}

}  // namespace cairn::frontend
