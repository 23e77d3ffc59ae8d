// Relocalisation through the System on a rendered sequence (full resolution: at half resolution
// the map itself is off by up to 5 cm) with a blackout: 2 s of all-black
// frames while the camera moves >= 0.5 m. Tracking is lost during the blackout and relocalised in
// the existing map within 5 frames after the light returns, within 5 cm and 2 degrees of the
// ground truth, with no new origin (stereo / RGB-D: the run starts at the true first pose, and
// the whole tracked trajectory, unaligned, stays within 0.03 m ATE). Mono: frames stay lost
// instead of restarting at the origin, and the map keeps its scale (the Sim(3) alignment of the
// frames before the blackout fits those after it).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/eval/alignment.h"
#include "cairn/eval/metrics.h"
#include "cairn/frontend/registry.h"
#include "cairn/plugins/bow/vocabulary_io.h"
#include "cairn/plugins/bow/vocabulary_training.h"
#include "cairn/system/system.h"
#include "system/rendered_sequence.h"

namespace cairn::system {
namespace {

constexpr double kRate = 20.0;
constexpr int kFirstBlack = 40;  // frames [kFirstBlack, kLastBlack) are black: 2 s
constexpr int kLastBlack = 80;
constexpr int kMaxFramesToRelocalise = 5;

const test::RenderedSequence& Sequence() {
  static const test::RenderedSequence seq = test::RenderSequence(5.0, kRate, 1.0, true);
  return seq;
}

// A k = 10, L = 5 ORB vocabulary trained on every 4th left image (the place recognizer's file).
const std::string& VocabularyFile() {
  static const std::string path = [] {
    auto extractor = frontend::CreateFeatureExtractor("orb", {{"num_features", "500"}});
    std::vector<cv::Mat> training;
    for (std::size_t k = 0; k < Sequence().images.size(); k += 4) {
      training.push_back(extractor->Extract(Sequence().images[k][0]).descriptors);
    }
    plugins::bow::VocabularyTrainingOptions options;
    options.levels = 5;
    const plugins::bow::Vocabulary vocabulary = plugins::bow::TrainVocabulary(
        training, {frontend::DescriptorMetric::kHamming, 32, "orb"}, options);
    std::string file = testing::TempDir() + "cairn_relocalization_vocabulary.cvoc";
    const std::string bytes = plugins::bow::SerializeVocabulary(vocabulary);
    std::ofstream(file, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
    return file;
  }();
  return path;
}

SystemOptions BlackoutOptions(frontend::SensorMode mode) {
  SystemOptions o;
  o.deterministic = true;
  o.tracker.mode = mode;
  o.tracker.extractor_options.Set("num_features", 500);
  o.tracker.initial_world_from_body = Sequence().ground_truth[0].world_from_body;
  o.smoother.window_size = 6;
  o.place_recognition.plugin = "bow";
  o.place_recognition.options.Set("vocabulary", VocabularyFile());
  o.place_recognition.options.Set("direct_index_level", 1);
  return o;
}

struct BlackoutRun {
  std::vector<frontend::FrameResult> results;
  io::Trajectory tracked;  // the System's trajectory at the frames tracked OK
  int relocalizations = 0;
};

BlackoutRun RunWithBlackout(frontend::SensorMode mode) {
  const test::RenderedSequence& seq = Sequence();
  factors::CameraRig rig = seq.rig;
  if (mode != frontend::SensorMode::kStereo) {
    rig = factors::CameraRig();
    rig.AddCamera(seq.rig.name(0), seq.rig.camera(0), seq.rig.body_from_cam(0));
  }
  System slam(BlackoutOptions(mode), rig);
  BlackoutRun run;
  for (std::size_t k = 0; k < seq.times.size(); ++k) {
    const bool black = static_cast<int>(k) >= kFirstBlack && static_cast<int>(k) < kLastBlack;
    std::vector<cv::Mat> images;
    for (const cv::Mat& image : seq.images[k]) {
      images.push_back(black ? cv::Mat::zeros(image.size(), image.type()) : image);
    }
    switch (mode) {
      case frontend::SensorMode::kStereo:
        run.results.push_back(slam.TrackStereo(seq.times[k], images[0], images[1]));
        break;
      case frontend::SensorMode::kRgbd:
        run.results.push_back(slam.TrackRgbd(seq.times[k], images[0], seq.depths[k]));
        break;
      case frontend::SensorMode::kMono:
        run.results.push_back(slam.TrackMono(seq.times[k], images[0]));
        break;
    }
    run.relocalizations += run.results.back().relocalized ? 1 : 0;
  }
  slam.Shutdown();
  EXPECT_EQ(slam.tracker().num_relocalizations(), run.relocalizations);
  std::size_t k = 0;
  for (const io::StampedPose& p : slam.Trajectory()) {
    while (k < run.results.size() && run.results[k].timestamp != p.timestamp) ++k;
    if (k < run.results.size() && run.results[k].state == frontend::TrackingState::kOk) {
      run.tracked.push_back(p);
    }
  }
  return run;
}

// The first frame relocalised after the blackout, or -1.
int FirstRelocalised(const BlackoutRun& run) {
  for (int k = kLastBlack; k < static_cast<int>(run.results.size()); ++k) {
    if (run.results[k].relocalized) return k;
  }
  return -1;
}

// Checks shared by every mode: lost in the dark, relocalised soon after, tracked to the end.
void ExpectLostThenRelocalised(const BlackoutRun& run, int* relocalised) {
  const test::RenderedSequence& seq = Sequence();
  const double moved = (seq.ground_truth[kLastBlack].world_from_body.translation() -
                        seq.ground_truth[kFirstBlack].world_from_body.translation())
                           .norm();
  std::printf("the camera moves %.2f m during the blackout\n", moved);
  ASSERT_GE(moved, 0.5);
  for (int k = kFirstBlack; k < kLastBlack; ++k) {
    ASSERT_EQ(run.results[k].state, frontend::TrackingState::kLost) << "frame " << k;
  }
  *relocalised = FirstRelocalised(run);
  ASSERT_GE(*relocalised, kLastBlack);
  std::printf("relocalised at frame %d (%d after the light returns), %d relocalisations\n",
              *relocalised, *relocalised - kLastBlack, run.relocalizations);
  EXPECT_LT(*relocalised - kLastBlack, kMaxFramesToRelocalise);
  for (int k = *relocalised; k < static_cast<int>(run.results.size()); ++k) {
    EXPECT_EQ(run.results[k].state, frontend::TrackingState::kOk) << "frame " << k;
  }
}

// Metric modes: the run starts at the true first pose, so poses compare without alignment.
void ExpectMetricRelocalisation(frontend::SensorMode mode) {
  const test::RenderedSequence& seq = Sequence();
  const BlackoutRun run = RunWithBlackout(mode);
  int k = -1;
  ASSERT_NO_FATAL_FAILURE(ExpectLostThenRelocalised(run, &k));
  const factors::SE3d error =
      seq.ground_truth[k].world_from_body.Inverse() * run.results[k].world_from_body;
  const double error_m = error.translation().norm();
  const double error_deg = error.rotation().Log().norm() * 180.0 / M_PI;
  eval::ApeOptions unaligned;
  unaligned.alignment.type = eval::AlignmentType::kNone;
  const double ate = eval::ComputeApe(seq.ground_truth, run.tracked, unaligned).statistics.rmse;
  std::printf(
      "%s: relocalised pose off by %.4f m, %.3f deg; ATE (no alignment) %.4f m over %zu "
      "tracked frames\n",
      frontend::ToString(mode), error_m, error_deg, ate, run.tracked.size());
  EXPECT_LT(error_m, 0.05);
  EXPECT_LT(error_deg, 2.0);
  EXPECT_LE(ate, 0.03);  // no new origin: the same frame before and after
  EXPECT_EQ(run.tracked.size(), seq.times.size() - (kLastBlack - kFirstBlack) - (k - kLastBlack));
}

TEST(RelocalizationSystemTest, StereoRelocalisesAfterABlackout) {
  ExpectMetricRelocalisation(frontend::SensorMode::kStereo);
}

TEST(RelocalizationSystemTest, RgbdRelocalisesAfterABlackout) {
  ExpectMetricRelocalisation(frontend::SensorMode::kRgbd);
}

// Mono: no restart at the origin while lost; the Sim(3) alignment of the frames tracked before
// the blackout (map units -> metres) places the relocalised frame within 5 cm and 2 degrees and
// fits the whole run (the map keeps its scale).
TEST(RelocalizationSystemTest, MonoRelocalisesAfterABlackoutAndKeepsItsScale) {
  const test::RenderedSequence& seq = Sequence();
  const BlackoutRun run = RunWithBlackout(frontend::SensorMode::kMono);
  int k = -1;
  ASSERT_NO_FATAL_FAILURE(ExpectLostThenRelocalised(run, &k));
  const factors::SE3d offset = frontend::TrackedBodyOffset(frontend::SensorMode::kMono, seq.rig);
  std::vector<factors::SE3d> truth_before, estimate_before;
  for (const io::StampedPose& p : run.tracked) {
    if (p.timestamp >= seq.times[kFirstBlack]) break;
    const auto it =
        std::find_if(seq.ground_truth.begin(), seq.ground_truth.end(),
                     [&](const io::StampedPose& g) { return g.timestamp == p.timestamp; });
    truth_before.push_back(it->world_from_body * offset);
    estimate_before.push_back(p.world_from_body);
  }
  ASSERT_GE(truth_before.size(), 10u);
  eval::AlignmentOptions sim3;
  sim3.type = eval::AlignmentType::kSim3;
  const eval::Similarity S = eval::ComputeAlignment(truth_before, estimate_before, sim3);
  const factors::SE3d aligned = eval::ApplyAlignment(S, {run.results[k].world_from_body})[0];
  const factors::SE3d error = (seq.ground_truth[k].world_from_body * offset).Inverse() * aligned;
  io::Trajectory truth = seq.ground_truth;
  for (io::StampedPose& p : truth) p.world_from_body = p.world_from_body * offset;
  eval::ApeOptions ape;
  ape.alignment = sim3;
  const double ate = eval::ComputeApe(truth, run.tracked, ape).statistics.rmse;
  std::printf(
      "mono: relocalised pose off by %.4f m, %.3f deg (before-blackout Sim(3)); whole-run "
      "ATE %.4f m (Sim(3)) over %zu frames\n",
      error.translation().norm(), error.rotation().Log().norm() * 180.0 / M_PI, ate,
      run.tracked.size());
  EXPECT_LT(error.translation().norm(), 0.05);
  EXPECT_LT(error.rotation().Log().norm() * 180.0 / M_PI, 2.0);
  EXPECT_LT(ate, 0.03);
}

// Loop closing through the System, in both modes (real-time: the loop-closer thread, the
// correction on the mapping thread, the global BA in its own thread): the sequence forward, then
// backward over the same path (the frames in reverse order, timestamps going on), without map
// reuse and with a short local map, so the way back builds landmarks of its own and meets the
// way out again only through place recognition. Every accepted loop must agree with the ground
// truth (relative pose within 0.2 m and 5 degrees), and the global BA must have run.
TEST(LoopClosingTest, OutAndBackIsClosedInBothModes) {
  const test::RenderedSequence& seq = Sequence();
  const std::size_t n = seq.times.size();
  const double dt = seq.times[1] - seq.times[0];
  for (bool deterministic : {true, false}) {
    SystemOptions o = BlackoutOptions(frontend::SensorMode::kStereo);
    o.deterministic = deterministic;
    o.tracker.map_reuse_keyframes = 0;
    o.tracker.local_keyframes = 3;
    o.loop_closing.min_map_keyframes = 5;
    o.loop_closing.min_keyframe_gap = 5;
    System slam(o, seq.rig);
    std::vector<std::pair<double, factors::SE3d>> truth;  // time -> world_from_body
    for (std::size_t k = 0; k < 2 * n; ++k) {
      const std::size_t frame = k < n ? k : 2 * n - 1 - k;
      const double t = seq.times[0] + static_cast<double>(k) * dt;
      truth.emplace_back(t, seq.ground_truth[frame].world_from_body);
      slam.TrackStereo(t, seq.images[frame][0], seq.images[frame][1]);
    }
    slam.Shutdown();
    auto truth_at = [&](double t) {
      return std::min_element(truth.begin(), truth.end(),
                              [t](const auto& a, const auto& b) {
                                return std::abs(a.first - t) < std::abs(b.first - t);
                              })
          ->second;
    };
    const std::vector<LoopRecord> loops = slam.Loops();
    ASSERT_GE(loops.size(), 1u) << "deterministic " << deterministic;
    for (const LoopRecord& r : loops) {
      const factors::SE3d gt =
          truth_at(r.event.match_timestamp).Inverse() * truth_at(r.event.timestamp);
      const factors::Sim3d& m = r.event.match_S_query;
      std::printf("%s: loop %lld -> %lld, %d projection matches, off by %.3f m, %.2f deg\n",
                  deterministic ? "deterministic" : "real-time",
                  static_cast<long long>(r.event.query), static_cast<long long>(r.event.match),
                  r.event.loop_matches, (m.translation() - gt.translation()).norm(),
                  (gt.rotation().Inverse() * m.rotation()).Log().norm() * 180.0 / M_PI);
      EXPECT_LT((m.translation() - gt.translation()).norm(), 0.2);
      EXPECT_LT((gt.rotation().Inverse() * m.rotation()).Log().norm() * 180.0 / M_PI, 5.0);
    }
    EXPECT_TRUE(loops.back().global_ba_run) << "deterministic " << deterministic;
    EXPECT_EQ(slam.LoopSummary().accepted, static_cast<int>(loops.size()));
    auto lock = slam.map().ReadLock();
    EXPECT_NO_THROW(slam.map().Check());
  }
}

}  // namespace
}  // namespace cairn::system
