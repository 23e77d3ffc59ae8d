// The ORB plugin on real EuRoC images (V1_01_easy micro, cam0, 752x480): extraction count,
// spatial spread, bounds and octaves; matching against a warped copy with a known homography;
// consecutive frames; projection-guided search; rotation-histogram consistency; option checks.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cairn/core/descriptor_distance.h"
#include "cairn/frontend/registry.h"
#include "cairn/plugins/orb/orb_extractor.h"
#include "cairn/plugins/orb/orb_matcher.h"
#include "common/test_data.h"

namespace cairn::plugins::orb {
namespace {

using frontend::FeatureMatch;
using frontend::FeatureSet;
using frontend::MatchOptions;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr char kImages[] = "euroc_v1_01_easy_micro/mav0/cam0/data";

std::vector<std::string> SortedImages(const std::string& folder) {
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (entry.path().extension() == ".png") files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

cv::Mat Load(const std::string& path) {
  cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (image.empty()) throw std::runtime_error("cannot read " + path);
  return image;
}

// Maps a point through the 3x3 homography H (CV_64F).
cv::Point2f Apply(const cv::Mat& H, const cv::Point2f& p) {
  const double x = H.at<double>(0, 0) * p.x + H.at<double>(0, 1) * p.y + H.at<double>(0, 2);
  const double y = H.at<double>(1, 0) * p.x + H.at<double>(1, 1) * p.y + H.at<double>(1, 2);
  const double w = H.at<double>(2, 0) * p.x + H.at<double>(2, 1) * p.y + H.at<double>(2, 2);
  return {static_cast<float>(x / w), static_cast<float>(y / w)};
}

// Fraction of matches whose b-keypoint is within `tolerance` pixels of the pyramid level of the
// a-keypoint (tolerance * scale full-resolution pixels) of H * a-keypoint: keypoints of level l
// are localised on a grid of 1.2^l full-resolution pixels.
double InlierRatio(const std::vector<FeatureMatch>& matches, const FeatureSet& a,
                   const FeatureSet& b, const cv::Mat& H, double tolerance) {
  if (matches.empty()) return 0.0;
  int inliers = 0;
  for (const FeatureMatch& m : matches) {
    const cv::Point2f predicted = Apply(H, a.keypoints[m.index_a].pt());
    const cv::Point2f d = b.keypoints[m.index_b].pt() - predicted;
    if (std::hypot(d.x, d.y) <= tolerance * a.keypoints[m.index_a].scale) ++inliers;
  }
  return static_cast<double>(inliers) / matches.size();
}

class OrbRealImageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto folder = test::DataPath(kImages);
    if (!folder) CAIRN_SKIP_OR_FAIL() << test::MissingDataMessage(kImages);
    files_ = SortedImages(*folder);
    ASSERT_GE(files_.size(), 2u);
    image0_ = Load(files_[0]);
    image1_ = Load(files_[1]);
  }
  std::vector<std::string> files_;
  cv::Mat image0_;
  cv::Mat image1_;
};

TEST_F(OrbRealImageTest, ExtractsAboutTheTargetCountSpreadOverTheImage) {
  for (int target : {500, 1000, 2000}) {
    SCOPED_TRACE("num_features " + std::to_string(target));
    OrbExtractorOptions options;
    options.num_features = target;
    OrbExtractor extractor(options);
    const FeatureSet set = extractor.Extract(image0_);
    set.Check();
    EXPECT_EQ(set.image_size, image0_.size());
    EXPECT_GE(set.size(), 0.9 * target);
    EXPECT_LE(set.size(), target);
    EXPECT_EQ(set.descriptors.rows, set.size());
    EXPECT_EQ(set.descriptors.cols, 32);
    EXPECT_EQ(set.descriptors.type(), CV_8U);
    EXPECT_EQ(set.metric, frontend::DescriptorMetric::kHamming);
    EXPECT_TRUE(set.has_orientation);
    ASSERT_EQ(set.level_scales.size(), 8u);
    EXPECT_NEAR(set.level_scales[7], std::pow(1.2, 7), 1e-4);

    std::vector<int> per_octave(8, 0);
    constexpr int kCellsX = 8, kCellsY = 5;
    std::vector<int> cells(kCellsX * kCellsY, 0);
    for (const frontend::Keypoint& kp : set.keypoints) {
      ASSERT_GE(kp.octave, 0);
      ASSERT_LT(kp.octave, 8);
      ++per_octave[kp.octave];
      // Keypoints keep kEdgeThreshold level pixels from the border (about 19 * scale here).
      EXPECT_GE(kp.x, kEdgeThreshold * kp.scale - kp.scale);
      EXPECT_GE(kp.y, kEdgeThreshold * kp.scale - kp.scale);
      EXPECT_LE(kp.x, image0_.cols - kEdgeThreshold * kp.scale + kp.scale);
      EXPECT_LE(kp.y, image0_.rows - kEdgeThreshold * kp.scale + kp.scale);
      EXPECT_FLOAT_EQ(kp.scale, set.level_scales[kp.octave]);
      EXPECT_GE(kp.angle, 0.0f);
      EXPECT_LT(kp.angle, 6.2832f);
      EXPECT_GT(kp.response, 0.0f);
      const int cx = std::min(kCellsX - 1, static_cast<int>(kp.x * kCellsX / image0_.cols));
      const int cy = std::min(kCellsY - 1, static_cast<int>(kp.y * kCellsY / image0_.rows));
      ++cells[cy * kCellsX + cx];
    }
    for (int o = 0; o < 8; ++o) {
      EXPECT_GT(per_octave[o], 0) << "octave " << o;
    }
    // Level shares decrease with the level (geometric series).
    EXPECT_GT(per_octave[0], per_octave[7]);
    const int occupied =
        static_cast<int>(std::count_if(cells.begin(), cells.end(), [](int c) { return c > 0; }));
    EXPECT_GE(occupied, 0.85 * cells.size()) << "occupied cells " << occupied;
    // No cell holds a large part of the features (uniform distribution).
    EXPECT_LT(*std::max_element(cells.begin(), cells.end()), 0.15 * set.size());
  }
}

TEST_F(OrbRealImageTest, ExtractionIsDeterministicAndHonoursTheMask) {
  OrbExtractor extractor;
  OrbExtractorOptions one_thread;
  one_thread.num_threads = 1;
  OrbExtractor serial(one_thread);
  const FeatureSet first = extractor.Extract(image0_);
  // The same keypoints, in the same order, with one thread as with two.
  const FeatureSet second = serial.Extract(image0_);
  ASSERT_EQ(first.size(), second.size());
  for (int i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first.keypoints[i].x, second.keypoints[i].x);
    EXPECT_EQ(first.keypoints[i].y, second.keypoints[i].y);
    EXPECT_EQ(first.keypoints[i].angle, second.keypoints[i].angle);
  }
  EXPECT_EQ(cv::norm(first.descriptors, second.descriptors, cv::NORM_HAMMING), 0.0);

