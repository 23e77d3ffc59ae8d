// Tests of the "alike" plugin: the published ALIKE-t weights, exported to ONNX at build time by
// scripts/export_alike.py, on real KITTI and EuRoC frames; the C++ DKD + descriptor sampling
// against the PyTorch reference (golden); the mutual-nearest-neighbour matcher; errors.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cairn/frontend/registry.h"
#include "cairn/plugins/alike/alike_extractor.h"
#include "cairn/plugins/alike/alike_matcher.h"
#include "cairn/plugins/onnx_runtime/onnx_model.h"
#include "common/test_data.h"

namespace cairn::plugins::alike {
namespace {

using ::testing::HasSubstr;

const std::string kModelsDir = CAIRN_ALIKE_MODELS_DIR;
const std::string kModelsReason = CAIRN_ALIKE_MODELS_REASON;
const std::string kModel = kModelsDir + "/alike-t.onnx";

#define REQUIRE_ALIKE_MODEL()                                                              \
  if (!onnx_runtime::OnnxRuntimeAvailable()) {                                             \
    CAIRN_SKIP_OR_FAIL() << onnx_runtime::OnnxRuntimeUnavailableMessage();                 \
  }                                                                                        \
  if (!kModelsReason.empty()) CAIRN_SKIP_OR_FAIL() << "no ALIKE model: " << kModelsReason; \
  ASSERT_TRUE(std::ifstream(kModel).good()) << kModel << " missing"

AlikeOptions DefaultOptions() {
  AlikeOptions o;
  o.model = kModel;
  o.model_kind = "alike-t";
  return o;
}

// Number of cells of a 4 x 4 grid over `size` holding at least one keypoint.
int OccupiedCells(const frontend::FeatureSet& set) {
  std::vector<int> cells(16, 0);
  for (const frontend::Keypoint& k : set.keypoints) {
    const int cx = std::min(3, static_cast<int>(4 * k.x / set.image_size.width));
    const int cy = std::min(3, static_cast<int>(4 * k.y / set.image_size.height));
    cells[cy * 4 + cx] = 1;
  }
  return std::count(cells.begin(), cells.end(), 1);
}

// Mutual matches of two consecutive frames and their fundamental-matrix RANSAC inlier ratio.
void ExpectConsistentMatches(const cv::Mat& im0, const cv::Mat& im1, int min_keypoints,
                             int min_matches) {
  AlikeExtractor extractor(DefaultOptions());
  const frontend::FeatureSet f0 = extractor.Extract(im0);
  const frontend::FeatureSet f1 = extractor.Extract(im1);
  f0.Check();
  f1.Check();
  EXPECT_GE(f0.size(), min_keypoints);
  EXPECT_GE(f1.size(), min_keypoints);
  EXPECT_LE(f0.size(), DefaultOptions().max_keypoints);
  EXPECT_GE(OccupiedCells(f0), 14) << "keypoints not spread over the image";
  EXPECT_EQ(f0.descriptor_type, "alike");
  EXPECT_EQ(f0.descriptors.cols, 64);
  for (int i = 0; i < f0.size(); ++i) {
    EXPECT_NEAR(cv::norm(f0.descriptors.row(i)), 1.0, 1e-4);
  }
  AlikeMatcher matcher;
  const std::vector<frontend::FeatureMatch> matches = matcher.Match(f0, f1);
  ASSERT_GE(static_cast<int>(matches.size()), min_matches);
  std::vector<cv::Point2f> p0, p1;
  for (const frontend::FeatureMatch& m : matches) {
    p0.push_back(f0.keypoints[m.index_a].pt());
    p1.push_back(f1.keypoints[m.index_b].pt());
  }
  cv::Mat inliers;
  cv::findFundamentalMat(p0, p1, cv::FM_RANSAC, 1.5, 0.999, inliers);  // 1.5 px
  const double ratio = cv::countNonZero(inliers) / static_cast<double>(matches.size());
  EXPECT_GT(ratio, 0.8) << matches.size() << " matches";
  std::cout << "alike: " << f0.size() << " / " << f1.size() << " keypoints, " << matches.size()
            << " mutual matches, F-RANSAC inlier ratio " << ratio << "\n";
}

TEST(AlikeOptionsTest, ParsesAndChecksPluginOptions) {
  frontend::PluginOptions options{{"model", "x.onnx"}, {"top_k", "0"}, {"score_threshold", "0.3"}};
  const AlikeOptions o = AlikeOptions::FromPluginOptions(options);
  EXPECT_EQ(o.model, "x.onnx");
  EXPECT_EQ(o.top_k, 0);
  EXPECT_FLOAT_EQ(o.score_threshold, 0.3f);
  EXPECT_THAT([] { AlikeOptions::FromPluginOptions({}); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("model")));
  EXPECT_THAT(
      [] {
        AlikeOptions::FromPluginOptions({{"model", "m"}, {"top-k", "3"}});
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("top-k")));
  EXPECT_THAT(
      [] {
        AlikeOptions::FromPluginOptions({{"model", "m"}, {"radius", "0"}});
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("radius")));
  EXPECT_THAT(
      [] {
        AlikeOptions::FromPluginOptions({{"model", "m"}, {"model_kind", "alike-x"}});
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("alike-x")));
  EXPECT_THAT(
      [] {
        AlikeMatcherOptions::FromPluginOptions({{"ratio", "1.5"}});
      },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("ratio")));
}

TEST(AlikeNmsTest, KeepsIsolatedMaximaOnly) {
  cv::Mat s = cv::Mat::zeros(20, 20, CV_32F);
  s.at<float>(5, 5) = 0.9f;
  s.at<float>(5, 6) = 0.8f;    // suppressed by its neighbour
  s.at<float>(12, 12) = 0.5f;  // isolated
  const cv::Mat nms = SimpleNms(s, 2);
  EXPECT_FLOAT_EQ(nms.at<float>(5, 5), 0.9f);
  EXPECT_FLOAT_EQ(nms.at<float>(5, 6), 0.0f);
  EXPECT_FLOAT_EQ(nms.at<float>(12, 12), 0.5f);
}

TEST(AlikeMatcherTest, MatchesAPermutedNoisyCopyExactly) {
  std::mt19937 rng(5);
  std::normal_distribution<float> gauss;
  const int n = 300, dim = 64;
  frontend::FeatureSet a;
  a.descriptor_type = "alike";
  a.metric = frontend::DescriptorMetric::kL2;
  a.image_size = {640, 480};
  a.descriptors.create(n, dim, CV_32F);
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < dim; ++d) a.descriptors.at<float>(i, d) = gauss(rng);
    cv::normalize(a.descriptors.row(i), a.descriptors.row(i));
    a.keypoints.push_back({static_cast<float>(i % 600), static_cast<float>(i % 400)});
  }
  std::vector<int> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  frontend::FeatureSet b = a;
  b.descriptors = a.descriptors.clone();
  for (int i = 0; i < n; ++i) {
    cv::Mat row = a.descriptors.row(i).clone();
    for (int d = 0; d < dim; ++d) row.at<float>(0, d) += 0.02f * gauss(rng);
    cv::normalize(row, row);
    row.copyTo(b.descriptors.row(perm[i]));
    b.keypoints[perm[i]] = a.keypoints[i];
  }
  AlikeMatcher matcher;
  const std::vector<frontend::FeatureMatch> matches = matcher.Match(a, b);
  ASSERT_EQ(static_cast<int>(matches.size()), n);
  for (const frontend::FeatureMatch& m : matches) {
    EXPECT_EQ(m.index_b, perm[m.index_a]);
    EXPECT_GT(m.score, 0.9f);
  }
  // Guided: predictions 50 px off with a 10 px radius find nothing.
  frontend::MatchOptions guided;
  for (int i = 0; i < n; ++i)
    guided.predicted_in_b.push_back(a.keypoints[i].pt() + cv::Point2f(50, 0));
  guided.search_radius = 10.0f;
  EXPECT_TRUE(matcher.Match(a, b, guided).empty());
  // Other descriptor types are rejected.
  frontend::FeatureSet c = a;
  c.descriptor_type = "superpoint";
  EXPECT_THROW(matcher.Match(c, c), std::invalid_argument);
}

