// EuRoC/ASL and TUM-VI readers: the real MicroEuroc fragment, corrupted copies of it, and a
// synthetic TUM-VI sequence.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cairn/io/dataset.h"
#include "common/test_data.h"
#include "io/io_test_util.h"

namespace cairn::io {
namespace {

namespace fs = std::filesystem;
using factors::CameraModelType;
using test::ExpectError;
using test::JoinLines;
using test::LineOf;
using test::MakeEurocCopy;
using test::ReadLines;
using test::ReadText;
using test::TempDir;
using test::WriteText;
using ::testing::HasSubstr;

constexpr const char* kEuroc = "euroc_v1_01_easy_micro";

// Reads the whole stream; checks the time order and that IMU samples come before a frame with the
// same timestamp.
void Drain(Dataset* dataset, std::size_t* frames, std::size_t* imu) {
  *frames = 0;
  *imu = 0;
  std::int64_t last = 0;
  bool last_was_frame = false;
  while (std::optional<Measurement> m = dataset->Next()) {
    const std::int64_t t = m->timestamp_ns();
    ASSERT_GE(t, last) << "measurement " << (*frames + *imu);
    if (m->imu() != nullptr && last_was_frame) {
      ASSERT_GT(t, last);
    }
    if (const CameraFrame* f = m->frame()) {
      EXPECT_EQ(f->index, *frames);
      ++*frames;
    } else {
      ++*imu;
    }
    last_was_frame = m->frame() != nullptr;
    last = t;
  }
}

TEST(EurocTest, ReadsTheMicroEurocFragment) {
  CAIRN_REQUIRE_DATA(root, kEuroc);
  DatasetOptions options;
  options.ground_truth_path = root + "/groundtruth/V1_01_easy_vicon2gt.csv";
  const std::unique_ptr<Dataset> d = OpenDataset(DatasetKind::kEuroc, root, options);
  EXPECT_EQ(d->kind(), DatasetKind::kEuroc);
  EXPECT_EQ(d->name(), kEuroc);
  // 95 stereo pairs (cam1/data.csv lists 4 extra trailing rows without images: trimmed).
  ASSERT_EQ(d->num_frames(), 95u);
  const std::vector<std::int64_t> times = d->frame_timestamps_ns();
  EXPECT_EQ(times.front(), 1403715273262142976);
  EXPECT_EQ(times.back(), 1403715277962142976);
  EXPECT_EQ(d->num_imu_samples(), 29120u);

  ASSERT_EQ(d->rig().num_cameras(), 2);
  EXPECT_EQ(d->rig().name(0), "cam0");
  EXPECT_EQ(d->rig().name(1), "cam1");
  const factors::Camera& cam0 = d->rig().camera(0);
  EXPECT_EQ(cam0.model_type(), CameraModelType::kRadialTangential);
  EXPECT_EQ(cam0.params(), (std::vector<double>{458.654, 457.296, 367.215, 248.375, -0.28340811,
                                                0.07395907, 0.00019359, 1.76187114e-05}));
  EXPECT_NEAR(d->rig().body_from_cam(1).translation().y(), 0.0453689425024, 1e-12);
  ASSERT_TRUE(d->imu().has_value());
  EXPECT_EQ(d->imu()->noise.gyro_noise_density, 1.6968e-04);
  EXPECT_EQ(d->imu()->noise.accel_random_walk, 3.0e-3);
  ASSERT_EQ(d->ground_truth().size(), 2895u);
  EXPECT_DOUBLE_EQ(d->ground_truth().front().timestamp, 1403715273262142976 / 1e9);

  // First measurement: the IMU sample at the first frame's time, then that frame.
  std::optional<Measurement> m = d->Next();
  ASSERT_TRUE(m && m->imu());
  EXPECT_EQ(m->imu()->timestamp_ns, 1403715273262142976);
  EXPECT_EQ(m->imu()->gyro,
            Eigen::Vector3d(-0.0020943951023931952, 0.017453292519943295, 0.07749261878854824));
  EXPECT_EQ(m->imu()->accel.x(), 9.0874956666666655);
  m = d->Next();
  ASSERT_TRUE(m && m->frame());
  const CameraFrame& frame = *m->frame();
  EXPECT_EQ(frame.timestamp_ns, 1403715273262142976);
  ASSERT_EQ(frame.images.size(), 2u);
  for (const cv::Mat& image : frame.images) {
    EXPECT_EQ(image.cols, 752);
    EXPECT_EQ(image.rows, 480);
    EXPECT_EQ(image.type(), CV_8UC1);
  }
  EXPECT_EQ(frame.image_paths[1], root + "/mav0/cam1/data/1403715273262142976.png");
  const cv::Mat expected = cv::imread(frame.image_paths[0], cv::IMREAD_UNCHANGED);
  EXPECT_EQ(cv::norm(frame.images[0], expected, cv::NORM_INF), 0.0);
  EXPECT_FALSE(frame.has_depth());
  // Random access does not move the stream.
  EXPECT_EQ(d->LoadFrame(94).timestamp_ns, 1403715277962142976);
  EXPECT_THROW(d->LoadFrame(95), std::out_of_range);
  m = d->Next();
  ASSERT_TRUE(m && m->imu());
  EXPECT_EQ(m->imu()->timestamp_ns, 1403715273267142912);
}

TEST(EurocTest, StreamsEverythingInTimeOrder) {
  CAIRN_REQUIRE_DATA(root, kEuroc);
  DatasetOptions options;
  options.load_images = false;  // Order and counts only: fast.
  const std::unique_ptr<Dataset> d = OpenDataset(DatasetKind::kEuroc, root, options);
  EXPECT_TRUE(d->ground_truth().empty());  // No state_groundtruth_estimate0/data.csv here.
  std::size_t frames = 0, imu = 0;
  Drain(d.get(), &frames, &imu);
  EXPECT_EQ(frames, 95u);
  EXPECT_EQ(imu, 29120u);
  d->Rewind();
  std::optional<Measurement> m = d->Next();
  ASSERT_TRUE(m && m->imu());
  EXPECT_EQ(m->timestamp_ns(), 1403715273262142976);

  // Mono, a TUM ground truth, no IMU.
  options.cameras = {"cam0"};
  options.use_imu = false;
  options.ground_truth_path = root + "/groundtruth/V1_01_easy_asl_groundtruth_tum.txt";
  const std::unique_ptr<Dataset> mono = OpenDataset(DatasetKind::kEuroc, root, options);
  EXPECT_EQ(mono->rig().num_cameras(), 1);
  EXPECT_EQ(mono->rig().camera(0).params()[0], 458.654);
  EXPECT_EQ(mono->num_frames(), 95u);
  EXPECT_FALSE(mono->imu().has_value());
  EXPECT_EQ(mono->num_imu_samples(), 0u);
  EXPECT_EQ(mono->ground_truth().size(), 28712u);
}

TEST(EurocTest, UntrimmedStereoMismatchNamesTheRow) {
  CAIRN_REQUIRE_DATA(root, kEuroc);
  DatasetOptions options;
  options.trim_unmatched_camera_ends = false;
  const std::string cam0 = root + "/mav0/cam0/data.csv";
  const std::string cam1 = root + "/mav0/cam1/data.csv";
  ExpectError([&] { OpenDataset(DatasetKind::kEuroc, root, options); },
              cam1 + ":97: timestamp 1403715278012143104 has no frame in " + cam0 +
                  " (95 rows in " + cam0 + " vs 99 in " + cam1 + ": mismatched stereo streams)");
  // Alone, cam1's 4 trailing rows name images that do not exist.
  options.cameras = {"cam1"};
  ExpectError(
      [&] { OpenDataset(DatasetKind::kEuroc, root, options); },
      cam1 + ":97: image '" + root + "/mav0/cam1/data/1403715278012143104.png' does not exist");
}

// A small copy (5 stereo frames, 50 IMU samples) to corrupt.
class EurocCopyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto data = cairn::test::DataPath(kEuroc);
    if (!data) CAIRN_SKIP_OR_FAIL() << cairn::test::MissingDataMessage(kEuroc);
    MakeEurocCopy(*data, dir_.path(), 5, 50);
    root_ = dir_.path().string();
  }
  std::string Mav0(const std::string& relative) const { return root_ + "/mav0/" + relative; }
  std::unique_ptr<Dataset> Open(const DatasetOptions& options = {}) const {
    return OpenDataset(DatasetKind::kEuroc, root_, options);
  }
  // Replaces line `line` (1-based) of `file`; an empty `text` deletes it.
  void EditLine(const std::string& file, std::size_t line, const std::string& text) const {
    std::vector<std::string> lines = ReadLines(file);
    if (text.empty()) {
      lines.erase(lines.begin() + static_cast<long>(line) - 1);
    } else {
      lines[line - 1] = text;
    }
    WriteText(file, JoinLines(lines));
  }
  std::string Line(const std::string& file, std::size_t line) const {
    return ReadLines(file)[line - 1];
  }
  std::string ImageOfRow(const std::string& cam, std::size_t line) const {
    const std::string row = Line(Mav0(cam + "/data.csv"), line);
    return Mav0(cam + "/data/" + row.substr(row.find(',') + 1));
  }