  cv::Mat mask(image0_.size(), CV_8UC1, cv::Scalar(255));
  mask(cv::Rect(0, 0, image0_.cols / 2, image0_.rows)).setTo(0);
  const FeatureSet masked = extractor.Extract(image0_, mask);
  masked.Check();
  EXPECT_GT(masked.size(), 300);
  for (const frontend::Keypoint& kp : masked.keypoints) {
    EXPECT_GE(std::lround(kp.x), image0_.cols / 2);
  }
}

// The first-pass FAST threshold adapts frame to frame: it stays at initial_fast_threshold on a
// real EuRoC frame (about 4 corners per feature there), reaches max_fast_threshold on
// corner-dense blocky noise, and the keypoint budget is still filled.
TEST_F(OrbRealImageTest, FastThresholdAdaptsToTheCornerDensity) {
  OrbExtractor real;
  for (int k = 0; k < 5; ++k) real.Extract(image0_);
  for (int t : real.fast_thresholds()) EXPECT_EQ(t, 20);

  cv::Mat blocks(240, 376, CV_8UC1);  // 2-pixel blocks: about 20000 corners at level 0
  cv::RNG rng(7);
  rng.fill(blocks, cv::RNG::UNIFORM, 0, 256);
  cv::Mat dense;
  cv::resize(blocks, dense, image0_.size(), 0, 0, cv::INTER_NEAREST);
  // The first call settles the threshold on its own image; later ones move it by at most 2.
  OrbExtractor adaptive;
  FeatureSet set = adaptive.Extract(dense);
  EXPECT_EQ(adaptive.fast_thresholds()[0], 40);
  std::vector<int> previous = adaptive.fast_thresholds();
  for (int k = 0; k < 10; ++k) {
    set = adaptive.Extract(dense);
    for (std::size_t l = 0; l < previous.size(); ++l) {
      EXPECT_LE(std::abs(adaptive.fast_thresholds()[l] - previous[l]), 2) << "level " << l;
    }
    previous = adaptive.fast_thresholds();
  }
  EXPECT_EQ(adaptive.fast_thresholds()[0], 40);
  for (int t : adaptive.fast_thresholds()) EXPECT_LE(t, 40);
  EXPECT_GE(set.size(), 900);

  // max_fast_threshold == initial_fast_threshold: stateless, identical output call to call.
  OrbExtractorOptions fixed_options;
  fixed_options.max_fast_threshold = fixed_options.initial_fast_threshold;
  OrbExtractor fixed(fixed_options);
  const FeatureSet first = fixed.Extract(dense);
  const FeatureSet second = fixed.Extract(dense);
  for (int t : fixed.fast_thresholds()) EXPECT_EQ(t, 20);
  ASSERT_EQ(first.size(), second.size());
  EXPECT_EQ(cv::norm(first.descriptors, second.descriptors, cv::NORM_HAMMING), 0.0);
}

