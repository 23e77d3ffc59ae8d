// The superpoint_lightglue plugin on the test models of scripts/export_test_models.py (seeded
// random SuperPoint- and LightGlue-shaped networks with the published interfaces, goldens from an
// independent numpy implementation): model loading and validation, end-to-end and raw-head
// extraction against the goldens, C++ raw-head post-processing, resizing to the network size and
// back, SL-SLAM's adaptive threshold and uniform selection, binarised descriptors, LightGlue
// keypoint normalisation and matching against the goldens, the identity matcher on a permuted
// noisy copy, clear errors for bad models / options / images, and registry creation by name.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "cairn/frontend/registry.h"
#include "cairn/plugins/superpoint_lightglue/lightglue.h"
#include "cairn/plugins/superpoint_lightglue/onnx_model.h"
#include "cairn/plugins/superpoint_lightglue/superpoint.h"
#include "cairn/plugins/superpoint_lightglue/superpoint_postprocess.h"
#include "common/test_data.h"
#include "plugins/permuted_copy.h"

namespace cairn::plugins::superpoint_lightglue {
namespace {

using ::testing::HasSubstr;

// ---- golden tensors ---------------------------------------------------------------------------

struct Golden {
  std::string dtype;
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;
  template <typename T>
  std::vector<T> As() const {
    std::vector<T> v(bytes.size() / sizeof(T));
    std::memcpy(v.data(), bytes.data(), v.size() * sizeof(T));
    return v;
  }
};

class TestModels {
 public:
  // Loads manifest.json of CAIRN_SL_TEST_MODELS_DIR; ok() is false when it is missing.
  TestModels() {
    dir_ = CAIRN_SL_TEST_MODELS_DIR;
    std::ifstream in(dir_ + "/manifest.json");
    if (!in) return;
    in >> manifest_;
    ok_ = true;
  }
  bool ok() const { return ok_; }
  std::string Model(const std::string& key) const {
    return dir_ + "/" + manifest_["models"][key].get<std::string>();
  }
  double Parameter(const std::string& group, const std::string& key) const {
    return manifest_["parameters"][group][key].get<double>();
  }
  Golden Tensor(const std::string& name) const {
    const auto& t = manifest_["tensors"].at(name);
    Golden g;
    g.dtype = t["dtype"].get<std::string>();
    g.shape = t["shape"].get<std::vector<int64_t>>();
    std::ifstream in(dir_ + "/" + t["file"].get<std::string>(), std::ios::binary);
    g.bytes.assign(std::istreambuf_iterator<char>(in), {});
    return g;
  }

