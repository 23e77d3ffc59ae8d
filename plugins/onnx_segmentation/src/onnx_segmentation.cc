#include "cairn/plugins/onnx_segmentation/onnx_segmentation.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "cairn/frontend/registry.h"
#include "cairn/plugins/onnx_runtime/onnx_model.h"

namespace cairn::plugins {

namespace onnx_segmentation {

using onnx_runtime::ElementType;
using onnx_runtime::ShapeToString;
using onnx_runtime::Tensor;

const frontend::OptionSchema<OnnxSegmentationOptions>& OnnxSegmentationOptions::Schema() {
  using O = OnnxSegmentationOptions;
  static const frontend::OptionSchema<O> schema = [] {
    frontend::OptionSchema<O> s("OnnxSegmentationOptions");
    s.Add("model", &O::model, "path of the segmentation ONNX file",
          frontend::NotEmpty("is required: the path of a segmentation ONNX file"));
    s.Add("dynamic_classes", &O::dynamic_classes,
          "comma-separated class ids masked out (e.g. 15 = person in Pascal VOC)",
          frontend::NotEmpty("is required: at least one class id"));
    s.Add("input_width", &O::input_width, "network input width for dynamic models (0: image)",
          frontend::AtLeast(0));
    s.Add("input_height", &O::input_height, "network input height for dynamic models (0: image)",
          frontend::AtLeast(0));
    s.Add("dilation", &O::dilation, "pixels the dynamic region grows by", frontend::InRange(0, 50));
    s.Add("threads", &O::threads, "ONNX Runtime intra-op threads", frontend::AtLeast(1));
    s.AddValidator([](const O& o) { o.DynamicClasses(); });
    s.AddCheck([](const O& o) { return (o.input_width == 0) == (o.input_height == 0); },
               "input_width and input_height must both be 0 or both > 0");
    return s;
  }();
  return schema;
}

void OnnxSegmentationOptions::Check() const { Schema().Check(*this); }

std::vector<int> OnnxSegmentationOptions::DynamicClasses() const {
  std::vector<int> ids;
  std::stringstream in(dynamic_classes);
  std::string item;
  while (std::getline(in, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    std::size_t used = 0;
    int id = -1;
    try {
      id = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || id < 0) {
      throw std::invalid_argument("OnnxSegmentationOptions.dynamic_classes: '" + item +
                                  "' is not a class id (a non-negative integer) in '" +
                                  dynamic_classes + "'");
    }
    ids.push_back(id);
  }
  if (ids.empty()) {
    throw std::invalid_argument("OnnxSegmentationOptions.dynamic_classes must list a class id");
  }
  return ids;
}

OnnxSegmentationProvider::OnnxSegmentationProvider(const OnnxSegmentationOptions& options)
    : options_(options) {
  options_.Check();
  onnx_runtime::ModelSignature signature;
  signature.input_count = 1;
  signature.output_count = 1;
  model_ = onnx_runtime::OpenModel(options_.model, options_.threads, signature);
  const onnx_runtime::TensorInfo& in = model_->inputs()[0];
  const onnx_runtime::TensorInfo& out = model_->outputs()[0];
  const std::string& path = model_->path();
  if (in.type != ElementType::kFloat32 || in.shape.size() != 4 ||
      !(in.shape[1] == 1 || in.shape[1] == 3)) {
    throw std::invalid_argument(path + ": input '" + in.name + "' is " + in.type_name + " " +
                                ShapeToString(in.shape) +
                                ", expected float32 [1,C,H,W] with C = 1 or 3");
  }
  if (out.type != ElementType::kFloat32 || out.shape.size() != 4 || out.shape[1] < 2) {
    throw std::invalid_argument(path + ": output '" + out.name + "' is " + out.type_name + " " +
                                ShapeToString(out.shape) +
                                ", expected float32 class scores [1,K,h,w] with K >= 2 fixed");
  }
  input_name_ = in.name;
  output_name_ = out.name;
  channels_ = static_cast<int>(in.shape[1]);
  num_classes_ = static_cast<int>(out.shape[1]);
  fixed_height_ = static_cast<int>(in.shape[2]);
  fixed_width_ = static_cast<int>(in.shape[3]);
  is_dynamic_.assign(static_cast<std::size_t>(num_classes_), false);
  for (int id : options_.DynamicClasses()) {
    if (id >= num_classes_) {
      throw std::invalid_argument("OnnxSegmentationOptions.dynamic_classes: class " +
                                  std::to_string(id) + " is not a class of " + path + " (" +
                                  std::to_string(num_classes_) + " classes: 0 to " +
                                  std::to_string(num_classes_ - 1) + ")");
    }
    is_dynamic_[static_cast<std::size_t>(id)] = true;
  }
}

OnnxSegmentationProvider::~OnnxSegmentationProvider() = default;

cv::Mat OnnxSegmentationProvider::Labels(const cv::Mat& image) {
  if (image.empty() || !(image.type() == CV_8UC1 || image.type() == CV_8UC3)) {
    throw std::invalid_argument("onnx_segmentation: the image must be CV_8UC1 or CV_8UC3");
  }
  cv::Size size(fixed_width_, fixed_height_);
  if (size.width <= 0 || size.height <= 0) {
    size = options_.input_width > 0 ? cv::Size(options_.input_width, options_.input_height)
                                    : image.size();
  }
  cv::Mat converted;
  if (channels_ == 1) {
    converted = image.type() == CV_8UC1 ? image : cv::Mat();
    if (converted.empty()) cv::cvtColor(image, converted, cv::COLOR_BGR2GRAY);
  } else {
    cv::cvtColor(image, converted,
                 image.type() == CV_8UC1 ? cv::COLOR_GRAY2RGB : cv::COLOR_BGR2RGB);
  }
  cv::Mat resized;
  cv::resize(converted, resized, size, 0, 0, cv::INTER_AREA);
  Tensor input;
  input.type = ElementType::kFloat32;
  input.shape = {1, channels_, size.height, size.width};
  input.floats.resize(static_cast<std::size_t>(channels_) * size.area());
  const std::size_t plane = static_cast<std::size_t>(size.area());
  for (int y = 0; y < size.height; ++y) {
    const unsigned char* row = resized.ptr<unsigned char>(y);
    for (int x = 0; x < size.width; ++x) {
      for (int c = 0; c < channels_; ++c) {
        input.floats[c * plane + static_cast<std::size_t>(y) * size.width + x] =
            static_cast<float>(row[x * channels_ + c]) / 255.0f;
      }
    }
  }
  const std::vector<Tensor> r = model_->Run({input_name_}, {&input}, {output_name_});
  const Tensor& scores = r[0];
  if (scores.shape.size() != 4 || scores.dim(0) != 1 || scores.dim(1) != num_classes_ ||
      scores.dim(2) < 1 || scores.dim(3) < 1) {
    throw std::runtime_error(model_->path() + ": output '" + output_name_ + "' has shape " +
                             ShapeToString(scores.shape) + ", expected [1," +
                             std::to_string(num_classes_) + ",h,w]");
  }
  const int h = static_cast<int>(scores.dim(2)), w = static_cast<int>(scores.dim(3));
  const std::size_t out_plane = static_cast<std::size_t>(h) * w;
  cv::Mat labels(h, w, CV_32SC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * w + x;
      int best = 0;
      for (int k = 1; k < num_classes_; ++k) {
        if (scores.floats[k * out_plane + p] > scores.floats[best * out_plane + p]) best = k;
      }
      labels.at<int>(y, x) = best;
    }
  }
  cv::Mat full;
  cv::resize(labels, full, image.size(), 0, 0, cv::INTER_NEAREST);
  return full;
}

cv::Mat OnnxSegmentationProvider::StaticMask(const frontend::MaskRequest& request) {
  if (request.image.empty()) {
    throw std::invalid_argument("onnx_segmentation: " + frontend::DescribeFrame(request) +
                                ": no image");
  }
  const cv::Mat labels = Labels(request.image);
  cv::Mat dynamic(labels.size(), CV_8UC1);
  for (int y = 0; y < labels.rows; ++y) {
    const int* in = labels.ptr<int>(y);
    unsigned char* out = dynamic.ptr<unsigned char>(y);
    for (int x = 0; x < labels.cols; ++x) {
      out[x] = is_dynamic_[static_cast<std::size_t>(in[x])] ? 255 : 0;
    }
  }
  return frontend::StaticFromDynamic(dynamic, options_.dilation);
}

}  // namespace onnx_segmentation

void RegisterOnnxSegmentationPlugin(frontend::PluginRegistry* registry) {
  using onnx_segmentation::OnnxSegmentationOptions;
  const std::string suffix =
      onnx_runtime::OnnxRuntimeAvailable()
          ? ""
          : " (unavailable: " + onnx_runtime::OnnxRuntimeUnavailableMessage() + ")";
  registry->Register<frontend::MaskProvider>(
      "onnx_segmentation", OnnxSegmentationOptions::Schema(),
      [](const OnnxSegmentationOptions& o) {
        return std::make_unique<onnx_segmentation::OnnxSegmentationProvider>(o);
      },
      "semantic segmentation on ONNX Runtime: the pixels of the dynamic classes are masked" +
          suffix);
}

}  // namespace cairn::plugins