  TempDir dir_;
  std::string root_;
};

TEST_F(EurocCopyTest, TheCopyReads) {
  const std::unique_ptr<Dataset> d = Open();
  EXPECT_EQ(d->num_frames(), 5u);
  EXPECT_EQ(d->num_imu_samples(), 50u);
  std::size_t frames = 0, imu = 0;
  Drain(d.get(), &frames, &imu);
  EXPECT_EQ(frames, 5u);
  EXPECT_EQ(imu, 50u);
}

TEST_F(EurocCopyTest, MissingFoldersAndFiles) {
  ExpectError([&] { OpenDataset(DatasetKind::kEuroc, root_ + "/nothing"); },
              root_ + "/nothing: missing folder (dataset folder)");
  fs::create_directories(dir_.path() / "empty");
  ExpectError([&] { OpenDataset(DatasetKind::kEuroc, root_ + "/empty"); },
              root_ +
                  "/empty/mav0: missing folder (the EuRoC/ASL layout "
                  "<sequence>/mav0/{cam0,cam1,imu0})");
  DatasetOptions options;
  options.cameras = {"cam0", "cam2"};
  ExpectError([&] { Open(options); }, Mav0("cam2") + ": missing folder (camera 'cam2')");
  options.cameras = {};
  options.ground_truth_path = root_ + "/gt.csv";
  ExpectError([&] { Open(options); },
              root_ + "/gt.csv: cannot open for reading (No such file or directory)");

  fs::remove(ImageOfRow("cam1", 3));
  ExpectError([&] { Open(); },
              Mav0("cam1/data.csv") + ":3: image '" + ImageOfRow("cam1", 3) + "' does not exist");
  fs::remove(Mav0("cam0/data.csv"));
  ExpectError([&] { Open(); },
              Mav0("cam0/data.csv") + ": cannot open for reading (No such file or directory)");
}

