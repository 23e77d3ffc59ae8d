// KITTI odometry reader: the real fragment (non-contiguous left frames, one right frame, the
// GTSAM calibration file, times_00.txt and poses_00.txt given explicitly) and the standard
// sequences/XX layout built in a temp folder.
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
using test::ExpectError;
using test::ReadLines;
using test::ReadText;
using test::TempDir;
using test::WriteText;
using ::testing::HasSubstr;

constexpr const char* kKitti = "kitti_odometry_00_first_frames";

DatasetOptions FragmentOptions(const std::string& root) {
  DatasetOptions options;
  options.times_path = root + "/times_00.txt";
  options.calibration_path = root + "/gtsam_VO_calibration00.txt";
  options.ground_truth_path = root + "/poses_00.txt";
  return options;
}

TEST(KittiTest, ReadsTheLeftFramesOfTheFragment) {
  CAIRN_REQUIRE_DATA(root, kKitti);
  DatasetOptions options = FragmentOptions(root);
  options.cameras = {"image_0"};
  const std::unique_ptr<Dataset> d = OpenDataset(DatasetKind::kKitti, root, options);
  EXPECT_EQ(d->kind(), DatasetKind::kKitti);
  EXPECT_EQ(d->name(), kKitti);
  ASSERT_EQ(d->num_frames(), 26u);  // Frames 0-5 and 100-119.
  const std::vector<std::int64_t> times = d->frame_timestamps_ns();
  EXPECT_EQ(times[0], 0);
  EXPECT_EQ(times[1], 103735900);  // times_00.txt line 2: 1.037359e-01.
  // Frame 100 is line 101 of times_00.txt; frame 119 line 120.
  const std::vector<std::string> lines = ReadLines(root + "/times_00.txt");
  EXPECT_EQ(times[6], std::llround(std::stod(lines[100]) * 1e9));
  EXPECT_EQ(times[25], std::llround(std::stod(lines[119]) * 1e9));
  ASSERT_EQ(d->rig().num_cameras(), 1);
  EXPECT_EQ(d->rig().name(0), "cam0");
  EXPECT_EQ(d->rig().camera(0).params(),
            (std::vector<double>{718.856, 718.856, 607.1928, 185.2157}));
  EXPECT_EQ(d->rig().camera(0).width(), 1241);
  EXPECT_EQ(d->rig().camera(0).height(), 376);
  ASSERT_EQ(d->ground_truth().size(), 4541u);
  EXPECT_EQ(d->ground_truth()[1].timestamp, 1.037359e-01);
  EXPECT_FALSE(d->imu().has_value());

  std::optional<Measurement> m = d->Next();
  ASSERT_TRUE(m && m->frame());
  EXPECT_EQ(m->frame()->images[0].type(), CV_8UC1);
  EXPECT_EQ(m->frame()->images[0].cols, 1241);
  EXPECT_EQ(m->frame()->image_paths[0], root + "/image_0/000000.png");
  const CameraFrame last = d->LoadFrame(25);
  EXPECT_EQ(last.image_paths[0], root + "/image_0/000119.png");
  EXPECT_EQ(last.images[0].rows, 376);
}

TEST(KittiTest, StereoCountMismatchOfTheFragment) {
  CAIRN_REQUIRE_DATA(root, kKitti);
  // image_1 holds only frame 0: stereo by default, so the first left frame without a partner
  // is named.
  ExpectError([&] { OpenDataset(DatasetKind::kKitti, root, FragmentOptions(root)); },
              root + "/image_1/000001.png: missing stereo partner of '" + root +
                  "/image_0/000001.png' (image_0 has 26 images, image_1 has 1: mismatched "
                  "stereo counts)");
  DatasetOptions no_times = FragmentOptions(root);
  no_times.cameras = {"image_0"};
  no_times.times_path.clear();
  ExpectError([&] { OpenDataset(DatasetKind::kKitti, root, no_times); },
              root + "/times.txt: cannot open for reading (No such file or directory)");
}

