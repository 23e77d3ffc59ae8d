#include "cairn/plugins/alike/alike_extractor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>
#include <utility>

#include "cairn/plugins/onnx_runtime/dense_features.h"

namespace cairn::plugins::alike {

using onnx_runtime::ElementType;
using onnx_runtime::OnnxModel;
using onnx_runtime::ShapeToString;
using onnx_runtime::Tensor;
using onnx_runtime::TensorInfo;

int AlikeDescriptorDim(const std::string& model_kind) {
  if (model_kind == "auto") return 0;
  if (model_kind == "alike-t") return 64;
  if (model_kind == "alike-s") return 96;
  if (model_kind == "alike-n" || model_kind == "alike-l") return 128;
  throw std::invalid_argument("alike: unknown model_kind '" + model_kind +
                              "' (known: auto, alike-t, alike-s, alike-n, alike-l)");
}

const frontend::OptionSchema<AlikeOptions>& AlikeOptions::Schema() {
  using O = AlikeOptions;
  static const frontend::OptionSchema<O> schema = [] {
    frontend::OptionSchema<O> s("AlikeOptions");
    s.Add("model", &O::model, "path of the ALIKE ONNX file",
          frontend::NotEmpty("is required: the path of an ALIKE ONNX file written by "
                             "scripts/export_alike.py (docs/alike.md)"));
    s.Add("model_kind", &O::model_kind, "auto, alike-t, alike-s, alike-n, alike-l (checks D)");
    s.Add("input_width", &O::input_width, "network input width (0 and 0: native size)");
    s.Add("input_height", &O::input_height, "network input height");
    s.Add("radius", &O::radius, "NMS / soft-argmax radius", frontend::InRange(1, 8));
    s.Add("top_k", &O::top_k, "> 0: top-k maxima; 0: threshold mode", frontend::AtLeast(0));
    s.Add("score_threshold", &O::score_threshold, "threshold mode: minimum score",
          frontend::InRangeClosedOpen(0.0f, 1.0f));
    s.Add("n_limit", &O::n_limit, "threshold mode: at most this many", frontend::AtLeast(1));
    s.Add("sub_pixel", &O::sub_pixel, "soft-argmax refinement");
    s.Add("max_keypoints", &O::max_keypoints, "budget after the uniform selection",
          frontend::AtLeast(1));
    s.Add("cell_size", &O::cell_size, "selection cells (full-res pixels); 0 = automatic",
          frontend::AtLeast(0.0f));
    s.Add("threads", &O::threads, "ONNX Runtime intra-op threads", frontend::AtLeast(1));
    s.AddValidator([](const O& o) { AlikeDescriptorDim(o.model_kind); });
    s.AddCheck(
        [](const O& o) {
          const bool native = o.input_width == 0 && o.input_height == 0;
          return native || (o.input_width >= 32 && o.input_height >= 32);
        },
        "input_width/input_height must both be 0 (native size) or both >= 32");
    return s;
  }();
  return schema;
}

void AlikeOptions::Check() const { Schema().Check(*this); }

AlikeOptions AlikeOptions::FromPluginOptions(const frontend::PluginOptions& options) {
  return Schema().Parse(options);
}

namespace {

// Bilinear sample of a plane (h x w floats, row-major) at (x, y) in pixel coordinates; the
// coordinates are inside [0, w-1] x [0, h-1] here.
float Bilinear(const float* plane, int w, int h, float x, float y) {
  const int x0 = std::clamp(static_cast<int>(std::floor(x)), 0, w - 1);
  const int y0 = std::clamp(static_cast<int>(std::floor(y)), 0, h - 1);
  const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  const float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0);
  const float* r0 = plane + std::size_t(y0) * w;
  const float* r1 = plane + std::size_t(y1) * w;
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x1]);
}

// Uniform spatial selection: cells of `cell` px; the best of every cell first (by score), then
// the second best of every cell, ... Returns at most `budget` indices.
std::vector<int> SelectUniform(const std::vector<cv::Point2f>& points,
                               const std::vector<float>& scores, float cell, int budget) {
  std::vector<int> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  if (static_cast<int>(points.size()) <= budget) return order;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return scores[a] > scores[b]; });
  std::map<std::pair<int, int>, int> rank_in_cell;
  std::vector<std::pair<int, int>> ranked;  // (rank in its cell, position in score order)
  for (std::size_t k = 0; k < order.size(); ++k) {
    const cv::Point2f& p = points[order[k]];
    const std::pair<int, int> key(static_cast<int>(std::floor(p.x / cell)),
                                  static_cast<int>(std::floor(p.y / cell)));
    ranked.emplace_back(rank_in_cell[key]++, static_cast<int>(k));
  }
  std::sort(ranked.begin(), ranked.end());
  std::vector<int> chosen;
  chosen.reserve(static_cast<std::size_t>(std::max(budget, 0)));
  for (int k = 0; k < budget; ++k) chosen.push_back(order[ranked[k].second]);
  return chosen;
}

}  // namespace

