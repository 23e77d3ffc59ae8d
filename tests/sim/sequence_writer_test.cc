#include "cairn/sim/sequence_writer.h"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "cairn/io/dataset.h"
#include "cairn/sim/default_rig.h"
#include "common/test_data.h"

namespace cairn::sim {
namespace {

namespace fs = std::filesystem;

// A fresh temporary folder per test (removed at the end).
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() /
              ("cairn_sequence_writer_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string operator/(const std::string& child) const { return (path_ / child).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::vector<std::string> Lines(const fs::path& path) {
  std::vector<std::string> lines;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

// Every regular file under `root`, by relative path, with its bytes.
std::map<std::string, std::string> Snapshot(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_regular_file()) {
      files[fs::relative(entry.path(), root).string()] = ReadFile(entry.path());
    }
  }
  return files;
}

struct SmallSequence {
  World world = DefaultWorld(3);
  factors::CameraRig rig = ScaleRigImages(EurocStereoRig(), 0.125);  // 94 x 60
  SE3Spline trajectory = [] {
    ProceduralTrajectoryOptions options;
    options.duration = 0.5;
    options.start_time = 100.0;
    return MakeProceduralTrajectory(options);
  }();
  SequenceWriterOptions options = [] {
    SequenceWriterOptions o;
    o.seed = 9;
    o.render.num_threads = 2;
    return o;
  }();
  SmallSequence() { AddRandomMovingObjects(2, 4, &world); }
};

// One sequence (with depth) written once for the tests that only read it.
class SequenceWriterOutput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("shared");
    sequence_ = new SmallSequence();
    sequence_->options.write_depth = true;
    progress_ = new std::vector<int>();
    summary_ = new SequenceSummary(WriteSequence(
        *dir_ / "out", sequence_->world, sequence_->rig, sequence_->trajectory, sequence_->options,
        nullptr, ImuLogAlignment::kAuto, [](const SequenceProgress& p) {
          EXPECT_EQ(p.num_frames, 11);
          progress_->push_back(p.frames_done);
        }));
  }
  static void TearDownTestSuite() {
    delete summary_;
    delete progress_;
    delete sequence_;
    delete dir_;
  }
  static TempDir* dir_;
  static SmallSequence* sequence_;
  static std::vector<int>* progress_;
  static SequenceSummary* summary_;
};
TempDir* SequenceWriterOutput::dir_ = nullptr;
SmallSequence* SequenceWriterOutput::sequence_ = nullptr;
std::vector<int>* SequenceWriterOutput::progress_ = nullptr;
SequenceSummary* SequenceWriterOutput::summary_ = nullptr;