TEST(AlikeExtractorTest, BadModelsGiveClearErrors) {
  if (!onnx_runtime::OnnxRuntimeAvailable()) {
    AlikeOptions o = DefaultOptions();
    EXPECT_THAT([&] { AlikeExtractor e(o); },
                ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("install_onnxruntime.sh")));
    return;
  }
  AlikeOptions o = DefaultOptions();
  o.model = "/nonexistent/alike.onnx";
  EXPECT_THAT([&] { AlikeExtractor e(o); }, ::testing::ThrowsMessage<std::invalid_argument>(
                                                HasSubstr("/nonexistent/alike.onnx")));
  REQUIRE_ALIKE_MODEL();
  o.model = kModelsDir + "/manifest.json";  // not an ONNX file
  EXPECT_THAT([&] { AlikeExtractor e(o); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("cannot load ONNX model")));
  o = DefaultOptions();
  o.model_kind = "alike-l";  // 128-dim, the file is alike-t (64)
  EXPECT_THAT([&] { AlikeExtractor e(o); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  ::testing::AllOf(HasSubstr(kModel), HasSubstr("'descriptor_map'"))));
}

TEST(AlikeExtractorTest, MatchesThePyTorchReference) {
  REQUIRE_ALIKE_MODEL();
  std::ifstream file(kModelsDir + "/alike-t_golden.json");
  ASSERT_TRUE(file.good());
  const nlohmann::json golden = nlohmann::json::parse(file);
  CAIRN_REQUIRE_DATA(image_path, golden["image"].get<std::string>());
  const cv::Mat full = cv::imread(image_path, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(full.empty());
  const std::vector<int> crop = golden["crop"].get<std::vector<int>>();
  cv::Mat image01;
  full(cv::Rect(crop[0], crop[1], crop[2], crop[3])).convertTo(image01, CV_32F, 1.0 / 255.0);

  AlikeOptions o = DefaultOptions();
  o.radius = golden["radius"].get<int>();
  o.top_k = golden["top_k"].get<int>();
  o.sub_pixel = golden["sub_pixel"].get<bool>();
  AlikeExtractor extractor(o);
  std::vector<float> desc_map;
  const cv::Mat scores = extractor.RunNetwork(image01, &desc_map);
  ASSERT_EQ(scores.size(), image01.size());
  const int dim = extractor.descriptor_dim();
  ASSERT_EQ(dim, 64);
  const auto sx = golden["sample_x"].get<std::vector<int>>();
  const auto sy = golden["sample_y"].get<std::vector<int>>();
  const auto ss = golden["sample_scores"].get<std::vector<float>>();
  const auto sd = golden["sample_descriptors"].get<std::vector<float>>();
  const std::size_t plane = std::size_t(scores.rows) * scores.cols;
  for (std::size_t k = 0; k < sx.size(); ++k) {
    EXPECT_NEAR(scores.at<float>(sy[k], sx[k]), ss[k], 1e-4) << "sample " << k;
    for (int d = 0; d < dim; ++d) {
      EXPECT_NEAR(desc_map[d * plane + std::size_t(sy[k]) * scores.cols + sx[k]], sd[k * dim + d],
                  1e-4);
    }
  }

  const AlikeDetections det = DetectAndDescribe(scores, desc_map.data(), dim, o);
  const auto gk = golden["keypoints"].get<std::vector<float>>();
  const auto gs = golden["scores"].get<std::vector<float>>();
  const auto gd = golden["descriptors"].get<std::vector<float>>();
  const int n = static_cast<int>(gs.size());
  ASSERT_EQ(static_cast<int>(det.keypoints.size()), n);
  int found = 0;
  for (int i = 0; i < n; ++i) {
    const cv::Point2f g(gk[2 * i], gk[2 * i + 1]);
    int best = -1;
    double best_d = 1e9;
    for (int j = 0; j < n; ++j) {
      const double d = cv::norm(det.keypoints[j] - g);
      if (d < best_d) best_d = d, best = j;
    }
    if (best_d > 1e-3) continue;  // an NMS / top-k tie decided differently
    ++found;
    EXPECT_NEAR(det.scores[best], gs[i], 1e-4);
    for (int d = 0; d < dim; ++d) {
      EXPECT_NEAR(det.descriptors.at<float>(best, d), gd[i * dim + d], 1e-4);
    }
  }
  EXPECT_GE(found, n * 98 / 100) << "of " << n << " reference keypoints";
}

TEST(AlikeExtractorTest, KittiFramesGiveManyConsistentMatches) {
  REQUIRE_ALIKE_MODEL();
  CAIRN_REQUIRE_DATA(p0, "kitti_odometry_00_first_frames/image_0/000000.png");
  CAIRN_REQUIRE_DATA(p1, "kitti_odometry_00_first_frames/image_0/000001.png");
  ExpectConsistentMatches(cv::imread(p0, cv::IMREAD_GRAYSCALE),
                          cv::imread(p1, cv::IMREAD_GRAYSCALE), 800, 300);
}

TEST(AlikeExtractorTest, EurocFramesGiveManyConsistentMatches) {
  REQUIRE_ALIKE_MODEL();
  CAIRN_REQUIRE_DATA(p0, "euroc_v1_01_easy_micro/mav0/cam0/data/1403715273262142976.png");
  CAIRN_REQUIRE_DATA(p1, "euroc_v1_01_easy_micro/mav0/cam0/data/1403715273312143104.png");
  ExpectConsistentMatches(cv::imread(p0, cv::IMREAD_GRAYSCALE),
                          cv::imread(p1, cv::IMREAD_GRAYSCALE), 500, 200);
}

TEST(AlikeExtractorTest, ResizedInputMapsKeypointsBackAndHonoursMask) {
  REQUIRE_ALIKE_MODEL();
  CAIRN_REQUIRE_DATA(p0, "euroc_v1_01_easy_micro/mav0/cam0/data/1403715273262142976.png");
  const cv::Mat gray = cv::imread(p0, cv::IMREAD_GRAYSCALE);
  frontend::PluginOptions options{
      {"model", kModel}, {"input_width", "376"}, {"input_height", "240"}, {"max_keypoints", "300"}};
  const std::unique_ptr<frontend::FeatureExtractor> extractor =
      frontend::CreateFeatureExtractor("alike", options);
  cv::Mat mask = cv::Mat::zeros(gray.size(), CV_8U);
  mask(cv::Rect(0, 0, gray.cols / 2, gray.rows)).setTo(255);
  const frontend::FeatureSet set = extractor->Extract(gray, mask);
  set.Check();
  EXPECT_EQ(set.image_size, gray.size());
  EXPECT_GT(set.size(), 100);
  EXPECT_LE(set.size(), 300);
  float max_x = 0.0f;
  for (const frontend::Keypoint& k : set.keypoints) max_x = std::max(max_x, k.x);
  const int mask_width = gray.cols / 2;  // the mask's width
  EXPECT_LT(max_x, static_cast<float>(mask_width) + 1.0f);
  EXPECT_GT(max_x, gray.cols / 4.0f) << "keypoints were not mapped back to full resolution";
  EXPECT_NO_THROW(frontend::CreateMatcher("alike", {{"min_similarity", "0.7"}}));
  // The extractor's keys are not the matcher's.
  EXPECT_THROW(frontend::CreateMatcher("alike", options), std::invalid_argument);
}

}  // namespace
}  // namespace cairn::plugins::alike