 private:
  std::string dir_;
  nlohmann::json manifest_;
  bool ok_ = false;
};

const TestModels& Models() {
  static const TestModels models;
  return models;
}

#define REQUIRE_TEST_MODELS()                                                                 \
  if (!Models().ok()) {                                                                       \
    CAIRN_SKIP_OR_FAIL() << "test models not generated (" << CAIRN_SL_TEST_MODELS_REASON      \
                         << "): " << CAIRN_SL_TEST_MODELS_DIR << "/manifest.json is missing"; \
  }

#define REQUIRE_ORT()                                        \
  REQUIRE_TEST_MODELS();                                     \
  if (!OnnxRuntimeAvailable()) {                             \
    CAIRN_SKIP_OR_FAIL() << OnnxRuntimeUnavailableMessage(); \
  }

cv::Mat GoldenImage() {
  const Golden g = Models().Tensor("sp_image_u8");
  cv::Mat img(static_cast<int>(g.shape[0]), static_cast<int>(g.shape[1]), CV_8U);
  std::memcpy(img.data, g.bytes.data(), g.bytes.size());
  return img;
}

cv::Mat ToUnitFloat(const cv::Mat& u8) {
  cv::Mat f(u8.size(), CV_32F);
  for (int y = 0; y < u8.rows; ++y) {
    for (int x = 0; x < u8.cols; ++x) f.at<float>(y, x) = u8.at<uint8_t>(y, x) / 255.0f;
  }
  return f;
}

std::vector<cv::Point2f> GoldenKeypoints() {
  const std::vector<int64_t> kp = Models().Tensor("sp_keypoints").As<int64_t>();
  std::vector<cv::Point2f> out;
  for (std::size_t i = 0; i < kp.size(); i += 2) {
    out.emplace_back(static_cast<float>(kp[i]), static_cast<float>(kp[i + 1]));
  }
  return out;
}

SuperPointOptions ExtractorOptions(const std::string& model_key) {
  SuperPointOptions o;
  o.model = Models().Model(model_key);
  o.input_width = 0;
  o.input_height = 0;
  o.adaptive_threshold = false;
  o.detection_threshold =
      static_cast<float>(Models().Parameter("superpoint", "detection_threshold"));
  o.nms_radius = static_cast<int>(Models().Parameter("superpoint", "nms_radius"));
  o.remove_borders = static_cast<int>(Models().Parameter("superpoint", "remove_borders"));
  o.max_keypoints = 5000;
  o.threads = 1;
  return o;
}

// Expects the detections to equal the goldens: keypoints exactly, scores and descriptors to tol.
void ExpectMatchesGolden(const SuperPointDetections& det, double tol) {
  const std::vector<cv::Point2f> kp = GoldenKeypoints();
  const std::vector<float> scores = Models().Tensor("sp_scores").As<float>();
  const std::vector<float> desc = Models().Tensor("sp_descriptors").As<float>();
  ASSERT_EQ(det.size(), static_cast<int>(kp.size()));
  ASSERT_EQ(det.descriptors.rows, det.size());
  ASSERT_EQ(det.descriptors.cols, kSuperPointDescriptorDim);
  for (int i = 0; i < det.size(); ++i) {
    SCOPED_TRACE("keypoint " + std::to_string(i));
    EXPECT_EQ(det.keypoints[i], kp[i]);
    EXPECT_NEAR(det.scores[i], scores[i], 1e-5);
    double err = 0.0;
    for (int c = 0; c < kSuperPointDescriptorDim; ++c) {
      err = std::max<double>(err, std::abs(det.descriptors.at<float>(i, c) -
                                           desc[std::size_t(i) * kSuperPointDescriptorDim + c]));
    }
    EXPECT_LT(err, tol);
  }
}

// ---- no ONNX Runtime needed -------------------------------------------------------------------

TEST(SuperPointLightGlueAvailability, ReportsInstallCommandWhenUnavailable) {
  if (OnnxRuntimeAvailable()) {
    EXPECT_EQ(OnnxRuntimeUnavailableMessage(), "");
    EXPECT_THAT(OnnxRuntimeVersion(), ::testing::StartsWith("1."));
    for (const auto& info : frontend::RegisteredPlugins()) {
      if (info.name == "superpoint_lightglue") {
        EXPECT_TRUE(info.Provides("feature extractor") && info.Provides("matcher"));
        EXPECT_THAT(info.description, ::testing::Not(HasSubstr("unavailable")));
      }
    }
    return;
  }
  EXPECT_THAT(OnnxRuntimeUnavailableMessage(), HasSubstr("scripts/install_onnxruntime.sh"));
  try {
    frontend::CreateFeatureExtractor("superpoint_lightglue", {{"extractor_model", "x.onnx"}});
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("scripts/install_onnxruntime.sh"));
  }
  bool listed = false;
  for (const auto& info : frontend::RegisteredPlugins()) {
    if (info.name == "superpoint_lightglue") {
      listed = true;
      EXPECT_THAT(info.description, HasSubstr("unavailable"));
    }
  }
  EXPECT_TRUE(listed);
}

TEST(SuperPointPostProcess, RawHeadsReproduceTheEndToEndGolden) {
  REQUIRE_TEST_MODELS();
  // The numpy goldens of the raw heads, post-processed in C++, give the end-to-end goldens.
  const Golden semi = Models().Tensor("sp_semi");
  const Golden desc = Models().Tensor("sp_desc");
  RawHeadOptions raw;
  raw.threshold = static_cast<float>(Models().Parameter("superpoint", "detection_threshold"));
  raw.nms_radius = static_cast<int>(Models().Parameter("superpoint", "nms_radius"));
  raw.remove_borders = static_cast<int>(Models().Parameter("superpoint", "remove_borders"));
  raw.max_keypoints = static_cast<int>(Models().Parameter("superpoint", "max_keypoints"));
  const SuperPointDetections det = PostProcessRawHeads(
      semi.As<float>().data(), desc.As<float>().data(), static_cast<int>(desc.shape[1]),
      static_cast<int>(semi.shape[2]), static_cast<int>(semi.shape[3]), raw);
  ExpectMatchesGolden(det, 1e-5);
}

TEST(SuperPointPostProcess, ScoreMapIsDepthToSpaceOfTheSoftmax) {
  // hc = 1, wc = 2; logit 5 on channel c of cell j puts the mass at pixel (c / 8, 8 j + c % 8).
  std::vector<float> semi(65 * 2, 0.0f);
  semi[10 * 2 + 0] = 5.0f;  // channel 10, cell 0 -> row 1, column 2
  semi[63 * 2 + 1] = 5.0f;  // channel 63, cell 1 -> row 7, column 15
  const cv::Mat map = SuperPointScoreMap(semi.data(), 1, 2);
  ASSERT_EQ(map.size(), cv::Size(16, 8));
  const float peak = std::exp(5.0f) / (std::exp(5.0f) + 64.0f);
  EXPECT_NEAR(map.at<float>(1, 2), peak, 1e-6);
  EXPECT_NEAR(map.at<float>(7, 15), peak, 1e-6);
  EXPECT_NEAR(map.at<float>(0, 0), 1.0f / (std::exp(5.0f) + 64.0f), 1e-7);
  double total = cv::sum(map.colRange(0, 8))[0];
  EXPECT_NEAR(total, 1.0 - 1.0 / (std::exp(5.0) + 64.0), 1e-5);  // dustbin dropped
}

TEST(SuperPointPostProcess, NmsKeepsIsolatedMaximaOnly) {
  cv::Mat s = cv::Mat::zeros(20, 20, CV_32F);
  s.at<float>(5, 5) = 0.9f;
  s.at<float>(6, 7) = 0.5f;    // inside the radius-4 window of (5,5): suppressed
  s.at<float>(15, 15) = 0.4f;  // far: kept
  const cv::Mat n = SimpleNms(s, 4);
  EXPECT_FLOAT_EQ(n.at<float>(5, 5), 0.9f);
  EXPECT_FLOAT_EQ(n.at<float>(6, 7), 0.0f);
  EXPECT_FLOAT_EQ(n.at<float>(15, 15), 0.4f);
  RawHeadOptions o;
  o.threshold = 0.1f;
  o.remove_borders = 6;  // (5,5) is within 6 pixels of the border
  const SuperPointDetections det = SelectKeypoints(n, o);
  ASSERT_EQ(det.size(), 0);
  o.remove_borders = 4;
  const SuperPointDetections det2 = SelectKeypoints(n, o);
  ASSERT_EQ(det2.size(), 2);
  EXPECT_EQ(det2.keypoints[0], cv::Point2f(5, 5));  // sorted by score
  EXPECT_EQ(det2.keypoints[1], cv::Point2f(15, 15));
}

TEST(SuperPointPostProcess, AdaptiveThresholdFollowsSlSlamFormula) {
  const std::vector<float> scores = {0.1f, 0.2f, 0.3f};
  const double mean = 0.2, sigma = std::sqrt(0.02 / 3.0);
  EXPECT_NEAR(AdaptiveThreshold(scores, 270), mean - 0.6 * sigma - 0.01, 1e-7);
  EXPECT_NEAR(AdaptiveThreshold(scores, 100000), mean - 0.6 * sigma - 0.02, 1e-7);
  EXPECT_NEAR(AdaptiveThreshold(scores, 0),
              mean - 0.6 * sigma - 0.02 / (1 + std::exp(-0.02 * (0 - 270))), 1e-7);
  AdaptiveThresholdOptions o;
  o.min_threshold = 0.15;
  EXPECT_DOUBLE_EQ(AdaptiveThreshold(scores, 270, o), 0.15);
  EXPECT_DOUBLE_EQ(AdaptiveThreshold({}, 270, o), 0.15);
  o.max_threshold = 0.1;
  EXPECT_THROW(AdaptiveThreshold(scores, 270, o), std::invalid_argument);
}

TEST(SuperPointPostProcess, UniformSelectionCoversEveryCellBeforeSecondBest) {
  // 50 strong points clustered in the top-left cell, one weak point in each of 15 other cells.
  std::vector<cv::Point2f> pts;
  std::vector<float> scores;
  for (int i = 0; i < 50; ++i) {
    const int column = i % 10, row = i / 10;
    pts.emplace_back(5.0f + column, 5.0f + row);
    scores.push_back(0.9f - 0.001f * i);
  }
  for (int c = 1; c < 16; ++c) {
    const int cell_column = c % 4, cell_row = c / 4;
    pts.emplace_back(50.0f * cell_column + 25.0f, 50.0f * cell_row + 25.0f);
    scores.push_back(0.1f + 0.01f * c);
  }
  const std::vector<int> chosen = SelectUniform(pts, scores, {200, 200}, 50.0f, 20);
  ASSERT_EQ(chosen.size(), 20u);
  // Round 0: the best of each of the 16 cells, by score: cluster's best (0), then cells 15..1.
  EXPECT_EQ(chosen[0], 0);
  std::set<int> first_round(chosen.begin(), chosen.begin() + 16);
  for (int i = 50; i < 65; ++i) EXPECT_TRUE(first_round.count(i)) << i;
  // Round 1: only the cluster has a second point: 1, 2, 3, 4.
  EXPECT_EQ(std::vector<int>(chosen.begin() + 16, chosen.end()), (std::vector<int>{1, 2, 3, 4}));
  // A budget above the count returns everything by score.
  const std::vector<int> all = SelectUniform(pts, scores, {200, 200}, 50.0f, 1000);
  ASSERT_EQ(all.size(), pts.size());
  for (std::size_t k = 1; k < all.size(); ++k) EXPECT_GE(scores[all[k - 1]], scores[all[k]]);
}

TEST(SuperPointPostProcess, BinarizedDescriptorsAreSignBits) {
  cv::Mat d(2, 256, CV_32F, cv::Scalar(-1.0f));
  d.at<float>(0, 0) = 0.5f;    // byte 0 bit 0
  d.at<float>(0, 9) = 0.1f;    // byte 1 bit 1
  d.at<float>(0, 255) = 2.0f;  // byte 31 bit 7
  d.at<float>(1, 100) = 0.0f;  // zero is not positive
  const cv::Mat b = BinarizeDescriptors(d);
  ASSERT_EQ(b.type(), CV_8U);
  ASSERT_EQ(b.size(), cv::Size(32, 2));
  EXPECT_EQ(b.at<uint8_t>(0, 0), 0x01);
  EXPECT_EQ(b.at<uint8_t>(0, 1), 0x02);
  EXPECT_EQ(b.at<uint8_t>(0, 31), 0x80);
  EXPECT_EQ(cv::countNonZero(b.row(1)), 0);
  EXPECT_EQ(cv::norm(b.row(0), cv::NORM_HAMMING), 3.0);
  EXPECT_THROW(BinarizeDescriptors(cv::Mat(1, 7, CV_32F)), std::invalid_argument);
}

TEST(LightGlueNormalisation, MatchesTheGoldenInputs) {
  REQUIRE_TEST_MODELS();
  const int w = static_cast<int>(Models().Parameter("lightglue", "image_width"));
  const int h = static_cast<int>(Models().Parameter("lightglue", "image_height"));
  for (const char* which : {"0", "1"}) {
    const std::vector<float> pix =
        Models().Tensor(std::string("lg_kpts") + which + "_pixels").As<float>();
    const std::vector<float> norm = Models().Tensor(std::string("lg_kpts") + which).As<float>();
    std::vector<cv::Point2f> pts;
    for (std::size_t i = 0; i < pix.size(); i += 2) pts.emplace_back(pix[i], pix[i + 1]);
    EXPECT_EQ(NormalizeKeypoints(pts, {w, h}), norm);  // bit-exact float32
  }
  // Corners of a 640 x 480 image: x in [-1, 1], y in [-0.75, 0.75].
  const std::vector<float> c = NormalizeKeypoints({{0, 0}, {640, 480}}, {640, 480});
  EXPECT_EQ(c, (std::vector<float>{-1.0f, -0.75f, 1.0f, 0.75f}));
}

TEST(SuperPointLightGlueOptions, ChecksKeysAndValues) {
  frontend::PluginOptions o{
      {"extractor_model", "sp.onnx"}, {"max_keypoints", "500"}, {"adaptive_threshold", "off"}};
  const SuperPointOptions sp = SuperPointOptions::FromPluginOptions(o);
  EXPECT_EQ(sp.model, "sp.onnx");
  EXPECT_EQ(sp.max_keypoints, 500);
  EXPECT_FALSE(sp.adaptive_threshold);
  EXPECT_EQ(sp.input_width, 400);  // SL-SLAM's size by default
  EXPECT_EQ(sp.input_height, 300);
  EXPECT_EQ(LightGlueOptions::FromPluginOptions({{"matcher_model", "lg.onnx"}}).model, "lg.onnx");
  // The extractor and the matcher have their own keys: one's key is unknown to the other.
  EXPECT_THAT(
      [] {
        LightGlueOptions::FromPluginOptions({{"extractor_model", "x"}});
      },
      ::testing::ThrowsMessage<std::invalid_argument>(
          HasSubstr("unknown option 'extractor_model'")));
  EXPECT_THAT(
      [] {
        SuperPointOptions::FromPluginOptions({{"extractor_modle", "x"}});
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("extractor_modle")));
  EXPECT_THAT([] { SuperPointOptions::FromPluginOptions({}); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("extractor_model")));
  EXPECT_THAT([] { LightGlueOptions::FromPluginOptions({}); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("matcher_model")));
  EXPECT_THAT(
      [] {
        SuperPointOptions::FromPluginOptions({{"extractor_model", "x"}, {"input_width", "8"}});
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("input_width")));
  EXPECT_THAT(
      [] {
        SuperPointOptions::FromPluginOptions({{"extractor_model", "x"}, {"model_kind", "big"}});
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("end2end, raw")));
}

// ---- with ONNX Runtime ------------------------------------------------------------------------

TEST(SuperPointExtractor, EndToEndModelMatchesGolden) {
  REQUIRE_ORT();
  SuperPointExtractor extractor(ExtractorOptions("superpoint_end2end"));
  EXPECT_EQ(extractor.model_kind(), SuperPointModelKind::kEndToEnd);
  ExpectMatchesGolden(extractor.RunNetwork(ToUnitFloat(GoldenImage())), 1e-4);
}

TEST(SuperPointExtractor, RawHeadModelOutputsAndCppPostProcessingMatchGolden) {
  REQUIRE_ORT();
  // The raw heads themselves.
  OnnxModel model(Models().Model("superpoint_raw"));
  const cv::Mat image = ToUnitFloat(GoldenImage());
  Tensor input{ElementType::kFloat32, {1, 1, image.rows, image.cols}, {}, {}};
  input.floats.assign(image.begin<float>(), image.end<float>());
  const std::vector<Tensor> out = model.Run({"image"}, {&input}, {"semi", "desc"});
  for (const auto& [index, name] : std::map<int, std::string>{{0, "sp_semi"}, {1, "sp_desc"}}) {
    const Golden g = Models().Tensor(name);
    ASSERT_EQ(out[index].shape, g.shape) << name;
    const std::vector<float> ref = g.As<float>();
    double err = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      err = std::max<double>(err, std::abs(out[index].floats[i] - ref[i]));
      scale = std::max<double>(scale, std::abs(ref[i]));
    }
    EXPECT_LT(err, 1e-5 * std::max(1.0, scale)) << name;
  }
  // The extractor's raw-head path (C++ post-processing of ONNX Runtime's heads).
  SuperPointExtractor extractor(ExtractorOptions("superpoint_raw"));
  EXPECT_EQ(extractor.model_kind(), SuperPointModelKind::kRawHeads);
  ExpectMatchesGolden(extractor.RunNetwork(image), 1e-4);
}

