#include "cairn/frontend/frame_builder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "cairn/core/stopwatch.h"
#include "dynamic_stage.h"

namespace cairn::frontend {

namespace {

using Clock = core::SteadyClock;

cv::Mat ToGray(const cv::Mat& image, const std::string& what) {
  if (image.empty()) throw std::invalid_argument("Tracker: " + what + " is empty");
  if (image.type() == CV_8UC1) return image;
  cv::Mat gray;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
    return gray;
  }
  if (image.type() == CV_8UC4) {
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
    return gray;
  }
  throw std::invalid_argument("Tracker: " + what + " must be CV_8UC1 or CV_8UC3");
}

}  // namespace

factors::SE3d TrackedBodyOffset(SensorMode mode, const factors::CameraRig& rig) {
  if (mode != SensorMode::kMono) return factors::SE3d();
  return factors::SE3d(factors::SO3d(), rig.body_from_cam(0).translation());
}

void FrameBuilderOptions::Check() const {
  auto fail = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument("tracker." + field + " " + what);
  };
  if (features.empty()) fail("features", "must name a plugin");
  stereo.Check();
  if (!(min_depth >= 0)) fail("min_depth", "must be >= 0");
  if (!(max_depth > min_depth)) fail("max_depth", "must be > min_depth");
  dynamic.Check();
}

// ---- extraction worker ----------------------------------------------------------------------

