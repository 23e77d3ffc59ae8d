// Tracker on a short rendered stereo sequence with known poses (no back-end): initialised at the
// true first pose, it recovers every later pose from its local map; the keyframe decision follows
// min/max_frames_between_keyframes (the eager rule) or makes fewer keyframes (ORB-SLAM's rule);
// keyframe updates carry the map content; the extractor gets the last frame's inlier count.
#include "cairn/frontend/tracker.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "recording_plugins.h"
#include "system/rendered_sequence.h"

namespace cairn::frontend {
namespace {

const test::RenderedSequence& Sequence() {
  static const test::RenderedSequence seq = test::RenderSequence(1.0, 20.0, 0.5, false);
  return seq;
}

TrackerOptions StereoOptions() {
  TrackerOptions o;
  o.mode = SensorMode::kStereo;
  o.extractor_options.Set("num_features", 500);
  o.initial_world_from_body = Sequence().ground_truth[0].world_from_body;
  return o;
}

struct TrackedRun {
  std::vector<FrameResult> results;
  std::vector<KeyframeUpdate> updates;
};

TrackedRun TrackAll(Tracker* tracker) {
  const test::RenderedSequence& seq = Sequence();
  TrackedRun run;
  tracker->SetKeyframeSink([&run](KeyframeUpdate u) { run.updates.push_back(std::move(u)); });
  for (std::size_t k = 0; k < seq.times.size(); ++k) {
    run.results.push_back(tracker->Track(seq.times[k], seq.images[k]));
  }
  return run;
}

// Initialised at the true first pose, without a back-end: every pose is recovered from the local
// map within a few centimetres (half-resolution images; no window optimisation corrects the
// landmarks of later keyframes).
TEST(TrackerTest, RecoversTheKnownPosesFromItsLocalMap) {
  const test::RenderedSequence& seq = Sequence();
  Tracker tracker(StereoOptions(), seq.rig, BuiltinPlugins());
  const TrackedRun run = TrackAll(&tracker);
  double worst_t = 0.0, worst_r = 0.0;
  for (std::size_t k = 0; k < run.results.size(); ++k) {
    const FrameResult& r = run.results[k];
    ASSERT_EQ(r.state, TrackingState::kOk) << "frame " << k;
    ASSERT_TRUE(r.has_pose);
    const factors::SE3d error = seq.ground_truth[k].world_from_body.Inverse() * r.world_from_body;
    worst_t = std::max(worst_t, error.translation().norm());
    worst_r = std::max(worst_r, error.rotation().Log().norm() * 180.0 / M_PI);
    if (k > 0) {
      EXPECT_GE(r.num_inliers, 50) << "frame " << k;
    }
  }
  const double path = (seq.ground_truth.back().world_from_body.translation() -
                       seq.ground_truth.front().world_from_body.translation())
                          .norm();
  std::printf("tracker alone over %zu frames (%.2f m): worst error %.4f m, %.3f deg\n",
              run.results.size(), path, worst_t, worst_r);
  EXPECT_GT(path, 0.2);  // the camera really moves
  EXPECT_LT(worst_t, 0.045);
  EXPECT_LT(worst_r, 0.6);
  EXPECT_TRUE(run.results[0].is_keyframe);
  EXPECT_EQ(run.results[0].reference_keyframe, 0);
}

TEST(TrackerTest, KeyframesFollowTheFrameInterval) {
  const test::RenderedSequence& seq = Sequence();
  TrackerOptions o = StereoOptions();
  o.min_frames_between_keyframes = 4;
  o.max_frames_between_keyframes = 4;
  Tracker tracker(o, seq.rig, BuiltinPlugins());
  const TrackedRun run = TrackAll(&tracker);
  int keyframes = 0;
  for (std::size_t k = 0; k < run.results.size(); ++k) {
    EXPECT_EQ(run.results[k].is_keyframe, k % 4 == 0) << "frame " << k;
    keyframes += run.results[k].is_keyframe ? 1 : 0;
    // Frames after a keyframe refer to it.
    EXPECT_EQ(run.results[k].reference_keyframe, static_cast<backend::KeyframeId>(k / 4));
  }
  // One update per keyframe, ids in order; the first holds the initial landmarks, later ones
  // observe existing landmarks too.
  ASSERT_EQ(static_cast<int>(run.updates.size()), keyframes);
  for (std::size_t i = 0; i < run.updates.size(); ++i) {
    ASSERT_EQ(run.updates[i].keyframes.size(), 1u);
    EXPECT_EQ(run.updates[i].keyframes[0].id, static_cast<backend::KeyframeId>(i));
    if (i == 0) continue;
    EXPECT_GT(run.updates[i].keyframes[0].observations.size(),
              run.updates[i].landmarks.added.size());
  }
  EXPECT_GE(static_cast<int>(run.updates[0].landmarks.added.size()), o.min_init_points);
  EXPECT_EQ(run.updates[0].keyframes[0].observations.size(), run.updates[0].landmarks.added.size());
  EXPECT_LE(tracker.num_keyframes(), o.local_keyframes);
}

int CountKeyframes(const TrackedRun& run) {
  int n = 0;
  for (const FrameResult& r : run.results) {
    EXPECT_EQ(r.state, TrackingState::kOk);
    n += r.is_keyframe ? 1 : 0;
  }
  return n;
}

// ORB-SLAM's rule makes fewer keyframes than the eager rule on the same frames, and
// a busy mapper fewer still: then only the frame interval or weak tracking makes one.
TEST(TrackerTest, KeyframesNeedATrackingDropAndAnIdleMapper) {
  const test::RenderedSequence& seq = Sequence();
  TrackerOptions eager = StereoOptions();  // the default rule
  Tracker eager_tracker(eager, seq.rig, BuiltinPlugins());
  const int eager_keyframes = CountKeyframes(TrackAll(&eager_tracker));

  TrackerOptions o = StereoOptions();
  o.keyframe_rule = KeyframeRule::kOrbSlam;
  Tracker idle_tracker(o, seq.rig, BuiltinPlugins());
  const int idle_keyframes = CountKeyframes(TrackAll(&idle_tracker));

  o.max_frames_between_keyframes = 8;
  Tracker busy_tracker(o, seq.rig, BuiltinPlugins());
  busy_tracker.SetMapperIdleHook([] { return false; });
  const TrackedRun busy = TrackAll(&busy_tracker);
  const int busy_keyframes = CountKeyframes(busy);
  std::printf("keyframes over %zu frames: eager %d, idle mapper %d, busy mapper %d\n",
              seq.times.size(), eager_keyframes, idle_keyframes, busy_keyframes);
  EXPECT_LT(idle_keyframes, eager_keyframes);
  EXPECT_LE(busy_keyframes, idle_keyframes);
  EXPECT_GE(busy_keyframes, 2);  // the interval still makes keyframes
}

using test_support::RecordingPlugins;  // recording_plugins.h

TEST(TrackerTest, FeedsTheLastInlierCountToTheExtractor) {
  const test::RenderedSequence& seq = Sequence();
  RecordingPlugins plugins;
  TrackerOptions o = StereoOptions();
  o.features = "recording_orb";
  Tracker tracker(o, seq.rig, plugins.registry);
  const TrackedRun run = TrackAll(&tracker);
  ASSERT_EQ(plugins.counts->size(), run.results.size());
  EXPECT_EQ((*plugins.counts)[0], 0);
  for (std::size_t k = 1; k < run.results.size(); ++k) {
    EXPECT_EQ((*plugins.counts)[k], run.results[k - 1].num_inliers) << "frame " << k;
    EXPECT_GT((*plugins.counts)[k], 0);
  }
}

}  // namespace
}  // namespace cairn::frontend
