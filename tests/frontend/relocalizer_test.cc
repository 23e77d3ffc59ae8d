// Relocalizer on a map with a known answer: a rendered stereo sequence tracked from its true
// first pose (relocalization_map.h). A frame between keyframes is relocalised within 5 cm and
// 2 degrees of its true pose; a frame of an unseen place (the same room with other textures) and
// an all-black frame are not; bad arguments are rejected by name.
#include "cairn/frontend/relocalizer.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cairn/frontend/frame_builder.h"
#include "cairn/sim/renderer.h"
#include "cairn/sim/world.h"
#include "frontend/relocalization_map.h"

namespace cairn::frontend {
namespace {

const test::RenderedSequence& Sequence() {
  static const test::RenderedSequence seq = test::RenderSequence(2.0, 20.0, 0.5, false);
  return seq;
}

// The map of the whole sequence (built once per test process).
const test::RelocalizationMap& Map() {
  static const std::unique_ptr<test::RelocalizationMap> map =
      test::BuildRelocalizationMap(Sequence(), test::RelocalizationTrackerOptions(Sequence()));
  return *map;
}

class RelocalizerTest : public ::testing::Test {
 protected:
  RelocalizerTest()
      : builder_(ToFrameBuilderOptions(Map().tracker_options), Sequence().rig, BuiltinPlugins()),
        matcher_(BuiltinPlugins().CreateMatcher("orb", {})),
        relocalizer_(WithTrackerMeasurements(RelocalizationOptions(), Map().tracker_options),
                     Map().tracker->tracking_rig(), Map().recognizer.get(), &Map().features,
                     &Map().map(), matcher_.get()) {}

  Frame BuildFrame(double timestamp, const std::vector<cv::Mat>& images) {
    Frame frame = builder_.Build(timestamp, images, cv::Mat());
    builder_.CompleteStereo(&frame);
    return frame;
  }