AlikeDetections DetectAndDescribe(const cv::Mat& score_map, const float* descriptor_map, int dim,
                                  const AlikeOptions& options) {
  CV_Assert(score_map.type() == CV_32FC1 && score_map.isContinuous());
  const int h = score_map.rows, w = score_map.cols, r = options.radius;
  cv::Mat nms = SimpleNms(score_map, r);
  // Border removal (DKD).
  for (int y = 0; y < h; ++y) {
    float* row = nms.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      if (y < r + 1 || x < r + 1 || y >= h - r || x >= w - r) row[x] = 0.0f;
    }
  }
  std::vector<int> candidates;
  const float* n = nms.ptr<float>(0);
  const float* s = score_map.ptr<float>(0);
  const int total = h * w;
  if (options.top_k > 0) {
    std::vector<int> all(total);
    std::iota(all.begin(), all.end(), 0);
    const int k = std::min(options.top_k, total);
    std::partial_sort(all.begin(), all.begin() + k, all.end(),
                      [&](int a, int b) { return n[a] > n[b] || (n[a] == n[b] && a < b); });
    all.resize(k);
    // Zero NMS entries are no maxima (only reached when the image has fewer than top_k).
    for (int i : all) {
      if (n[i] > 0.0f) candidates.push_back(i);
    }
  } else {
    double th = options.score_threshold;
    auto collect = [&](double t) {
      candidates.clear();
      for (int i = 0; i < total; ++i) {
        if (n[i] > t) candidates.push_back(i);
      }
    };
    collect(th);
    if (candidates.empty()) collect(cv::mean(score_map)[0]);
    if (static_cast<int>(candidates.size()) > options.n_limit) {
      std::stable_sort(candidates.begin(), candidates.end(),
                       [&](int a, int b) { return s[a] > s[b]; });
      candidates.resize(options.n_limit);
    }
  }

  AlikeDetections out;
  out.descriptors.create(static_cast<int>(candidates.size()), dim, CV_32F);
  const int k = 2 * r + 1;
  std::vector<float> e(static_cast<std::size_t>(k * k));
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const int idx = candidates[c];
    const int cx = idx % w, cy = idx / w;
    float x = static_cast<float>(cx), y = static_cast<float>(cy), score = s[idx];
    if (options.sub_pixel) {
      // Soft-argmax over the patch (zero padding outside the map, as nn.Unfold).
      float vmax = -std::numeric_limits<float>::infinity();
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const int px = cx + dx, py = cy + dy;
          const float v = (px < 0 || py < 0 || px >= w || py >= h) ? 0.0f : s[py * w + px];
          e[(dy + r) * k + dx + r] = v;
          vmax = std::max(vmax, v);
        }
      }
      double sum = 0.0, sx = 0.0, sy = 0.0;
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const double ex = std::exp((e[(dy + r) * k + dx + r] - vmax) / 0.1);
          sum += ex;
          sx += ex * dx;
          sy += ex * dy;
        }
      }
      x += static_cast<float>(sx / sum);
      y += static_cast<float>(sy / sum);
      score = Bilinear(s, w, h, x, y);
    }
    out.keypoints.emplace_back(x, y);
    out.scores.push_back(score);
    float* row = out.descriptors.ptr<float>(static_cast<int>(c));
    double norm2 = 0.0;
    for (int d = 0; d < dim; ++d) {
      const float* plane = descriptor_map + std::size_t(d) * total;
      row[d] = options.sub_pixel ? Bilinear(plane, w, h, x, y) : plane[idx];
      norm2 += double(row[d]) * row[d];
    }
    const float inv = norm2 > 1e-24 ? static_cast<float>(1.0 / std::sqrt(norm2)) : 0.0f;
    for (int d = 0; d < dim; ++d) row[d] *= inv;
  }
  return out;
}

AlikeExtractor::AlikeExtractor(const AlikeOptions& options) : options_(options) {
  options_.Check();
  const int want = AlikeDescriptorDim(options_.model_kind);
  onnx_runtime::ModelSignature signature;
  signature.input_count = 1;
  signature.inputs = {{"image", ElementType::kFloat32, {1, 1, -1, -1}}};
  signature.outputs = {
      {"score_map", ElementType::kFloat32, {1, 1, -1, -1}},
      {"descriptor_map", ElementType::kFloat32, {1, want > 0 ? want : -1, -1, -1}}};
  model_ = onnx_runtime::OpenModel(options_.model, options_.threads, signature);
  dim_ = static_cast<int>(model_->FindOutput("descriptor_map")->shape[1]);
  if (want > 0 && dim_ < 0) dim_ = want;
}

cv::Size AlikeExtractor::NetworkSize(cv::Size image_size) const {
  if (options_.input_width > 0) return {options_.input_width, options_.input_height};
  return image_size;
}