TEST_F(EurocCopyTest, MalformedLines) {
  const std::string index = Mav0("cam0/data.csv");
  const std::string row3 = Line(index, 3);
  EditLine(index, 3, row3 + ",extra");
  ExpectError([&] { Open(); }, index + ":3: expected 2 columns, found 3");
  EditLine(index, 3, "12a4," + row3.substr(row3.find(',') + 1));
  ExpectError([&] { Open(); },
              index + ":3: column 1: '12a4' is not a timestamp in integer nanoseconds");
  EditLine(index, 3, row3);

  const std::string imu = Mav0("imu0/data.csv");
  std::string row = Line(imu, 4);
  const std::size_t second_comma = row.find(',', row.find(',') + 1);
  EditLine(imu, 4,
           row.substr(0, second_comma) + ",x" + row.substr(row.find(',', second_comma + 1)));
  ExpectError([&] { Open(); }, imu + ":4: column 3: 'x' is not a number");
  EditLine(imu, 4, row + ",1.0");
  ExpectError([&] { Open(); }, imu + ":4: expected 7 columns, found 8");
  // The IMU log is not read when it is not used.
  DatasetOptions options;
  options.use_imu = false;
  EXPECT_EQ(Open(options)->num_imu_samples(), 0u);
}

TEST_F(EurocCopyTest, NonMonotonicAndDuplicateTimestamps) {
  const std::string index = Mav0("cam0/data.csv");
  const std::string row3 = Line(index, 3);
  const std::string row4 = Line(index, 4);
  EditLine(index, 3, row4);
  EditLine(index, 4, row3);
  const std::string t3 = row3.substr(0, row3.find(','));
  const std::string t4 = row4.substr(0, row4.find(','));
  ExpectError([&] { Open(); },
              index + ":4: non-monotonic timestamp " + t3 + " ns after " + t4 + " ns");
  EditLine(index, 3, row3);
  EditLine(index, 4, row4);

  // IMU rows are dropped with a warning instead (imu_log_test.cc has the cases).
  const std::string imu = Mav0("imu0/data.csv");
  const std::string imu4 = Line(imu, 4);
  const std::string imu5 = Line(imu, 5);
  EditLine(imu, 5, imu4.substr(0, imu4.find(',')) + imu5.substr(imu5.find(',')));
  const std::unique_ptr<Dataset> d = Open();
  EXPECT_EQ(d->num_imu_samples(), 49u);
  EXPECT_EQ(d->imu_log_counts().duplicate, 1u);
  EXPECT_THAT(d->warnings(), ::testing::ElementsAre(imu + ":5: duplicate timestamp " +
                                                    imu4.substr(0, imu4.find(',')) +
                                                    " ns (same as line 4): sample dropped"));
}