  FrameBuilder builder_;
  std::unique_ptr<Matcher> matcher_;
  Relocalizer relocalizer_;
};

TEST_F(RelocalizerTest, RelocalisesFramesBetweenKeyframesAtTheirTruePose) {
  const test::RenderedSequence& seq = Sequence();
  ASSERT_GE(Map().map().num_keyframes(), 3);
  int tried = 0;
  for (std::size_t start = 3; start < seq.times.size(); start += 6) {
    std::size_t k = start;  // the first frame from `start` on that is not a keyframe
    while (k < seq.times.size() && Map().keyframe_frames.count(static_cast<std::int64_t>(k))) ++k;
    if (k >= seq.times.size()) break;
    ++tried;
    const Frame frame = BuildFrame(seq.times[k], seq.images[k]);
    RelocalizationSummary summary;
    const std::optional<RelocalizationResult> r = relocalizer_.Relocalize(frame, &summary);
    ASSERT_TRUE(r.has_value()) << "frame " << k << ": " << summary.BriefReport();
    const factors::SE3d error = seq.ground_truth[k].world_from_body.Inverse() * r->world_from_body;
    std::printf("frame %zu: %s; off by %.4f m, %.3f deg\n", k, summary.BriefReport().c_str(),
                error.translation().norm(), error.rotation().Log().norm() * 180.0 / M_PI);
    EXPECT_LT(error.translation().norm(), 0.05) << "frame " << k;
    EXPECT_LT(error.rotation().Log().norm() * 180.0 / M_PI, 2.0) << "frame " << k;
    EXPECT_GE(static_cast<int>(r->associations.size()), 50);
    EXPECT_EQ(summary.keyframe_id, r->keyframe_id);
    ASSERT_FALSE(r->keyframes.empty());
    EXPECT_EQ(r->keyframes.back().id, r->keyframe_id);  // the candidate comes last
    // Every association names a feature of the frame and a landmark of the Map, once.
    std::set<backend::LandmarkId> ids;
    auto lock = Map().map().ReadLock();
    for (const auto& [feature, id] : r->associations) {
      EXPECT_GE(feature, 0);
      EXPECT_LT(feature, frame.num_features());
      EXPECT_TRUE(Map().map().HasLandmark(id));
      EXPECT_TRUE(ids.insert(id).second);
    }
  }
  EXPECT_GE(tried, 3);
}

TEST_F(RelocalizerTest, IsDeterministic) {
  const test::RenderedSequence& seq = Sequence();
  const Frame frame = BuildFrame(seq.times[21], seq.images[21]);
  const std::optional<RelocalizationResult> a = relocalizer_.Relocalize(frame);
  const std::optional<RelocalizationResult> b = relocalizer_.Relocalize(frame);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->keyframe_id, b->keyframe_id);
  EXPECT_EQ(a->associations, b->associations);
  EXPECT_EQ(a->world_from_body.translation(), b->world_from_body.translation());
}

TEST_F(RelocalizerTest, RejectsAnUnseenPlace) {
  // The same room and pose, other textures: nothing the map has seen.
  const test::RenderedSequence& seq = Sequence();
  const sim::World world = sim::DefaultWorld(5);
  const sim::Renderer renderer(world, sim::RenderOptions());
  const std::size_t k = 20;
  std::vector<cv::Mat> images;
  images.reserve(seq.rig.num_cameras());
  for (int c = 0; c < seq.rig.num_cameras(); ++c) {
    images.push_back(renderer
                         .Render(seq.rig.camera(c),
                                 seq.ground_truth[k].world_from_body * seq.rig.body_from_cam(c),
                                 seq.times[k])
                         .image);
  }
  const Frame frame = BuildFrame(seq.times[k], images);
  ASSERT_GT(frame.num_features(), 100);
  RelocalizationSummary summary;
  EXPECT_FALSE(relocalizer_.Relocalize(frame, &summary).has_value()) << summary.BriefReport();
  std::printf("unseen place: %s\n", summary.BriefReport().c_str());
  EXPECT_FALSE(summary.success);
  EXPECT_EQ(summary.keyframe_id, -1);
}

TEST_F(RelocalizerTest, AllBlackFrameHasNoCandidate) {
  const test::RenderedSequence& seq = Sequence();
  std::vector<cv::Mat> black;
  for (const cv::Mat& image : seq.images[10])
    black.push_back(cv::Mat::zeros(image.size(), image.type()));
  const Frame frame = BuildFrame(seq.times[10], black);
  EXPECT_EQ(frame.num_features(), 0);
  RelocalizationSummary summary;
  EXPECT_FALSE(relocalizer_.Relocalize(frame, &summary).has_value());
  EXPECT_EQ(summary.num_candidates, 0);
  EXPECT_EQ(summary.candidates_tried, 0);
  EXPECT_FALSE(relocalizer_.Relocalize(Frame()).has_value());  // no feature set at all
}

TEST(RelocalizerOptionsTest, BadOptionsAndArgumentsAreRejectedByName) {
  RelocalizationOptions o;
  o.min_inliers = 5;
  EXPECT_THAT([&] { o.Check(); }, testing::ThrowsMessage<std::invalid_argument>(
                                      testing::HasSubstr("relocalization.min_inliers")));
  o = RelocalizationOptions();
  o.ransac_pixel_error = 0.0;
  EXPECT_THAT([&] { o.Check(); }, testing::ThrowsMessage<std::invalid_argument>(
                                      testing::HasSubstr("relocalization.ransac_pixel_error")));
  const factors::CameraRig& rig = Sequence().rig;
  KeyframeFeatureStore features;
  backend::Map map;
  EXPECT_THAT(
      [&] { Relocalizer(RelocalizationOptions(), rig, nullptr, &features, &map, nullptr); },
      testing::ThrowsMessage<std::invalid_argument>(testing::HasSubstr("must not be null")));
}

}  // namespace
}  // namespace cairn::frontend
