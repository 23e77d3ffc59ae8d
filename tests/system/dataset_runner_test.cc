// system::RunDataset on an in-memory rendered stereo sequence: the run's counts, the summary.json
// keys, and real-time feeding (frames superseded while tracking is behind are dropped).
#include "cairn/system/dataset_runner.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <opencv2/imgcodecs.hpp>

#include "cairn/io/calibration.h"
#include "cairn/io/dataset.h"
#include "cairn/io/trajectory_io.h"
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
  const std::vector<io::ImuSample>& imu_samples() const override { return imu_samples_; }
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
  std::vector<io::ImuSample> imu_samples_;
  std::size_t next_ = 0;
};

const test::RenderedSequence& Sequence();

// The sequence with every image black (nothing to track).
test::RenderedSequence BlackSequence() {
  test::RenderedSequence seq = Sequence();
  for (auto& images : seq.images) {
    // A new buffer: assigning zeros() would write into the shared images of Sequence().
    for (cv::Mat& image : images) image = cv::Mat(image.size(), image.type(), cv::Scalar(0));
  }
  return seq;
}

std::filesystem::path FreshFolder(const std::string& name) {
  std::filesystem::path dir = std::filesystem::temp_directory_path() /
                              ("cairn_runner_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  return nlohmann::json::parse(in);
}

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
  const std::filesystem::path out = FreshFolder("keys");
  RunOptions run;
  run.output_dir = out.string();
  run.max_frames = 20;
  const RunSummary summary = RunDataset(&dataset, Deterministic(), run);
  const nlohmann::json j = ReadJson(out / "summary.json");
  EXPECT_EQ(j.at("status").get<std::string>(), "complete");
  EXPECT_FALSE(j.contains("error"));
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
  // The back-end's share per minute of sequence: 20 frames at the sequence's rate.
  const double seconds = summary.frames > 1 ? summary.sequence_seconds : 0.0;
  EXPECT_GT(seconds, 0.0);
  EXPECT_DOUBLE_EQ(j.at("sequence_seconds").get<double>(), seconds);
  EXPECT_NEAR(j.at("keyframes_per_minute").get<double>(), summary.keyframes * 60.0 / seconds, 1e-9);
  EXPECT_NEAR(j.at("smoother_seconds_per_minute").get<double>(),
              j.at("smoother_seconds").get<double>() * 60.0 / seconds, 1e-9);
  // smoother.csv: a header and one row per keyframe, its phases summing to at most the total.
  std::ifstream csv(out / "smoother.csv");
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line.rfind("keyframe,timestamp,window,fixed_keyframes,landmarks", 0), 0u) << line;
  int rows = 0;
  while (std::getline(csv, line)) {
    std::vector<double> v;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 17u) << line;
    EXPECT_GE(v[2], 1) << line;  // window
    double phases = 0.0;
    for (int c = 9; c < 15; ++c) phases += v[c];
    EXPECT_LE(phases, v[15] + 1e-6) << line;
    EXPECT_GT(v[16], 0.0) << line;  // thread CPU time
    ++rows;
  }
  EXPECT_EQ(rows, summary.keyframes);
  std::filesystem::remove_all(out);
}

TEST(DatasetRunnerTest, StopRequestDrainsAndWritesEveryOutputMarkedInterrupted) {
  InMemoryDataset dataset(Sequence());
  const std::filesystem::path out = FreshFolder("stop");
  std::atomic<bool> stop{false};
  RunOptions run;
  run.output_dir = out.string();
  run.stop = &stop;
  run.progress = [&](std::size_t done, std::size_t) {
    if (done == 12) stop = true;
  };
  SystemOptions options = Deterministic();
  options.deterministic = false;  // the real-time pipeline: the queue must be drained
  const RunSummary summary = RunDataset(&dataset, options, run);
  EXPECT_EQ(summary.status, "interrupted");
  EXPECT_EQ(summary.frames, 12);
  const nlohmann::json j = ReadJson(out / "summary.json");
  EXPECT_EQ(j.at("status").get<std::string>(), "interrupted");
  EXPECT_EQ(j.at("frames").get<int>(), 12);
  // Every output whole: the trajectory has a pose per tracked frame, the keyframes all of theirs.
  EXPECT_EQ(io::ReadTumTrajectory((out / "trajectory.txt").string()).size(),
            summary.trajectory.size());
  EXPECT_EQ(static_cast<int>(io::ReadTumTrajectory((out / "keyframes.txt").string()).size()),
            summary.keyframes);
  for (const auto& entry : std::filesystem::directory_iterator(out)) {
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path();
    EXPECT_NE(entry.path().extension(), ".partial") << entry.path();
  }
  std::filesystem::remove_all(out);
}

TEST(DatasetRunnerTest, FramesCsvListsEveryFrameWithItsState) {
  InMemoryDataset dataset(Sequence());
  const std::filesystem::path out = FreshFolder("frames");
  RunOptions run;
  run.output_dir = out.string();
  run.max_frames = 15;
  run.journal_every = 4;
  const RunSummary summary = RunDataset(&dataset, Deterministic(), run);
  EXPECT_FALSE(std::filesystem::exists(out / "frames.csv.partial"));
  std::ifstream in(out / "frames.csv");
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "index,timestamp,state,tx,ty,tz,qx,qy,qz,qw");
  int rows = 0, ok = 0;
  while (std::getline(in, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 9) << line;
    EXPECT_EQ(line.rfind(std::to_string(rows) + ",", 0), 0u) << line;
    if (line.find(",ok,") != std::string::npos) ++ok;
    ++rows;
  }
  EXPECT_EQ(rows, 15);
  EXPECT_EQ(ok, summary.tracked_frames);
  std::filesystem::remove_all(out);
}

