#include "cairn/plugins/superpoint_lightglue/superpoint_postprocess.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

namespace cairn::plugins::superpoint_lightglue {

void RawHeadOptions::Check() const {
  if (!(threshold >= 0.0f)) {
    throw std::invalid_argument("RawHeadOptions::threshold must be >= 0, got " +
                                std::to_string(threshold));
  }
  if (nms_radius < 0) {
    throw std::invalid_argument("RawHeadOptions::nms_radius must be >= 0, got " +
                                std::to_string(nms_radius));
  }
  if (remove_borders < 0) {
    throw std::invalid_argument("RawHeadOptions::remove_borders must be >= 0, got " +
                                std::to_string(remove_borders));
  }
  if (max_keypoints < 0) {
    throw std::invalid_argument("RawHeadOptions::max_keypoints must be >= 0, got " +
                                std::to_string(max_keypoints));
  }
}

cv::Mat SuperPointScoreMap(const float* semi, int hc, int wc) {
  const int cells = hc * wc;
  cv::Mat map(hc * kSuperPointCell, wc * kSuperPointCell, CV_32F);
  float prob[65];
  for (int i = 0; i < hc; ++i) {
    for (int j = 0; j < wc; ++j) {
      const int cell = i * wc + j;
      float max_logit = -std::numeric_limits<float>::infinity();
      for (int c = 0; c < 65; ++c) max_logit = std::max(max_logit, semi[c * cells + cell]);
      float sum = 0.0f;
      for (int c = 0; c < 65; ++c) {
        prob[c] = std::exp(semi[c * cells + cell] - max_logit);
        sum += prob[c];
      }
      for (int c = 0; c < 64; ++c) {
        map.at<float>(i * kSuperPointCell + c / kSuperPointCell,
                      j * kSuperPointCell + c % kSuperPointCell) = prob[c] / sum;
      }
    }
  }
  return map;
}

SuperPointDetections SelectKeypoints(const cv::Mat& nms_scores, const RawHeadOptions& options) {
  options.Check();
  const int h = nms_scores.rows, w = nms_scores.cols, b = options.remove_borders;
  std::vector<std::pair<float, int>> candidates;  // (score, row-major index)
  for (int y = b; y < h - b; ++y) {
    const float* row = nms_scores.ptr<float>(y);
    for (int x = b; x < w - b; ++x) {
      if (row[x] > options.threshold) candidates.emplace_back(row[x], y * w + x);
    }
  }
  // Border pixels hold -1 (never > threshold >= 0), so skipping them is the same as the graph.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const auto& p, const auto& q) { return p.first > q.first; });
  if (options.max_keypoints > 0 && static_cast<int>(candidates.size()) > options.max_keypoints) {
    candidates.resize(static_cast<std::size_t>(options.max_keypoints));
  }
  SuperPointDetections out;
  for (const auto& [score, index] : candidates) {
    const int x = index % w;
    const int y = index / w;  // row-major pixel index
    out.keypoints.emplace_back(static_cast<float>(x), static_cast<float>(y));
    out.scores.push_back(score);
  }
  return out;
}

cv::Mat SampleDescriptors(const float* desc, int dim, int hc, int wc,
                          const std::vector<cv::Point2f>& keypoints) {
  const int cells = hc * wc;
  // Per-cell L2 normalisation of the coarse map (torch normalize: eps 1e-12).
  std::vector<float> inv_norm(static_cast<std::size_t>(cells));
  for (int cell = 0; cell < cells; ++cell) {
    double sum = 0.0;
    for (int c = 0; c < dim; ++c) sum += double(desc[c * cells + cell]) * desc[c * cells + cell];
    inv_norm[cell] = static_cast<float>(1.0 / std::max(std::sqrt(sum), 1e-12));
  }
  const double s = kSuperPointCell;
  cv::Mat out(static_cast<int>(keypoints.size()), dim, CV_32F, cv::Scalar(0));
  for (int k = 0; k < out.rows; ++k) {
    // Grid coordinates in [-1, 1], then align_corners pixel coordinates of the coarse map.
    const double u = (keypoints[k].x - s / 2 + 0.5) / (wc * s - s / 2 - 0.5) * 2 - 1;
    const double v = (keypoints[k].y - s / 2 + 0.5) / (hc * s - s / 2 - 0.5) * 2 - 1;
    const double px = (u + 1) / 2 * (wc - 1);
    const double py = (v + 1) / 2 * (hc - 1);
    const int x0 = static_cast<int>(std::floor(px)), y0 = static_cast<int>(std::floor(py));
    float* row = out.ptr<float>(k);
    for (int dy = 0; dy <= 1; ++dy) {
      for (int dx = 0; dx <= 1; ++dx) {
        const int xi = x0 + dx, yi = y0 + dy;
        if (xi < 0 || xi >= wc || yi < 0 || yi >= hc) continue;  // zero padding
        const float weight = static_cast<float>((1 - std::abs(px - xi)) * (1 - std::abs(py - yi)));
        const int cell = yi * wc + xi;
        const float f = weight * inv_norm[cell];
        for (int c = 0; c < dim; ++c) row[c] += f * desc[c * cells + cell];
      }
    }
    double sum = 0.0;
    for (int c = 0; c < dim; ++c) sum += double(row[c]) * row[c];
    const float inv = static_cast<float>(1.0 / std::max(std::sqrt(sum), 1e-12));
    for (int c = 0; c < dim; ++c) row[c] *= inv;
  }
  return out;
}

SuperPointDetections PostProcessRawHeads(const float* semi, const float* desc, int dim, int hc,
                                         int wc, const RawHeadOptions& options) {
  options.Check();
  if (hc <= 0 || wc <= 0 || dim <= 0) {
    throw std::invalid_argument("PostProcessRawHeads: empty heads (hc, wc, dim must be > 0)");
  }
  SuperPointDetections out =
      SelectKeypoints(SimpleNms(SuperPointScoreMap(semi, hc, wc), options.nms_radius), options);
  out.descriptors = SampleDescriptors(desc, dim, hc, wc, out.keypoints);
  return out;
}

void AdaptiveThresholdOptions::Check() const {
  if (!(min_threshold >= 0.0)) {
    throw std::invalid_argument("AdaptiveThresholdOptions::min_threshold must be >= 0");
  }
  if (!(max_threshold >= min_threshold)) {
    throw std::invalid_argument("AdaptiveThresholdOptions::max_threshold must be >= min_threshold");
  }
  if (!std::isfinite(std_weight) || !std::isfinite(match_term) || !std::isfinite(match_slope) ||
      !std::isfinite(match_centre)) {
    throw std::invalid_argument("AdaptiveThresholdOptions: coefficients must be finite");
  }
}

double AdaptiveThreshold(const std::vector<float>& scores, int last_matches,
                         const AdaptiveThresholdOptions& options) {
  options.Check();
  if (scores.empty()) return options.min_threshold;
  double mean = 0.0;
  for (float s : scores) mean += s;
  mean /= static_cast<double>(scores.size());
  double var = 0.0;
  for (float s : scores) var += (s - mean) * (s - mean);
  const double sigma = std::sqrt(var / static_cast<double>(scores.size()));
  const double th =
      mean - options.std_weight * sigma -
      options.match_term /
          (1.0 + std::exp(-options.match_slope * (last_matches - options.match_centre)));
  return std::clamp(th, options.min_threshold, options.max_threshold);
}

std::vector<int> SelectUniform(const std::vector<cv::Point2f>& points,
                               const std::vector<float>& scores, cv::Size image_size,
                               float cell_size, int budget) {
  if (points.size() != scores.size()) {
    throw std::invalid_argument("SelectUniform: points and scores differ in size");
  }
  if (!(cell_size > 0.0f)) throw std::invalid_argument("SelectUniform: cell_size must be > 0");
  if (budget < 0) throw std::invalid_argument("SelectUniform: budget must be >= 0");
  const int n = static_cast<int>(points.size());
  auto better = [&](int a, int b) {
    return scores[a] > scores[b] || (scores[a] == scores[b] && a < b);
  };
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  if (budget >= n) {
    std::sort(order.begin(), order.end(), better);
    return order;
  }
  const int cols = std::max(1, static_cast<int>(std::ceil(image_size.width / cell_size)));
  const int rows = std::max(1, static_cast<int>(std::ceil(image_size.height / cell_size)));
  std::vector<std::vector<int>> cells(static_cast<std::size_t>(cols * rows));
  for (int i = 0; i < n; ++i) {
    const int cx = std::clamp(static_cast<int>(points[i].x / cell_size), 0, cols - 1);
    const int cy = std::clamp(static_cast<int>(points[i].y / cell_size), 0, rows - 1);
    cells[cy * cols + cx].push_back(i);
  }
  for (auto& cell : cells) std::sort(cell.begin(), cell.end(), better);
  std::vector<int> chosen;
  chosen.reserve(static_cast<std::size_t>(budget));
  for (std::size_t round = 0; static_cast<int>(chosen.size()) < budget; ++round) {
    std::vector<int> this_round;
    for (const auto& cell : cells) {
      if (round < cell.size()) this_round.push_back(cell[round]);
    }
    if (this_round.empty()) break;
    std::sort(this_round.begin(), this_round.end(), better);
    for (int i : this_round) {
      if (static_cast<int>(chosen.size()) == budget) break;
      chosen.push_back(i);
    }
  }
  return chosen;
}

cv::Mat BinarizeDescriptors(const cv::Mat& descriptors) {
  if (descriptors.empty()) return cv::Mat(0, kSuperPointBinaryBytes, CV_8U);
  if (descriptors.type() != CV_32F || descriptors.cols % 8 != 0) {
    throw std::invalid_argument(
        "BinarizeDescriptors: expected CV_32F rows whose width is a multiple of 8");
  }
  cv::Mat out(descriptors.rows, descriptors.cols / 8, CV_8U, cv::Scalar(0));
  for (int i = 0; i < descriptors.rows; ++i) {
    const float* in = descriptors.ptr<float>(i);
    uint8_t* bytes = out.ptr<uint8_t>(i);
    for (int d = 0; d < descriptors.cols; ++d) {
      if (in[d] > 0.0f) bytes[d / 8] |= static_cast<uint8_t>(1u << (d % 8));
    }
  }
  return out;
}

}  // namespace cairn::plugins::superpoint_lightglue
