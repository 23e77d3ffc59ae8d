#include "cairn/plugins/orb/orb_extractor.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <functional>
#include <future>
#include <queue>
#include <stdexcept>
#include <string>
#include <utility>

#include <opencv2/imgproc.hpp>

namespace cairn::plugins::orb {
namespace {

constexpr int kOrientationRadius = 15;  // circular patch of the intensity centroid
constexpr double kTwoPi = 6.283185307179586;

struct QuadNode {
  float x0, x1, y0, y1;
  std::vector<int> indices;
  bool Splittable() const { return indices.size() > 1 && (x1 - x0) > 1.0f && (y1 - y0) > 1.0f; }
};

// Splits `node` into up to four non-empty children, appended to `out`.
void SplitNode(const QuadNode& node, const std::vector<cv::KeyPoint>& keypoints,
               std::vector<QuadNode>* out) {
  const float mx = 0.5f * (node.x0 + node.x1);
  const float my = 0.5f * (node.y0 + node.y1);
  QuadNode children[4] = {{node.x0, mx, node.y0, my, {}},
                          {mx, node.x1, node.y0, my, {}},
                          {node.x0, mx, my, node.y1, {}},
                          {mx, node.x1, my, node.y1, {}}};
  for (int i : node.indices) {
    const cv::Point2f& p = keypoints[i].pt;
    children[(p.x < mx ? 0 : 1) + (p.y < my ? 0 : 2)].indices.push_back(i);
  }
  for (QuadNode& child : children) {
    if (!child.indices.empty()) out->push_back(std::move(child));
  }
}

}  // namespace

const frontend::OptionSchema<OrbExtractorOptions>& OrbExtractorOptions::Schema() {
  using O = OrbExtractorOptions;
  static const frontend::OptionSchema<O> schema = [] {
    frontend::OptionSchema<O> s("OrbExtractorOptions");
    s.Add("num_features", &O::num_features, "target number of keypoints over all levels",
          frontend::AtLeast(1));
    s.Add("scale_factor", &O::scale_factor, "ratio between consecutive pyramid levels",
          frontend::OptionRule<double>{[](double v) { return std::isfinite(v) && v > 1.0; },
                                       "must be > 1"});
    s.Add("num_levels", &O::num_levels, "pyramid levels", frontend::InRange(1, 32));
    s.Add("initial_fast_threshold", &O::initial_fast_threshold,
          "FAST threshold tried first in every cell", frontend::InRange(1, 255));
    s.Add("min_fast_threshold", &O::min_fast_threshold,
          "fallback threshold for cells with no corner", frontend::AtLeast(1));
    s.Add("max_fast_threshold", &O::max_fast_threshold, "cap of the adapted threshold",
          frontend::InRange(1, 255));
    s.Add("target_corners_per_feature", &O::target_corners_per_feature,
          "first-pass corners aimed at per feature", frontend::AtLeast(1));
    s.Add("cell_size", &O::cell_size, "side of the adaptive-threshold cells (pixels)",
          frontend::AtLeast(8));
    s.Add("num_threads", &O::num_threads, "threads per Extract call",
          frontend::OneOf(std::vector<int>{1, 2}));
    s.AddCheck([](const O& o) { return o.min_fast_threshold <= o.initial_fast_threshold; },
               "min_fast_threshold must be in [1, initial_fast_threshold]");
    s.AddCheck([](const O& o) { return o.max_fast_threshold >= o.initial_fast_threshold; },
               "max_fast_threshold must be in [initial_fast_threshold, 255]");
    return s;
  }();
  return schema;
}

void OrbExtractorOptions::Check() const { Schema().Check(*this); }

OrbExtractorOptions OrbExtractorOptions::FromPluginOptions(const frontend::PluginOptions& options) {
  return Schema().Parse(options);
}

std::vector<cv::KeyPoint> DistributeQuadTree(const std::vector<cv::KeyPoint>& keypoints,
                                             float min_x, float max_x, float min_y, float max_y,
                                             int target) {
  if (keypoints.empty() || target <= 0) return {};
  const float width = max_x - min_x;
  const float height = max_y - min_y;
  const int num_initial =
      std::max(1, static_cast<int>(std::lround(width / std::max(height, 1.0f))));
  const float step = width / num_initial;
  std::vector<QuadNode> nodes(num_initial);
  for (int i = 0; i < num_initial; ++i) {
    nodes[i] = {min_x + i * step, min_x + (i + 1) * step, min_y, max_y, {}};
  }
  for (int i = 0; i < static_cast<int>(keypoints.size()); ++i) {
    const int n =
        std::clamp(static_cast<int>((keypoints[i].pt.x - min_x) / step), 0, num_initial - 1);
    nodes[n].indices.push_back(i);
  }
  nodes.erase(std::remove_if(nodes.begin(), nodes.end(),
                             [](const QuadNode& n) { return n.indices.empty(); }),
              nodes.end());

  // Breadth-first rounds split every splittable node while that cannot overshoot the target;
  // the last round splits the fullest nodes first until the target is reached (ORB-SLAM).
  while (static_cast<int>(nodes.size()) < target) {
    int splittable = 0;
    for (const QuadNode& n : nodes) splittable += n.Splittable() ? 1 : 0;
    if (splittable == 0) break;
    if (static_cast<int>(nodes.size()) + 3 * splittable <= target) {
      std::vector<QuadNode> next;
      next.reserve(nodes.size() + 3 * splittable);
      for (QuadNode& n : nodes) {
        if (n.Splittable()) {
          SplitNode(n, keypoints, &next);
        } else {
          next.push_back(std::move(n));
        }
      }
      nodes = std::move(next);
      continue;
    }
    // Last round: a max-heap on the number of keypoints.
    const auto fuller = [&nodes](int a, int b) {
      return nodes[a].indices.size() < nodes[b].indices.size();
    };
    std::priority_queue<int, std::vector<int>, decltype(fuller)> heap(fuller);
    for (int i = 0; i < static_cast<int>(nodes.size()); ++i) {
      if (nodes[i].Splittable()) heap.push(i);
    }
    int count = static_cast<int>(nodes.size());
    std::vector<QuadNode> children;
    while (count < target && !heap.empty()) {
      const int i = heap.top();
      heap.pop();
      children.clear();
      SplitNode(nodes[i], keypoints, &children);
      count += static_cast<int>(children.size()) - 1;
      nodes[i] = std::move(children[0]);
      if (nodes[i].Splittable()) heap.push(i);
      for (size_t c = 1; c < children.size(); ++c) {
        nodes.push_back(std::move(children[c]));
        if (nodes.back().Splittable()) heap.push(static_cast<int>(nodes.size()) - 1);
      }
    }
    break;
  }

  std::vector<cv::KeyPoint> kept;
  kept.reserve(nodes.size());
  for (const QuadNode& n : nodes) {
    int best = n.indices.front();
    for (int i : n.indices) {
      if (keypoints[i].response > keypoints[best].response) best = i;
    }
    kept.push_back(keypoints[best]);
  }
  if (static_cast<int>(kept.size()) > target) {
    std::stable_sort(kept.begin(), kept.end(), [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
      return a.response > b.response;
    });
    kept.resize(target);
  }
  return kept;
}

OrbExtractor::OrbExtractor(const OrbExtractorOptions& options)
    : options_(options), threads_(options.num_threads) {
  options_.Check();
  const int levels = options_.num_levels;
  level_scales_.resize(levels);
  level_scales_[0] = 1.0f;
  for (int l = 1; l < levels; ++l) {
    level_scales_[l] = static_cast<float>(std::pow(options_.scale_factor, l));
  }
  // Share of level l proportional to (1/scale_factor)^l (geometric series, as ORB-SLAM).
  features_per_level_.resize(levels);
  const double f = 1.0 / options_.scale_factor;
  double share = options_.num_features * (1.0 - f) / (1.0 - std::pow(f, levels));
  int assigned = 0;
  for (int l = 0; l < levels - 1; ++l) {
    features_per_level_[l] = static_cast<int>(std::lround(share));
    assigned += features_per_level_[l];
    share *= f;
  }
  features_per_level_[levels - 1] = std::max(0, options_.num_features - assigned);
  fast_thresholds_.assign(levels, options_.initial_fast_threshold);

  // Circular patch: |(u, v)| <= r + 0.5, symmetric in u and v by construction.
  const double r2 = (kOrientationRadius + 0.5) * (kOrientationRadius + 0.5);
  umax_.resize(kOrientationRadius + 1);
  for (int v = 0; v <= kOrientationRadius; ++v) {
    umax_[v] = static_cast<int>(std::floor(std::sqrt(r2 - v * v)));
  }
}

void OrbExtractor::SetMaxThreads(int threads) {
  if (threads < 1) throw std::invalid_argument("OrbExtractor::SetMaxThreads: threads must be >= 1");
  threads_ = std::min(options_.num_threads, threads);
}

// The cells of a level's interior [kEdgeThreshold, size - kEdgeThreshold): about cell_size
// pixels square, at least one per axis.
struct OrbExtractor::LevelGrid {
  float min_x = 0, min_y = 0, max_x = 0, max_y = 0;
  int cells_x = 1, cells_y = 1;
  float cell_w = 0, cell_h = 0;