TEST(SuperPointExtractor, ResizesToTheNetworkAndMapsKeypointsBack) {
  REQUIRE_ORT();
  const cv::Mat golden = GoldenImage();
  cv::Mat big;  // Exact 2x nearest upscale: INTER_AREA brings back the golden image exactly.
  cv::resize(golden, big, golden.size() * 2, 0, 0, cv::INTER_NEAREST);
  for (const char* key : {"superpoint_end2end", "superpoint_raw"}) {
    SCOPED_TRACE(key);
    SuperPointOptions o = ExtractorOptions(key);
    o.input_width = golden.cols;
    o.input_height = golden.rows;
    SuperPointExtractor extractor(o);
    const frontend::FeatureSet set = extractor.Extract(big, cv::Mat());
    EXPECT_NO_THROW(set.Check());
    EXPECT_EQ(set.image_size, big.size());
    EXPECT_EQ(set.descriptor_type, "superpoint");
    EXPECT_EQ(set.metric, frontend::DescriptorMetric::kL2);
    ASSERT_EQ(set.descriptors.cols, 256);
    const std::vector<cv::Point2f> kp = GoldenKeypoints();
    const std::vector<float> desc = Models().Tensor("sp_descriptors").As<float>();
    ASSERT_EQ(set.size(), static_cast<int>(kp.size()));
    // Budget above the count: every keypoint, by decreasing score = the golden order.
    for (int i = 0; i < set.size(); ++i) {
      EXPECT_FLOAT_EQ(set.keypoints[i].x, 2 * kp[i].x + 0.5f);
      EXPECT_FLOAT_EQ(set.keypoints[i].y, 2 * kp[i].y + 0.5f);
      EXPECT_NEAR(set.descriptors.at<float>(i, 17), desc[std::size_t(i) * 256 + 17], 1e-4);
    }
    // A mask over the left half keeps exactly the keypoints there.
    cv::Mat mask = cv::Mat::zeros(big.size(), CV_8U);
    mask.colRange(0, big.cols / 2).setTo(255);
    const frontend::FeatureSet left = extractor.Extract(big, mask);
    int expected = 0;
    for (const auto& p : kp) expected += std::lround(2 * p.x + 0.5f) < big.cols / 2;
    EXPECT_EQ(left.size(), expected);
    for (const auto& k : left.keypoints) EXPECT_LT(k.x, big.cols / 2);
  }
}

