#include "dynamic_run.h"

#include <filesystem>
#include <stdexcept>
#include <utility>

#include <opencv2/imgcodecs.hpp>

namespace cairn::system {

namespace {
double Ratio(long a, long b) {
  return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : 0.0;
}
}  // namespace

double DynamicRunSummary::DynamicRejectedRate() const {
  return Ratio(truth_dynamic_rejected, truth_dynamic);
}
double DynamicRunSummary::StaticRejectedRate() const {
  return Ratio(truth_static_rejected, truth_static);
}

bool NeedsDatasetMasks(const SystemOptions& options) {
  return options.tracker.dynamic.NeedsDatasetMasks();
}

DynamicCollector::DynamicCollector(const frontend::DynamicSceneOptions& options,
                                   const std::string& output_dir)
    : options_(options) {
  if (options_.debug_every > 0 && !output_dir.empty()) {
    debug_dir_ = (std::filesystem::path(output_dir) / "dynamic_debug").string();
    std::filesystem::create_directories(debug_dir_);
  }
}

void DynamicCollector::Add(std::size_t index, const frontend::DynamicFrameReport& report,
                           const frontend::FrameResult& result) {
  if (!report.ran) return;
  ++sum_.frames;
  sum_.extracted += report.extracted;
  sum_.rejected += report.rejected();
  sum_.rejected_flow += report.rejected_flow;
  sum_.rejected_epipolar += report.rejected_epipolar;
  sum_.rejected_depth += report.rejected_depth;
  sum_.rejected_propagated += report.rejected_propagated;
  sum_.rejected_region += report.rejected_region;
  sum_.moving_landmarks += result.moving_landmarks;
  masked_sum_ += report.masked_fraction;
  filter_ms_.push_back(report.filter_ms);
  mask_ms_.push_back(report.mask_ms);
  if (report.has_truth) {
    sum_.has_truth = true;
    truth_fraction_sum_ += report.truth_fraction;
    ++truth_frames_;
    sum_.truth_dynamic += report.truth_dynamic;
    sum_.truth_dynamic_rejected += report.truth_dynamic_rejected;
    sum_.truth_static += report.truth_static;
    sum_.truth_static_rejected += report.truth_static_rejected;
  }
  if (!debug_dir_.empty() && index % static_cast<std::size_t>(options_.debug_every) == 0) {
    const cv::Mat image = frontend::DrawDynamicReport(report);
    const std::string path = debug_dir_ + "/" + std::to_string(index) + ".png";
    if (!image.empty() && !cv::imwrite(path, image)) {
      throw std::runtime_error(path + ": cannot write the dynamic debug image");
    }
  }
}

DynamicRunSummary DynamicCollector::Summary() const {
  DynamicRunSummary s = sum_;
  s.mean_masked_fraction = s.frames > 0 ? masked_sum_ / s.frames : 0.0;
  s.median_filter_ms = Quantile(filter_ms_, 0.5);
  s.p95_filter_ms = Quantile(filter_ms_, 0.95);
  s.median_mask_ms = Quantile(mask_ms_, 0.5);
  s.mean_truth_fraction = truth_frames_ > 0 ? truth_fraction_sum_ / truth_frames_ : 0.0;
  return s;
}

nlohmann::ordered_json DynamicJson(const DynamicRunSummary& s) {
  nlohmann::ordered_json j;
  j["frames"] = s.frames;
  j["extracted"] = s.extracted;
  j["rejected"] = s.rejected;
  j["rejected_flow"] = s.rejected_flow;
  j["rejected_epipolar"] = s.rejected_epipolar;
  j["rejected_depth"] = s.rejected_depth;
  j["rejected_propagated"] = s.rejected_propagated;
  j["rejected_region"] = s.rejected_region;
  j["moving_landmarks"] = s.moving_landmarks;
  j["mean_masked_fraction"] = s.mean_masked_fraction;
  j["median_filter_ms"] = s.median_filter_ms;
  j["p95_filter_ms"] = s.p95_filter_ms;
  j["median_mask_ms"] = s.median_mask_ms;
  if (s.has_truth) {
    j["truth"] = {{"mean_mask_fraction", s.mean_truth_fraction},
                  {"dynamic_features", s.truth_dynamic},
                  {"dynamic_rejected", s.truth_dynamic_rejected},
                  {"dynamic_rejected_rate", s.DynamicRejectedRate()},
                  {"static_features", s.truth_static},
                  {"static_rejected", s.truth_static_rejected},
                  {"static_rejected_rate", s.StaticRejectedRate()}};
  }
  return j;
}

}  // namespace cairn::system
