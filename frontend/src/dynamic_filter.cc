#include "cairn/frontend/dynamic_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "cairn/core/check.h"
#include "cairn/core/enum_names.h"
#include "cairn/core/stopwatch.h"

namespace cairn::frontend {

namespace {

using Clock = core::SteadyClock;

constexpr core::EnumNames<DynamicReason, 7> kReasonNames(
    "dynamic reason", {{{DynamicReason::kStatic, "static"},
                        {DynamicReason::kUntracked, "untracked"},
                        {DynamicReason::kFlow, "flow"},
                        {DynamicReason::kEpipolar, "epipolar"},
                        {DynamicReason::kDepth, "depth"},
                        {DynamicReason::kPropagated, "propagated"},
                        {DynamicReason::kRegion, "region"}}});

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

const char* ToString(DynamicReason reason) { return kReasonNames.ToString(reason); }

void DynamicFilterOptions::Check() const {
  const core::Checker check("dynamic");
  check(lk_window >= 5 && lk_window % 2 == 1, "lk_window must be odd and >= 5, got ", lk_window);
  check(lk_levels >= 0 && lk_levels <= 8, "lk_levels must be in [0, 8], got ", lk_levels);
  check(lk_iterations >= 1, "lk_iterations must be >= 1, got ", lk_iterations);
  check(lk_min_eigen >= 0, "lk_min_eigen must be >= 0, got ", lk_min_eigen);
  check(flow_factor >= 1, "flow_factor must be >= 1, got ", flow_factor);
  check(flow_margin >= 0, "flow_margin must be >= 0, got ", flow_margin);
  check(ransac_flow_factor >= 1, "ransac_flow_factor must be >= 1, got ", ransac_flow_factor);
  check(stationary_flow >= 0, "stationary_flow must be >= 0, got ", stationary_flow);
  check(stationary_dynamic_flow > 0, "stationary_dynamic_flow must be > 0, got ",
        stationary_dynamic_flow);
  check(epipolar_threshold > 0, "epipolar_threshold must be > 0, got ", epipolar_threshold);
  check(ransac_confidence > 0 && ransac_confidence < 1, "ransac_confidence must be in (0, 1), got ",
        ransac_confidence);
  check(min_tracks >= 8, "min_tracks must be >= 8, got ", min_tracks);
  check(depth_ratio_threshold > 1, "depth_ratio_threshold must be > 1, got ",
        depth_ratio_threshold);
  check(max_depth_spread > 0, "max_depth_spread must be > 0, got ", max_depth_spread);
  check(propagation_frames >= 0, "propagation_frames must be >= 0, got ", propagation_frames);
  check(propagation_radius > 0, "propagation_radius must be > 0, got ", propagation_radius);
  check(region_radius >= 0, "region_radius must be >= 0, got ", region_radius);
  check(region_ratio > 0 && region_ratio <= 1, "region_ratio must be in (0, 1], got ",
        region_ratio);
  check(min_region_neighbours >= 1, "min_region_neighbours must be >= 1, got ",
        min_region_neighbours);
}

void DynamicSceneOptions::Check() const {
  filter.Check();
  core::Require(debug_every >= 0, "dynamic.debug_every must be >= 0, got ", debug_every);
  core::Require(!enabled || geometric || !mask_provider.empty(),
                "dynamic.enabled needs dynamic.geometric or a dynamic.mask_provider");
}

cv::Mat DrawDynamicReport(const DynamicFrameReport& report) {
  cv::Mat out;
  if (report.image.empty()) return out;
  if (report.image.channels() == 1) {
    cv::cvtColor(report.image, out, cv::COLOR_GRAY2BGR);
  } else {
    out = report.image.clone();
  }
  for (std::size_t i = 0; i < report.keypoints.size(); ++i) {
    cv::Scalar colour(0, 200, 0);  // BGR
    switch (report.reasons[i]) {
      case DynamicReason::kStatic:
        break;
      case DynamicReason::kUntracked:
        colour = cv::Scalar(0, 220, 220);
        break;
      case DynamicReason::kFlow:
        colour = cv::Scalar(0, 0, 255);
        break;
      case DynamicReason::kEpipolar:
        colour = cv::Scalar(255, 0, 255);
        break;
      case DynamicReason::kDepth:
        colour = cv::Scalar(255, 80, 0);
        break;
      case DynamicReason::kPropagated:
        colour = cv::Scalar(0, 120, 255);
        break;
      case DynamicReason::kRegion:
        colour = cv::Scalar(0, 200, 255);
        break;
    }
    if (IsRejected(report.reasons[i])) {
      cv::line(out, report.previous[i], report.keypoints[i], colour, 1, cv::LINE_AA);
    }
    cv::circle(out, report.keypoints[i], 3, colour, 1, cv::LINE_AA);
  }
  const std::string text = "features " + std::to_string(report.extracted) + "  rejected flow " +
                           std::to_string(report.rejected_flow) + " epipolar " +
                           std::to_string(report.rejected_epipolar) + " depth " +
                           std::to_string(report.rejected_depth) + " propagated " +
                           std::to_string(report.rejected_propagated);
  cv::putText(out, text, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255),
              1, cv::LINE_AA);
  return out;
}

// ---- the equations ------------------------------------------------------------------------------

double MeanFlow(const std::vector<FeatureTrack>& tracks) {
  double sum = 0.0;
  int n = 0;
  for (const FeatureTrack& t : tracks) {
    if (!t.tracked) continue;
    sum += (t.current - t.previous).norm();
    ++n;
  }
  return n > 0 ? sum / n : 0.0;
}

Eigen::Vector3d EpipolarLine(const Eigen::Matrix3d& F, const Eigen::Vector2d& x1) {
  return F * x1.homogeneous();
}

double EpipolarDistance(const Eigen::Matrix3d& F, const Eigen::Vector2d& x1,
                        const Eigen::Vector2d& x2) {
  const Eigen::Vector3d line = EpipolarLine(F, x1);
  const double norm = std::hypot(line.x(), line.y());
  if (norm == 0.0) return std::numeric_limits<double>::infinity();
  return std::abs(x2.homogeneous().dot(line)) / norm;
}

double PredictedDepth(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Eigen::Vector2d& x1,
                      double previous_depth) {
  return (R * (previous_depth * x1.homogeneous()) + t).z();
}

double DepthErrorRatio(double depth, double predicted_depth) {
  const double diff = std::abs(depth - predicted_depth);
  if (diff == 0.0) return std::numeric_limits<double>::infinity();
  return depth / diff;
}

// ---- the filter ---------------------------------------------------------------------------------

DynamicFeatureFilter::DynamicFeatureFilter(const DynamicFilterOptions& options,
                                           const factors::Camera& camera)
    : options_(options), camera_(camera) {
  options_.Check();
  // Every model's first two parameters are fx, fy (camera_models.h).
  focal_ = 0.5 * (camera_.params().at(0) + camera_.params().at(1));
  core::Require(focal_ > 0, "DynamicFeatureFilter: the camera's focal length must be > 0");
}

void DynamicFeatureFilter::Reset() {
  previous_pyramid_.clear();
  previous_depth_.release();
  previous_rejected_.clear();
}

bool DynamicFeatureFilter::Normalize(const Eigen::Vector2d& uv, Eigen::Vector2d* x) const {
  Eigen::Vector3d bearing;
  if (!camera_.Unproject(uv, &bearing) || !(bearing.z() > 1e-6)) return false;
  *x = bearing.head<2>() / bearing.z();
  return true;
}

DynamicFilterResult DynamicFeatureFilter::Classify(std::vector<FeatureTrack> tracks) const {
  DynamicFilterResult r = ClassifyTests(std::move(tracks));
  RegionTest(&r);
  return r;
}

DynamicFilterResult DynamicFeatureFilter::ClassifyTests(std::vector<FeatureTrack> tracks) const {
  DynamicFilterResult r;
  const std::size_t n = tracks.size();
  r.reason.assign(n, DynamicReason::kStatic);
  std::vector<Eigen::Vector2d> x_prev(n), x_cur(n);
  for (std::size_t i = 0; i < n; ++i) {
    FeatureTrack& t = tracks[i];
    if (t.tracked && !(Normalize(t.previous, &x_prev[i]) && Normalize(t.current, &x_cur[i]))) {
      t.tracked = false;
    }
    if (!t.tracked) {
      r.reason[i] = DynamicReason::kUntracked;
    } else {
      ++r.num_tracked;
    }
  }
  r.tracks = std::move(tracks);
  std::vector<bool> static_looking;
  FlowTest(&r, &static_looking);
  if (!r.stationary) {
    EpipolarTest(x_prev, x_cur, static_looking, &r);
    if (options_.depth_test) DepthTest(x_prev, x_cur, &r);
  }
  for (DynamicReason reason : r.reason) {
    if (reason == DynamicReason::kFlow) ++r.num_flow;
    if (reason == DynamicReason::kEpipolar) ++r.num_epipolar;
    if (reason == DynamicReason::kDepth) ++r.num_depth;
  }
  return r;
}

void DynamicFeatureFilter::FlowTest(DynamicFilterResult* r,
                                    std::vector<bool>* static_looking) const {
  const std::size_t n = r->tracks.size();
  static_looking->assign(n, false);
  r->flow_threshold = MeanFlow(r->tracks);  // eq. 10
  std::vector<double> flows;
  flows.reserve(n);
  for (const FeatureTrack& t : r->tracks) {
    if (t.tracked) flows.push_back((t.current - t.previous).norm());
  }
  if (flows.empty()) return;
  r->stationary = Median(flows) < options_.stationary_flow;
  const double v = r->flow_threshold;
  for (std::size_t i = 0; i < n; ++i) {
    const FeatureTrack& t = r->tracks[i];
    if (!t.tracked) continue;
    const double f = (t.current - t.previous).norm();
    const bool dynamic = r->stationary
                             ? f > options_.stationary_dynamic_flow
                             : f >= options_.flow_factor * v && f >= v + options_.flow_margin;
    if (dynamic) r->reason[i] = DynamicReason::kFlow;
    (*static_looking)[i] = !dynamic && f <= options_.ransac_flow_factor * v;
  }
}

void DynamicFeatureFilter::EpipolarTest(const std::vector<Eigen::Vector2d>& x_prev,
                                        const std::vector<Eigen::Vector2d>& x_cur,
                                        const std::vector<bool>& static_looking,
                                        DynamicFilterResult* r) const {
  std::vector<cv::Point2d> a, b;
  for (std::size_t i = 0; i < static_looking.size(); ++i) {
    if (!static_looking[i]) continue;
    a.emplace_back(x_prev[i].x(), x_prev[i].y());
    b.emplace_back(x_cur[i].x(), x_cur[i].y());
  }
  if (static_cast<int>(a.size()) < options_.min_tracks) return;
  const double threshold = options_.epipolar_threshold / focal_;
  cv::Mat F;
  try {
    F = cv::findFundamentalMat(a, b, cv::FM_RANSAC, threshold, options_.ransac_confidence);
  } catch (const cv::Exception&) {
    return;  // degenerate sample sets: no epipolar test on this frame
  }
  if (F.rows != 3 || F.cols != 3) return;  // none, or several (7-point) solutions
  cv::cv2eigen(F, r->fundamental);
  r->has_epipolar = true;
  for (std::size_t i = 0; i < r->reason.size(); ++i) {
    if (r->reason[i] != DynamicReason::kStatic) continue;
    if (EpipolarDistance(r->fundamental, x_prev[i], x_cur[i]) * focal_ >
        options_.epipolar_threshold) {
      r->reason[i] = DynamicReason::kEpipolar;  // eq. 12
    }
  }
}

void DynamicFeatureFilter::DepthTest(const std::vector<Eigen::Vector2d>& x_prev,
                                     const std::vector<Eigen::Vector2d>& x_cur,
                                     DynamicFilterResult* r) const {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (std::size_t i = 0; i < r->reason.size(); ++i) {
    const FeatureTrack& t = r->tracks[i];
    if (r->reason[i] != DynamicReason::kStatic || !(t.previous_depth > 0)) continue;
    const Eigen::Vector3d X = t.previous_depth * x_prev[i].homogeneous();
    object.emplace_back(X.x(), X.y(), X.z());
    image.emplace_back(x_cur[i].x(), x_cur[i].y());
  }
  if (static_cast<int>(object.size()) < options_.min_tracks) return;
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  const float threshold = static_cast<float>(2.0 * options_.epipolar_threshold / focal_);
  bool ok = false;
  try {
    ok = cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, false, 100, threshold,
                            0.99, inliers, cv::SOLVEPNP_EPNP);
    if (ok && static_cast<int>(inliers.size()) >= options_.min_tracks) {
      std::vector<cv::Point3d> in_object;
      std::vector<cv::Point2d> in_image;
      for (int k : inliers) {
        in_object.push_back(object[static_cast<std::size_t>(k)]);
        in_image.push_back(image[static_cast<std::size_t>(k)]);
      }
      cv::solvePnPRefineLM(in_object, in_image, K, cv::noArray(), rvec, tvec);
    } else {
      ok = false;
    }
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) return;
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  cv::cv2eigen(R_cv, r->rotation);
  cv::cv2eigen(tvec, r->translation);
  r->has_pose = true;
  for (std::size_t i = 0; i < r->reason.size(); ++i) {
    const FeatureTrack& t = r->tracks[i];
    if (IsRejected(r->reason[i]) || !t.tracked) continue;
    if (!(t.previous_depth > 0) || !(t.current_depth > 0)) continue;
    const double predicted = PredictedDepth(r->rotation, r->translation, x_prev[i],
                                            t.previous_depth);  // eq. 13
    if (DepthErrorRatio(t.current_depth, predicted) < options_.depth_ratio_threshold) {
      r->reason[i] = DynamicReason::kDepth;  // eq. 15
    }
  }
}