TEST(SuperPointExtractor, BudgetAdaptiveThresholdAndBinaryDescriptors) {
  REQUIRE_ORT();
  const cv::Mat image = GoldenImage();
  SuperPointOptions o = ExtractorOptions("superpoint_end2end");
  o.detection_threshold = 0.0f;
  o.adaptive_threshold = true;
  o.max_keypoints = 40;
  o.binary_descriptors = true;
  SuperPointExtractor extractor(o);
  extractor.SetLastMatchCount(400);
  const frontend::FeatureSet set = extractor.Extract(image, cv::Mat());
  EXPECT_NO_THROW(set.Check());
  const std::vector<float> scores = Models().Tensor("sp_scores").As<float>();
  const double th = AdaptiveThreshold(scores, 400);
  EXPECT_NEAR(extractor.last_threshold(), th, 1e-6);
  const int above = static_cast<int>(
      std::count_if(scores.begin(), scores.end(), [&](float s) { return s >= th; }));
  ASSERT_GT(above, 40);
  EXPECT_EQ(set.size(), 40);  // the budget
  EXPECT_EQ(set.descriptor_type, "superpoint_binary");
  EXPECT_EQ(set.metric, frontend::DescriptorMetric::kHamming);
  EXPECT_EQ(set.descriptors.size(), cv::Size(32, 40));
  for (const auto& k : set.keypoints) EXPECT_GE(k.response, th - 1e-6);
  // Fewer matches last frame -> a higher threshold -> no more candidates.
  extractor.SetLastMatchCount(0);
  extractor.Extract(image, cv::Mat());
  EXPECT_GT(extractor.last_threshold(), th);
}

