// Interface-level types of the front-end: FeatureSet, MatchOptions, RestrictToSearchRegion,
// PluginOptions.
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cairn/frontend/features.h"
#include "cairn/frontend/matcher.h"
#include "cairn/frontend/registry.h"

namespace cairn::frontend {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

FeatureSet MakeSet(int n, cv::Size size = {100, 80}) {
  FeatureSet set;
  set.image_size = size;
  set.metric = DescriptorMetric::kHamming;
  set.descriptor_type = "test";
  set.descriptors = cv::Mat::zeros(n, 32, CV_8U);
  for (int i = 0; i < n; ++i) {
    Keypoint kp;
    kp.x = static_cast<float>(10 * i);
    kp.y = 5.0f;
    set.keypoints.push_back(kp);
  }
  return set;
}

TEST(DescriptorMetricTest, RoundTrip) {
  for (DescriptorMetric m : {DescriptorMetric::kHamming, DescriptorMetric::kL2}) {
    EXPECT_EQ(DescriptorMetricFromString(ToString(m)), m);
  }
  EXPECT_THAT([] { DescriptorMetricFromString("cosine"); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("known: hamming, l2")));
}

TEST(FeatureSetTest, CheckCatchesInconsistencies) {
  MakeSet(5).Check();
  FeatureSet rows = MakeSet(5);
  rows.descriptors = cv::Mat::zeros(4, 32, CV_8U);
  EXPECT_THAT([&] { rows.Check(); }, ThrowsMessage<std::invalid_argument>(HasSubstr("4 rows")));
  FeatureSet type = MakeSet(5);
  type.descriptors = cv::Mat::zeros(5, 32, CV_32F);
  EXPECT_THAT([&] { type.Check(); }, ThrowsMessage<std::invalid_argument>(HasSubstr("hamming")));
  type.metric = DescriptorMetric::kL2;
  type.Check();
  FeatureSet outside = MakeSet(5);
  outside.keypoints[3].x = 100.0f;
  EXPECT_THAT([&] { outside.Check(); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("keypoint 3")));
  FeatureSet octave = MakeSet(5);
  octave.keypoints[1].octave = 1;  // level_scales has one level
  EXPECT_THAT([&] { octave.Check(); }, ThrowsMessage<std::invalid_argument>(HasSubstr("octave 1")));
}

TEST(MatchOptionsTest, CheckNamesTheField) {
  MatchOptions options;
  options.Check(3);
  options.predicted_in_b.resize(2);
  EXPECT_THAT([&] { options.Check(3); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("predicted_in_b")));
  options.predicted_in_b.resize(3);
  options.search_radii = {1.0f, -1.0f, 2.0f};
  EXPECT_THAT([&] { options.Check(3); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("search_radii")));
  options.search_radii.clear();
  options.search_radius = 0.0f;
  EXPECT_THAT([&] { options.Check(3); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("search_radius")));
  options.search_radius = 5.0f;
  options.predicted_octaves = {0};
  EXPECT_THAT([&] { options.Check(3); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("predicted_octaves")));
  options.predicted_octaves.clear();
  options.ratio = 1.5f;
  EXPECT_THAT([&] { options.Check(3); }, ThrowsMessage<std::invalid_argument>(HasSubstr("ratio")));
  options.ratio.reset();
  options.max_distance = -1.0f;
  EXPECT_THAT([&] { options.Check(3); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("max_distance")));
  options.max_distance.reset();
  options.min_score = 2.0f;
  EXPECT_THAT([&] { options.Check(3); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("min_score")));
}

TEST(RestrictToSearchRegionTest, KeepsMatchesInsideRadiusAndOctaveWindow) {
  FeatureSet a = MakeSet(4);
  FeatureSet b = MakeSet(4);
  b.level_scales = {1.0f, 1.2f, 1.44f};
  b.keypoints[2].octave = 2;
  std::vector<FeatureMatch> matches = {{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  MatchOptions options;
  EXPECT_EQ(RestrictToSearchRegion(matches, a, b, options).size(), 4u);  // unguided
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // b keypoints at x = 0, 10, 20, 30 (y = 5).
  options.predicted_in_b = {{0.0f, 5.0f}, {13.0f, 5.0f}, {20.0f, 5.0f}, {nan, nan}};
  options.search_radii = {1.0f, 2.9f, 1.0f, 100.0f};
  std::vector<FeatureMatch> kept = RestrictToSearchRegion(matches, a, b, options);
  ASSERT_EQ(kept.size(), 2u);  // 1 is 3 px away (radius 2.9); 3 has no prediction
  EXPECT_EQ(kept[0].index_a, 0);
  EXPECT_EQ(kept[1].index_a, 2);
  options.search_radii[1] = 3.1f;
  EXPECT_EQ(RestrictToSearchRegion(matches, a, b, options).size(), 3u);
  // Octave window: b_2 is on octave 2, predicted 0 with window 1.
  options.predicted_octaves = {0, 0, 0, 0};
  kept = RestrictToSearchRegion(matches, a, b, options);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept[1].index_a, 1);
  options.octave_window = 2;
  EXPECT_EQ(RestrictToSearchRegion(matches, a, b, options).size(), 3u);
}

TEST(CheckMatchableTest, RejectsDifferentDescriptors) {
  FeatureSet a = MakeSet(3);
  FeatureSet b = MakeSet(3);
  CheckMatchable(a, b, "who");
  b.descriptor_type = "other";
  EXPECT_THAT([&] { CheckMatchable(a, b, "who"); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("who: cannot match")));
  b = MakeSet(3);
  b.descriptors = cv::Mat::zeros(3, 64, CV_8U);
  EXPECT_THAT([&] { CheckMatchable(a, b, "who"); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("widths")));
}

TEST(CheckExtractorInputTest, RejectsBadImages) {
  const cv::Mat gray(10, 10, CV_8UC1, cv::Scalar(0));
  CheckExtractorInput(gray, cv::Mat(), "x");
  CheckExtractorInput(gray, cv::Mat(10, 10, CV_8UC1), "x");
  EXPECT_THROW(CheckExtractorInput(cv::Mat(), cv::Mat(), "x"), std::invalid_argument);
  EXPECT_THROW(CheckExtractorInput(cv::Mat(10, 10, CV_8UC3), cv::Mat(), "x"),
               std::invalid_argument);
  EXPECT_THROW(CheckExtractorInput(gray, cv::Mat(10, 11, CV_8UC1), "x"), std::invalid_argument);
}

TEST(PluginOptionsTest, TypedGettersParseOrNameTheKey) {
  PluginOptions options{{"n", "12"}, {"f", "1.5"}, {"flag", "Yes"}, {"s", "abc"}};
  options.Set("d", 0.25).Set("i", 7).Set("b", false).Set("c", "txt");
  EXPECT_EQ(options.GetInt("n", 0), 12);
  EXPECT_DOUBLE_EQ(options.GetDouble("f", 0.0), 1.5);
  EXPECT_DOUBLE_EQ(options.GetDouble("d", 0.0), 0.25);
  EXPECT_DOUBLE_EQ(options.GetDouble("n", 0.0), 12.0);
  EXPECT_EQ(options.GetInt("i", 0), 7);
  EXPECT_TRUE(options.GetBool("flag", false));
  EXPECT_FALSE(options.GetBool("b", true));
  EXPECT_EQ(options.GetString("c", ""), "txt");
  EXPECT_EQ(options.GetInt("missing", 3), 3);
  EXPECT_THAT([&] { options.GetInt("f", 0); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("'f': '1.5' is not an integer")));
  EXPECT_THAT([&] { options.GetDouble("s", 0); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("'s'")));
  EXPECT_THAT([&] { options.GetBool("s", false); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("boolean")));
  const PluginOptions huge{{"x", "99999999999"}};
  EXPECT_THAT([&] { huge.GetInt("x", 0); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("integer")));
  options.CheckKnownKeys({"n", "f", "flag", "s", "d", "i", "b", "c"}, "ctx");
  EXPECT_THAT([&] { options.CheckKnownKeys({"n"}, "ctx"); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("ctx: unknown option")));
}

}  // namespace
}  // namespace cairn::frontend