// The standard layout dataset/sequences/00/{image_0, image_1, calib.txt, times.txt} and
// dataset/poses/00.txt, with frame 0 of the fragment (both cameras) and a synthetic frame 1.
class KittiLayoutTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto data = cairn::test::DataPath(kKitti);
    if (!data) CAIRN_SKIP_OR_FAIL() << cairn::test::MissingDataMessage(kKitti);
    sequence_ = dir_ / "dataset/sequences/00";
    for (const std::string cam : {"image_0", "image_1"}) {
      fs::create_directories(sequence_ + "/" + cam);
      fs::copy_file(*data + "/" + cam + "/000000.png", sequence_ + "/" + cam + "/000000.png");
      ASSERT_TRUE(cv::imwrite(sequence_ + "/" + cam + "/000001.png",
                              cv::Mat(376, 1241, CV_8UC1, cv::Scalar(90))));
    }
    WriteText(sequence_ + "/calib.txt",
              "P0: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 0.000000000000e+00 "
              "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 "
              "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00\n"
              "P1: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 "
              "-3.861448000000e+02 0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 "
              "0.000000000000e+00 0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 "
              "0.000000000000e+00\n");
    WriteText(sequence_ + "/times.txt", "0.000000e+00\n1.037359e-01\n");
    const std::vector<std::string> poses = ReadLines(*data + "/poses_00.txt");
    WriteText(dir_ / "dataset/poses/00.txt", poses[0] + "\n" + poses[1] + "\n");
  }
  std::unique_ptr<Dataset> Open(const DatasetOptions& options = {}) const {
    return OpenDataset(DatasetKind::kKitti, sequence_, options);
  }

  TempDir dir_;
  std::string sequence_;
};

TEST_F(KittiLayoutTest, ReadsTheStandardLayout) {
  const std::unique_ptr<Dataset> d = Open();
  EXPECT_EQ(d->name(), "00");
  ASSERT_EQ(d->rig().num_cameras(), 2);
  EXPECT_NEAR(d->rig().StereoBaseline(0, 1), 0.5371657189, 1e-9);
  EXPECT_NEAR(d->rig().body_from_cam(1).translation().x(), 0.5371657189, 1e-9);
  EXPECT_EQ(d->num_frames(), 2u);
  EXPECT_EQ(d->ground_truth().size(), 2u);  // ../../poses/00.txt found.
  std::optional<Measurement> m = d->Next();
  ASSERT_TRUE(m && m->frame());
  ASSERT_EQ(m->frame()->images.size(), 2u);
  EXPECT_EQ(m->frame()->images[1].cols, 1241);
  m = d->Next();
  ASSERT_TRUE(m && m->frame());
  EXPECT_EQ(m->frame()->timestamp_ns, 103735900);
  EXPECT_FALSE(d->Next().has_value());
  // A trailing separator is fine.
  EXPECT_EQ(OpenDataset(DatasetKind::kKitti, sequence_ + "/")->ground_truth().size(), 2u);
}

