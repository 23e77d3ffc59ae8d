// Mask providers (frontend/mask_provider.h) through the built-in registry: the new kind needs no
// registry edit; ground_truth_mask turns a dataset mask into a static-region mask and names the
// frame when the mask is missing or of the wrong size; onnx_segmentation labels exact grey bands
// with a tiny generated model (scripts/export_segmentation_test_models.py) and masks out only the
// configured dynamic classes.
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "cairn/frontend/mask_provider.h"
#include "cairn/frontend/registry.h"
#include "cairn/plugins/onnx_runtime/onnx_model.h"
#include "cairn/plugins/onnx_segmentation/onnx_segmentation.h"

namespace cairn {
namespace {

using frontend::MaskProvider;
using frontend::MaskRequest;
using frontend::PluginOptions;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

MaskRequest Request(const cv::Mat& image, const cv::Mat& dataset_mask) {
  MaskRequest r;
  r.frame_id = 3;
  r.timestamp = 1.5;
  r.image = image;
  r.dataset_mask = dataset_mask;
  return r;
}

TEST(MaskProviders, TheRegistryServesTheNewKind) {
  const std::vector<std::string> names = frontend::BuiltinPlugins().Names<MaskProvider>();
  EXPECT_NE(std::find(names.begin(), names.end(), "ground_truth_mask"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "onnx_segmentation"), names.end());
  const std::string error = ErrorOf([] { frontend::CreatePlugin<MaskProvider>("nope"); });
  EXPECT_NE(error.find("unknown mask provider 'nope' (known: ground_truth_mask"), std::string::npos)
      << error;
}

TEST(MaskProviders, GroundTruthMaskIsTheDilatedComplement) {
  auto provider =
      frontend::CreatePlugin<MaskProvider>("ground_truth_mask", PluginOptions{{"dilation", "2"}});
  EXPECT_TRUE(provider->NeedsDatasetMasks());
  const cv::Mat image(48, 64, CV_8UC1, cv::Scalar(100));
  cv::Mat dynamic = cv::Mat::zeros(48, 64, CV_8UC1);
  dynamic(cv::Rect(20, 10, 8, 6)).setTo(255);
  const cv::Mat mask = provider->StaticMask(Request(image, dynamic));
  ASSERT_EQ(mask.type(), CV_8UC1);
  ASSERT_EQ(mask.size(), image.size());
  for (int y = 0; y < mask.rows; ++y) {
    for (int x = 0; x < mask.cols; ++x) {
      const bool grown = x >= 18 && x < 30 && y >= 8 && y < 18;
      EXPECT_EQ(mask.at<unsigned char>(y, x), grown ? 0 : 255) << x << "," << y;
    }
  }
}

TEST(MaskProviders, GroundTruthMaskNamesTheFrameOfAMissingOrWrongSizeMask) {
  auto provider = frontend::CreatePlugin<MaskProvider>("ground_truth_mask");
  const cv::Mat image(48, 64, CV_8UC1, cv::Scalar(100));
  std::string error = ErrorOf([&] { provider->StaticMask(Request(image, cv::Mat())); });
  EXPECT_NE(error.find("frame 3 (t = 1.500000000 s)"), std::string::npos) << error;
  EXPECT_NE(error.find("no mask"), std::string::npos) << error;
  error = ErrorOf([&] { provider->StaticMask(Request(image, cv::Mat::zeros(24, 32, CV_8UC1))); });
  EXPECT_NE(error.find("frame 3"), std::string::npos) << error;
  EXPECT_NE(error.find("32x24"), std::string::npos) << error;
  EXPECT_NE(error.find("the image is 64x48"), std::string::npos) << error;
  EXPECT_NE(ErrorOf([] {
              frontend::CreatePlugin<MaskProvider>("ground_truth_mask",
                                                   PluginOptions{{"dilation", "-1"}});
            }),
            "");
}

// ---- onnx_segmentation
// ---------------------------------------------------------------------------

std::string ModelPath(const std::string& name) {
  return std::string(CAIRN_SEG_TEST_MODELS_DIR) + "/" + name;
}

#define SKIP_WITHOUT_MODELS()                                                          \
  do {                                                                                 \
    if (!plugins::onnx_runtime::OnnxRuntimeAvailable()) {                              \
      GTEST_SKIP() << plugins::onnx_runtime::OnnxRuntimeUnavailableMessage();          \
    }                                                                                  \
    if (!std::string(CAIRN_SEG_TEST_MODELS_REASON).empty()) {                          \
      GTEST_SKIP() << "no segmentation test models: " << CAIRN_SEG_TEST_MODELS_REASON; \
    }                                                                                  \
  } while (0)

// Grey 0.1 background, a 0.5 square (class 1) and a 0.95 square (class 2), on even coordinates so
// that the model's 2x2 pooling never mixes two bands.
cv::Mat BandImage() {
  cv::Mat image(64, 96, CV_8UC1, cv::Scalar(26));
  image(cv::Rect(10, 10, 20, 16)).setTo(128);
  image(cv::Rect(50, 30, 24, 20)).setTo(242);
  return image;
}

TEST(OnnxSegmentation, LabelsTheBandsAndMasksOnlyTheDynamicClasses) {
  SKIP_WITHOUT_MODELS();
  PluginOptions options{
      {"model", ModelPath("segmentation_bands.onnx")}, {"dynamic_classes", "2"}, {"dilation", "0"}};
  auto provider = frontend::CreatePlugin<MaskProvider>("onnx_segmentation", options);
  const cv::Mat image = BandImage();
  const cv::Mat mask = provider->StaticMask(Request(image, cv::Mat()));
  ASSERT_EQ(mask.size(), image.size());
  plugins::onnx_segmentation::OnnxSegmentationOptions o;
  o.model = ModelPath("segmentation_bands.onnx");
  o.dynamic_classes = "1, 2";
  o.dilation = 0;
  plugins::onnx_segmentation::OnnxSegmentationProvider both(o);
  EXPECT_EQ(both.num_classes(), 3);
  const cv::Mat labels = both.Labels(image);
  const cv::Mat both_mask = both.StaticMask(Request(image, cv::Mat()));
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const bool bright = cv::Rect(50, 30, 24, 20).contains({x, y});
      const bool mid = cv::Rect(10, 10, 20, 16).contains({x, y});
      ASSERT_EQ(labels.at<int>(y, x), bright ? 2 : mid ? 1 : 0) << x << "," << y;
      ASSERT_EQ(mask.at<unsigned char>(y, x), bright ? 0 : 255) << x << "," << y;
      ASSERT_EQ(both_mask.at<unsigned char>(y, x) == 0, bright || mid) << x << "," << y;
    }
  }
  // A BGR image through the RGB model gives the same labels.
  o.model = ModelPath("segmentation_rgb.onnx");
  plugins::onnx_segmentation::OnnxSegmentationProvider rgb(o);
  cv::Mat bgr;
  cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  EXPECT_EQ(cv::countNonZero(rgb.Labels(bgr) != labels), 0);
}

TEST(OnnxSegmentation, BadOptionsAndModelsNameTheProblem) {
  SKIP_WITHOUT_MODELS();
  auto create = [](const std::string& model, const std::string& classes) {
    return ErrorOf([&] {
      frontend::CreatePlugin<MaskProvider>(
          "onnx_segmentation", PluginOptions{{"model", model}, {"dynamic_classes", classes}});
    });
  };
  std::string error = create(ModelPath("segmentation_bands.onnx"), "7");
  EXPECT_NE(error.find("class 7 is not a class"), std::string::npos) << error;
  EXPECT_NE(error.find("3 classes"), std::string::npos) << error;
  error = create(ModelPath("segmentation_bands.onnx"), "1,person");
  EXPECT_NE(error.find("'person' is not a class id"), std::string::npos) << error;
  error = create(ModelPath("segmentation_flat.onnx"), "1");
  EXPECT_NE(error.find("segmentation_flat.onnx: output 'scores'"), std::string::npos) << error;
  error = create(ModelPath("missing.onnx"), "1");
  EXPECT_NE(error.find("missing.onnx"), std::string::npos) << error;
  EXPECT_NE(create("", "1"), "");
}

}  // namespace
}  // namespace cairn