double DynamicFeatureFilter::SampleDepth(const cv::Mat& depth, const Eigen::Vector2d& uv) const {
  const int x = static_cast<int>(std::lround(uv.x()));
  const int y = static_cast<int>(std::lround(uv.y()));
  if (x < 1 || y < 1 || x >= depth.cols - 1 || y >= depth.rows - 1) return -1.0;
  const float z = depth.at<float>(y, x);
  if (!(z > 0) || !std::isfinite(z)) return -1.0;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const float zn = depth.at<float>(y + dy, x + dx);
      if (!(std::abs(zn - z) <= options_.max_depth_spread * z)) return -1.0;
    }
  }
  return z;
}

void DynamicFeatureFilter::RegionTest(DynamicFilterResult* r) const {
  const double radius = options_.region_radius;
  if (radius <= 0 || r->tracks.empty()) return;
  // Buckets of side `radius` over the current pixels.
  const int cols = static_cast<int>(std::ceil(camera_.width() / radius)) + 1;
  const int rows = static_cast<int>(std::ceil(camera_.height() / radius)) + 1;
  std::vector<std::vector<int>> cells(static_cast<std::size_t>(cols) * rows);
  auto cell_of = [&](const Eigen::Vector2d& p, int* cx, int* cy) {
    *cx = std::clamp(static_cast<int>(std::floor(p.x() / radius)), 0, cols - 1);
    *cy = std::clamp(static_cast<int>(std::floor(p.y() / radius)), 0, rows - 1);
  };
  for (std::size_t i = 0; i < r->tracks.size(); ++i) {
    int cx = 0, cy = 0;
    cell_of(r->tracks[i].current, &cx, &cy);
    cells[static_cast<std::size_t>(cy) * cols + cx].push_back(static_cast<int>(i));
  }
  std::vector<DynamicReason> out = r->reason;
  for (std::size_t i = 0; i < r->tracks.size(); ++i) {
    if (IsRejected(r->reason[i])) continue;
    const Eigen::Vector2d& p = r->tracks[i].current;
    int cx = 0, cy = 0, neighbours = 0, rejected = 0;
    cell_of(p, &cx, &cy);
    for (int y = std::max(0, cy - 1); y <= std::min(rows - 1, cy + 1); ++y) {
      for (int x = std::max(0, cx - 1); x <= std::min(cols - 1, cx + 1); ++x) {
        for (int j : cells[static_cast<std::size_t>(y) * cols + x]) {
          if (j == static_cast<int>(i) ||
              (r->tracks[static_cast<std::size_t>(j)].current - p).norm() > radius) {
            continue;
          }
          ++neighbours;
          rejected += IsRejected(r->reason[static_cast<std::size_t>(j)]) ? 1 : 0;
        }
      }
    }
    if (neighbours >= options_.min_region_neighbours &&
        rejected >= options_.region_ratio * neighbours) {
      out[i] = DynamicReason::kRegion;
      ++r->num_region;
    }
  }
  r->reason = std::move(out);
}