TEST_F(KittiLayoutTest, BadInputNamesTheFile) {
  const std::string times = sequence_ + "/times.txt";
  WriteText(times, "0.0\n");
  ExpectError([&] { Open(); },
              sequence_ + "/image_0/000001.png: frame 1 has no time in " + times + " (1 lines)");
  WriteText(times, "0.0\n0.0\n");
  ExpectError([&] { Open(); }, times + ":2: duplicate timestamp 0 ns");
  WriteText(times, "0.0 1.0\n0.1\n");
  ExpectError([&] { Open(); }, times + ":1: expected 1 columns, found 2");
  WriteText(times, "0.0\n1.037359e-01\n");

  const std::string calib = sequence_ + "/calib.txt";
  const std::string calib_text = ReadText(calib);
  fs::remove(calib);
  ExpectError([&] { Open(); }, calib + ": cannot open for reading (No such file or directory)");
  WriteText(calib, calib_text.substr(0, calib_text.find("P1:")));
  ExpectError([&] { Open(); }, calib + ": no projection matrix P1 for image_1");
  WriteText(calib, calib_text);

  // Stereo partner missing, odd file names, corrupt images.
  const std::string right = sequence_ + "/image_1/000001.png";
  fs::rename(right, sequence_ + "/image_1/000002.png");
  ExpectError([&] { Open(); }, right + ": missing stereo partner of '" + sequence_ +
                                   "/image_0/000001.png' (image_0 has 2 images, image_1 has 2: "
                                   "mismatched stereo counts)");
  fs::rename(sequence_ + "/image_1/000002.png", right);
  WriteText(sequence_ + "/image_0/left.png", "x");
  ExpectError([&] { Open(); }, sequence_ +
                                   "/image_0/left.png: not a KITTI frame name (expected the "
                                   "frame index, e.g. 000042.png)");
  fs::remove(sequence_ + "/image_0/left.png");
  const std::string png = ReadText(right);
  WriteText(right, png.substr(0, png.size() / 2));
  const std::unique_ptr<Dataset> d = Open();
  ExpectError([&] { d->LoadFrame(1); }, right + ": cannot decode image '" + right +
                                            "' (missing, unreadable, truncated or corrupt)");
  const std::string left = sequence_ + "/image_0/000000.png";
  WriteText(left, "");
  ExpectError([&] { Open(); },
              left + ": cannot decode image '" + left + "' (missing, truncated or corrupt)");
  ExpectError([&] { OpenDataset(DatasetKind::kKitti, dir_ / "dataset"); },
              (dir_ / "dataset/image_0") + ": missing folder (KITTI camera 'image_0')");
}

// A generated mono sequence dataset/sequences/07 (three 40x30 frames, P0 only) and its
// dataset/poses/07.txt: ground-truth pose i is frame i (line i of times.txt).
TEST(KittiPosesTest, PosesArePairedWithFramesByLineAndCountsMustAgree) {
  TempDir dir;
  const std::string sequence = dir / "dataset/sequences/07";
  fs::create_directories(sequence + "/image_0");
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(cv::imwrite(sequence + "/image_0/00000" + std::to_string(i) + ".png",
                            cv::Mat(30, 40, CV_8UC1, cv::Scalar(40 * i))));
  }
  WriteText(sequence + "/calib.txt", "P0: 35 0 20 0 0 35 15 0 0 0 1 0\n");
  const std::string times = sequence + "/times.txt";
  WriteText(times, "0.0\n0.1\n0.25\n");
  const std::string poses = dir / "dataset/poses/07.txt";
  const auto pose_row = [](int i) {
    return "1 0 0 " + std::to_string(i) + " 0 1 0 0 0 0 1 " + std::to_string(2 * i) + "\n";
  };
  WriteText(poses, pose_row(0) + pose_row(1) + pose_row(2));
  const std::unique_ptr<Dataset> d = OpenDataset(DatasetKind::kKitti, sequence);
  ASSERT_EQ(d->num_frames(), 3u);
  ASSERT_EQ(d->ground_truth().size(), 3u);
  const std::vector<std::int64_t> frame_times = d->frame_timestamps_ns();
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(d->ground_truth()[i].timestamp, static_cast<double>(frame_times[i]) * 1e-9);
    EXPECT_EQ(d->ground_truth()[i].world_from_body.translation(), Eigen::Vector3d(i, 0.0, 2.0 * i));
  }
  // A poses file with a row fewer or more than the frames (times.txt) is an error.
  WriteText(poses, pose_row(0) + pose_row(1));
  ExpectError([&] { OpenDataset(DatasetKind::kKitti, sequence); },
              times + ":3: more times than poses: 3 times for the 2 poses of " + poses +
                  " (KITTI pairs poses and times line by line)");
  WriteText(poses, pose_row(0) + pose_row(1) + pose_row(2) + pose_row(3));
  ExpectError([&] { OpenDataset(DatasetKind::kKitti, sequence); },
              times + ":3: only 3 times for the 4 poses of " + poses +
                  " (KITTI pairs poses and times line by line)");
}

}  // namespace
}  // namespace cairn::io
