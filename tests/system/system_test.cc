// System on short rendered sequences: stereo and RGB-D track every frame with a small ATE, the
// deterministic mode is bit-identical run to run, the real-time mode agrees, bad configurations
// and inputs give clear errors.
#include "cairn/system/system.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/eval/metrics.h"
#include "system/rendered_sequence.h"

namespace cairn::system {
namespace {

SystemOptions FastOptions(frontend::SensorMode mode, bool deterministic) {
  SystemOptions o;
  o.deterministic = deterministic;
  o.tracker.mode = mode;
  o.tracker.extractor_options.Set("num_features", 500);
  o.smoother.window_size = 6;
  return o;
}

const test::RenderedSequence& StereoSequence() {
  static const test::RenderedSequence seq = test::RenderSequence(2.0, 20.0, 0.5, true);
  return seq;
}

struct RunResult {
  io::Trajectory trajectory;
  int lost = 0;
  int keyframes = 0;
  int map_keyframes = 0;
  int keyframes_with_stereo = 0;  // Map keyframes with at least one stereo observation
};

RunResult RunSlam(const SystemOptions& options, const test::RenderedSequence& seq,
                  const frontend::PluginRegistry& plugins = frontend::BuiltinPlugins()) {
  factors::CameraRig rig = seq.rig;
  if (options.tracker.mode != frontend::SensorMode::kStereo) {
    factors::CameraRig mono;
    mono.AddCamera(rig.name(0), rig.camera(0), rig.body_from_cam(0));
    rig = mono;
  }
  System slam(options, rig, plugins);
  RunResult r;
  for (std::size_t k = 0; k < seq.times.size(); ++k) {
    frontend::FrameResult f;
    switch (options.tracker.mode) {
      case frontend::SensorMode::kStereo:
        f = slam.TrackStereo(seq.times[k], seq.images[k][0], seq.images[k][1]);
        break;
      case frontend::SensorMode::kRgbd:
        f = slam.TrackRgbd(seq.times[k], seq.images[k][0], seq.depths[k]);
        break;
      case frontend::SensorMode::kMono:
        f = slam.TrackMono(seq.times[k], seq.images[k][0]);
        break;
    }
    if (f.state != frontend::TrackingState::kOk) ++r.lost;
  }
  slam.Shutdown();
  r.trajectory = slam.Trajectory();
  r.keyframes = static_cast<int>(slam.KeyframeRecords().size());
  const auto lock = slam.map().ReadLock();
  for (backend::KeyframeId id : slam.map().KeyframeIds()) {
    ++r.map_keyframes;
    const auto& observations = slam.map().keyframe(id).observations;
    r.keyframes_with_stereo +=
        std::any_of(observations.begin(), observations.end(),
                    [](const backend::Observation& o) { return o.right_camera_index >= 0; });
  }
  return r;
}

double Ate(const io::Trajectory& gt, const io::Trajectory& est) {
  return eval::ComputeApe(gt, est).statistics.rmse;
}

TEST(SystemTest, StereoTracksEveryFrame) {
  const test::RenderedSequence& seq = StereoSequence();
  const RunResult r = RunSlam(FastOptions(frontend::SensorMode::kStereo, true), seq);
  EXPECT_EQ(r.lost, 0);
  ASSERT_EQ(r.trajectory.size(), seq.times.size());
  EXPECT_GE(r.keyframes, 2);
  const double ate = Ate(seq.ground_truth, r.trajectory);
  std::printf("stereo: %zu frames, %d keyframes, ATE %.4f m\n", seq.times.size(), r.keyframes, ate);
  EXPECT_LT(ate, 0.03);
}

// Mono: initialises from two views, then tracks; its body frame sits at the camera centre
// (Tracker::tracking_rig()), so the Sim(3)-aligned ATE is taken against the ground truth moved the
// same way. Half-resolution images and a 2 s sequence: the bound is loose (measured 0.021 m).
TEST(SystemTest, MonoInitialisesAndTracks) {
  const test::RenderedSequence& seq = StereoSequence();
  const RunResult r = RunSlam(FastOptions(frontend::SensorMode::kMono, true), seq);
  const int n = static_cast<int>(seq.times.size());
  // Frames before the two-view initialisation have no pose; none is lost after it.
  ASSERT_GE(static_cast<int>(r.trajectory.size()), n / 2);
  EXPECT_EQ(r.lost, n - static_cast<int>(r.trajectory.size()));
  io::Trajectory ground_truth = seq.ground_truth;
  const factors::SE3d offset = frontend::TrackedBodyOffset(frontend::SensorMode::kMono, seq.rig);
  for (io::StampedPose& p : ground_truth) p.world_from_body = p.world_from_body * offset;
  eval::ApeOptions ape;
  ape.alignment.type = eval::AlignmentType::kSim3;
  const double ate = eval::ComputeApe(ground_truth, r.trajectory, ape).statistics.rmse;
  std::printf("mono: %zu of %d frames with a pose, ATE %.4f m (Sim(3))\n", r.trajectory.size(), n,
              ate);
  EXPECT_LT(ate, 0.04);
}

TEST(SystemTest, RgbdTracksEveryFrame) {
  const test::RenderedSequence& seq = StereoSequence();
  const RunResult r = RunSlam(FastOptions(frontend::SensorMode::kRgbd, true), seq);
  EXPECT_EQ(r.lost, 0);
  ASSERT_EQ(r.trajectory.size(), seq.times.size());
  const double ate = Ate(seq.ground_truth, r.trajectory);
  std::printf("rgbd: ATE %.4f m\n", ate);
  EXPECT_LT(ate, 0.03);
}

// The built-in ORB plugin under the name "counting_orb", whose matcher counts its unguided calls
// (the tracker's projection search is guided; frame-to-frame matching with frame_matching =
// kMatcher and the last-keyframe fallback are not).
struct CountingOrb {
  std::shared_ptr<std::atomic<int>> unguided = std::make_shared<std::atomic<int>>(0);
  frontend::PluginRegistry registry;