TEST_F(OrbRealImageTest, RejectsBadInput) {
  OrbExtractor extractor;
  EXPECT_THAT([&] { extractor.Extract(cv::Mat()); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("empty image")));
  cv::Mat color;
  cv::cvtColor(image0_, color, cv::COLOR_GRAY2BGR);
  EXPECT_THAT([&] { extractor.Extract(color); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("CV_8UC1")));
  EXPECT_THAT([&] { extractor.Extract(image0_, cv::Mat(10, 10, CV_8UC1)); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("mask")));
  // A tiny or flat image gives an empty but valid set.
  const FeatureSet tiny = extractor.Extract(cv::Mat(20, 20, CV_8UC1, cv::Scalar(7)));
  tiny.Check();
  EXPECT_TRUE(tiny.empty());
  const FeatureSet flat = extractor.Extract(cv::Mat(480, 752, CV_8UC1, cv::Scalar(7)));
  EXPECT_TRUE(flat.empty());
  OrbMatcher matcher;
  EXPECT_TRUE(matcher.Match(flat, flat).empty());
  // A mask that excludes everything gives no keypoints; odd sizes and ROI views work.
  EXPECT_TRUE(extractor.Extract(image0_, cv::Mat::zeros(image0_.size(), CV_8UC1)).empty());
  for (const cv::Size size : {cv::Size(1, 1), cv::Size(41, 39), cv::Size(97, 61)}) {
    const FeatureSet small = extractor.Extract(image0_(cv::Rect(cv::Point(100, 50), size)));
    small.Check();
  }
  const cv::Mat view = image0_(cv::Rect(13, 7, 600, 400));
  const FeatureSet cropped = extractor.Extract(view);
  cropped.Check();
  EXPECT_GT(cropped.size(), 900);
}

// Matching an image against a copy warped by a known homography (rotation, scale, perspective).
TEST_F(OrbRealImageTest, MatchesAWarpedCopyWithKnownHomography) {
  OrbExtractor extractor;
  OrbMatcher matcher;
  const FeatureSet a = extractor.Extract(image0_);
  const cv::Point2f center(image0_.cols / 2.0f, image0_.rows / 2.0f);
  struct Case {
    double angle_deg, scale, perspective;
  };
  for (const Case& c :
       {Case{0.0, 1.0, 0.0}, Case{15.0, 1.0, 0.0}, Case{40.0, 1.1, 0.0}, Case{-25.0, 0.85, 0.0},
        Case{10.0, 1.0, 2e-4}, Case{90.0, 1.0, 0.0}, Case{180.0, 1.0, 0.0}}) {
    SCOPED_TRACE("angle " + std::to_string(c.angle_deg) + " scale " + std::to_string(c.scale) +
                 " perspective " + std::to_string(c.perspective));
    cv::Mat H = cv::Mat::eye(3, 3, CV_64F);
    cv::getRotationMatrix2D(center, c.angle_deg, c.scale).copyTo(H.rowRange(0, 2));
    cv::Mat P = cv::Mat::eye(3, 3, CV_64F);
    P.at<double>(2, 0) = c.perspective;
    // Perspective about the centre: T * P * T^-1.
    cv::Mat T = (cv::Mat_<double>(3, 3) << 1, 0, center.x, 0, 1, center.y, 0, 0, 1);
    H = T * P * T.inv() * H;
    cv::Mat warped;
    cv::warpPerspective(image0_, warped, H, image0_.size(), cv::INTER_LINEAR);
    const FeatureSet b = extractor.Extract(warped);
    const std::vector<FeatureMatch> matches = matcher.Match(a, b);
    const double inliers = InlierRatio(matches, a, b, H, 2.0);
    EXPECT_GT(matches.size(), 150u);
    // The identity warp matches every feature to itself.
    if (c.angle_deg == 0.0) {
      EXPECT_EQ(matches.size(), static_cast<size_t>(a.size()));
    }
    EXPECT_GT(inliers, 0.9) << matches.size() << " matches";
    for (size_t k = 1; k < matches.size(); ++k) {
      EXPECT_LT(matches[k - 1].index_a, matches[k].index_a);
    }
  }
}