TEST(DatasetRunnerTest, RunThatTracksNothingEndsWithAnError) {
  InMemoryDataset dataset(BlackSequence());
  const std::filesystem::path out = FreshFolder("black");
  RunOptions run;
  run.output_dir = out.string();
  const RunSummary summary = RunDataset(&dataset, Deterministic(), run);
  EXPECT_EQ(summary.tracked_frames, 0);
  EXPECT_EQ(summary.status, "error");
  EXPECT_NE(summary.error.find("no frame was tracked (40 frames"), std::string::npos)
      << summary.error;
  EXPECT_NE(summary.error.find("40 not initialised"), std::string::npos) << summary.error;
  // The reason a dark sequence gives (issue 14 item 3).
  EXPECT_NE(summary.error.find("40 of 40 frames read had fewer than 20 features (dark, blank or "
                               "textureless images?)"),
            std::string::npos)
      << summary.error;
  EXPECT_EQ(ReadJson(out / "summary.json").at("status").get<std::string>(), "error");
  std::filesystem::remove_all(out);
}

TEST(DatasetRunnerTest, RerunFailingBeforeItsFirstFrameKeepsTheEarlierOutputs) {
  InMemoryDataset dataset(Sequence());
  const std::filesystem::path out = FreshFolder("rerun");
  RunOptions run;
  run.output_dir = out.string();
  run.max_frames = 10;
  const RunSummary first = RunDataset(&dataset, Deterministic(), run);
  ASSERT_EQ(first.status, "complete");
  std::ifstream before_in(out / "summary.json");
  const std::string before((std::istreambuf_iterator<char>(before_in)),
                           std::istreambuf_iterator<char>());
  // RGB-D on a dataset without depth fails on its first frame.
  SystemOptions rgbd = Deterministic();
  rgbd.tracker.mode = frontend::SensorMode::kRgbd;
  run.force = true;
  EXPECT_THROW(RunDataset(&dataset, rgbd, run), std::invalid_argument);
  std::ifstream after_in(out / "summary.json");
  const std::string after((std::istreambuf_iterator<char>(after_in)),
                          std::istreambuf_iterator<char>());
  EXPECT_EQ(after, before);
  std::filesystem::remove_all(out);
}

// A dataset that reports warnings from its reader (e.g. dropped IMU rows).
class WarningDataset : public InMemoryDataset {
 public:
  using InMemoryDataset::InMemoryDataset;
  const std::vector<std::string>& warnings() const override { return warnings_; }

 private:
  std::vector<std::string> warnings_ = {
      "imu0/data.csv:7: duplicate timestamp 5 ns (same as line "
      "6): sample dropped"};
};

TEST(DatasetRunnerTest, TheDatasetsWarningsAreInTheSummary) {
  WarningDataset dataset(Sequence());
  RunOptions run;
  run.max_frames = 3;
  const RunSummary summary = RunDataset(&dataset, Deterministic(), run);
  ASSERT_FALSE(summary.warnings.empty());
  EXPECT_EQ(summary.warnings.front(), dataset.warnings().front());
}

// A EuRoC folder on disk whose cam0/sensor.yaml says 40x24 for 32x24 images.
TEST(DatasetRunnerTest, ACalibrationOfAnotherImageSizeEndsTheRunNamingBothFiles) {
  const std::filesystem::path root = FreshFolder("wrong_size");
  const std::filesystem::path cam0 = root / "mav0" / "cam0";
  std::filesystem::create_directories(cam0 / "data");
  std::ofstream index(cam0 / "data.csv");
  index << "#timestamp [ns],filename\n";
  for (int i = 0; i < 3; ++i) {
    const std::string t = std::to_string(1'000'000'000 + 50'000'000 * i);
    index << t << "," << t << ".png\n";
    ASSERT_TRUE(cv::imwrite((cam0 / "data" / (t + ".png")).string(),
                            cv::Mat(24, 32, CV_8UC1, cv::Scalar(50))));
  }
  index.close();
  io::CameraCalibration calibration;
  calibration.name = "cam0";
  calibration.camera =
      factors::Camera::Create(factors::CameraModelType::kPinhole, 40, 24, {30.0, 30.0, 20.0, 12.0});
  io::WriteEurocCameraYaml((cam0 / "sensor.yaml").string(), calibration, "wrong size");
  const std::unique_ptr<io::Dataset> dataset =
      io::OpenDataset(io::DatasetKind::kEuroc, root.string());
  SystemOptions options = Deterministic();
  options.tracker.mode = frontend::SensorMode::kMono;
  RunOptions run;
  run.output_dir = (root / "out").string();
  try {
    RunDataset(dataset.get(), options, run);
    ADD_FAILURE() << "no exception";
  } catch (const io::ImageSizeError& e) {
    EXPECT_EQ(std::string(e.what()), (cam0 / "data.csv").string() + ":2: image '" +
                                         (cam0 / "data" / "1000000000.png").string() +
                                         "' is 32x24, the calibration of camera 'cam0' (" +
                                         (cam0 / "sensor.yaml").string() + ") says 40x24");
  }
  EXPECT_FALSE(std::filesystem::exists(root / "out" / "summary.json"));
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace cairn::system