  class Matcher : public frontend::Matcher {
   public:
    Matcher(std::unique_ptr<frontend::Matcher> inner, std::shared_ptr<std::atomic<int>> unguided)
        : inner_(std::move(inner)), unguided_(std::move(unguided)) {}
    std::vector<frontend::FeatureMatch> Match(
        const frontend::FeatureSet& a, const frontend::FeatureSet& b,
        const frontend::MatchOptions& options = frontend::MatchOptions()) override {
      if (!options.guided()) ++*unguided_;
      return inner_->Match(a, b, options);
    }
    std::string name() const override { return "counting_orb"; }

   private:
    std::unique_ptr<frontend::Matcher> inner_;
    std::shared_ptr<std::atomic<int>> unguided_;
  };

  CountingOrb() {
    registry.RegisterFeatureExtractor("counting_orb", [](const frontend::PluginOptions& o) {
      return frontend::BuiltinPlugins().CreateFeatureExtractor("orb", o);
    });
    auto counter = unguided;
    registry.RegisterMatcher("counting_orb", [counter](const frontend::PluginOptions& o) {
      return std::unique_ptr<frontend::Matcher>(
          new Matcher(frontend::BuiltinPlugins().CreateMatcher("orb", o), counter));
    });
  }
};

// frame_matching: matcher (SL-SLAM's frame-to-frame matching through the plugin Matcher instead
// of the constant-velocity projection search): every frame tracked, the same ATE bound, and the
// unguided matcher really runs on every tracked frame (projection mode: only on fallbacks).
TEST(SystemTest, StereoFrameToFrameMatcherTracksEveryFrame) {
  const test::RenderedSequence& seq = StereoSequence();
  const int n = static_cast<int>(seq.times.size());
  SystemOptions o = FastOptions(frontend::SensorMode::kStereo, true);
  o.tracker.features = "counting_orb";
  CountingOrb projection_plugins;
  const RunResult projection = RunSlam(o, seq, projection_plugins.registry);
  o.tracker.frame_matching = frontend::FrameMatching::kMatcher;
  CountingOrb matcher_plugins;
  const RunResult r = RunSlam(o, seq, matcher_plugins.registry);
  EXPECT_EQ(r.lost, 0);
  ASSERT_EQ(r.trajectory.size(), seq.times.size());
  const double ate = Ate(seq.ground_truth, r.trajectory);
  std::printf(
      "stereo, frame matching by the matcher: ATE %.4f m, unguided matches %d (projection "
      "mode: %d) over %d frames\n",
      ate, matcher_plugins.unguided->load(), projection_plugins.unguided->load(), n);
  EXPECT_LT(ate, 0.03);
  EXPECT_GE(matcher_plugins.unguided->load(), n - 1);
  EXPECT_LT(projection_plugins.unguided->load(), n / 2);
}

// The built-in ORB plugin under the name "counting_orb", whose extractor counts its calls.
struct CountingExtractorOrb {
  std::shared_ptr<std::atomic<int>> extractions = std::make_shared<std::atomic<int>>(0);
  frontend::PluginRegistry registry;