class FrameBuilder::ExtractionWorker {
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

// ---- construction ---------------------------------------------------------------------------

FrameBuilder::FrameBuilder(FrameBuilderOptions options, const factors::CameraRig& rig,
                           const PluginRegistry& plugins)
    : options_(std::move(options)), input_rig_(rig) {
  options_.Check();
  const bool stereo = options_.mode == SensorMode::kStereo;
  const int needed = stereo ? 2 : 1;
  if (rig.num_cameras() < needed) {
    throw std::invalid_argument(std::string("Tracker: ") + ToString(options_.mode) + " needs " +
                                std::to_string(needed) + " camera(s), the rig has " +
                                std::to_string(rig.num_cameras()));
  }
  if (stereo) {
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
  if (options_.dynamic.enabled) {
    dynamic_ = std::make_unique<internal::DynamicStage>(options_.dynamic, tracking_rig_.camera(0),
                                                        plugins);
  }
  if (stereo) {
    right_extractor_ =
        plugins.CreateFeatureExtractor(options_.features, options_.extractor_options);
    if (options_.stereo_every_frame && options_.parallel_extraction) {
      // Two extractions at once: one thread each.
      right_worker_ = std::make_unique<ExtractionWorker>();
      extractor_->SetMaxThreads(1);
      right_extractor_->SetMaxThreads(1);
    }
  }
}

FrameBuilder::~FrameBuilder() = default;

double FrameBuilder::baseline() const { return rectifier_ ? rectifier_->baseline() : 0.0; }
double FrameBuilder::fx() const { return rectifier_ ? rectifier_->fx() : 0.0; }

const DynamicFrameReport& FrameBuilder::last_dynamic_report() const {
  return dynamic_ ? dynamic_->report() : no_dynamic_report_;
}

bool FrameBuilder::NeedsDatasetMasks() const { return options_.dynamic.NeedsDatasetMasks(); }

cv::Mat FrameBuilder::BeginDynamic(const Frame& frame, const cv::Mat& image,
                                   const std::vector<cv::Mat>& dataset_masks) {
  if (!dynamic_) return cv::Mat();
  const cv::Mat dataset_mask = dataset_masks.empty() ? cv::Mat() : dataset_masks[0];
  std::function<cv::Mat(const cv::Mat&)> to_tracking;
  if (rectifier_) {
    to_tracking = [this](const cv::Mat& m) {
      cv::Mat rectified;
      rectifier_->RectifyOne(0, m, &rectified);
      return rectified;
    };
  }
  return dynamic_->BeginFrame(frame.id, frame.timestamp, image, dataset_mask, to_tracking);
}

FeatureSet FrameBuilder::ExtractCamera0(const cv::Mat& gray, const cv::Mat& mask,
                                        const cv::Mat& depth) {
  FeatureSet features = extractor_->Extract(gray, mask);
  if (dynamic_) dynamic_->Filter(gray, depth, &features);
  return features;
}

void FrameBuilder::SetLastMatchCount(int matches) {
  extractor_->SetLastMatchCount(matches);
  if (right_extractor_) right_extractor_->SetLastMatchCount(matches);
}

// ---- frames ---------------------------------------------------------------------------------

void FrameBuilder::CheckSize(const cv::Mat& m, int camera, const std::string& what) const {
  const factors::Camera& c = input_rig_.camera(camera);
  if (m.cols != c.width() || m.rows != c.height()) {
    throw std::invalid_argument("Tracker: " + what + " is " + std::to_string(m.cols) + "x" +
                                std::to_string(m.rows) + ", the calibration says " +
                                std::to_string(c.width()) + "x" + std::to_string(c.height()));
  }
}

Frame FrameBuilder::Build(double timestamp, const std::vector<cv::Mat>& images,
                          const cv::Mat& depth, const std::vector<cv::Mat>& dataset_masks) {
  const int needed = options_.mode == SensorMode::kStereo ? 2 : 1;
  if (static_cast<int>(images.size()) != needed) {
    throw std::invalid_argument(std::string("Tracker: ") + ToString(options_.mode) + " takes " +
                                std::to_string(needed) + " image(s), got " +
                                std::to_string(images.size()));
  }
  Frame frame;
  frame.id = next_frame_id_++;
  frame.timestamp = timestamp;
  if (options_.mode == SensorMode::kStereo) {
    BuildStereo(images, dataset_masks, &frame);
  } else {
    BuildMonoOrRgbd(images, depth, dataset_masks, &frame);
  }
  return frame;
}

void FrameBuilder::BuildStereo(const std::vector<cv::Mat>& images,
                               const std::vector<cv::Mat>& dataset_masks, Frame* frame) {
  const cv::Mat left = ToGray(images[0], "the left image");
  const cv::Mat right = ToGray(images[1], "the right image");
  CheckSize(left, 0, "the left image");
  CheckSize(right, 1, "the right image");
  cv::Mat left_rect;
  rectifier_->RectifyOne(0, left, &left_rect);
  const cv::Mat mask = BeginDynamic(*frame, images[0], dataset_masks);
  frame->images = {left_rect};
  frame->pending_right = right;
  if (options_.stereo_every_frame && options_.parallel_extraction) {
    cv::Mat right_rect;
    rectifier_->RectifyOne(1, right, &right_rect);
    right_worker_->Submit(right_extractor_.get(), right_rect);
    frame->features = {ExtractCamera0(left_rect, mask, cv::Mat())};
    FeatureSet right_features = right_worker_->Wait();
    frame->ResetAssociations();
    MatchStereo(right_rect, std::move(right_features), frame);
  } else {
    frame->features = {ExtractCamera0(left_rect, mask, cv::Mat())};
    frame->ResetAssociations();
    if (options_.stereo_every_frame) CompleteStereo(frame);
  }
}

void FrameBuilder::BuildMonoOrRgbd(const std::vector<cv::Mat>& images, const cv::Mat& depth,
                                   const std::vector<cv::Mat>& dataset_masks, Frame* frame) {
  const cv::Mat gray = ToGray(images[0], "the image");
  CheckSize(gray, 0, "the image");
  frame->images = {gray};
  const cv::Mat mask = BeginDynamic(*frame, images[0], dataset_masks);
  const bool rgbd_depth =
      options_.mode == SensorMode::kRgbd && depth.type() == CV_32FC1 && depth.size() == gray.size();
  frame->features = {ExtractCamera0(gray, mask, rgbd_depth ? depth : cv::Mat())};
  frame->ResetAssociations();
  if (options_.mode == SensorMode::kRgbd) ReadDepth(depth, frame);
}

void FrameBuilder::ReadDepth(const cv::Mat& depth, Frame* frame) const {
  const factors::Camera& cam0 = input_rig_.camera(0);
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

void FrameBuilder::MatchStereo(const cv::Mat& right_rect, FeatureSet right_features,
                               Frame* frame) const {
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

void FrameBuilder::CompleteStereo(Frame* frame, double* extraction_ms) {
  if (options_.mode != SensorMode::kStereo || frame->pending_right.empty()) return;
  const Clock::time_point t = Clock::now();
  cv::Mat right_rect;
  rectifier_->RectifyOne(1, frame->pending_right, &right_rect);
  MatchStereo(right_rect, right_extractor_->Extract(right_rect), frame);
  if (extraction_ms) *extraction_ms += core::MillisecondsBetween(t, Clock::now());
}

}  // namespace cairn::frontend