cv::Mat AlikeExtractor::RunNetwork(const cv::Mat& image01, std::vector<float>* descriptor_map) {
  const std::string& path = model_->path();
  if (image01.type() != CV_32FC1 || image01.cols < 8 || image01.rows < 8) {
    throw std::invalid_argument(path + ": input 'image' must be a CV_32FC1 image of >= 8 x 8");
  }
  const int h = image01.rows, w = image01.cols;
  const int hp = (h + 31) / 32 * 32, wp = (w + 31) / 32 * 32;
  Tensor input;
  input.type = ElementType::kFloat32;
  input.shape = {1, 1, hp, wp};
  input.floats.assign(std::size_t(hp) * wp, 0.0f);
  for (int y = 0; y < h; ++y) {
    const float* row = image01.ptr<float>(y);
    std::copy(row, row + w, input.floats.begin() + std::size_t(y) * wp);
  }
  std::vector<Tensor> r = model_->Run({"image"}, {&input}, {"score_map", "descriptor_map"});
  const Tensor &sc = r[0], &ds = r[1];
  if (sc.shape != std::vector<int64_t>{1, 1, hp, wp}) {
    throw std::runtime_error(path + ": output 'score_map' has shape " + ShapeToString(sc.shape) +
                             ", expected [1,1," + std::to_string(hp) + "," + std::to_string(wp) +
                             "]");
  }
  if (ds.shape.size() != 4 || ds.dim(0) != 1 || ds.dim(2) != hp || ds.dim(3) != wp ||
      (dim_ > 0 && ds.dim(1) != dim_)) {
    throw std::runtime_error(path + ": output 'descriptor_map' has shape " +
                             ShapeToString(ds.shape) + ", expected [1," +
                             (dim_ > 0 ? std::to_string(dim_) : std::string("D")) + "," +
                             std::to_string(hp) + "," + std::to_string(wp) + "]");
  }
  dim_ = static_cast<int>(ds.dim(1));
  cv::Mat scores(h, w, CV_32F);
  for (int y = 0; y < h; ++y) {
    std::copy(sc.floats.begin() + std::size_t(y) * wp, sc.floats.begin() + std::size_t(y) * wp + w,
              scores.ptr<float>(y));
  }
  descriptor_map->resize(std::size_t(dim_) * h * w);
  for (int d = 0; d < dim_; ++d) {
    for (int y = 0; y < h; ++y) {
      const auto src = ds.floats.begin() + (std::size_t(d) * hp + y) * wp;
      std::copy(src, src + w, descriptor_map->begin() + (std::size_t(d) * h + y) * w);
    }
  }
  return scores;
}

frontend::FeatureSet AlikeExtractor::Extract(const cv::Mat& gray, const cv::Mat& mask) {
  frontend::CheckExtractorInput(gray, mask, "alike extractor");
  const cv::Size net = NetworkSize(gray.size());
  cv::Mat image01;
  onnx_runtime::ResizeToNetwork(gray, net).convertTo(image01, CV_32F, 1.0 / 255.0);
  // descriptor_map_ is reused across calls (D x H x W floats: tens of MB at VGA size).
  const cv::Mat scores = RunNetwork(image01, &descriptor_map_);
  last_ = DetectAndDescribe(scores, descriptor_map_.data(), dim_, options_);

  const onnx_runtime::NetworkToImage to_image(net, gray.size());
  const onnx_runtime::ImageCandidates candidates =
      onnx_runtime::MapToImage(last_.keypoints, last_.scores, net, gray.size(), mask,
                               -std::numeric_limits<double>::infinity());
  const std::vector<cv::Point2f>& points = candidates.points;
  const std::vector<float>& kept_scores = candidates.scores;
  const std::vector<int>& source = candidates.source;
  float cell = options_.cell_size;
  if (cell <= 0.0f) cell = onnx_runtime::AutomaticCellSize(gray.size(), options_.max_keypoints);
  const std::vector<int> chosen = SelectUniform(points, kept_scores, cell, options_.max_keypoints);

  frontend::FeatureSet set;
  set.image_size = gray.size();
  set.metric = frontend::DescriptorMetric::kL2;
  set.descriptor_type = "alike";
  set.descriptors.create(static_cast<int>(chosen.size()), dim_, CV_32F);
  for (std::size_t k = 0; k < chosen.size(); ++k) {
    const int i = chosen[k];
    frontend::Keypoint kp;
    kp.x = std::clamp(points[i].x, 0.0f, static_cast<float>(gray.cols - 1));
    kp.y = std::clamp(points[i].y, 0.0f, static_cast<float>(gray.rows - 1));
    kp.response = kept_scores[i];
    kp.size = static_cast<float>(2 * options_.radius + 1) * std::max(to_image.sx, to_image.sy);
    set.keypoints.push_back(kp);
    last_.descriptors.row(source[i]).copyTo(set.descriptors.row(static_cast<int>(k)));
  }
  return set;
}

}  // namespace cairn::plugins::alike