TEST_F(EurocCopyTest, MismatchedStereoStreams) {
  const std::string cam0 = Mav0("cam0/data.csv");
  const std::string cam1 = Mav0("cam1/data.csv");
  const std::string row4 = Line(cam0, 4);
  EditLine(cam1, 4, "");  // cam1 loses the frame of line 4 (inside the common interval).
  ExpectError([&] { Open(); }, cam0 + ":4: timestamp " + row4.substr(0, row4.find(',')) +
                                   " has no frame in " + cam1 + " (5 rows in " + cam0 +
                                   " vs 4 in " + cam1 + ": mismatched stereo streams)");
}

// Issue 14 item 5: cam0/data.csv cut at a line boundary used to run on the common interval
// without a word. A few trimmed rows stay silent (the fragment's 4); more are reported.
TEST(EurocTrimTest, TrimmingMoreThanAFewRowsIsReported) {
  CAIRN_REQUIRE_DATA(data, kEuroc);
  TempDir dir;
  MakeEurocCopy(data, dir.path(), 20, 50);
  const std::string root = dir.path().string();
  const std::string cam0 = root + "/mav0/cam0/data.csv";
  const std::string cam1 = root + "/mav0/cam1/data.csv";
  EXPECT_TRUE(OpenDataset(DatasetKind::kEuroc, root)->warnings().empty());
  const std::vector<std::string> all0 = ReadLines(cam0);
  const std::vector<std::string> all1 = ReadLines(cam1);
  const auto first_rows = [](const std::vector<std::string>& lines, std::size_t rows) {
    return JoinLines(std::vector<std::string>(lines.begin(), lines.begin() + 1 + rows));
  };
  WriteText(cam0, first_rows(all0, 8));  // The header and 8 rows: cam1 loses 12.
  const std::unique_ptr<Dataset> d = OpenDataset(DatasetKind::kEuroc, root);
  EXPECT_EQ(d->num_frames(), 8u);
  ASSERT_EQ(d->warnings().size(), 1u);
  EXPECT_THAT(d->warnings()[0], HasSubstr(cam1 + ":10: 12 of 20 rows dropped: outside the time "
                                                 "common to all cameras ("));
  EXPECT_THAT(d->warnings()[0], HasSubstr("is another camera's data.csv cut short?"));
  // Three rows trimmed: silent, as for the fragment's cam1.
  WriteText(cam0, first_rows(all0, 11));
  WriteText(cam1, first_rows(all1, 8));
  const std::unique_ptr<Dataset> few = OpenDataset(DatasetKind::kEuroc, root);
  EXPECT_EQ(few->num_frames(), 8u);
  EXPECT_TRUE(few->warnings().empty());
}

