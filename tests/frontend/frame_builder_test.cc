// FrameBuilder on synthetic images with known answers: a rectified stereo pair whose right image
// is the left one shifted by a known disparity gives depth fx b / d at every matched feature;
// matching is deferred until CompleteStereo; RGB-D depths are read at the keypoints within the
// range; the extractor receives the match-count feedback; bad inputs throw.
#include "cairn/frontend/frame_builder.h"

#include <algorithm>
#include <memory>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "cairn/frontend/registry.h"
#include "recording_plugins.h"

namespace cairn::frontend {
namespace {

constexpr int kWidth = 640, kHeight = 480;
constexpr double kFocal = 500.0, kBaseline = 0.1;

factors::Camera Pinhole() {
  return factors::Camera::Create(factors::CameraModelType::kPinhole, kWidth, kHeight,
                                 {kFocal, kFocal, 319.5, 239.5});
}

// Two pinhole cameras, equal intrinsics and orientation, the right one at x = +baseline: an
// already rectified pair (the rectifier passes it through).
factors::CameraRig StereoRig() {
  factors::CameraRig rig;
  rig.AddCamera("left", Pinhole(), factors::SE3d());
  rig.AddCamera("right", Pinhole(),
                factors::SE3d(factors::SO3d(), Eigen::Vector3d(kBaseline, 0.0, 0.0)));
  return rig;
}

// Blurred seeded noise: corners everywhere.
cv::Mat Texture(int width, int height) {
  cv::Mat noise(height, width, CV_8UC1);
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::Mat smooth;
  cv::GaussianBlur(noise, smooth, cv::Size(0, 0), 1.5);
  cv::normalize(smooth, smooth, 0, 255, cv::NORM_MINMAX);
  return smooth;
}

// Left and right views of a fronto-parallel textured plane at disparity `d` px: x_r = x_l - d.
void PlanePair(int d, cv::Mat* left, cv::Mat* right) {
  const cv::Mat wide = Texture(kWidth + d, kHeight);
  *left = wide(cv::Rect(0, 0, kWidth, kHeight)).clone();
  *right = wide(cv::Rect(d, 0, kWidth, kHeight)).clone();
}

FrameBuilderOptions StereoOptions() {
  FrameBuilderOptions o;
  o.mode = SensorMode::kStereo;
  o.extractor_options.Set("num_features", 800);
  return o;
}

double MedianDepth(const Frame& frame, int* num_with_depth) {
  std::vector<float> depths;
  for (float z : frame.depth) {
    if (z > 0) depths.push_back(z);
  }
  *num_with_depth = static_cast<int>(depths.size());
  if (depths.empty()) return 0.0;
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  return depths[depths.size() / 2];
}

TEST(FrameBuilderTest, StereoPairGivesTheKnownDepth) {
  for (int d : {10, 25, 50}) {
    cv::Mat left, right;
    PlanePair(d, &left, &right);
    FrameBuilderOptions o = StereoOptions();
    o.stereo_every_frame = true;
    FrameBuilder builder(o, StereoRig(), BuiltinPlugins());
    EXPECT_NEAR(builder.baseline(), kBaseline, 1e-9);
    EXPECT_NEAR(builder.fx(), kFocal, 1e-9);
    const Frame frame = builder.Build(0.0, {left, right}, cv::Mat());
    ASSERT_GT(frame.num_features(), 200);
    int with_depth = 0;
    const double median = MedianDepth(frame, &with_depth);
    const double expected = kFocal * kBaseline / d;
    std::printf("disparity %d px: %d of %d features with depth, median %.4f m (expected %.4f)\n", d,
                with_depth, frame.num_features(), median, expected);
    EXPECT_GT(with_depth, 0.4 * frame.num_features());
    EXPECT_NEAR(median, expected, 0.01 * expected);
    // Every matched feature: right_u = u - d within a pixel, depth from that disparity.
    int near_truth = 0;
    for (int i = 0; i < frame.num_features(); ++i) {
      if (frame.right_u[i] < 0) continue;
      const float u = frame.features[0].keypoints[i].x;
      EXPECT_NEAR(frame.depth[i], kFocal * kBaseline / (u - frame.right_u[i]), 1e-3);
      near_truth += std::abs(u - frame.right_u[i] - d) < 1.0 ? 1 : 0;
    }
    EXPECT_GT(near_truth, 0.95 * with_depth);
  }
}

TEST(FrameBuilderTest, StereoMatchingIsDeferredUntilCompleteStereo) {
  cv::Mat left, right;
  PlanePair(20, &left, &right);
  FrameBuilder builder(StereoOptions(), StereoRig(), BuiltinPlugins());
  Frame frame = builder.Build(1.5, {left, right}, cv::Mat());
  EXPECT_EQ(frame.id, 0);
  EXPECT_EQ(frame.timestamp, 1.5);
  EXPECT_FALSE(frame.pending_right.empty());
  ASSERT_EQ(frame.features.size(), 1u);
  EXPECT_TRUE(std::all_of(frame.depth.begin(), frame.depth.end(), [](float z) { return z < 0; }));
  double ms = 0.0;
  builder.CompleteStereo(&frame, &ms);
  EXPECT_TRUE(frame.pending_right.empty());
  ASSERT_EQ(frame.features.size(), 2u);
  EXPECT_GT(ms, 0.0);
  int with_depth = 0;
  EXPECT_NEAR(MedianDepth(frame, &with_depth), kFocal * kBaseline / 20, 0.01 * 2.5);
  builder.CompleteStereo(&frame, &ms);  // a no-op now
  EXPECT_EQ(frame.features.size(), 2u);
  EXPECT_EQ(builder.Build(1.6, {left, right}, cv::Mat()).id, 1);
}

TEST(FrameBuilderTest, RgbdDepthIsReadAtTheKeypointsWithinRange) {
  factors::CameraRig rig;
  rig.AddCamera("cam0", Pinhole(), factors::SE3d());
  FrameBuilderOptions o;
  o.mode = SensorMode::kRgbd;
  o.min_depth = 0.5;
  o.max_depth = 4.0;
  FrameBuilder builder(o, rig, BuiltinPlugins());
  // Left half at 1.25 m, right half at 5 m (beyond max_depth), one band without depth.
  cv::Mat depth(kHeight, kWidth, CV_32FC1, cv::Scalar(1.25f));
  depth(cv::Rect(kWidth / 2, 0, kWidth / 2, kHeight)).setTo(5.0f);
  depth(cv::Rect(0, 0, kWidth / 2, 40)).setTo(0.0f);
  const Frame frame = builder.Build(0.0, {Texture(kWidth, kHeight)}, depth);
  ASSERT_GT(frame.num_features(), 100);
  int inside = 0;
  for (int i = 0; i < frame.num_features(); ++i) {
    const Keypoint& kp = frame.features[0].keypoints[i];
    const int x = static_cast<int>(std::lround(kp.x)), y = static_cast<int>(std::lround(kp.y));
    const bool expect_depth = x < kWidth / 2 && y >= 40;
    if (expect_depth) {
      EXPECT_FLOAT_EQ(frame.depth[i], 1.25f) << "feature " << i;
      ++inside;
    } else {
      EXPECT_LT(frame.depth[i], 0.0f) << "feature " << i;
    }
    EXPECT_LT(frame.right_u[i], 0.0f);
  }
  EXPECT_GT(inside, 10);
}

using test_support::RecordingPlugins;  // recording_plugins.h

TEST(FrameBuilderTest, MatchCountFeedbackReachesTheExtractor) {
  RecordingPlugins plugins;
  factors::CameraRig rig;
  rig.AddCamera("cam0", Pinhole(), factors::SE3d());
  FrameBuilderOptions o;
  o.mode = SensorMode::kMono;
  o.features = "recording_orb";
  FrameBuilder builder(o, rig, plugins.registry);
  const cv::Mat image = Texture(kWidth, kHeight);
  builder.SetLastMatchCount(0);
  builder.Build(0.0, {image}, cv::Mat());
  builder.SetLastMatchCount(321);
  builder.Build(0.1, {image}, cv::Mat());
  EXPECT_EQ(*plugins.counts, (std::vector<int>{0, 321}));
}

// Dynamic scenes. The ground-truth mask provider's static mask reaches the extractor (no feature
// on the masked square); a mask of the wrong size, or none, is an error naming the frame.
TEST(FrameBuilderTest, DynamicStageMaskReachesTheExtractor) {
  factors::CameraRig rig;
  rig.AddCamera("cam0", Pinhole(), factors::SE3d());
  FrameBuilderOptions o;
  o.mode = SensorMode::kMono;
  o.dynamic.enabled = true;
  o.dynamic.geometric = false;
  o.dynamic.mask_provider = "ground_truth_mask";
  o.dynamic.mask_options.Set("dilation", 0);
  FrameBuilder builder(o, rig, BuiltinPlugins());
  EXPECT_TRUE(builder.NeedsDatasetMasks());
  const cv::Mat image = Texture(kWidth, kHeight);
  const cv::Rect masked(400, 60, 120, 120);
  cv::Mat mask = cv::Mat::zeros(kHeight, kWidth, CV_8UC1);
  mask(masked).setTo(255);
  const Frame frame = builder.Build(0.0, {image}, cv::Mat(), {mask});
  const DynamicFrameReport& r = builder.last_dynamic_report();
  EXPECT_TRUE(r.ran);
  EXPECT_NEAR(r.masked_fraction, 120.0 * 120.0 / (kWidth * kHeight), 1e-9);
  ASSERT_GT(frame.num_features(), 100);
  for (const Keypoint& kp : frame.features[0].keypoints) {
    EXPECT_FALSE(masked.contains(kp.pt())) << kp.x << "," << kp.y;
  }
  try {
    builder.Build(0.1, {image}, cv::Mat(), {cv::Mat::zeros(10, 10, CV_8UC1)});
    ADD_FAILURE() << "no error for a wrong-size mask";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("frame 1 (t = 0.100000000 s)"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(builder.Build(0.15, {image}, cv::Mat()), std::invalid_argument);  // no mask
}

// The geometric filter removes the features of a patch that moves while the camera stands still,
// and counts them against the ground-truth mask given with the frame.
TEST(FrameBuilderTest, DynamicStageFilterRemovesAMovingPatch) {
  factors::CameraRig rig;
  rig.AddCamera("cam0", Pinhole(), factors::SE3d());
  FrameBuilderOptions o;
  o.mode = SensorMode::kMono;
  o.dynamic.enabled = true;
  FrameBuilder builder(o, rig, BuiltinPlugins());
  EXPECT_FALSE(builder.NeedsDatasetMasks());
  const cv::Mat background = Texture(kWidth, kHeight);
  cv::Mat patch = Texture(100, 100);
  cv::flip(patch, patch, 1);
  const cv::Rect before(150, 250, 100, 100), after(156, 252, 100, 100);  // moves (6, 2) px
  cv::Mat first = background.clone(), second = background.clone();
  patch.copyTo(first(before));
  patch.copyTo(second(after));
  builder.Build(0.0, {first}, cv::Mat());
  EXPECT_EQ(builder.last_dynamic_report().rejected(), 0);  // nothing to track from yet
  // The truth: where the patch was and is, with the LK window's margin (the background it
  // uncovers changes appearance too).
  cv::Mat truth = cv::Mat::zeros(kHeight, kWidth, CV_8UC1);
  truth(cv::Rect(before.x - 10, before.y - 10, before.width + 26, before.height + 22)).setTo(255);
  const Frame frame = builder.Build(0.05, {second}, cv::Mat(), {truth});
  const DynamicFrameReport& r = builder.last_dynamic_report();
  ASSERT_GT(frame.num_features(), 100);
  const cv::Rect core(after.x + 12, after.y + 12, after.width - 24, after.height - 24);
  for (const Keypoint& kp : frame.features[0].keypoints) {
    EXPECT_FALSE(core.contains(kp.pt())) << kp.x << "," << kp.y;  // the patch's features are gone
  }
  EXPECT_GT(r.rejected_flow, 5);
  EXPECT_EQ(frame.num_features(), r.extracted - r.rejected());
  ASSERT_TRUE(r.has_truth);
  EXPECT_GT(r.truth_dynamic, 5);
  EXPECT_GE(r.truth_dynamic_rejected, 0.8 * r.truth_dynamic);
  EXPECT_LE(r.truth_static_rejected, 2);
}

TEST(FrameBuilderTest, BadInputsThrow) {
  FrameBuilder builder(StereoOptions(), StereoRig(), BuiltinPlugins());
  const cv::Mat image = Texture(kWidth, kHeight);
  EXPECT_THROW(builder.Build(0.0, {image}, cv::Mat()), std::invalid_argument);
  EXPECT_THROW(builder.Build(0.0, {image, cv::Mat()}, cv::Mat()), std::invalid_argument);
  EXPECT_THROW(builder.Build(0.0, {image, Texture(320, 240)}, cv::Mat()), std::invalid_argument);
  factors::CameraRig one;
  one.AddCamera("cam0", Pinhole(), factors::SE3d());
  EXPECT_THROW(FrameBuilder(StereoOptions(), one, BuiltinPlugins()), std::invalid_argument);
  FrameBuilderOptions rgbd;
  rgbd.mode = SensorMode::kRgbd;
  FrameBuilder rgbd_builder(rgbd, one, BuiltinPlugins());
  EXPECT_THROW(rgbd_builder.Build(0.0, {image}, cv::Mat()), std::invalid_argument);
  EXPECT_THROW(rgbd_builder.Build(0.0, {image}, cv::Mat(kHeight, kWidth, CV_16UC1)),
               std::invalid_argument);
}

}  // namespace
}  // namespace cairn::frontend