void DynamicFeatureFilter::Propagate(const std::vector<Keypoint>& keypoints,
                                     DynamicFilterResult* r) {
  const float radius = static_cast<float>(options_.propagation_radius);
  std::vector<Rejection> rejected;
  for (std::size_t i = 0; i < r->reason.size(); ++i) {
    DynamicReason& reason = r->reason[i];
    if (IsRejected(reason)) {
      rejected.push_back({keypoints[i].pt(), 0});
      continue;
    }
    if (reason != DynamicReason::kStatic || options_.propagation_frames == 0) continue;
    const Eigen::Vector2d& p = r->tracks[i].previous;
    const cv::Point2f from(static_cast<float>(p.x()), static_cast<float>(p.y()));
    for (const Rejection& q : previous_rejected_) {
      if (std::abs(q.pixel.x - from.x) <= radius && std::abs(q.pixel.y - from.y) <= radius) {
        reason = DynamicReason::kPropagated;
        ++r->num_propagated;
        if (q.age + 1 < options_.propagation_frames)
          rejected.push_back({keypoints[i].pt(), q.age + 1});
        break;
      }
    }
  }
  previous_rejected_ = std::move(rejected);
}

DynamicFilterResult DynamicFeatureFilter::Filter(const cv::Mat& gray,
                                                 const std::vector<Keypoint>& keypoints,
                                                 const cv::Mat& depth) {
  const Clock::time_point t0 = Clock::now();
  core::Require(
      gray.type() == CV_8UC1 && gray.cols == camera_.width() && gray.rows == camera_.height(),
      "DynamicFeatureFilter: the image must be CV_8UC1 of ", camera_.width(), "x", camera_.height(),
      ", got ", gray.cols, "x", gray.rows);
  core::Require(depth.empty() || (depth.type() == CV_32FC1 && depth.size() == gray.size()),
                "DynamicFeatureFilter: the depth image must be CV_32FC1 of the image's size");
  const cv::Size window(options_.lk_window, options_.lk_window);
  std::vector<cv::Mat> pyramid;
  cv::buildOpticalFlowPyramid(gray, pyramid, window, options_.lk_levels, true);
  std::vector<FeatureTrack> tracks(keypoints.size());
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    tracks[i].current = Eigen::Vector2d(keypoints[i].x, keypoints[i].y);
    tracks[i].tracked = false;
  }
  if (!previous_pyramid_.empty() && !keypoints.empty()) {
    std::vector<cv::Point2f> current, previous;
    current.reserve(keypoints.size());
    for (const Keypoint& kp : keypoints) current.push_back(kp.pt());
    std::vector<unsigned char> status;
    std::vector<float> error;
    const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                    options_.lk_iterations, 0.03);
    cv::calcOpticalFlowPyrLK(pyramid, previous_pyramid_, current, previous, status, error, window,
                             options_.lk_levels, criteria, 0, options_.lk_min_eigen);
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      FeatureTrack& t = tracks[i];
      t.previous = Eigen::Vector2d(previous[i].x, previous[i].y);
      t.tracked = status[i] != 0 && camera_.IsInImage(t.previous);
      if (t.tracked && !depth.empty() && !previous_depth_.empty()) {
        t.previous_depth = SampleDepth(previous_depth_, t.previous);
        t.current_depth = SampleDepth(depth, t.current);
      }
    }
  }
  DynamicFilterResult result = ClassifyTests(std::move(tracks));
  Propagate(keypoints, &result);
  RegionTest(&result);
  previous_pyramid_ = std::move(pyramid);
  previous_depth_ = depth.empty() ? cv::Mat() : depth.clone();
  result.time_ms = core::MillisecondsBetween(t0, Clock::now());
  return result;
}

}  // namespace cairn::frontend