TEST(LightGlueMatcher, RandomModelMatchesGolden) {
  REQUIRE_ORT();
  LightGlueOptions o;
  o.model = Models().Model("lightglue_random");
  o.min_score = 0.0f;
  o.threads = 1;
  LightGlueMatcher matcher(o);
  auto mat = [](const std::string& name) {
    const Golden g = Models().Tensor(name);
    cv::Mat m(static_cast<int>(g.shape[1]), static_cast<int>(g.shape[2]), CV_32F);
    std::memcpy(m.data, g.bytes.data(), g.bytes.size());
    return m;
  };
  const std::vector<int64_t> matches = Models().Tensor("lg_matches0").As<int64_t>();
  const std::vector<float> mscores = Models().Tensor("lg_mscores0").As<float>();
  ASSERT_GE(mscores.size(), 5u);
  const auto raw =
      matcher.RunModel(Models().Tensor("lg_kpts0").As<float>(),
                       Models().Tensor("lg_kpts1").As<float>(), mat("lg_desc0"), mat("lg_desc1"));
  ASSERT_EQ(raw.size(), mscores.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    EXPECT_EQ(raw[i].index0, matches[2 * i]);
    EXPECT_EQ(raw[i].index1, matches[2 * i + 1]);
    EXPECT_NEAR(raw[i].score, mscores[i], 1e-4);
  }

  // Through the Matcher interface, from pixel keypoints and the image size.
  const int w = static_cast<int>(Models().Parameter("lightglue", "image_width"));
  const int h = static_cast<int>(Models().Parameter("lightglue", "image_height"));
  auto set = [&](const std::string& which) {
    frontend::FeatureSet s;
    s.image_size = {w, h};
    s.metric = frontend::DescriptorMetric::kL2;
    s.descriptor_type = "superpoint";
    s.descriptors = mat("lg_desc" + which);
    const std::vector<float> pix = Models().Tensor("lg_kpts" + which + "_pixels").As<float>();
    for (std::size_t i = 0; i < pix.size(); i += 2) {
      frontend::Keypoint k;
      k.x = std::clamp(pix[i], 0.0f, w - 1.0f);
      k.y = std::clamp(pix[i + 1], 0.0f, h - 1.0f);
      s.keypoints.push_back(k);
    }
    return s;
  };
  const frontend::FeatureSet a = set("0"), b = set("1");
  const std::vector<frontend::FeatureMatch> m = matcher.Match(a, b, {});
  // Clamping moves a few keypoints by < 1.5 px: same matches (scores to 1e-2).
  ASSERT_EQ(m.size(), raw.size());
  for (std::size_t i = 0; i < m.size(); ++i) {
    EXPECT_EQ(m[i].index_a, raw[i].index0);  // sorted by index_a like matches0
    EXPECT_EQ(m[i].index_b, raw[i].index1);
    EXPECT_NEAR(m[i].score, raw[i].score, 1e-2);
    EXPECT_NEAR(m[i].distance,
                cv::norm(a.descriptors.row(m[i].index_a), b.descriptors.row(m[i].index_b)), 1e-5);
  }
  // The score threshold.
  frontend::MatchOptions strict;
  strict.min_score = 0.7f;
  for (const auto& x : matcher.Match(a, b, strict)) EXPECT_GE(x.score, 0.7f);
}