TEST_F(SequenceWriterOutput, WritesTheEurocLayout) {
  const TempDir& dir = *dir_;
  const SmallSequence& s = *sequence_;
  const SequenceSummary& summary = *summary_;
  SCOPED_TRACE(summary.ToString());
  EXPECT_EQ(summary.num_frames, 11);  // 0.5 s at 20 Hz, both ends.
  EXPECT_EQ(summary.num_cameras, 2);
  EXPECT_EQ(summary.num_imu_samples, 101);
  EXPECT_EQ(*progress_, std::vector<int>({0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}));

  const fs::path mav0 = fs::path(dir / "out") / "mav0";
  for (const char* cam : {"cam0", "cam1"}) {
    SCOPED_TRACE(cam);
    const std::vector<std::string> csv = Lines(mav0 / cam / "data.csv");
    ASSERT_EQ(csv.size(), 12u);
    EXPECT_EQ(csv[0], "#timestamp [ns],filename");
    EXPECT_EQ(csv[1], "100000000000,100000000000.png");
    EXPECT_EQ(csv[2], "100050000000,100050000000.png");
    const cv::Mat image =
        cv::imread((mav0 / cam / "data" / "100050000000.png").string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(image.empty());
    EXPECT_EQ(image.type(), CV_8UC1);
    EXPECT_EQ(image.cols, 94);
    EXPECT_EQ(image.rows, 60);
    // Textured, not blank.
    cv::Scalar mean, stddev;
    cv::meanStdDev(image, mean, stddev);
    EXPECT_GT(stddev[0], 5.0);
    const cv::Mat mask =
        cv::imread((mav0 / cam / "mask" / "100500000000.png").string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(mask.empty());
    EXPECT_EQ(mask.type(), CV_8UC1);
    const std::string yaml = ReadFile(mav0 / cam / "sensor.yaml");
    EXPECT_EQ(yaml.rfind("%YAML:1.0\n", 0), 0u);
    for (const char* key : {"sensor_type: camera", "T_BS:", "rate_hz: 20", "resolution: [94, 60]",
                            "camera_model: pinhole", "intrinsics: [",
                            "distortion_model: radial-tangential", "distortion_coefficients: ["}) {
      EXPECT_NE(yaml.find(key), std::string::npos) << key << "\n" << yaml;
    }
  }
  const std::vector<std::string> imu = Lines(mav0 / "imu0" / "data.csv");
  ASSERT_EQ(imu.size(), 102u);
  EXPECT_EQ(imu[0].rfind("#timestamp [ns],w_RS_S_x [rad s^-1]", 0), 0u);
  EXPECT_EQ(imu[2].rfind("100005000000,", 0), 0u);
  const std::string imu_yaml = ReadFile(mav0 / "imu0" / "sensor.yaml");
  EXPECT_NE(imu_yaml.find("gyroscope_noise_density: 0.00016968 "), std::string::npos) << imu_yaml;
  EXPECT_NE(imu_yaml.find("rate_hz: 200"), std::string::npos) << imu_yaml;
  const std::vector<std::string> gt = Lines(mav0 / "state_groundtruth_estimate0" / "data.csv");
  ASSERT_EQ(gt.size(), 102u);
  EXPECT_EQ(std::count(gt[1].begin(), gt[1].end(), ','), 16);
  // The TUM ground truth holds the spline's poses.
  const std::vector<std::string> tum = Lines(fs::path(dir / "out") / "groundtruth.txt");
  ASSERT_EQ(tum.size(), 102u);
  std::istringstream line(tum[21]);
  std::string time;
  double v[7];
  line >> time >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5] >> v[6];
  EXPECT_EQ(time, "100.100000000");
  const factors::SE3d truth = s.trajectory.Pose(100.1);
  EXPECT_NEAR((Eigen::Vector3d(v[0], v[1], v[2]) - truth.translation()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(
      std::abs(Eigen::Vector4d(v[3], v[4], v[5], v[6]).dot(truth.rotation().quaternion().coeffs())),
      1.0, 1e-12);
  EXPECT_TRUE(fs::exists(fs::path(dir / "out") / "rig.yaml"));
}

TEST_F(SequenceWriterOutput, WritesTheTumRgbdLayoutWithDepth) {
  const TempDir& dir = *dir_;
  const fs::path rgbd = fs::path(dir / "out") / "rgbd";
  const std::vector<std::string> rgb = Lines(rgbd / "rgb.txt");
  const std::vector<std::string> depth = Lines(rgbd / "depth.txt");
  const std::vector<std::string> gt = Lines(rgbd / "groundtruth.txt");
  ASSERT_EQ(rgb.size(), 13u);  // 2 comment lines + 11 frames
  ASSERT_EQ(depth.size(), 13u);
  ASSERT_EQ(gt.size(), 13u);
  EXPECT_EQ(rgb[2], "100.000000000 rgb/100.000000000.png");
  EXPECT_EQ(depth[3], "100.050000000 depth/100.050000000.png");
  const cv::Mat d =
      cv::imread((rgbd / "depth" / "100.050000000.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(d.empty());
  EXPECT_EQ(d.type(), CV_16UC1);
  // Inside the 8 x 8 x 4 m room from its central area: 0.3 m to 12 m, i.e. 1500..60000.
  double lo, hi;
  cv::minMaxLoc(d, &lo, &hi);
  EXPECT_GT(lo, 1500.0);
  EXPECT_LT(hi, 60000.0);
  EXPECT_TRUE(fs::exists(rgbd / "rgb" / "100.500000000.png"));
  EXPECT_TRUE(fs::exists(rgbd / "mask" / "100.500000000.png"));
  EXPECT_TRUE(fs::exists(rgbd / "rig.yaml"));
}

TEST_F(SequenceWriterOutput, SameSeedGivesIdenticalBytes) {
  const TempDir dir("determinism");
  SmallSequence s;
  s.options.write_depth = true;
  s.options.render.num_threads = 1;  // The thread count does not matter.
  WriteSequence(dir / "b", s.world, s.rig, s.trajectory, s.options);
  s.options.seed = 10;
  WriteSequence(dir / "c", s.world, s.rig, s.trajectory, s.options);
  const auto a = Snapshot(*dir_ / "out"), b = Snapshot(dir / "b"), c = Snapshot(dir / "c");
  EXPECT_GT(a.size(), 80u);
  EXPECT_TRUE(a == b);
  for (const auto& [name, bytes] : a) EXPECT_EQ(bytes, b.at(name)) << name;
  // Another seed: other noise in the images and the IMU, same layout and ground truth.
  ASSERT_EQ(a.size(), c.size());
  EXPECT_NE(a.at("mav0/cam0/data/100250000000.png"), c.at("mav0/cam0/data/100250000000.png"));
  EXPECT_NE(a.at("mav0/imu0/data.csv"), c.at("mav0/imu0/data.csv"));
  EXPECT_EQ(a.at("groundtruth.txt"), c.at("groundtruth.txt"));
}

TEST(SequenceWriter, RefusesANonEmptyFolderUnlessForced) {
  const TempDir dir("force");
  SmallSequence s;
  ProceduralTrajectoryOptions short_trajectory;
  short_trajectory.duration = 0.1;
  s.trajectory = MakeProceduralTrajectory(short_trajectory);
  s.world.moving_objects.clear();
  fs::create_directories(dir / "out");
  { std::ofstream(dir / "out/notes.txt") << "keep me\n"; }
  try {
    WriteSequence(dir / "out", s.world, s.rig, s.trajectory, s.options);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not empty"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(dir / "out"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "out/mav0"));
  // An empty existing folder is fine; a second run needs force, which replaces our outputs only.
  fs::create_directories(dir / "empty");
  EXPECT_NO_THROW(WriteSequence(dir / "empty", s.world, s.rig, s.trajectory, s.options));
  EXPECT_THROW(WriteSequence(dir / "empty", s.world, s.rig, s.trajectory, s.options),
               std::runtime_error);
  s.options.force = true;
  { std::ofstream(dir / "out/mav0_stale.png") << "x"; }
  fs::create_directories(dir / "out/mav0/cam7");
  WriteSequence(dir / "out", s.world, s.rig, s.trajectory, s.options);
  EXPECT_FALSE(fs::exists(dir / "out/mav0/cam7"));
  EXPECT_TRUE(fs::exists(dir / "out/mav0/cam0/data.csv"));
  EXPECT_EQ(ReadFile(dir / "out/notes.txt"), "keep me\n");
  // Bad options name the field.
  s.options.camera_rate_hz = 0.0;
  try {
    WriteSequence(dir / "other", s.world, s.rig, s.trajectory, s.options);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("camera_rate_hz"), std::string::npos) << e.what();
  }
}

TEST(SequenceWriter, UsesARealImuLog) {
  CAIRN_REQUIRE_DATA(path, "euroc_v1_02_medium_imu_gt_segment/mav0/imu0/data.csv");
  const std::vector<ImuSample> log = ReadAslImuCsv(path);
  ASSERT_EQ(log.size(), 7999u);
  EXPECT_EQ(log.front().timestamp_ns, 1403715523912140000);
  EXPECT_NEAR(log.front().accel.x(), 9.218251, 1e-12);
  const TempDir dir("imu_log");
  SmallSequence s;
  const SequenceSummary summary =
      WriteSequence(dir / "out", s.world, s.rig, s.trajectory, s.options, &log);
  EXPECT_TRUE(summary.imu_from_log);
  EXPECT_EQ(summary.imu_log_offset_ns, 100000000000 - 1403715523912140000);
  EXPECT_EQ(summary.num_imu_samples, 101);
  const std::vector<std::string> imu = Lines(fs::path(dir / "out") / "mav0/imu0/data.csv");
  ASSERT_EQ(imu.size(), 102u);
  EXPECT_EQ(imu[1].rfind("100000000000,-0.0006981317,0.0195476876,0.0767944871,9.218251,", 0), 0u)
      << imu[1];
  // Malformed logs name the file and line.
  const TempDir bad("imu_log_bad");
  { std::ofstream(bad / "imu.csv") << "#header\n1,0,0,0,0,0,0\n2,0,0,x,0,0,0\n"; }
  try {
    ReadAslImuCsv(bad / "imu.csv");
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("imu.csv:3:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadAslImuCsv(bad / "missing.csv"), std::runtime_error);
}

TEST(SequenceWriter, ImuLogRowsWithBadValuesOrTimesAreDroppedWithWarnings) {
  const TempDir dir("imu_log_drops");
  {
    std::ofstream(dir / "imu.csv") << "#header\n"
                                      "1000,0,0,0,9.8,0,0\n"
                                      "2000,nan,0,0,9.8,0,0\n"
                                      "2000,0,0,0,9.8,0,0\n"
                                      "2000,0,0,0,9.8,0,0\n"
                                      "1500,0,0,0,9.8,0,0\n"
                                      "3000,0,0,0,9.8,0,-inf\n"
                                      "4000,0,0,0,9.8,0,0\n";
  }
  std::vector<std::string> warnings;
  const std::vector<ImuSample> log = ReadAslImuCsv(dir / "imu.csv", &warnings);
  ASSERT_EQ(log.size(), 3u);
  EXPECT_EQ(log[0].timestamp_ns, 1000);
  EXPECT_EQ(log[1].timestamp_ns, 2000);
  EXPECT_EQ(log[2].timestamp_ns, 4000);
  const std::string file = dir / "imu.csv";
  EXPECT_EQ(warnings, (std::vector<std::string>{
                          file + ":3: non-finite value nan in column 2 (w_x): sample dropped",
                          file + ":5: duplicate timestamp 2000 ns (same as line 4): sample dropped",
                          file + ":6: timestamp 1500 ns goes back (after 2000 ns at line 4): "
                                 "sample dropped",
                          file + ":7: non-finite value -inf in column 7 (a_z): sample dropped"}));
  EXPECT_EQ(ReadAslImuCsv(dir / "imu.csv").size(), 3u);  // Warnings are optional.
  // A malformed row is still an error naming the file and line.
  { std::ofstream(dir / "short.csv") << "1000,0,0,0,9.8,0,0\n2000,0,0,0,9.8,0\n"; }
  try {
    ReadAslImuCsv(dir / "short.csv");
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "short.csv") + ":2: expected 7 columns, found 6");
  }
}

TEST(SequenceWriter, NanosecondTimestampsAsSeconds) {
  EXPECT_EQ(NanosecondsToSecondsString(1403715273262142976), "1403715273.262142976");
  EXPECT_EQ(NanosecondsToSecondsString(50000000), "0.050000000");
  EXPECT_EQ(NanosecondsToSecondsString(-1500000000), "-1.500000000");
}

// io/ reads the output back: the EuRoC layout (images, calibration, IMU, ground truth) and the
// TUM RGB-D layout (depth in metres).
TEST_F(SequenceWriterOutput, IoReadsTheOutputBack) {
  const TempDir& dir = *dir_;
  const SmallSequence& s = *sequence_;

  const std::unique_ptr<io::Dataset> euroc = io::OpenDataset(io::DatasetKind::kEuroc, dir / "out");
  ASSERT_EQ(euroc->rig().num_cameras(), 2);
  EXPECT_EQ(euroc->num_frames(), 11u);
  EXPECT_EQ(euroc->num_imu_samples(), 101u);
  EXPECT_EQ(euroc->ground_truth().size(), 101u);
  for (int i = 0; i < 2; ++i) {
    const factors::Camera& read = euroc->rig().camera(i);
    EXPECT_EQ(read.model_type(), factors::CameraModelType::kRadialTangential);
    EXPECT_EQ(read.width(), 94);
    EXPECT_EQ(read.params(), s.rig.camera(i).params());
    EXPECT_NEAR((euroc->rig().body_from_cam(i).Matrix() - s.rig.body_from_cam(i).Matrix())
                    .cwiseAbs()
                    .maxCoeff(),
                0.0, 1e-12);
  }
  ASSERT_TRUE(euroc->imu().has_value());
  EXPECT_EQ(euroc->imu()->noise.accel_noise_density, 2.0e-3);
  const factors::SE3d gt = euroc->ground_truth()[40].world_from_body;
  const factors::SE3d truth = s.trajectory.Pose(euroc->ground_truth()[40].timestamp);
  EXPECT_NEAR((gt.translation() - truth.translation()).norm(), 0.0, 1e-6);
  int frames = 0, imu_samples = 0;
  while (std::optional<io::Measurement> m = euroc->Next()) {
    if (const io::CameraFrame* frame = m->frame()) {
      ASSERT_EQ(frame->images.size(), 2u);
      EXPECT_EQ(frame->images[0].cols, 94);
      if (frames == 3) {
        const cv::Mat written =
            cv::imread((fs::path(dir / "out") / "mav0/cam1/data/100150000000.png").string(),
                       cv::IMREAD_UNCHANGED);
        EXPECT_EQ(frame->timestamp_ns, 100150000000);
        EXPECT_EQ(cv::norm(frame->images[1], written, cv::NORM_INF), 0.0);
      }
      ++frames;
    } else {
      ++imu_samples;
    }
  }
  EXPECT_EQ(frames, 11);
  EXPECT_EQ(imu_samples, 101);

  io::DatasetOptions tum_options;
  tum_options.calibration_path = dir / "out/rgbd/rig.yaml";
  const std::unique_ptr<io::Dataset> tum =
      io::OpenDataset(io::DatasetKind::kTumRgbd, dir / "out/rgbd", tum_options);
  EXPECT_EQ(tum->num_frames(), 11u);
  EXPECT_EQ(tum->ground_truth().size(), 11u);
  EXPECT_EQ(tum->rig().camera(0).params(), s.rig.camera(0).params());
  const io::CameraFrame frame = tum->LoadFrame(5);
  ASSERT_TRUE(frame.has_depth());
  ASSERT_EQ(frame.depth.type(), CV_32FC1);
  // Depth in metres: the renderer's depth of camera 0 to 1/5000 m.
  RenderOptions render = s.options.render;
  render.depth = true;
  render.seed = s.options.seed;
  const Renderer renderer(s.world, render);
  const double t = s.trajectory.TimeFromNs(frame.timestamp_ns);
  const RenderedFrame expected =
      renderer.Render(s.rig.camera(0), s.trajectory.Pose(t) * s.rig.body_from_cam(0), t - 100.0);
  EXPECT_LE(cv::norm(frame.depth, expected.depth, cv::NORM_INF), 1.0 / 5000.0);
}

}  // namespace
}  // namespace cairn::sim