  LevelGrid(const cv::Mat& image, int cell_size)
      : min_x(kEdgeThreshold),
        min_y(kEdgeThreshold),
        max_x(image.cols - kEdgeThreshold),
        max_y(image.rows - kEdgeThreshold),
        cells_x(std::max(1, static_cast<int>(std::lround((max_x - min_x) / cell_size)))),
        cells_y(std::max(1, static_cast<int>(std::lround((max_y - min_y) / cell_size)))),
        cell_w((max_x - min_x) / cells_x),
        cell_h((max_y - min_y) / cells_y) {}

  int CellOf(const cv::KeyPoint& kp) const {
    const int cx = std::clamp(static_cast<int>((kp.pt.x - min_x) / cell_w), 0, cells_x - 1);
    const int cy = std::clamp(static_cast<int>((kp.pt.y - min_y) / cell_h), 0, cells_y - 1);
    return cy * cells_x + cx;
  }
  // The cell (cx, cy) as [x0, x1) x [y0, y1) in whole pixels.
  cv::Rect Cell(int cx, int cy) const {
    const int x0 = static_cast<int>(std::floor(min_x + cx * cell_w));
    const int y0 = static_cast<int>(std::floor(min_y + cy * cell_h));
    const int x1 = cx + 1 == cells_x ? static_cast<int>(max_x)
                                     : static_cast<int>(std::floor(min_x + (cx + 1) * cell_w));
    const int y1 = cy + 1 == cells_y ? static_cast<int>(max_y)
                                     : static_cast<int>(std::floor(min_y + (cy + 1) * cell_h));
    return cv::Rect(x0, y0, x1 - x0, y1 - y0);
  }
};

int OrbExtractor::FirstPassCorners(int l, const cv::Mat& image, const MaskTest& masked_out,
                                   bool settle, std::vector<cv::KeyPoint>* corners) const {
  // FAST-9 inside [kEdgeThreshold, size - kEdgeThreshold): the ROI is 3 pixels larger on each
  // side because FAST never reports its outermost 3 pixels. The first call settles the threshold
  // on its own image (steps of 4), so that the first frames see the same threshold as the
  // following ones (a mono initialisation pairs them).
  const int b = kEdgeThreshold - 3;
  const double target = CornerAim(l);
  int threshold = fast_thresholds_[l];
  while (true) {
    corners->clear();
    cv::FAST(image(cv::Rect(b, b, image.cols - 2 * b, image.rows - 2 * b)), *corners, threshold,
             true, cv::FastFeatureDetector::TYPE_9_16);
    for (cv::KeyPoint& kp : *corners) kp.pt += cv::Point2f(b, b);
    corners->erase(std::remove_if(corners->begin(), corners->end(), masked_out), corners->end());
    if (!settle || corners->size() <= 1.5 * target || threshold >= options_.max_fast_threshold) {
      return threshold;
    }
    threshold = std::min(threshold + 4, options_.max_fast_threshold);
  }
}

void OrbExtractor::FillEmptyCells(const cv::Mat& image, const LevelGrid& grid, int threshold,
                                  const MaskTest& masked_out, LevelScratch* scratch) const {
  std::vector<cv::KeyPoint>& corners = scratch->corners;
  std::vector<char> has_corner(grid.cells_x * grid.cells_y, 0);
  for (const cv::KeyPoint& kp : corners) has_corner[grid.CellOf(kp)] = 1;
  for (int cy = 0; cy < grid.cells_y; ++cy) {
    for (int cx = 0; cx < grid.cells_x; ++cx) {
      if (has_corner[cy * grid.cells_x + cx]) continue;
      const cv::Rect cell = grid.Cell(cx, cy);
      if (cell.width <= 0 || cell.height <= 0) continue;
      // An adapted (raised) threshold falls back to initial_fast_threshold first: a weakly
      // textured cell keeps its texture corners rather than jumping to noise-level ones.
      const int fallbacks[2] = {options_.initial_fast_threshold, options_.min_fast_threshold};
      for (int f = threshold > options_.initial_fast_threshold ? 0 : 1; f < 2; ++f) {
        std::vector<cv::KeyPoint>& cell_corners = scratch->cell_corners;
        cell_corners.clear();
        // The cell and 3 pixels around it (FAST's border).
        cv::FAST(image(cv::Rect(cell.x - 3, cell.y - 3, cell.width + 6, cell.height + 6)),
                 cell_corners, fallbacks[f], true, cv::FastFeatureDetector::TYPE_9_16);
        bool found = false;
        for (cv::KeyPoint& kp : cell_corners) {
          kp.pt += cv::Point2f(cell.x - 3, cell.y - 3);
          if (kp.pt.x < cell.x || kp.pt.x >= cell.x + cell.width || kp.pt.y < cell.y ||
              kp.pt.y >= cell.y + cell.height) {
            continue;
          }
          if (masked_out(kp)) continue;
          corners.push_back(kp);
          found = true;
        }
        if (found) break;
      }
    }
  }
}

void OrbExtractor::Orient(const cv::Mat& image, std::vector<cv::KeyPoint>* keypoints) const {
  // Orientation by intensity centroid over the circular patch.
  const int step = static_cast<int>(image.step1());
  for (cv::KeyPoint& kp : *keypoints) {
    const uint8_t* center =
        image.ptr<uint8_t>(static_cast<int>(kp.pt.y)) + static_cast<int>(kp.pt.x);
    int m10 = 0;
    int m01 = 0;
    for (int u = -kOrientationRadius; u <= kOrientationRadius; ++u) m10 += u * center[u];
    for (int v = 1; v <= kOrientationRadius; ++v) {
      int v_sum = 0;
      const int d = umax_[v];
      for (int u = -d; u <= d; ++u) {
        const int below = center[u + v * step];
        const int above = center[u - v * step];
        v_sum += below - above;
        m10 += u * (below + above);
      }
      m01 += v * v_sum;
    }
    double angle = std::atan2(static_cast<double>(m01), static_cast<double>(m10));
    if (angle < 0.0) angle += kTwoPi;
    if (angle >= kTwoPi) angle = 0.0;
    kp.angle = static_cast<float>(angle * 180.0 / CV_PI);  // OpenCV: degrees
    kp.octave = 0;                                         // the single level given to orb_
    kp.size = static_cast<float>(kPatchSize);
  }
}

void OrbExtractor::Describe(int l, const cv::Mat& image, const std::vector<cv::KeyPoint>& selected,
                            cv::Point2f to_full, LevelScratch* scratch, LevelResult* result) const {
  // Rotated BRIEF on this level (OpenCV smooths it and keeps the provided angles).
  std::vector<cv::KeyPoint> described = selected;
  cv::Mat descriptors;
  scratch->orb->compute(image, described, descriptors);
  if (described.size() != selected.size()) {
    throw std::logic_error("orb extractor: OpenCV ORB dropped keypoints at level " +
                           std::to_string(l));
  }
  result->descriptors = descriptors;
  for (const cv::KeyPoint& kp : described) {
    frontend::Keypoint out;
    out.x = (kp.pt.x + 0.5f) * to_full.x - 0.5f;
    out.y = (kp.pt.y + 0.5f) * to_full.y - 0.5f;
    out.octave = l;
    out.scale = level_scales_[l];
    double angle = kp.angle * CV_PI / 180.0;
    if (angle >= kTwoPi || angle < 0.0) angle = std::fmod(angle + kTwoPi, kTwoPi);
    out.angle = static_cast<float>(angle);
    out.response = kp.response;
    out.size = kPatchSize * level_scales_[l];
    result->keypoints.push_back(out);
  }
}

void OrbExtractor::ExtractLevel(int l, const cv::Mat& gray, const cv::Mat& mask, bool settle,
                                LevelScratch* scratch, LevelResult* result) const {
  result->keypoints.clear();
  result->descriptors.release();
  const cv::Mat& image = pyramid_[l];
  if (image.empty()) return;
  const int b = kEdgeThreshold - 3;
  if (image.cols - 2 * b < 7 || image.rows - 2 * b < 7) return;
  // Full-resolution mapping with pixel centres aligned (cv::resize's convention; exact for
  // the composition of resizes since the ratios multiply).
  const cv::Point2f to_full(static_cast<float>(gray.cols) / image.cols,
                            static_cast<float>(gray.rows) / image.rows);
  const MaskTest masked_out = [&](const cv::KeyPoint& kp) {
    if (mask.empty()) return false;
    const int x = std::clamp(static_cast<int>(std::lround((kp.pt.x + 0.5f) * to_full.x - 0.5f)), 0,
                             gray.cols - 1);
    const int y = std::clamp(static_cast<int>(std::lround((kp.pt.y + 0.5f) * to_full.y - 0.5f)), 0,
                             gray.rows - 1);
    return mask.at<uint8_t>(y, x) == 0;
  };
  // Per-cell adaptive threshold: the whole level at the level's first-pass threshold, then the
  // cells that got no corner again at lower thresholds (ORB-SLAM runs both per cell; one pass
  // over the level finds the same strong corners faster).
  const LevelGrid grid(image, options_.cell_size);
  result->threshold = FirstPassCorners(l, image, masked_out, settle, &scratch->corners);
  result->first_pass_corners = static_cast<int>(scratch->corners.size());
  FillEmptyCells(image, grid, result->threshold, masked_out, scratch);
  std::vector<cv::KeyPoint> selected = DistributeQuadTree(
      scratch->corners, grid.min_x, grid.max_x, grid.min_y, grid.max_y, features_per_level_[l]);
  if (selected.empty()) return;
  Orient(image, &selected);
  Describe(l, image, selected, to_full, scratch, result);
}

frontend::FeatureSet OrbExtractor::Extract(const cv::Mat& gray, const cv::Mat& mask) {
  frontend::CheckExtractorInput(gray, mask, "orb extractor");
  const int levels = options_.num_levels;
  pyramid_.resize(levels);
  pyramid_[0] = gray;
  for (int l = 1; l < levels; ++l) {
    const cv::Size size(static_cast<int>(std::lround(gray.cols / level_scales_[l])),
                        static_cast<int>(std::lround(gray.rows / level_scales_[l])));
    if (size.width < 1 || size.height < 1) {
      pyramid_[l].release();
      continue;
    }
    cv::resize(pyramid_[l - 1].empty() ? gray : pyramid_[l - 1], pyramid_[l], size, 0, 0,
               cv::INTER_LINEAR);
  }

  frontend::FeatureSet set;
  set.metric = frontend::DescriptorMetric::kHamming;
  set.descriptor_type = "orb";
  set.has_orientation = true;
  set.image_size = gray.size();
  set.level_scales = level_scales_;

  // Levels in two groups of about equal pixel count, the second in a worker thread; the result
  // does not depend on the split.
  std::vector<LevelResult> results(levels);
  const bool settle = !settled_ && options_.max_fast_threshold > options_.initial_fast_threshold;
  if (scratch_.size() < 2) scratch_.resize(2);
  for (LevelScratch& scratch : scratch_) {
    if (scratch.orb.empty()) {
      scratch.orb =
          cv::ORB::create(options_.num_features, 1.2f, 1, kEdgeThreshold, 0, 2,
                          cv::ORB::HARRIS_SCORE, kPatchSize, options_.initial_fast_threshold);
    }
  }
  std::vector<int> group_of(levels, 0);
  if (threads_ > 1) {
    double load[2] = {0.0, 0.0};
    for (int l = 0; l < levels; ++l) {
      const int g = load[1] < load[0] ? 1 : 0;
      group_of[l] = g;
      load[g] += pyramid_[l].total();
    }
  }
  auto run_group = [&](int g) {
    for (int l = 0; l < levels; ++l) {
      if (group_of[l] == g) ExtractLevel(l, gray, mask, settle, &scratch_[g], &results[l]);
    }
  };
  if (threads_ > 1) {
    std::future<void> second = std::async(std::launch::async, run_group, 1);
    std::exception_ptr error;
    try {
      run_group(0);
    } catch (...) {
      error = std::current_exception();
    }
    second.get();  // rethrows the worker's exception
    if (error) std::rethrow_exception(error);
  } else {
    run_group(0);
  }

  // Step 2's threshold adaptation, from this call's first-pass counts.
  settled_ = true;
  for (int l = 0; l < levels; ++l) {
    const double target = CornerAim(l);
    int& threshold = fast_thresholds_[l];
    if (settle && !pyramid_[l].empty()) threshold = results[l].threshold;
    if (results[l].first_pass_corners > 1.5 * target) {
      threshold = std::min(threshold + 2, options_.max_fast_threshold);
    } else if (results[l].first_pass_corners < target / 1.5) {
      threshold = std::max(threshold - 2, options_.initial_fast_threshold);
    }
  }

  std::vector<cv::Mat> level_descriptors;
  for (LevelResult& result : results) {
    if (result.keypoints.empty()) continue;
    set.keypoints.insert(set.keypoints.end(), result.keypoints.begin(), result.keypoints.end());
    level_descriptors.push_back(result.descriptors);
  }
  if (!level_descriptors.empty()) {
    cv::vconcat(level_descriptors, set.descriptors);
  } else {
    set.descriptors = cv::Mat(0, 32, CV_8U);
  }
  return set;
}

}  // namespace cairn::plugins::orb
