// The same rendered stereo frames through the whole pipeline (system::System) with each feature
// plugin, chosen only by the `features:` key of a YAML configuration: orb, superpoint_lightglue
// (the generated test models: random weights, so only that the pipeline runs is checked) and alike
// (real weights: every frame must be tracked).
#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "cairn/system/system.h"
#include "common/test_data.h"
#include "system/rendered_sequence.h"

namespace cairn::system {
namespace {

const test::RenderedSequence& Sequence() {
  static const test::RenderedSequence seq = test::RenderSequence(0.5, 20.0, 0.5, false);
  return seq;
}

// Writes `yaml` to a temporary file and loads it as the configuration.
SystemOptions LoadConfig(const std::string& name, const std::string& yaml) {
  const std::string path = ::testing::TempDir() + "cairn_feature_switch_" + name + ".yaml";
  std::ofstream(path) << yaml;
  SystemOptions options = LoadSystemOptions(path);
  std::remove(path.c_str());
  return options;
}

std::string Config(const std::string& features, const std::string& extractor,
                   const std::string& matcher) {
  return "deterministic: true\ntracker:\n  mode: stereo\n  features: " + features +
         "\n  extractor: {" + extractor + "}\n  matcher: {" + matcher +
         "}\nsmoother:\n  window_size: 5\n";
}

// Runs every frame; returns the number of frames tracked (state OK). Every tracked frame has a
// pose in the trajectory.
int TrackedFrames(const SystemOptions& options, int* features_on_first_frame) {
  const test::RenderedSequence& seq = Sequence();
  System slam(options, seq.rig);
  int tracked = 0;
  for (std::size_t k = 0; k < seq.times.size(); ++k) {
    const frontend::FrameResult f =
        slam.TrackStereo(seq.times[k], seq.images[k][0], seq.images[k][1]);
    if (k == 0) *features_on_first_frame = f.num_features;
    if (f.state == frontend::TrackingState::kOk) ++tracked;
  }
  slam.Shutdown();
  EXPECT_GE(slam.Trajectory().size(), static_cast<std::size_t>(tracked));
  return tracked;
}

TEST(FeatureSwitch, OrbTracksEveryFrame) {
  const SystemOptions options = LoadConfig("orb", Config("orb", "num_features: 500", ""));
  ASSERT_EQ(options.tracker.features, "orb");
  int features = 0;
  EXPECT_EQ(TrackedFrames(options, &features), static_cast<int>(Sequence().times.size()));
  EXPECT_GT(features, 300);
}

TEST(FeatureSwitch, SuperPointLightGlueRunsThePipeline) {
  const std::string dir = CAIRN_SL_TEST_MODELS_DIR;
  if (!std::ifstream(dir + "/superpoint_end2end.onnx")) {
    CAIRN_SKIP_OR_FAIL() << "no superpoint_lightglue test models: " << CAIRN_SL_TEST_MODELS_REASON;
  }
  const SystemOptions options = LoadConfig(
      "superpoint_lightglue",
      Config("superpoint_lightglue", "extractor_model: " + dir + "/superpoint_end2end.onnx",
             "matcher_model: " + dir + "/lightglue_random.onnx"));
  ASSERT_EQ(options.tracker.features, "superpoint_lightglue");
  int features = 0;
  TrackedFrames(options, &features);  // random weights: tracking quality is not checked
  EXPECT_GT(features, 0);
}

TEST(FeatureSwitch, AlikeTracksEveryFrame) {
  const std::string model = std::string(CAIRN_ALIKE_MODELS_DIR) + "/alike-t.onnx";
  if (!std::ifstream(model))
    CAIRN_SKIP_OR_FAIL() << "no ALIKE model: " << CAIRN_ALIKE_MODELS_REASON;
  const SystemOptions options =
      LoadConfig("alike", Config("alike", "model: " + model + ", max_keypoints: 500", ""));
  ASSERT_EQ(options.tracker.features, "alike");
  int features = 0;
  EXPECT_EQ(TrackedFrames(options, &features), static_cast<int>(Sequence().times.size()));
  EXPECT_GT(features, 200);
}

// SL-SLAM's frame-to-frame tracking through the plugin Matcher (ALIKE's mutual nearest
// neighbours) instead of the projection search, also chosen only by configuration.
TEST(FeatureSwitch, AlikeFrameToFrameMatcherTracksEveryFrame) {
  const std::string model = std::string(CAIRN_ALIKE_MODELS_DIR) + "/alike-t.onnx";
  if (!std::ifstream(model))
    CAIRN_SKIP_OR_FAIL() << "no ALIKE model: " << CAIRN_ALIKE_MODELS_REASON;
  std::string yaml = Config("alike", "model: " + model + ", max_keypoints: 500", "");
  yaml.insert(yaml.find("smoother:"), "  frame_matching: matcher\n");
  const SystemOptions options = LoadConfig("alike_matcher", yaml);
  ASSERT_EQ(options.tracker.frame_matching, frontend::FrameMatching::kMatcher);
  int features = 0;
  EXPECT_EQ(TrackedFrames(options, &features), static_cast<int>(Sequence().times.size()));
  EXPECT_GT(features, 200);
}

}  // namespace
}  // namespace cairn::system
