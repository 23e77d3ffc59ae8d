#include "cairn/plugins/superpoint_lightglue/superpoint.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "cairn/core/enum_names.h"
#include "cairn/plugins/onnx_runtime/dense_features.h"

namespace cairn::plugins::superpoint_lightglue {

namespace {

constexpr core::EnumNames<SuperPointModelKind, 3> kModelKindNames(
    "model_kind", {{{SuperPointModelKind::kAuto, "auto"},
                    {SuperPointModelKind::kEndToEnd, "end2end"},
                    {SuperPointModelKind::kRawHeads, "raw"}}});

}  // namespace

const char* ToString(SuperPointModelKind kind) { return kModelKindNames.ToString(kind); }

SuperPointModelKind SuperPointModelKindFromString(const std::string& name) {
  return kModelKindNames.FromString(name);
}

const frontend::OptionSchema<SuperPointOptions>& SuperPointOptions::Schema() {
  using O = SuperPointOptions;
  static const frontend::OptionSchema<O> schema = [] {
    frontend::OptionSchema<O> s("SuperPointOptions");
    s.Add("extractor_model", &O::model, "path of the SuperPoint ONNX file",
          frontend::NotEmpty("is required: the path of a SuperPoint ONNX file "
                             "(docs/superpoint_lightglue.md)"));
    s.AddEnum("model_kind", &O::model_kind, kModelKindNames, "export kind (auto: by the outputs)");
    s.Add("input_width", &O::input_width, "network input width (0 and 0: native size)");
    s.Add("input_height", &O::input_height, "network input height");
    s.Add("detection_threshold", &O::detection_threshold,
          "fixed threshold / lower clamp of the adaptive one",
          frontend::InRangeClosedOpen(0.0f, 1.0f));
    s.Add("adaptive_threshold", &O::adaptive_threshold, "SL-SLAM's per-frame threshold");
    s.Add("nms_radius", &O::nms_radius, "NMS radius (raw heads only)", frontend::AtLeast(0));
    s.Add("remove_borders", &O::remove_borders, "border pixels dropped (raw heads only)",
          frontend::AtLeast(0));
    s.Add("max_keypoints", &O::max_keypoints, "budget after selection", frontend::AtLeast(1));
    s.Add("cell_size", &O::cell_size, "selection cells (full-res pixels); 0 = automatic",
          frontend::AtLeast(0.0f));
    s.Add("binary_descriptors", &O::binary_descriptors, "output 32-byte sign bits");
    s.Add("threads", &O::threads, "ONNX Runtime intra-op threads", frontend::AtLeast(1));
    s.AddCheck(
        [](const O& o) {
          const bool native = o.input_width == 0 && o.input_height == 0;
          return native || (o.input_width >= 16 && o.input_height >= 16);
        },
        "input_width/input_height must both be 0 (native size) or both >= 16");
    s.AddFixup([](O* o) { o->adaptive.min_threshold = o->detection_threshold; });
    s.AddValidator([](const O& o) { o.adaptive.Check(); });
    return s;
  }();
  return schema;
}

void SuperPointOptions::Check() const { Schema().Check(*this); }

SuperPointOptions SuperPointOptions::FromPluginOptions(const frontend::PluginOptions& options) {
  return Schema().Parse(options);
}

SuperPointExtractor::SuperPointExtractor(const SuperPointOptions& options) : options_(options) {
  options_.Check();
  onnx_runtime::ModelSignature signature;
  signature.inputs = {{"image", ElementType::kFloat32, {1, 1, -1, -1}}};
  model_ = onnx_runtime::OpenModel(options_.model, options_.threads, signature);
  const OnnxModel& m = *model_;
  m.ExpectInputCount(1);  // after 'image', so that a matcher model is named as no extractor
  const TensorInfo& image = *m.FindInput("image");
  fixed_height_ = static_cast<int>(image.shape[2]);
  fixed_width_ = static_cast<int>(image.shape[3]);
  if ((fixed_width_ > 0) != (fixed_height_ > 0)) {
    throw std::invalid_argument(m.path() + ": input 'image' " + ShapeToString(image.shape) +
                                " must have both or neither spatial dimension fixed");
  }
  const bool configured = options_.input_width > 0;
  if (fixed_width_ > 0 && configured &&
      (fixed_width_ != options_.input_width || fixed_height_ != options_.input_height)) {
    throw std::invalid_argument(
        m.path() + ": input 'image' has the fixed size " + std::to_string(fixed_width_) + " x " +
        std::to_string(fixed_height_) + " (W x H), but input_width x input_height is " +
        std::to_string(options_.input_width) + " x " + std::to_string(options_.input_height) +
        "; set them to the model's size (or 0 x 0) or export a dynamic model");
  }

  const bool has_e2e =
      m.FindOutput("keypoints") && m.FindOutput("scores") && m.FindOutput("descriptors");
  kind_ = options_.model_kind;
  if (kind_ == SuperPointModelKind::kAuto) {
    kind_ = has_e2e || m.outputs().size() != 2 ? SuperPointModelKind::kEndToEnd
                                               : SuperPointModelKind::kRawHeads;
  }
  if (kind_ == SuperPointModelKind::kEndToEnd) {
    m.ExpectOutput("keypoints", ElementType::kInt64, {1, -1, 2});
    m.ExpectOutput("scores", ElementType::kFloat32, {1, -1});
    m.ExpectOutput("descriptors", ElementType::kFloat32, {1, -1, kSuperPointDescriptorDim});
  } else {
    m.ExpectOutputCount(2);
    for (const TensorInfo& out : m.outputs()) {
      const bool rank4 = out.type == ElementType::kFloat32 && out.shape.size() == 4;
      if (rank4 && out.shape[1] == 65) {
        semi_name_ = out.name;
      } else if (rank4 && out.shape[1] == kSuperPointDescriptorDim) {
        desc_name_ = out.name;
      }
    }
    if (semi_name_.empty() || desc_name_.empty()) {
      throw std::invalid_argument(
          m.path() +
          ": a raw-head SuperPoint model needs two float32 outputs [1,65,H/8,W/8] "
          "(detector logits) and [1,256,H/8,W/8] (descriptors); it has " +
          m.DescribeOutputs());
    }
  }
}

cv::Size SuperPointExtractor::NetworkSize(cv::Size image_size) const {
  if (options_.input_width > 0) return {options_.input_width, options_.input_height};
  if (fixed_width_ > 0) return {fixed_width_, fixed_height_};
  return image_size;
}

SuperPointDetections SuperPointExtractor::RunNetwork(const cv::Mat& image01) {
  if (image01.type() != CV_32FC1 || image01.empty()) {
    throw std::invalid_argument(model_->path() + ": input 'image' must be a non-empty CV_32FC1");
  }
  if (image01.cols < 16 || image01.rows < 16) {
    throw std::invalid_argument(model_->path() + ": input 'image' of " +
                                std::to_string(image01.cols) + " x " +
                                std::to_string(image01.rows) + " is too small (>= 16 x 16)");
  }
  if (fixed_width_ > 0 && (image01.cols != fixed_width_ || image01.rows != fixed_height_)) {
    throw std::invalid_argument(
        model_->path() + ": input 'image' must be " + std::to_string(fixed_width_) + " x " +
        std::to_string(fixed_height_) + ", got " + std::to_string(image01.cols) + " x " +
        std::to_string(image01.rows));
  }
  Tensor input;
  input.type = ElementType::kFloat32;
  input.shape = {1, 1, image01.rows, image01.cols};
  input.floats.resize(static_cast<std::size_t>(image01.total()));
  for (int y = 0; y < image01.rows; ++y) {
    const float* row = image01.ptr<float>(y);
    std::copy(row, row + image01.cols, input.floats.begin() + std::size_t(y) * image01.cols);
  }

  SuperPointDetections out;
  const std::string& path = model_->path();
  if (kind_ == SuperPointModelKind::kEndToEnd) {
    std::vector<Tensor> r =
        model_->Run({"image"}, {&input}, {"keypoints", "scores", "descriptors"});
    const Tensor &kp = r[0], &sc = r[1], &ds = r[2];
    if (kp.shape.size() != 3 || kp.dim(0) != 1 || kp.dim(2) != 2 ||
        kp.type != ElementType::kInt64) {
      throw std::runtime_error(path + ": output 'keypoints' has shape " + ShapeToString(kp.shape) +
                               ", expected int64 [1,N,2]");
    }
    const int64_t n = kp.dim(1);
    if (sc.shape != std::vector<int64_t>{1, n}) {
      throw std::runtime_error(path + ": output 'scores' has shape " + ShapeToString(sc.shape) +
                               ", expected [1," + std::to_string(n) + "]");
    }
    if (ds.shape != std::vector<int64_t>{1, n, kSuperPointDescriptorDim}) {
      throw std::runtime_error(path + ": output 'descriptors' has shape " +
                               ShapeToString(ds.shape) + ", expected [1," + std::to_string(n) +
                               ",256]");
    }
    out.descriptors.create(static_cast<int>(n), kSuperPointDescriptorDim, CV_32F);
    for (int64_t i = 0; i < n; ++i) {
      const int64_t x = kp.ints[2 * i], y = kp.ints[2 * i + 1];
      if (x < 0 || y < 0 || x >= image01.cols || y >= image01.rows) {
        throw std::runtime_error(path + ": output 'keypoints' holds (" + std::to_string(x) + ", " +
                                 std::to_string(y) + "), outside the " +
                                 std::to_string(image01.cols) + " x " +
                                 std::to_string(image01.rows) + " input");
      }
      out.keypoints.emplace_back(static_cast<float>(x), static_cast<float>(y));
      out.scores.push_back(sc.floats[i]);
      std::copy(ds.floats.begin() + i * kSuperPointDescriptorDim,
                ds.floats.begin() + (i + 1) * kSuperPointDescriptorDim,
                out.descriptors.ptr<float>(static_cast<int>(i)));
    }
  } else {
    std::vector<Tensor> r = model_->Run({"image"}, {&input}, {semi_name_, desc_name_});
    const Tensor &semi = r[0], &desc = r[1];
    if (semi.shape.size() != 4 || desc.shape.size() != 4 || semi.dim(2) != desc.dim(2) ||
        semi.dim(3) != desc.dim(3) || semi.dim(0) != 1 || desc.dim(0) != 1) {
      throw std::runtime_error(path + ": outputs '" + semi_name_ + "' " +
                               ShapeToString(semi.shape) + " and '" + desc_name_ + "' " +
                               ShapeToString(desc.shape) + " do not agree");
    }
    RawHeadOptions raw;
    raw.threshold = options_.detection_threshold;
    raw.nms_radius = options_.nms_radius;
    raw.remove_borders = options_.remove_borders;
    out = PostProcessRawHeads(semi.floats.data(), desc.floats.data(), static_cast<int>(desc.dim(1)),
                              static_cast<int>(semi.dim(2)), static_cast<int>(semi.dim(3)), raw);
  }
  return out;
}

frontend::FeatureSet SuperPointExtractor::Extract(const cv::Mat& gray, const cv::Mat& mask) {
  frontend::CheckExtractorInput(gray, mask, "superpoint_lightglue extractor");
  const cv::Size net = NetworkSize(gray.size());
  const cv::Mat resized = onnx_runtime::ResizeToNetwork(gray, net);
  cv::Mat image01(resized.size(), CV_32F);
  for (int y = 0; y < resized.rows; ++y) {
    const uint8_t* src = resized.ptr<uint8_t>(y);
    float* dst = image01.ptr<float>(y);
    for (int x = 0; x < resized.cols; ++x) dst[x] = static_cast<float>(src[x]) / 255.0f;
  }
  last_network_output_ = RunNetwork(image01);
  const SuperPointDetections& det = last_network_output_;

  AdaptiveThresholdOptions adaptive = options_.adaptive;
  adaptive.min_threshold = std::max<double>(adaptive.min_threshold, options_.detection_threshold);
  last_threshold_ = options_.adaptive_threshold
                        ? AdaptiveThreshold(det.scores, last_matches_, adaptive)
                        : options_.detection_threshold;

  const onnx_runtime::NetworkToImage to_image(net, gray.size());
  const onnx_runtime::ImageCandidates candidates =
      onnx_runtime::MapToImage(det.keypoints, det.scores, net, gray.size(), mask, last_threshold_);
  const std::vector<cv::Point2f>& points = candidates.points;
  const std::vector<float>& scores = candidates.scores;
  const std::vector<int>& source = candidates.source;
  float cell = options_.cell_size;
  if (cell <= 0.0f) cell = onnx_runtime::AutomaticCellSize(gray.size(), options_.max_keypoints);
  const std::vector<int> chosen =
      SelectUniform(points, scores, gray.size(), cell, options_.max_keypoints);

  frontend::FeatureSet set;
  set.image_size = gray.size();
  set.has_orientation = false;
  set.level_scales = {1.0f};
  cv::Mat floats(static_cast<int>(chosen.size()), kSuperPointDescriptorDim, CV_32F);
  for (std::size_t k = 0; k < chosen.size(); ++k) {
    const int i = chosen[k];
    frontend::Keypoint kp;
    kp.x = std::clamp(points[i].x, 0.0f, static_cast<float>(gray.cols - 1));
    kp.y = std::clamp(points[i].y, 0.0f, static_cast<float>(gray.rows - 1));
    kp.response = scores[i];
    kp.size = kSuperPointCell * std::max(to_image.sx, to_image.sy);
    set.keypoints.push_back(kp);
    det.descriptors.row(source[i]).copyTo(floats.row(static_cast<int>(k)));
  }
  if (options_.binary_descriptors) {
    set.descriptors = BinarizeDescriptors(floats);
    set.metric = frontend::DescriptorMetric::kHamming;
    set.descriptor_type = "superpoint_binary";
  } else {
    set.descriptors = floats;
    set.metric = frontend::DescriptorMetric::kL2;
    set.descriptor_type = "superpoint";
  }
  return set;
}

}  // namespace cairn::plugins::superpoint_lightglue