  class Extractor : public frontend::FeatureExtractor {
   public:
    Extractor(std::unique_ptr<frontend::FeatureExtractor> inner,
              std::shared_ptr<std::atomic<int>> extractions)
        : inner_(std::move(inner)), extractions_(std::move(extractions)) {}
    frontend::FeatureSet Extract(const cv::Mat& gray, const cv::Mat& mask) override {
      ++*extractions_;
      return inner_->Extract(gray, mask);
    }
    std::string name() const override { return "counting_orb"; }

   private:
    std::unique_ptr<frontend::FeatureExtractor> inner_;
    std::shared_ptr<std::atomic<int>> extractions_;
  };

  CountingExtractorOrb() {
    auto counter = extractions;
    registry.RegisterFeatureExtractor("counting_orb", [counter](const frontend::PluginOptions& o) {
      return std::unique_ptr<frontend::FeatureExtractor>(
          new Extractor(frontend::BuiltinPlugins().CreateFeatureExtractor("orb", o), counter));
    });
    registry.RegisterMatcher("counting_orb", [](const frontend::PluginOptions& o) {
      return frontend::BuiltinPlugins().CreateMatcher("orb", o);
    });
  }
};

// Deferred stereo matching (the default): the right image is extracted only where depth is
// needed (initialisation, the close-point keyframe test, keyframes), and every keyframe still
// carries stereo observations; stereo_every_frame extracts both images of every frame. Both
// track every frame within the stereo ATE bound.
TEST(SystemTest, StereoMatchingIsDeferredToWhereDepthIsNeeded) {
  const test::RenderedSequence& seq = StereoSequence();
  const int n = static_cast<int>(seq.times.size());
  SystemOptions o = FastOptions(frontend::SensorMode::kStereo, true);
  o.tracker.features = "counting_orb";
  ASSERT_FALSE(o.tracker.stereo_every_frame);
  CountingExtractorOrb deferred_plugins;
  const RunResult deferred = RunSlam(o, seq, deferred_plugins.registry);
  o.tracker.stereo_every_frame = true;
  CountingExtractorOrb every_plugins;
  const RunResult every = RunSlam(o, seq, every_plugins.registry);
  const double ate_deferred = Ate(seq.ground_truth, deferred.trajectory);
  const double ate_every = Ate(seq.ground_truth, every.trajectory);
  std::printf(
      "stereo, deferred matching: %d extractions, %d keyframes, ATE %.4f m; every frame: %d "
      "extractions, ATE %.4f m (%d frames)\n",
      deferred_plugins.extractions->load(), deferred.keyframes, ate_deferred,
      every_plugins.extractions->load(), ate_every, n);
  for (const RunResult* r : {&deferred, &every}) {
    EXPECT_EQ(r->lost, 0);
    ASSERT_EQ(r->trajectory.size(), seq.times.size());
    EXPECT_GE(r->map_keyframes, 2);
    EXPECT_EQ(r->keyframes_with_stereo, r->map_keyframes);
  }
  EXPECT_LT(ate_deferred, 0.03);
  EXPECT_LT(ate_every, 0.03);
  EXPECT_EQ(every_plugins.extractions->load(), 2 * n);
  // Left images, plus the right images of keyframes and close-point tests.
  EXPECT_GE(deferred_plugins.extractions->load(), n + deferred.keyframes);
  EXPECT_LT(deferred_plugins.extractions->load(), 2 * n - n / 4);
}

TEST(SystemTest, FrameMatchingConfig) {
  const std::string path = ::testing::TempDir() + "/cairn_system_frame_matching.yaml";
  std::ofstream(path) << "tracker:\n  frame_matching: matcher\n";
  EXPECT_EQ(LoadSystemOptions(path).tracker.frame_matching, frontend::FrameMatching::kMatcher);
  std::ofstream(path) << "tracker:\n  frame_matching: lightglue\n";
  try {
    LoadSystemOptions(path);
    FAIL() << "expected io::ParseError";
  } catch (const io::ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("frame_matching"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
  EXPECT_EQ(SystemOptions().tracker.frame_matching, frontend::FrameMatching::kProjection);
  EXPECT_STREQ(frontend::ToString(frontend::FrameMatching::kMatcher), "matcher");
}

// Runs the deterministic system in a forked child writing the trajectory as exact hex floats to
// `path`; returns the child's pid.
pid_t DeterministicRunInChild(const test::RenderedSequence& seq, const char* path) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  RunResult r;
  try {
    r = RunSlam(FastOptions(frontend::SensorMode::kStereo, true), seq);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "child run failed: %s\n", e.what());
    _exit(1);
  }
  FILE* f = std::fopen(path, "w");
  for (const io::StampedPose& p : r.trajectory) {
    double d[7];
    p.world_from_body.ToData(d);
    std::fprintf(f, "%a", p.timestamp);
    for (double x : d) std::fprintf(f, " %a", x);
    std::fprintf(f, "\n");
  }
  std::fclose(f);
  _exit(0);
}

std::string ReadAndRemove(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::remove(path.c_str());
  return text.str();
}

// Two runs of the deterministic mode as two invocations of `cairn run --deterministic` would
// make them: two processes started from the same state (forked children of this one, both forked
// before either runs, so their memory layouts are the same).
TEST(SystemTest, DeterministicModeIsBitIdentical) {
  const test::RenderedSequence& seq = StereoSequence();
  const std::string base = ::testing::TempDir() + "/cairn_det_" + std::to_string(getpid());
  const std::string path_a = base + "_a.txt", path_b = base + "_b.txt";
  const pid_t a = DeterministicRunInChild(seq, path_a.c_str());
  const pid_t b = DeterministicRunInChild(seq, path_b.c_str());
  int status_a = 0, status_b = 0;
  waitpid(a, &status_a, 0);
  waitpid(b, &status_b, 0);
  ASSERT_TRUE(WIFEXITED(status_a) && WEXITSTATUS(status_a) == 0) << "status " << status_a;
  ASSERT_TRUE(WIFEXITED(status_b) && WEXITSTATUS(status_b) == 0);
  const std::string text_a = ReadAndRemove(path_a);
  const std::string text_b = ReadAndRemove(path_b);
  EXPECT_EQ(std::count(text_a.begin(), text_a.end(), '\n'), static_cast<long>(seq.times.size()));
  EXPECT_TRUE(text_a == text_b) << "the two deterministic runs differ";
}

// Two deterministic runs inside one process (different heap layouts): the back-end's elimination
// order follows insertion order, not addresses, so the trajectories are bit-identical too.
TEST(SystemTest, DeterministicModeIsBitIdenticalWithinOneProcess) {
  const test::RenderedSequence& seq = StereoSequence();
  const RunResult a = RunSlam(FastOptions(frontend::SensorMode::kStereo, true), seq);
  std::vector<std::unique_ptr<double[]>> heap_noise;  // shift the allocator's state
  heap_noise.reserve(1000);
  for (int i = 0; i < 1000; ++i) heap_noise.emplace_back(new double[1 + (i * 37) % 101]);
  const RunResult b = RunSlam(FastOptions(frontend::SensorMode::kStereo, true), seq);
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (std::size_t i = 0; i < a.trajectory.size(); ++i) {
    double da[7], db[7];
    a.trajectory[i].world_from_body.ToData(da);
    b.trajectory[i].world_from_body.ToData(db);
    for (int k = 0; k < 7; ++k) {  // bit-identical, not only equal (-0.0 != 0.0 here)
      std::uint64_t bits_a = 0, bits_b = 0;
      std::memcpy(&bits_a, &da[k], sizeof(double));
      std::memcpy(&bits_b, &db[k], sizeof(double));
      ASSERT_EQ(bits_a, bits_b) << "pose " << i << " differs in element " << k;
    }
  }
}

TEST(SystemTest, RealTimeModeTracks) {
  const test::RenderedSequence& seq = StereoSequence();
  const RunResult r = RunSlam(FastOptions(frontend::SensorMode::kStereo, false), seq);
  EXPECT_EQ(r.lost, 0);
  EXPECT_LT(Ate(seq.ground_truth, r.trajectory), 0.03);
}

// The loop-closer stage receives every keyframe the LocalMapper finished, in order, in both
// modes (real-time: through its own thread and queue, drained by Shutdown).
TEST(SystemTest, LoopCloserStageReceivesEveryFinishedKeyframe) {
  const test::RenderedSequence& seq = StereoSequence();
  for (bool deterministic : {true, false}) {
    SystemOptions o = FastOptions(frontend::SensorMode::kStereo, deterministic);
    o.queue_capacity = 1;
    o.loop_queue_capacity = 1;
    System slam(o, seq.rig);
    for (std::size_t k = 0; k < seq.times.size(); ++k) {
      slam.TrackStereo(seq.times[k], seq.images[k][0], seq.images[k][1]);
    }
    slam.Shutdown();
    std::vector<backend::KeyframeId> inserted;
    for (const KeyframeRecord& r : slam.KeyframeRecords()) inserted.push_back(r.id);
    EXPECT_GE(inserted.size(), 2u);
    EXPECT_EQ(slam.LoopCloserKeyframes(), inserted) << "deterministic " << deterministic;
  }
}

// Every keyframe of the Map has its features stored, and every observation names the feature
// that made it (same pixel), for loop closure and relocalisation.
TEST(SystemTest, KeyframeFeaturesBackEveryObservation) {
  for (frontend::SensorMode mode : {frontend::SensorMode::kStereo, frontend::SensorMode::kMono}) {
    const test::RenderedSequence& seq = StereoSequence();
    System slam(FastOptions(mode, true), seq.rig);
    for (std::size_t k = 0; k < seq.times.size(); ++k) {
      if (mode == frontend::SensorMode::kMono) {
        slam.TrackMono(seq.times[k], seq.images[k][0]);
      } else {
        slam.TrackStereo(seq.times[k], seq.images[k][0], seq.images[k][1]);
      }
    }
    slam.Shutdown();
    const backend::Map& map = slam.map();
    auto lock = map.ReadLock();
    ASSERT_GE(map.num_keyframes(), 2) << frontend::ToString(mode);
    EXPECT_EQ(slam.keyframe_features().size(), map.num_keyframes());
    int checked = 0;
    for (backend::KeyframeId id : map.KeyframeIds()) {
      const std::shared_ptr<const frontend::FeatureSet> f = slam.keyframe_features().Find(id);
      ASSERT_NE(f, nullptr) << "keyframe " << id;
      for (const backend::Observation& o : map.keyframe(id).observations) {
        ASSERT_GE(o.feature_index, 0) << "keyframe " << id << " landmark " << o.landmark_id;
        ASSERT_LT(o.feature_index, f->size());
        const frontend::Keypoint& kp = f->keypoints[o.feature_index];
        ASSERT_EQ(o.uv, Eigen::Vector2d(kp.x, kp.y)) << "keyframe " << id;
        ++checked;
      }
      const std::vector<backend::LandmarkId> landmarks =
          frontend::FeatureLandmarks(map, id, f->size());
      EXPECT_EQ(static_cast<int>(std::count_if(landmarks.begin(), landmarks.end(),
                                               [](backend::LandmarkId l) { return l >= 0; })),
                static_cast<int>(map.keyframe(id).observations.size()));
    }
    EXPECT_GT(checked, 100) << frontend::ToString(mode);
  }
}

// The ORB plugin under the name "feedback_orb", whose (left) extractor records the match count it
// was given before each Extract.
struct FeedbackOrb {
  std::shared_ptr<std::vector<int>> counts = std::make_shared<std::vector<int>>();
  frontend::PluginRegistry registry;

