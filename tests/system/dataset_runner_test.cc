// system::RunDataset on an in-memory rendered stereo sequence: the run's counts, the summary.json
// keys, and real-time feeding (frames superseded while tracking is behind are dropped).
#include "cairn/system/dataset_runner.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "rendered_sequence.h"

namespace cairn::system {
namespace {

// A Dataset over frames held in memory (stereo, ground truth, no IMU).
class InMemoryDataset : public io::Dataset {
 public:
  explicit InMemoryDataset(test::RenderedSequence seq) : seq_(std::move(seq)) {}
  io::DatasetKind kind() const override { return io::DatasetKind::kEuroc; }
  const std::string& name() const override { return name_; }
  const factors::CameraRig& rig() const override { return seq_.rig; }
  const std::optional<io::ImuCalibration>& imu() const override { return imu_; }
  const io::Trajectory& ground_truth() const override { return seq_.ground_truth; }
  std::size_t num_frames() const override { return seq_.times.size(); }
  std::size_t num_imu_samples() const override { return 0; }
  std::vector<std::int64_t> frame_timestamps_ns() const override {
    std::vector<std::int64_t> ns;
    for (double t : seq_.times) ns.push_back(static_cast<std::int64_t>(t * 1e9));
    return ns;
  }
  std::optional<io::Measurement> Next() override {
    if (next_ >= num_frames()) return std::nullopt;
    return io::Measurement{LoadFrame(next_++)};
  }
  io::CameraFrame LoadFrame(std::size_t index) const override {
    io::CameraFrame frame;
    frame.index = index;
    frame.timestamp_ns = frame_timestamps_ns().at(index);
    frame.images = seq_.images.at(index);
    frame.image_paths.assign(frame.images.size(), "memory");
    return frame;
  }
  void Rewind() override { next_ = 0; }

 private:
  test::RenderedSequence seq_;
  std::string name_ = "rendered";
  std::optional<io::ImuCalibration> imu_;
  std::size_t next_ = 0;
};

const test::RenderedSequence& Sequence() {
  static const test::RenderedSequence seq = test::RenderSequence(2.0, 20.0, 0.5, false);
  return seq;
}

SystemOptions Deterministic() {
  SystemOptions options;
  options.deterministic = true;
  options.tracker.mode = frontend::SensorMode::kStereo;
  return options;
}

TEST(DatasetRunnerTest, EveryFrameTrackedWithoutPacing) {
  InMemoryDataset dataset(Sequence());
  const RunSummary summary = RunDataset(&dataset, Deterministic(), RunOptions());
  EXPECT_EQ(summary.frames, 40);
  EXPECT_EQ(summary.dropped_frames, 0);
  EXPECT_EQ(summary.tracked_frames + summary.not_initialized_frames, 40);
  EXPECT_GE(summary.tracked_frames, 39);
  ASSERT_TRUE(summary.ate.has_value());
  EXPECT_LT(summary.ate->statistics.rmse, 0.05);
}

TEST(DatasetRunnerTest, FramesSupersededWhileTrackingIsBehindAreDropped) {
  // At a million times the camera rate all 40 frames have arrived before the first one is
  // tracked: the runner tracks the first, then only the newest, the last.
  InMemoryDataset dataset(Sequence());
  RunOptions run;
  run.realtime_rate = 1e6;
  const RunSummary summary = RunDataset(&dataset, Deterministic(), run);
  EXPECT_EQ(summary.frames, 2);
  EXPECT_EQ(summary.dropped_frames, 38);
  EXPECT_EQ(summary.realtime_rate, 1e6);
}

TEST(DatasetRunnerTest, NegativeRealtimeRateIsRejected) {
  InMemoryDataset dataset(Sequence());
  RunOptions run;
  run.realtime_rate = -1.0;
  EXPECT_THROW(RunDataset(&dataset, Deterministic(), run), std::invalid_argument);
}

TEST(DatasetRunnerTest, SummaryJsonHasTheDocumentedKeys) {
  InMemoryDataset dataset(Sequence());
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("cairn_runner_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  RunOptions run;
  run.output_dir = out.string();
  run.max_frames = 20;
  const RunSummary summary = RunDataset(&dataset, Deterministic(), run);
  std::ifstream in(out / "summary.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("frames").get<int>(), 20);
  EXPECT_EQ(j.at("tracked_frames").get<int>(), summary.tracked_frames);
  EXPECT_EQ(j.at("dropped_frames").get<int>(), 0);
  EXPECT_EQ(j.at("mode").get<std::string>(), "stereo");
  EXPECT_DOUBLE_EQ(j.at("ate").at("rmse").get<double>(), summary.ate->statistics.rmse);
  EXPECT_EQ(j.at("ate").at("alignment").get<std::string>(), "se3");
  for (const char* key : {"median_tracking_ms", "p95_tracking_ms", "median_smoother_ms",
                          "wall_seconds", "keyframes", "landmarks", "warnings"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace cairn::system