TEST_F(EurocCopyTest, CorruptImagesFailInNext) {
  // Truncate the cam0 image of row 3 (the second frame) to half its size.
  const std::string image = ImageOfRow("cam0", 3);
  const std::string bytes = ReadText(image);
  WriteText(image, bytes.substr(0, bytes.size() / 2));
  const std::unique_ptr<Dataset> d = Open();  // Opening only checks that the files exist.
  const std::string message = Mav0("cam0/data.csv") + ":3: cannot decode image '" + image +
                              "' (missing, unreadable, truncated or corrupt)";
  std::size_t frames = 0;
  try {
    while (std::optional<Measurement> m = d->Next()) frames += m->frame() != nullptr;
    ADD_FAILURE() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
  EXPECT_EQ(frames, 1u);
  ExpectError([&] { d->Next(); }, message);  // The stream stays at the bad frame.
  ExpectError([&] { d->LoadFrame(1); }, message);

  WriteText(image, "not a PNG at all");
  ExpectError([&] { d->LoadFrame(1); }, message);

  // An image of the wrong size: ImageSizeError, naming the calibration file too.
  cv::imwrite(image, cv::Mat(100, 120, CV_8UC1, cv::Scalar(7)));
  ExpectError([&] { d->LoadFrame(1); }, Mav0("cam0/data.csv") + ":3: image '" + image +
                                            "' is 120x100, the calibration of camera 'cam0' (" +
                                            Mav0("cam0/sensor.yaml") + ") says 752x480");
  EXPECT_THROW(d->LoadFrame(1), ImageSizeError);
}

TEST_F(EurocCopyTest, BadCalibration) {
  const std::string yaml = Mav0("cam1/sensor.yaml");
  std::string text = ReadText(yaml);
  text.replace(text.find("camera_model: pinhole"), 21, "camera_model: omni");
  WriteText(yaml, text);
  ExpectError([&] { Open(); }, yaml + ":" + std::to_string(LineOf(yaml, "camera_model")) +
                                   ": camera_model: unknown camera model 'omni' (known: pinhole)");
  fs::remove(yaml);
  ExpectError([&] { Open(); }, yaml + ": cannot open for reading (No such file or directory)");

  const std::string imu = Mav0("imu0/sensor.yaml");
  text = ReadText(imu);
  text.replace(text.find("gyroscope_random_walk: 1.9393e-05"), 33, "gyroscope_random_walk: fast");
  WriteText(imu, text);
  DatasetOptions options;
  options.cameras = {"cam0"};
  ExpectError([&] { Open(options); },
              imu + ":" + std::to_string(LineOf(imu, "gyroscope_random_walk")) +
                  ": gyroscope_random_walk: expected a finite number, found 'fast'");
}

TEST_F(EurocCopyTest, ReadsWrittenSensorYamlAndRigYamlOverrides) {
  // sensor.yaml files written by WriteEurocCameraYaml (as the simulator's output) read back.
  CameraCalibration cam0;
  cam0.name = "cam0";
  cam0.camera = factors::Camera::Create(CameraModelType::kEquidistant, 752, 480,
                                        {400.0, 401.0, 376.0, 240.0, 0.01, -0.002, 0.0003, 0.0});
  cam0.body_from_cam = factors::SE3d(factors::SO3d::Exp(Eigen::Vector3d(0.0, 0.0, 1.57)),
                                     Eigen::Vector3d(-0.02, -0.06, 0.01));
  cam0.rate_hz = 20.0;
  WriteEurocCameraYaml(Mav0("cam0/sensor.yaml"), cam0, "simulated cam0");
  std::unique_ptr<Dataset> d = Open();
  EXPECT_EQ(d->rig().camera(0).model_type(), CameraModelType::kEquidistant);
  EXPECT_EQ(d->rig().camera(0).params(), cam0.camera.params());
  EXPECT_LT(
      (d->rig().body_from_cam(0).Matrix() - cam0.body_from_cam.Matrix()).cwiseAbs().maxCoeff(),
      1e-15);

  // A Cairn rig YAML replaces the sensor.yaml files (cameras matched by name).
  RigCalibration rig;
  rig.rig.AddCamera(
      "cam1",
      factors::Camera::Create(CameraModelType::kPinhole, 752, 480, {450.0, 450.0, 376.0, 240.0}),
      factors::SE3d(factors::SO3d(), Eigen::Vector3d(0.11, 0.0, 0.0)));
  rig.rig.AddCamera(
      "cam0",
      factors::Camera::Create(CameraModelType::kPinhole, 752, 480, {451.0, 451.0, 376.0, 240.0}),
      factors::SE3d());
  WriteRigYaml(dir_ / "rig.yaml", rig);
  DatasetOptions options;
  options.calibration_path = dir_ / "rig.yaml";
  d = Open(options);
  EXPECT_EQ(d->rig().name(0), "cam0");
  EXPECT_EQ(d->rig().camera(0).params()[0], 451.0);
  EXPECT_EQ(d->rig().camera(1).params()[0], 450.0);
  EXPECT_NEAR(d->rig().StereoBaseline(0, 1), 0.11, 1e-15);
}

// A synthetic TUM-VI sequence: ASL layout, Kalibr dso/camchain.yaml (equidistant), mocap0.
TEST(TumViTest, ReadsTheAslLayoutWithACamchain) {
  TempDir dir;
  const fs::path mav0 = dir.path() / "mav0";
  const cv::Mat image(64, 64, CV_8UC1, cv::Scalar(100));
  std::string cam_rows = "#timestamp [ns],filename\n";
  for (int i = 0; i < 4; ++i) {
    const std::string t = std::to_string(1520530308199447626LL + 50'000'000LL * i);
    cam_rows.append(t).append(",").append(t).append(".png\n");
    for (const std::string cam : {"cam0", "cam1"}) {
      fs::create_directories(mav0 / cam / "data");
      ASSERT_TRUE(cv::imwrite((mav0 / cam / "data" / (t + ".png")).string(), image));
    }
  }
  WriteText((mav0 / "cam0" / "data.csv").string(), cam_rows);
  WriteText((mav0 / "cam1" / "data.csv").string(), cam_rows);
  std::string imu_rows = "#timestamp [ns],w_RS_S_x,w_RS_S_y,w_RS_S_z,a_RS_S_x,a_RS_S_y,a_RS_S_z\n";
  for (int i = 0; i < 40; ++i) {
    imu_rows += std::to_string(1520530308199447626LL + 5'000'000LL * i - 2'000'000LL) +
                ",0.01,-0.02,0.03,9.7,0.1,-0.2\n";
  }
  WriteText((mav0 / "imu0" / "data.csv").string(), imu_rows);
  WriteText((mav0 / "mocap0" / "data.csv").string(),
            "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
            "q_RS_y [], q_RS_z []\n"
            "1520530308199447626,0.1,0.2,0.3,1,0,0,0\n"
            "1520530308249447626,0.1,0.2,0.4,1,0,0,0\n");
  WriteText(dir / "dso/camchain.yaml",
            "cam0:\n  T_cam_imu:\n  - [1, 0, 0, 0.05]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n"
            "  - [0, 0, 0, 1]\n  camera_model: pinhole\n"
            "  distortion_coeffs: [0.0034, 0.0007, -0.0020, 0.0002]\n"
            "  distortion_model: equidistant\n  intrinsics: [19.1, 19.0, 31.5, 31.6]\n"
            "  resolution: [64, 64]\n"
            "cam1:\n  T_cam_imu:\n  - [1, 0, 0, -0.05]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n"
            "  - [0, 0, 0, 1]\n  camera_model: pinhole\n"
            "  distortion_coeffs: [0.0034, 0.0007, -0.0020, 0.0002]\n"
            "  distortion_model: equidistant\n  intrinsics: [19.1, 19.0, 31.5, 31.6]\n"
            "  resolution: [64, 64]\n");
  WriteText(dir / "dso/imu_config.yaml",
            "%YAML:1.0\nupdate_rate: 200.0\naccelerometer_noise_density: 0.0028\n"
            "accelerometer_random_walk: 0.00086\ngyroscope_noise_density: 0.00016\n"
            "gyroscope_random_walk: 2.2e-05\n");

  const std::unique_ptr<Dataset> d = OpenDataset(DatasetKind::kTumVi, dir.path().string());
  EXPECT_EQ(d->kind(), DatasetKind::kTumVi);
  ASSERT_EQ(d->rig().num_cameras(), 2);
  EXPECT_EQ(d->rig().camera(0).model_type(), CameraModelType::kEquidistant);
  EXPECT_EQ(d->rig().camera(1).params()[4], 0.0034);
  // T_cam_imu = cam_from_imu: cam0 sits at x = -0.05 in the IMU (body) frame.
  EXPECT_NEAR(d->rig().body_from_cam(0).translation().x(), -0.05, 1e-15);
  EXPECT_NEAR(d->rig().StereoBaseline(0, 1), 0.1, 1e-15);
  ASSERT_TRUE(d->imu().has_value());
  EXPECT_EQ(d->imu()->noise.accel_noise_density, 0.0028);
  EXPECT_EQ(d->imu()->rate_hz, 200.0);
  EXPECT_EQ(d->ground_truth().size(), 2u);
  EXPECT_EQ(d->num_frames(), 4u);
  std::size_t frames = 0, imu = 0;
  Drain(d.get(), &frames, &imu);
  EXPECT_EQ(frames, 4u);
  EXPECT_EQ(imu, 40u);
}

}  // namespace
}  // namespace cairn::io