TEST_F(OrbRealImageTest, MatchesConsecutiveFrames) {
  OrbExtractor extractor;
  OrbMatcher matcher;
  const FeatureSet a = extractor.Extract(image0_);
  const FeatureSet b = extractor.Extract(image1_);
  const std::vector<FeatureMatch> matches = matcher.Match(a, b);
  EXPECT_GT(matches.size(), 400u);
  // Consecutive frames at 20 Hz move little: most matches are short.
  std::vector<float> motion;
  std::vector<int> used_b(b.size(), 0);
  for (const FeatureMatch& m : matches) {
    ASSERT_GE(m.index_b, 0);
    ASSERT_LT(m.index_b, b.size());
    EXPECT_EQ(used_b[m.index_b]++, 0) << "b feature matched twice";
    EXPECT_LE(m.distance, 64.0f);
    EXPECT_NEAR(m.score, 1.0f - m.distance / 256.0f, 1e-6f);
    const cv::Point2f d = b.keypoints[m.index_b].pt() - a.keypoints[m.index_a].pt();
    motion.push_back(std::hypot(d.x, d.y));
  }
  std::nth_element(motion.begin(), motion.begin() + motion.size() * 9 / 10, motion.end());
  EXPECT_LT(motion[motion.size() * 9 / 10], 20.0f);
  // The ratio test and the mutual check remove matches.
  MatchOptions loose;
  loose.ratio = 1.0f;
  loose.mutual = false;
  loose.check_orientation = false;
  loose.max_distance = 256.0f;
  EXPECT_GT(matcher.Match(a, b, loose).size(), matches.size());
}

TEST_F(OrbRealImageTest, ProjectionGuidedSearchStaysWithinTheRadius) {
  OrbExtractor extractor;
  OrbMatcher matcher;
  const FeatureSet a = extractor.Extract(image0_);
  const FeatureSet b = extractor.Extract(image1_);
  // Predict every a-feature where it was (zero motion), except every fifth: no prediction.
  MatchOptions options;
  options.predicted_in_b.resize(a.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < a.size(); ++i) {
    options.predicted_in_b[i] = i % 5 == 0 ? cv::Point2f(nan, nan) : a.keypoints[i].pt();
  }
  size_t previous = 0;
  for (float radius : {3.0f, 8.0f, 20.0f}) {
    SCOPED_TRACE("radius " + std::to_string(radius));
    options.search_radius = radius;
    const std::vector<FeatureMatch> matches = matcher.Match(a, b, options);
    EXPECT_GT(matches.size(), radius >= 8.0f ? 300u : 50u);
    std::vector<int> used_b(b.size(), 0);
    for (const FeatureMatch& m : matches) {
      EXPECT_NE(m.index_a % 5, 0) << "matched a feature without a prediction";
      const cv::Point2f d = b.keypoints[m.index_b].pt() - options.predicted_in_b[m.index_a];
      EXPECT_LE(std::hypot(d.x, d.y), radius + 1e-4f);
      EXPECT_EQ(used_b[m.index_b]++, 0) << "b feature matched twice";
      EXPECT_LE(m.distance, 100.0f);
    }
    EXPECT_GE(matches.size(), previous);  // a larger radius finds at least as many
    previous = matches.size();
  }
  // Per-feature radii: a zero radius for odd features excludes them (no b-keypoint exactly at
  // the prediction, except by chance: allow none here since positions are sub-pixel).
  options.search_radii.assign(a.size(), 8.0f);
  for (int i = 1; i < a.size(); i += 2) options.search_radii[i] = 0.0f;
  for (const FeatureMatch& m : matcher.Match(a, b, options)) {
    const cv::Point2f d = b.keypoints[m.index_b].pt() - options.predicted_in_b[m.index_a];
    EXPECT_LE(std::hypot(d.x, d.y), options.search_radii[m.index_a] + 1e-4f);
  }
  // Octave window: matches only where b's octave is within 0 of the prediction.
  options.search_radii.clear();
  options.search_radius = 8.0f;
  options.predicted_octaves.resize(a.size());
  for (int i = 0; i < a.size(); ++i) options.predicted_octaves[i] = a.keypoints[i].octave;
  options.octave_window = 0;
  const std::vector<FeatureMatch> windowed = matcher.Match(a, b, options);
  EXPECT_GT(windowed.size(), 200u);
  for (const FeatureMatch& m : windowed) {
    EXPECT_EQ(b.keypoints[m.index_b].octave, a.keypoints[m.index_a].octave);
  }
  // A guided match agrees with an independent brute-force search restricted to the radius.
  options.predicted_octaves.clear();
  options.check_orientation = false;
  options.ratio = 1.0f;
  const std::vector<FeatureMatch> guided = matcher.Match(a, b, options);
  for (const FeatureMatch& m : guided) {
    int best = std::numeric_limits<int>::max();
    for (int j = 0; j < b.size(); ++j) {
      const cv::Point2f d = b.keypoints[j].pt() - options.predicted_in_b[m.index_a];
      if (std::hypot(d.x, d.y) > options.search_radius) continue;
      best = std::min(best, core::HammingDistance(a.descriptors.ptr<uint8_t>(m.index_a),
                                                  b.descriptors.ptr<uint8_t>(j), 32));
    }
    EXPECT_EQ(static_cast<int>(m.distance), best);
  }
}

