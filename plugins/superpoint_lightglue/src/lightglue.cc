#include "cairn/plugins/superpoint_lightglue/lightglue.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "cairn/plugins/superpoint_lightglue/superpoint.h"

namespace cairn::plugins::superpoint_lightglue {

const frontend::OptionSchema<LightGlueOptions>& LightGlueOptions::Schema() {
  using O = LightGlueOptions;
  static const frontend::OptionSchema<O> schema = [] {
    frontend::OptionSchema<O> s("LightGlueOptions");
    s.Add("matcher_model", &O::model, "path of the LightGlue ONNX file",
          frontend::NotEmpty("is required: the path of a LightGlue ONNX file "
                             "(docs/superpoint_lightglue.md)"));
    s.Add("min_score", &O::min_score, "keep matches with a score >= min_score",
          frontend::InRange(0.0f, 1.0f));
    s.Add("matcher_threads", &O::threads, "ONNX Runtime intra-op threads", frontend::AtLeast(1));
    return s;
  }();
  return schema;
}

void LightGlueOptions::Check() const { Schema().Check(*this); }

LightGlueOptions LightGlueOptions::FromPluginOptions(const frontend::PluginOptions& options) {
  return Schema().Parse(options);
}

std::vector<float> NormalizeKeypoints(const std::vector<cv::Point2f>& kpts, cv::Size image_size) {
  if (image_size.width <= 0 || image_size.height <= 0) {
    throw std::invalid_argument("NormalizeKeypoints: image_size must be positive");
  }
  const float shift_x = static_cast<float>(image_size.width / 2.0);
  const float shift_y = static_cast<float>(image_size.height / 2.0);
  const float scale = static_cast<float>(std::max(image_size.width, image_size.height) / 2.0);
  std::vector<float> out;
  out.reserve(2 * kpts.size());
  for (const cv::Point2f& p : kpts) {
    out.push_back((p.x - shift_x) / scale);
    out.push_back((p.y - shift_y) / scale);
  }
  return out;
}

LightGlueMatcher::LightGlueMatcher(const LightGlueOptions& options) : options_(options) {
  options_.Check();
  onnx_runtime::ModelSignature signature;
  signature.input_count = 4;
  signature.inputs = {{"kpts0", ElementType::kFloat32, {1, -1, 2}},
                      {"kpts1", ElementType::kFloat32, {1, -1, 2}},
                      {"desc0", ElementType::kFloat32, {1, -1, -1}},
                      {"desc1", ElementType::kFloat32, {1, -1, -1}}};
  signature.outputs = {{"matches0", ElementType::kInt64, {-1, 2}},
                       {"mscores0", ElementType::kFloat32, {-1}}};
  model_ = onnx_runtime::OpenModel(options_.model, options_.threads, signature);
  const OnnxModel& m = *model_;
  const TensorInfo& d0 = *m.FindInput("desc0");
  const TensorInfo& d1 = *m.FindInput("desc1");
  if (d0.shape[2] > 0) descriptor_dim_ = static_cast<int>(d0.shape[2]);
  if (d1.shape[2] > 0 && d1.shape[2] != descriptor_dim_) {
    throw std::invalid_argument(m.path() + ": inputs 'desc0' " + ShapeToString(d0.shape) +
                                " and 'desc1' " + ShapeToString(d1.shape) +
                                " have different descriptor sizes");
  }
}

std::vector<LightGlueMatcher::RawMatch> LightGlueMatcher::RunModel(const std::vector<float>& kpts0,
                                                                   const std::vector<float>& kpts1,
                                                                   const cv::Mat& desc0,
                                                                   const cv::Mat& desc1) {
  const std::string& path = model_->path();
  const int n = desc0.rows, m = desc1.rows;
  if (desc0.type() != CV_32F || desc1.type() != CV_32F || desc0.cols != descriptor_dim_ ||
      desc1.cols != descriptor_dim_) {
    throw std::invalid_argument(path + ": inputs 'desc0'/'desc1' need CV_32F rows of " +
                                std::to_string(descriptor_dim_) + " floats");
  }
  if (kpts0.size() != 2 * std::size_t(n) || kpts1.size() != 2 * std::size_t(m)) {
    throw std::invalid_argument(path + ": inputs 'kpts0'/'kpts1' need one (x, y) per descriptor");
  }
  Tensor k0{ElementType::kFloat32, {1, n, 2}, kpts0, {}};
  Tensor k1{ElementType::kFloat32, {1, m, 2}, kpts1, {}};
  auto to_tensor = [&](const cv::Mat& d) {
    Tensor t{ElementType::kFloat32, {1, d.rows, d.cols}, {}, {}};
    t.floats.resize(d.total());
    for (int i = 0; i < d.rows; ++i) {
      std::copy(d.ptr<float>(i), d.ptr<float>(i) + d.cols,
                t.floats.begin() + std::size_t(i) * d.cols);
    }
    return t;
  };
  const Tensor t0 = to_tensor(desc0), t1 = to_tensor(desc1);
  std::vector<Tensor> r = model_->Run({"kpts0", "kpts1", "desc0", "desc1"}, {&k0, &k1, &t0, &t1},
                                      {"matches0", "mscores0"});
  const Tensor &matches = r[0], &scores = r[1];
  if (matches.type != ElementType::kInt64 || matches.shape.size() != 2 || matches.dim(1) != 2) {
    throw std::runtime_error(path + ": output 'matches0' has shape " +
                             ShapeToString(matches.shape) + ", expected int64 [K,2]");
  }
  const int64_t k = matches.dim(0);
  if (scores.type != ElementType::kFloat32 || scores.shape != std::vector<int64_t>{k}) {
    throw std::runtime_error(path + ": output 'mscores0' has shape " + ShapeToString(scores.shape) +
                             ", expected float32 [" + std::to_string(k) + "]");
  }
  std::vector<RawMatch> out;
  out.reserve(static_cast<std::size_t>(k));
  for (int64_t i = 0; i < k; ++i) {
    const int64_t i0 = matches.ints[2 * i], i1 = matches.ints[2 * i + 1];
    if (i0 < 0 || i0 >= n || i1 < 0 || i1 >= m) {
      throw std::runtime_error(path + ": output 'matches0' holds (" + std::to_string(i0) + ", " +
                               std::to_string(i1) + "), outside " + std::to_string(n) + " x " +
                               std::to_string(m) + " keypoints");
    }
    out.push_back({static_cast<int>(i0), static_cast<int>(i1), scores.floats[i]});
  }
  return out;
}

std::vector<frontend::FeatureMatch> LightGlueMatcher::Match(const frontend::FeatureSet& a,
                                                            const frontend::FeatureSet& b,
                                                            const frontend::MatchOptions& options) {
  frontend::CheckMatchable(a, b, "superpoint_lightglue matcher");
  options.Check(a.size());
  if (a.metric != frontend::DescriptorMetric::kL2 || a.descriptor_type != "superpoint" ||
      a.descriptors.cols != descriptor_dim_) {
    throw std::invalid_argument(
        "superpoint_lightglue matcher: needs float 'superpoint' descriptors of " +
        std::to_string(descriptor_dim_) + " dimensions, got '" + a.descriptor_type + "' (" +
        frontend::ToString(a.metric) + ", " + std::to_string(a.descriptors.cols) + " columns)");
  }
  if (a.empty() || b.empty()) return {};
  auto points = [](const frontend::FeatureSet& s) {
    std::vector<cv::Point2f> p;
    p.reserve(s.keypoints.size());
    for (const frontend::Keypoint& k : s.keypoints) p.push_back(k.pt());
    return p;
  };
  const cv::Size size_a = a.image_size.area() > 0 ? a.image_size : b.image_size;
  const cv::Size size_b = b.image_size.area() > 0 ? b.image_size : a.image_size;
  if (size_a.area() <= 0) {
    throw std::invalid_argument("superpoint_lightglue matcher: FeatureSet::image_size is unset");
  }
  const std::vector<RawMatch> raw =
      RunModel(NormalizeKeypoints(points(a), size_a), NormalizeKeypoints(points(b), size_b),
               a.descriptors, b.descriptors);

  const float min_score = options.min_score.value_or(options_.min_score);
  std::vector<char> used_a(a.keypoints.size(), 0), used_b(b.keypoints.size(), 0);
  std::vector<RawMatch> sorted = raw;
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const RawMatch& p, const RawMatch& q) { return p.score > q.score; });
  std::vector<frontend::FeatureMatch> out;
  for (const RawMatch& r : sorted) {
    if (r.score < min_score || used_a[r.index0] || used_b[r.index1]) continue;
    used_a[r.index0] = used_b[r.index1] = 1;
    frontend::FeatureMatch match;
    match.index_a = r.index0;
    match.index_b = r.index1;
    match.score = std::clamp(r.score, 0.0f, 1.0f);
    match.distance =
        static_cast<float>(cv::norm(a.descriptors.row(r.index0), b.descriptors.row(r.index1)));
    out.push_back(match);
  }
  std::sort(out.begin(), out.end(),
            [](const frontend::FeatureMatch& p, const frontend::FeatureMatch& q) {
              return p.index_a < q.index_a;
            });
  return frontend::RestrictToSearchRegion(out, a, b, options);
}

}  // namespace cairn::plugins::superpoint_lightglue