using test::MakePermutedCopy;
using test::PermutedCopy;

TEST(LightGlueMatcher, IdentityModelMatchesAPermutedNoisyCopyExactly) {
  REQUIRE_ORT();
  LightGlueOptions o;
  o.model = Models().Model("lightglue_identity");
  o.threads = 1;
  LightGlueMatcher matcher(o);
  for (uint32_t seed : {7u, 8u, 9u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    // The whole set, permuted and noisy: exactly the permutation, with confident scores.
    const PermutedCopy full = MakePermutedCopy(seed, 300, 300, 0);
    const std::vector<frontend::FeatureMatch> m = matcher.Match(full.a, full.b, {});
    ASSERT_EQ(m.size(), 300u);
    for (const auto& x : m) {
      EXPECT_EQ(full.source[x.index_b], x.index_a);
      EXPECT_GT(x.score, 0.99f);
    }
    // 240 of 300 kept plus 60 distractors: every kept feature finds its copy. The dual softmax
    // has no dustbin, so a dropped a-feature may pair with a distractor, never with a copy.
    const PermutedCopy part = MakePermutedCopy(seed, 300, 240, 60);
    std::map<int, int> expected;
    for (int j = 0; j < static_cast<int>(part.source.size()); ++j) {
      if (part.source[j] >= 0) expected[part.source[j]] = j;
    }
    int found = 0;
    for (const auto& x : matcher.Match(part.a, part.b, {})) {
      if (expected.count(x.index_a)) {
        EXPECT_EQ(x.index_b, expected[x.index_a]);
        EXPECT_GT(x.score, 0.99f);
        ++found;
      } else {
        EXPECT_EQ(part.source[x.index_b], -1) << "a dropped feature matched a copy";
      }
    }
    EXPECT_EQ(found, 240);
  }
  // Empty sets give no matches (and no inference).
  const PermutedCopy p = MakePermutedCopy(1, 10, 10, 0);
  frontend::FeatureSet empty = p.a;
  empty.keypoints.clear();
  empty.descriptors = cv::Mat(0, 256, CV_32F);
  EXPECT_TRUE(matcher.Match(empty, p.b, {}).empty());
}

TEST(SuperPointLightGlueErrors, NameTheModelAndTheTensor) {
  REQUIRE_ORT();
  SuperPointOptions sp = ExtractorOptions("superpoint_end2end");
  sp.model = "/nonexistent/superpoint.onnx";
  EXPECT_THAT([&] { SuperPointExtractor e(sp); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("/nonexistent/superpoint.onnx: cannot open")));
  // A LightGlue model is no extractor: no input 'image'.
  sp.model = Models().Model("lightglue_random");
  EXPECT_THAT([&] { SuperPointExtractor e(sp); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::AllOf(
                  HasSubstr("lightglue_random.onnx"), HasSubstr("input 'image'"))));
  // A raw-head model forced as end-to-end: no output 'keypoints'.
  sp.model = Models().Model("superpoint_raw");
  sp.model_kind = SuperPointModelKind::kEndToEnd;
  EXPECT_THAT([&] { SuperPointExtractor e(sp); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  ::testing::AllOf(HasSubstr("superpoint_raw.onnx"), HasSubstr("'keypoints'"))));
  // A SuperPoint model is no matcher.
  LightGlueOptions lg;
  lg.model = Models().Model("superpoint_end2end");
  EXPECT_THAT([&] { LightGlueMatcher m(lg); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  ::testing::AllOf(HasSubstr("superpoint_end2end.onnx"), HasSubstr("inputs"))));
  // A file that is not an ONNX model.
  const std::string junk = std::string(CAIRN_SL_TEST_MODELS_DIR) + "/manifest.json";
  lg.model = junk;
  EXPECT_THAT([&] { LightGlueMatcher m(lg); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("cannot load ONNX model")));
  // Bad images.
  SuperPointExtractor extractor(ExtractorOptions("superpoint_end2end"));
  EXPECT_THROW(extractor.Extract(cv::Mat(), cv::Mat()), std::invalid_argument);
  EXPECT_THROW(extractor.Extract(cv::Mat(64, 64, CV_8UC3), cv::Mat()), std::invalid_argument);
  EXPECT_THAT(
      [&] { extractor.Extract(cv::Mat(10, 12, CV_8U, cv::Scalar(0)), cv::Mat()); },
      ::testing::ThrowsMessage<std::invalid_argument>(::testing::AllOf(
          HasSubstr("superpoint_end2end.onnx"), HasSubstr("'image'"), HasSubstr("too small"))));
  // ORB descriptors cannot go to LightGlue.
  LightGlueOptions ok;
  ok.model = Models().Model("lightglue_identity");
  LightGlueMatcher matcher(ok);
  frontend::FeatureSet orb;
  orb.descriptor_type = "orb";
  orb.metric = frontend::DescriptorMetric::kHamming;
  orb.descriptors = cv::Mat(0, 32, CV_8U);
  orb.image_size = {100, 100};
  EXPECT_THAT([&] { matcher.Match(orb, orb, {}); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("'superpoint'")));
}

TEST(SuperPointLightGlueRegistry, CreatesExtractorAndMatcherByName) {
  REQUIRE_ORT();
  const frontend::PluginOptions extractor_options{
      {"extractor_model", Models().Model("superpoint_end2end")},
      {"input_width", "0"},
      {"input_height", "0"},
      {"threads", "1"}};
  const frontend::PluginOptions matcher_options{
      {"matcher_model", Models().Model("lightglue_identity")}, {"matcher_threads", "1"}};
  auto extractor = frontend::CreateFeatureExtractor("superpoint_lightglue", extractor_options);
  auto matcher = frontend::CreateMatcher("superpoint_lightglue", matcher_options);
  EXPECT_EQ(extractor->name(), "superpoint_lightglue");
  EXPECT_EQ(matcher->name(), "superpoint_lightglue");
  const cv::Mat image = GoldenImage();
  const frontend::FeatureSet a = extractor->Extract(image, cv::Mat());
  ASSERT_GT(a.size(), 10);
  // Matching a set with itself through the identity model: every match is a feature with itself
  // (the random extractor's descriptors are much alike, so the dual softmax keeps only some).
  const std::vector<frontend::FeatureMatch> m = matcher->Match(a, a, {});
  ASSERT_FALSE(m.empty());
  for (const auto& x : m) EXPECT_EQ(x.index_a, x.index_b);
}

}  // namespace
}  // namespace cairn::plugins::superpoint_lightglue