TEST_F(OrbRealImageTest, RotationHistogramRemovesInconsistentMatches) {
  OrbExtractor extractor;
  const FeatureSet a = extractor.Extract(image0_);
  // b: a copy of a whose features 0, 10, 20, ... are turned by 60..300 degrees (descriptor kept).
  FeatureSet b = a;
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> turn(1.05f, 5.24f);
  std::vector<int> injected;
  for (int i = 0; i < b.size(); i += 10) {
    b.keypoints[i].angle = std::fmod(b.keypoints[i].angle + turn(rng), 6.2831853f);
    injected.push_back(i);
  }
  OrbMatcher matcher;
  MatchOptions no_check;
  no_check.check_orientation = false;
  const std::vector<FeatureMatch> all = matcher.Match(a, b, no_check);
  const std::vector<FeatureMatch> checked = matcher.Match(a, b);
  std::vector<int> kept_a(a.size(), 0);
  for (const FeatureMatch& m : checked) kept_a[m.index_a] = 1;
  int injected_in_all = 0;
  for (const FeatureMatch& m : all) injected_in_all += m.index_a % 10 == 0 ? 1 : 0;
  EXPECT_GT(injected_in_all, 0.8 * injected.size());
  for (int i : injected) EXPECT_EQ(kept_a[i], 0) << "inconsistent match " << i << " kept";
  EXPECT_EQ(checked.size(), all.size() - injected_in_all);

  // The histogram function directly: 100 consistent matches at +30 deg, 20 at +31 deg (next
  // bin), 5 scattered: the scattered ones go.
  FeatureSet x, y;
  x.has_orientation = y.has_orientation = true;
  std::vector<FeatureMatch> matches;
  for (int i = 0; i < 125; ++i) {
    frontend::Keypoint kp;
    kp.angle = 0.5f;
    x.keypoints.push_back(kp);
    const float offset = i < 100 ? 0.5236f : (i < 120 ? 0.541f : 1.5f + 0.7f * (i - 120));
    kp.angle = std::fmod(0.5f + 6.2831853f - offset, 6.2831853f);
    y.keypoints.push_back(kp);
    matches.push_back({i, i});
  }
  const std::vector<int> kept = RotationConsistentMatches(matches, x, y, 30, 3);
  ASSERT_EQ(kept.size(), 120u);
  EXPECT_EQ(kept.back(), 119);
}

