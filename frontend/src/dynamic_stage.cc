#include "dynamic_stage.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "cairn/core/stopwatch.h"
#include "cairn/frontend/frame.h"

namespace cairn::frontend::internal {

namespace {
using Clock = core::SteadyClock;
}  // namespace

DynamicStage::DynamicStage(const DynamicSceneOptions& options, const factors::Camera& camera,
                           const PluginRegistry& plugins)
    : options_(options) {
  options_.Check();
  if (!options_.mask_provider.empty()) {
    provider_ = plugins.Create<MaskProvider>(options_.mask_provider, options_.mask_options);
  }
  if (options_.geometric) {
    filter_ = std::make_unique<DynamicFeatureFilter>(options_.filter, camera);
  }
}

cv::Mat DynamicStage::BeginFrame(std::int64_t frame_id, double timestamp, const cv::Mat& image,
                                 const cv::Mat& dataset_mask,
                                 const std::function<cv::Mat(const cv::Mat&)>& to_tracking) {
  report_ = DynamicFrameReport();
  report_.ran = true;
  MaskRequest request;
  request.frame_id = frame_id;
  request.timestamp = timestamp;
  request.image = image;
  request.dataset_mask = dataset_mask;
  if (!dataset_mask.empty()) {
    CheckMaskSize(dataset_mask, image, request, "Tracker", "the dataset mask");
  }
  auto map = [&](const cv::Mat& m) {
    if (!to_tracking) return m;
    cv::Mat mapped = to_tracking(m), binary;
    cv::compare(mapped, 127, binary, cv::CMP_GT);
    return binary;
  };
  truth_ = dataset_mask.empty() ? cv::Mat() : map(dataset_mask);
  if (!truth_.empty()) {
    report_.truth_fraction =
        static_cast<double>(cv::countNonZero(truth_)) / static_cast<double>(truth_.total());
  }
  if (!provider_) return cv::Mat();
  const Clock::time_point t0 = Clock::now();
  const cv::Mat mask = provider_->StaticMask(request);
  CheckMaskSize(mask, image, request, options_.mask_provider, "the provider's mask");
  report_.masked_fraction =
      1.0 - static_cast<double>(cv::countNonZero(mask)) / static_cast<double>(mask.total());
  cv::Mat tracking = map(mask);
  report_.mask_ms = core::MillisecondsBetween(t0, Clock::now());
  return tracking;
}

void DynamicStage::Filter(const cv::Mat& gray, const cv::Mat& depth, FeatureSet* features) {
  const int n = features->size();
  report_.extracted = n;
  report_.keypoints.reserve(static_cast<std::size_t>(n));
  for (const Keypoint& kp : features->keypoints) report_.keypoints.push_back(kp.pt());
  report_.reasons.assign(static_cast<std::size_t>(n), DynamicReason::kUntracked);
  report_.previous.assign(static_cast<std::size_t>(n), cv::Point2f(-1, -1));
  if (options_.debug_every > 0) report_.image = gray;
  if (filter_) {
    const DynamicFilterResult r = filter_->Filter(gray, features->keypoints, depth);
    report_.reasons = r.reason;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d& p = r.tracks[static_cast<std::size_t>(i)].previous;
      report_.previous[static_cast<std::size_t>(i)] =
          cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
    }
    report_.rejected_flow = r.num_flow;
    report_.rejected_epipolar = r.num_epipolar;
    report_.rejected_depth = r.num_depth;
    report_.rejected_propagated = r.num_propagated;
    report_.rejected_region = r.num_region;
    report_.filter_ms = r.time_ms;
  }
  std::vector<int> keep;
  keep.reserve(static_cast<std::size_t>(n));
  report_.has_truth = !truth_.empty();
  for (int i = 0; i < n; ++i) {
    const DynamicReason reason = report_.reasons[static_cast<std::size_t>(i)];
    const bool rejected = IsRejected(reason);
    if (!rejected) keep.push_back(i);
    if (!report_.has_truth) continue;
    const cv::Point2f& p = report_.keypoints[static_cast<std::size_t>(i)];
    const int x = std::clamp(static_cast<int>(std::lround(p.x)), 0, truth_.cols - 1);
    const int y = std::clamp(static_cast<int>(std::lround(p.y)), 0, truth_.rows - 1);
    if (truth_.at<unsigned char>(y, x) != 0) {
      ++report_.truth_dynamic;
      report_.truth_dynamic_rejected += rejected ? 1 : 0;
    } else {
      ++report_.truth_static;
      report_.truth_static_rejected += rejected ? 1 : 0;
    }
  }
  if (static_cast<int>(keep.size()) != n) *features = FeatureSubset(*features, keep);
}

}  // namespace cairn::frontend::internal