  class Extractor : public frontend::FeatureExtractor {
   public:
    Extractor(std::unique_ptr<frontend::FeatureExtractor> inner,
              std::shared_ptr<std::vector<int>> counts)
        : inner_(std::move(inner)), counts_(std::move(counts)) {}
    frontend::FeatureSet Extract(const cv::Mat& gray, const cv::Mat& mask) override {
      counts_->push_back(last_);
      return inner_->Extract(gray, mask);
    }
    void SetLastMatchCount(int matches) override { last_ = matches; }
    std::string name() const override { return "feedback_orb"; }

   private:
    std::unique_ptr<frontend::FeatureExtractor> inner_;
    std::shared_ptr<std::vector<int>> counts_;
    int last_ = -1;  // never set: -1
  };

  FeedbackOrb() {
    auto c = counts;
    registry.RegisterFeatureExtractor("feedback_orb", [c](const frontend::PluginOptions& o) {
      return std::unique_ptr<frontend::FeatureExtractor>(
          new Extractor(frontend::BuiltinPlugins().CreateFeatureExtractor("orb", o), c));
    });
    registry.RegisterMatcher("feedback_orb", [](const frontend::PluginOptions& o) {
      return frontend::BuiltinPlugins().CreateMatcher("orb", o);
    });
  }
};

// Tracking feedback: inside the pipeline the extractor receives, before every frame, the inlier
// count of the frame before (SL-SLAM's adaptive threshold term), not a constant.
TEST(SystemTest, PipelineFeedsTheLastMatchCountToTheExtractor) {
  const test::RenderedSequence& seq = StereoSequence();
  FeedbackOrb plugins;
  SystemOptions o = FastOptions(frontend::SensorMode::kRgbd, true);
  o.tracker.features = "feedback_orb";
  factors::CameraRig rig;
  rig.AddCamera(seq.rig.name(0), seq.rig.camera(0), seq.rig.body_from_cam(0));
  System slam(o, rig, plugins.registry);
  std::vector<frontend::FrameResult> results;
  for (std::size_t k = 0; k < seq.times.size(); ++k) {
    results.push_back(slam.TrackRgbd(seq.times[k], seq.images[k][0], seq.depths[k]));
  }
  slam.Shutdown();
  const std::vector<int>& counts = *plugins.counts;
  ASSERT_EQ(counts.size(), results.size());
  EXPECT_EQ(counts[0], 0);
  std::set<int> distinct;
  for (std::size_t k = 1; k < results.size(); ++k) {
    ASSERT_EQ(results[k - 1].state, frontend::TrackingState::kOk);
    EXPECT_EQ(counts[k], results[k - 1].num_inliers) << "frame " << k;
    distinct.insert(counts[k]);
  }
  EXPECT_GT(distinct.size(), results.size() / 4);  // it varies frame to frame
}

// Redundant keyframe culling on the pipeline, with a keyframe every other frame and a short
// window so that keyframes overlap and leave the window: some are removed, the Map stays
// consistent, every frame keeps a pose (re-expressed against the parent of a removed reference)
// and the ATE stays within the stereo bound.
TEST(SystemTest, RedundantKeyframeCullingKeepsThePipelineAccurate) {
  const test::RenderedSequence& seq = StereoSequence();
  SystemOptions o = FastOptions(frontend::SensorMode::kStereo, true);
  o.tracker.cull_redundant_keyframes = true;
  o.tracker.max_frames_between_keyframes = 2;
  o.smoother.window_size = 3;
  System slam(o, seq.rig);
  for (std::size_t k = 0; k < seq.times.size(); ++k) {
    EXPECT_EQ(slam.TrackStereo(seq.times[k], seq.images[k][0], seq.images[k][1]).state,
              frontend::TrackingState::kOk);
  }
  slam.Shutdown();
  const io::Trajectory trajectory = slam.Trajectory();
  ASSERT_EQ(trajectory.size(), seq.times.size());
  const double ate = Ate(seq.ground_truth, trajectory);
  const int removed = static_cast<int>(slam.RemovedKeyframes().size());
  std::printf("stereo with keyframe culling: %d of %zu keyframes removed, ATE %.4f m\n", removed,
              slam.KeyframeRecords().size(), ate);
  EXPECT_LT(ate, 0.03);
  EXPECT_GT(removed, 0);
  const auto lock = slam.map().ReadLock();
  EXPECT_NO_THROW(slam.map().Check());
  for (const frontend::RemovedKeyframe& r : slam.RemovedKeyframes()) {
    EXPECT_FALSE(slam.map().HasKeyframe(r.id));
  }
}

TEST(SystemTest, WrongModeAndBadImagesThrow) {
  const test::RenderedSequence& seq = StereoSequence();
  System slam(FastOptions(frontend::SensorMode::kStereo, true), seq.rig);
  EXPECT_THROW(slam.TrackMono(0.0, seq.images[0][0]), std::invalid_argument);
  cv::Mat small(10, 10, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(slam.TrackStereo(0.0, small, small), std::invalid_argument);
  // A black frame: tracked as lost, no crash.
  slam.TrackStereo(seq.times[0], seq.images[0][0], seq.images[0][1]);
  cv::Mat black = cv::Mat::zeros(seq.images[0][0].size(), CV_8UC1);
  const frontend::FrameResult f = slam.TrackStereo(seq.times[1], black, black);
  EXPECT_EQ(f.state, frontend::TrackingState::kLost);
}

TEST(SystemTest, UnknownPluginListsTheKnownOnes) {
  SystemOptions o = FastOptions(frontend::SensorMode::kStereo, true);
  o.tracker.features = "no_such_plugin";
  try {
    System slam(o, StereoSequence().rig);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("orb"), std::string::npos) << e.what();
  }
}

TEST(SystemTest, ConfigErrorsNameTheKey) {
  const std::string path = ::testing::TempDir() + "/cairn_system_bad.yaml";
  {
    std::ofstream out(path);
    out << "tracker:\n  mode: stereo\n  min_inliers: 2\n";
  }
  try {
    LoadSystemOptions(path);
    FAIL() << "expected io::ParseError";
  } catch (const io::ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("min_inliers"), std::string::npos) << e.what();
  }
  {
    std::ofstream out(path);
    out << "tracker:\n  mode: stereo\n  min_inlier: 30\n";
  }
  try {
    LoadSystemOptions(path);
    FAIL() << "expected io::ParseError";
  } catch (const io::ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("min_inlier"), std::string::npos) << e.what();
  }
  {
    std::ofstream out(path);
    out << "deterministic: true\ntracker:\n  mode: rgbd\n  extractor: {num_features: 800}\n"
           "smoother:\n  window_size: 5\n";
  }
  const SystemOptions o = LoadSystemOptions(path);
  EXPECT_TRUE(o.deterministic);
  EXPECT_EQ(o.tracker.mode, frontend::SensorMode::kRgbd);
  EXPECT_EQ(o.tracker.extractor_options.GetInt("num_features", 0), 800);
  EXPECT_EQ(o.smoother.window_size, 5);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace cairn::system

namespace cairn::system {
namespace {

TEST(SystemConfigTest, ExampleConfigsLoad) {
  const char* source = std::getenv("CAIRN_SOURCE_DIR");
  const std::string dir =
      std::string(source ? source : CAIRN_TEST_SOURCE_DIR) + "/examples/config/";
  for (const char* name : {"euroc", "tum_rgbd", "tumvi", "kitti", "sim", "euroc_alike",
                           "euroc_superpoint_lightglue"}) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(LoadSystemOptions(dir + name + ".yaml"));
  }
}

}  // namespace
}  // namespace cairn::system