TEST(OrbOptionsTest, CheckNamesTheField) {
  const auto extractor_error = [](auto modify) {
    OrbExtractorOptions o;
    modify(o);
    try {
      o.Check();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("<none>");
  };
  OrbExtractorOptions().Check();
  EXPECT_THAT(extractor_error([](auto& o) { o.num_features = 0; }), HasSubstr("num_features"));
  EXPECT_THAT(extractor_error([](auto& o) { o.scale_factor = 1.0; }), HasSubstr("scale_factor"));
  EXPECT_THAT(extractor_error([](auto& o) { o.num_levels = 0; }), HasSubstr("num_levels"));
  EXPECT_THAT(extractor_error([](auto& o) { o.initial_fast_threshold = 0; }),
              HasSubstr("initial_fast_threshold"));
  EXPECT_THAT(extractor_error([](auto& o) { o.max_fast_threshold = 19; }),
              HasSubstr("max_fast_threshold"));
  EXPECT_THAT(extractor_error([](auto& o) { o.target_corners_per_feature = 0; }),
              HasSubstr("target_corners_per_feature"));
  EXPECT_THAT(extractor_error([](auto& o) { o.min_fast_threshold = 30; }),
              HasSubstr("min_fast_threshold"));
  EXPECT_THAT(extractor_error([](auto& o) { o.cell_size = 4; }), HasSubstr("cell_size"));
  EXPECT_THAT(extractor_error([](auto& o) { o.num_threads = 3; }), HasSubstr("num_threads"));
  EXPECT_THROW(OrbExtractor(OrbExtractorOptions{0}), std::invalid_argument);

  const auto matcher_error = [](auto modify) {
    OrbMatcherOptions o;
    modify(o);
    try {
      o.Check();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("<none>");
  };
  OrbMatcherOptions().Check();
  EXPECT_THAT(matcher_error([](auto& o) { o.ratio = 0.0f; }), HasSubstr("OrbMatcherOptions.ratio"));
  EXPECT_THAT(matcher_error([](auto& o) { o.max_distance = -1.0f; }), HasSubstr("max_distance"));
  EXPECT_THAT(matcher_error([](auto& o) { o.guided_ratio = 2.0f; }), HasSubstr("guided_ratio"));
  EXPECT_THAT(matcher_error([](auto& o) { o.guided_max_distance = -1.0f; }),
              HasSubstr("guided_max_distance"));
  EXPECT_THAT(matcher_error([](auto& o) { o.histogram_bins = 0; }), HasSubstr("histogram_bins"));
  EXPECT_THAT(matcher_error([](auto& o) { o.histogram_keep = 31; }), HasSubstr("histogram_keep"));
  EXPECT_THAT(matcher_error([](auto& o) { o.grid_cell_size = 0.0f; }), HasSubstr("grid_cell_size"));
}

TEST(OrbOptionsTest, FromPluginOptions) {
  const OrbExtractorOptions e = OrbExtractorOptions::FromPluginOptions(
      {{"num_features", "1500"}, {"scale_factor", "1.3"}, {"num_levels", "6"}});
  EXPECT_EQ(e.num_features, 1500);
  EXPECT_DOUBLE_EQ(e.scale_factor, 1.3);
  EXPECT_EQ(e.num_levels, 6);
  EXPECT_EQ(e.initial_fast_threshold, 20);
  EXPECT_THAT(
      [] {
        OrbExtractorOptions::FromPluginOptions({{"nfeatures", "5"}});
      },
      ThrowsMessage<std::invalid_argument>(HasSubstr("unknown option 'nfeatures'")));
  EXPECT_THAT(
      [] {
        OrbExtractorOptions::FromPluginOptions({{"num_levels", "40"}});
      },
      ThrowsMessage<std::invalid_argument>(HasSubstr("num_levels")));
  const OrbMatcherOptions m =
      OrbMatcherOptions::FromPluginOptions({{"mutual", "false"}, {"ratio", "0.7"}});
  EXPECT_FALSE(m.mutual);
  EXPECT_FLOAT_EQ(m.ratio, 0.7f);
  EXPECT_THROW(OrbMatcherOptions::FromPluginOptions({{"ratios", "0.7"}}), std::invalid_argument);
}

TEST(OrbMatcherTest, RejectsUnmatchableSets) {
  FeatureSet binary;
  binary.descriptor_type = "orb";
  binary.image_size = {10, 10};
  FeatureSet floats = binary;
  floats.metric = frontend::DescriptorMetric::kL2;
  OrbMatcher matcher;
  EXPECT_THROW(matcher.Match(binary, floats), std::invalid_argument);
  floats.descriptor_type = "superpoint";
  EXPECT_THROW(matcher.Match(floats, floats), std::invalid_argument);  // not binary
}

}  // namespace
}  // namespace cairn::plugins::orb
