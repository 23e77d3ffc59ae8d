// TUM RGB-D reader: the real fragment (rgb/ only) and complete synthetic sequences (rgb.txt,
// depth.txt, groundtruth.txt) with corrupted variants.
#include <cstdint>
#include <cstdio>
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
using test::ReadLines;
using test::ReadText;
using test::TempDir;
using test::WriteText;
using ::testing::HasSubstr;

TEST(TumRgbdTest, ReadsTheRgbOnlyFragment) {
  CAIRN_REQUIRE_DATA(root, "tum_rgbd_fr3_long_office_household_superglue");
  const std::unique_ptr<Dataset> d = OpenDataset(DatasetKind::kTumRgbd, root);
  EXPECT_EQ(d->kind(), DatasetKind::kTumRgbd);
  EXPECT_EQ(d->name(), "tum_rgbd_fr3_long_office_household_superglue");
  ASSERT_EQ(d->num_frames(), 17u);
  const std::vector<std::int64_t> times = d->frame_timestamps_ns();
  EXPECT_EQ(times.front(), 1341847980722988000);  // rgb/1341847980.722988.png, exactly.
  EXPECT_EQ(times.back(), 1341847996874766000);
  EXPECT_TRUE(d->ground_truth().empty());
  EXPECT_FALSE(d->imu().has_value());
  EXPECT_EQ(d->num_imu_samples(), 0u);
  // fr3 from the folder name: pinhole, TUM's published values.
  ASSERT_EQ(d->rig().num_cameras(), 1);
  EXPECT_EQ(d->rig().camera(0).model_type(), CameraModelType::kPinhole);
  EXPECT_EQ(d->rig().camera(0).params(), (std::vector<double>{535.4, 539.2, 320.1, 247.6}));
  std::int64_t last = 0;
  std::size_t count = 0;
  while (std::optional<Measurement> m = d->Next()) {
    const CameraFrame* f = m->frame();
    ASSERT_NE(f, nullptr);
    EXPECT_GT(f->timestamp_ns, last);
    last = f->timestamp_ns;
    ASSERT_EQ(f->images.size(), 1u);
    EXPECT_EQ(f->images[0].cols, 640);
    EXPECT_EQ(f->images[0].rows, 480);
    EXPECT_EQ(f->images[0].type(), CV_8UC3);
    EXPECT_FALSE(f->has_depth());
    ++count;
    if (count == 3) break;  // Decoding all 17 adds nothing.
  }
  EXPECT_EQ(count, 3u);
  DatasetOptions gray;
  gray.image_mode = ImageMode::kGray;
  EXPECT_EQ(OpenDataset(DatasetKind::kTumRgbd, root, gray)->LoadFrame(16).images[0].type(),
            CV_8UC1);
}

// A complete TUM RGB-D sequence in the layout of rgbd_dataset_freiburg1_xyz: 5 colour frames at
// ~30 Hz, 5 depth frames a few ms apart (one too far from its colour frame), ground truth.
class TumRgbdSyntheticTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = dir_ / "rgbd_dataset_freiburg1_synthetic";
    fs::create_directories(root_ + "/rgb");
    fs::create_directories(root_ + "/depth");
    std::string rgb = "# color images\n# file: 'synthetic.bag'\n# timestamp filename\n";
    std::string depth = "# depth maps\n# file: 'synthetic.bag'\n# timestamp filename\n";
    const char* rgb_times[] = {"1305031102.175304", "1305031102.211214", "1305031102.243211",
                               "1305031102.275326", "1305031102.311267"};
    // Frame 2 has no depth within 20 ms (the nearest is 30 ms away).
    const char* depth_times[] = {"1305031102.160407", "1305031102.226738", "1305031102.273000",
                                 "1305031102.290000", "1305031102.307"};
    for (int i = 0; i < 5; ++i) {
      rgb += std::string(rgb_times[i]) + " rgb/" + rgb_times[i] + ".png\n";
      depth += std::string(depth_times[i]) + " depth/" + depth_times[i] + ".png\n";
      ASSERT_TRUE(cv::imwrite(root_ + "/rgb/" + rgb_times[i] + ".png",
                              cv::Mat(480, 640, CV_8UC3, cv::Scalar(10, 20, 30 + i))));
      ASSERT_TRUE(cv::imwrite(root_ + "/depth/" + depth_times[i] + ".png",
                              cv::Mat(480, 640, CV_16UC1, cv::Scalar(5000 + 1000 * i))));
    }
    WriteText(root_ + "/rgb.txt", rgb);
    WriteText(root_ + "/depth.txt", depth);
    WriteText(root_ + "/groundtruth.txt",
              "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n"
              "1305031102.1758 1.3405 0.6266 1.6575 0.6574 0.6126 -0.2949 -0.3248\n"
              "1305031102.1858 1.3303 0.6256 1.6464 0.6579 0.6161 -0.2932 -0.3189\n"
              "1305031102.1858 1.3303 0.6256 1.6464 0.6579 0.6161 -0.2932 -0.3189\n"
              "1305031102.1958 1.3218 0.6268 1.6438 0.6573 0.6166 -0.2926 -0.3190\n");
  }
  std::unique_ptr<Dataset> Open(const DatasetOptions& options = {}) const {
    return OpenDataset(DatasetKind::kTumRgbd, root_, options);
  }
  void EditLine(const std::string& file, std::size_t line, const std::string& text) const {
    std::vector<std::string> lines = ReadLines(file);
    lines[line - 1] = text;
    WriteText(file, JoinLines(lines));
  }

  TempDir dir_;
  std::string root_;
};

TEST_F(TumRgbdSyntheticTest, AssociatesDepthAndScalesIt) {
  const std::unique_ptr<Dataset> d = Open();
  // fr1 from the folder name, with TUM's five coefficients (k3 included).
  EXPECT_EQ(d->rig().camera(0).model_type(), CameraModelType::kRadialTangentialK3);
  EXPECT_EQ(d->rig().camera(0).params(), std::vector<double>({517.3, 516.5, 318.6, 255.3, 0.2624,
                                                              -0.9531, -0.0054, 0.0026, 1.1633}));
  // Equal consecutive ground-truth times are accepted, as in the real fr2/desk file.
  EXPECT_EQ(d->ground_truth().size(), 4u);
  // Colour frame 2 (t = .243211) has no depth within 20 ms: dropped, as associate.py does.
  ASSERT_EQ(d->num_frames(), 4u);
  const std::vector<std::int64_t> expected_rgb = {1305031102175304000, 1305031102211214000,
                                                  1305031102275326000, 1305031102311267000};
  // Greedy by time difference: .275326 takes .273000 (2.3 ms), .311267 takes .307 (4.3 ms).
  const std::vector<std::int64_t> expected_depth = {1305031102160407000, 1305031102226738000,
                                                    1305031102273000000, 1305031102307000000};
  const std::vector<float> expected_metres = {1.0f, 1.2f, 1.4f, 1.8f};
  for (std::size_t i = 0; i < 4; ++i) {
    SCOPED_TRACE("frame " + std::to_string(i));
    std::optional<Measurement> m = d->Next();
    ASSERT_TRUE(m && m->frame());
    const CameraFrame& f = *m->frame();
    EXPECT_EQ(f.timestamp_ns, expected_rgb[i]);
    ASSERT_TRUE(f.has_depth());
    EXPECT_EQ(f.depth_timestamp_ns, expected_depth[i]);
    ASSERT_EQ(f.depth.type(), CV_32FC1);
    EXPECT_EQ(f.depth.size(), f.images[0].size());
    EXPECT_FLOAT_EQ(f.depth.at<float>(100, 200), expected_metres[i]);
  }
  EXPECT_FALSE(d->Next().has_value());

  DatasetOptions keep;
  keep.keep_frames_without_depth = true;
  keep.tum_intrinsics = TumIntrinsics::kFreiburg3;
  const std::unique_ptr<Dataset> all = Open(keep);
  ASSERT_EQ(all->num_frames(), 5u);
  EXPECT_FALSE(all->LoadFrame(2).has_depth());
  EXPECT_EQ(all->rig().camera(0).params()[0], 535.4);
  DatasetOptions fr2;
  fr2.tum_intrinsics = TumIntrinsics::kFreiburg2;
  const std::unique_ptr<Dataset> freiburg2 = Open(fr2);
  EXPECT_EQ(freiburg2->rig().camera(0).model_type(), CameraModelType::kRadialTangentialK3);
  EXPECT_EQ(
      freiburg2->rig().camera(0).params(),
      std::vector<double>({520.9, 521.0, 325.1, 249.7, 0.2312, -0.7849, -0.0033, -0.0001, 0.9172}));

  // A tighter tolerance drops more frames; a calibration file replaces the preset.
  DatasetOptions tight;
  tight.max_association_difference = 0.005;
  RigCalibration rig;
  rig.rig.AddCamera(
      "kinect",
      factors::Camera::Create(CameraModelType::kPinhole, 640, 480, {500.0, 500.0, 320.0, 240.0}),
      factors::SE3d());
  WriteRigYaml(dir_ / "rig.yaml", rig);
  tight.calibration_path = dir_ / "rig.yaml";
  const std::unique_ptr<Dataset> t = Open(tight);
  EXPECT_EQ(t->num_frames(), 2u);
  EXPECT_EQ(t->rig().camera(0).params()[0], 500.0);
}

TEST_F(TumRgbdSyntheticTest, ReadsMasksBesideTheImagesAndNamesTheFrameOfABadOne) {
  const char* times[] = {"1305031102.175304", "1305031102.211214", "1305031102.243211",
                         "1305031102.275326", "1305031102.311267"};
  fs::create_directories(root_ + "/mask");
  for (int i = 0; i < 5; ++i) {
    cv::Mat mask = cv::Mat::zeros(480, 640, CV_8UC1);
    mask(cv::Rect(10 * i, 20, 30, 40)).setTo(255);
    ASSERT_TRUE(cv::imwrite(root_ + "/mask/" + times[i] + ".png", mask));
  }
  EXPECT_EQ(MaskPathOf(root_ + "/rgb/" + times[0] + ".png"), root_ + "/mask/" + times[0] + ".png");
  // Without load_masks nothing is read.
  EXPECT_TRUE(Open()->LoadFrame(0).masks.empty());
  DatasetOptions options;
  options.load_masks = true;
  options.keep_frames_without_depth = true;  // all 5 frames: index = line - 4
  const CameraFrame frame = Open(options)->LoadFrame(1);
  ASSERT_EQ(frame.masks.size(), 1u);
  ASSERT_EQ(frame.masks[0].type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(frame.masks[0]), 30 * 40);
  EXPECT_EQ(frame.masks[0].at<unsigned char>(20, 10), 255);
  EXPECT_EQ(frame.mask_paths[0], root_ + "/mask/" + times[1] + ".png");
  // A wrong-size mask and a missing one: errors naming the list's line and the frame.
  ASSERT_TRUE(cv::imwrite(root_ + "/mask/" + times[3] + ".png", cv::Mat::zeros(240, 320, CV_8UC1)));
  fs::remove(root_ + "/mask/" + times[4] + ".png");
  const std::unique_ptr<Dataset> d = Open(options);
  try {
    d->LoadFrame(3);
    ADD_FAILURE() << "no error for a wrong-size mask";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr("rgb.txt:7: frame 1305031102275326000: mask '"));
    EXPECT_THAT(e.what(), HasSubstr("is 320x240, the image is 640x480"));
  }
  try {
    d->LoadFrame(4);
    ADD_FAILURE() << "no error for a missing mask";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr("rgb.txt:8: frame 1305031102311267000: mask '"));
    EXPECT_THAT(e.what(), HasSubstr("does not exist (load_masks is set)"));
  }
}

// Issue 14 item 3: `cairn sim --depth` writes <seq>/rgbd/rig.yaml; without --calibration the
// reader uses it instead of the built-in intrinsics (which do not fit the rendered images).
TEST_F(TumRgbdSyntheticTest, PicksUpTheRigYamlBesideTheLists) {
  RigCalibration rig;
  rig.rig.AddCamera(
      "rgb",
      factors::Camera::Create(CameraModelType::kPinhole, 640, 480, {400.0, 401.0, 320.0, 240.0}),
      factors::SE3d());
  WriteRigYaml(root_ + "/rig.yaml", rig);
  const std::unique_ptr<Dataset> d = Open();
  EXPECT_EQ(d->rig().camera(0).params(), (std::vector<double>{400.0, 401.0, 320.0, 240.0}));
  // The override still wins.
  RigCalibration other = rig;
  other.rig = factors::CameraRig();
  other.rig.AddCamera(
      "rgb",
      factors::Camera::Create(CameraModelType::kPinhole, 640, 480, {500.0, 500.0, 320.0, 240.0}),
      factors::SE3d());
  WriteRigYaml(dir_ / "other.yaml", other);
  DatasetOptions options;
  options.calibration_path = dir_ / "other.yaml";
  EXPECT_EQ(Open(options)->rig().camera(0).params()[0], 500.0);
  // A rig.yaml whose size is not the images' is named by the size error.
  rig.rig = factors::CameraRig();
  rig.rig.AddCamera(
      "rgb",
      factors::Camera::Create(CameraModelType::kPinhole, 320, 240, {200.0, 200.0, 160.0, 120.0}),
      factors::SE3d());
  WriteRigYaml(root_ + "/rig.yaml", rig);
  try {
    Open()->LoadFrame(0);
    ADD_FAILURE() << "no exception";
  } catch (const ImageSizeError& e) {
    EXPECT_THAT(e.what(), HasSubstr("(" + root_ + "/rig.yaml) says 320x240"));
  }
}

// Issue 14 item 3: 8-bit depth PNGs are an error when the dataset opens, at the depth list line.
TEST_F(TumRgbdSyntheticTest, EightBitDepthIsAnErrorAtOpen) {
  const std::string depth_image = root_ + "/depth/1305031102.226738.png";
  ASSERT_TRUE(cv::imwrite(depth_image, cv::Mat(480, 640, CV_8UC1, cv::Scalar(3))));
  ExpectError([&] { Open(); }, root_ + "/depth.txt:5: depth image '" + depth_image +
                                   "' is a 8-bit grayscale PNG; TUM depth images are 16-bit "
                                   "single-channel PNGs (value = depth_scale x metres)");
  ASSERT_TRUE(cv::imwrite(depth_image, cv::Mat(480, 640, CV_16UC3, cv::Scalar(3, 3, 3))));
  EXPECT_THROW(Open(), ParseError);
  DatasetOptions listing;  // Listing does not read image headers.
  listing.load_images = false;
  EXPECT_EQ(Open(listing)->num_frames(), 4u);
}

// Issue 14 item 5: a depth.txt cut short drops the colour frames after its end; more than a few
// dropped frames are reported with their count.
TEST_F(TumRgbdSyntheticTest, DroppedColourFramesAreCounted) {
  EXPECT_TRUE(Open()->warnings().empty());  // One frame without depth: associate.py's way.
  // 20 colour frames, depth for the first 5 only.
  std::string rgb = "# color images\n";
  std::string depth = "# depth maps\n";
  for (int i = 0; i < 20; ++i) {
    char t[32];
    std::snprintf(t, sizeof(t), "1305031103.%06d", 100000 + 33000 * i);
    rgb += std::string(t) + " rgb/" + t + ".png\n";
    ASSERT_TRUE(
        cv::imwrite(root_ + "/rgb/" + t + ".png", cv::Mat(480, 640, CV_8UC3, cv::Scalar(1))));
    if (i < 5) {
      depth += std::string(t) + " depth/" + t + ".png\n";
      ASSERT_TRUE(cv::imwrite(root_ + "/depth/" + t + ".png",
                              cv::Mat(480, 640, CV_16UC1, cv::Scalar(5000))));
    }
  }
  WriteText(root_ + "/rgb.txt", rgb);
  WriteText(root_ + "/depth.txt", depth);
  const std::unique_ptr<Dataset> d = Open();
  EXPECT_EQ(d->num_frames(), 5u);
  ASSERT_EQ(d->warnings().size(), 1u);
  EXPECT_EQ(d->warnings()[0], root_ +
                                  "/rgb.txt:7: 15 of 20 colour frames dropped: no depth "
                                  "image within 0.02 s (5 depth images listed)");
}

TEST_F(TumRgbdSyntheticTest, BadInputNamesFileAndLine) {
  const std::string rgb = root_ + "/rgb.txt";
  const std::string depth = root_ + "/depth.txt";
  const std::string row = ReadLines(rgb)[4];
  EditLine(rgb, 5, row + " extra");
  ExpectError([&] { Open(); }, rgb + ":5: expected 2 columns, found 3");
  EditLine(rgb, 5, "1305031102.2x " + row.substr(row.find(' ') + 1));
  ExpectError([&] { Open(); }, rgb + ":5: column 1: '1305031102.2x' is not a time in seconds");
  EditLine(rgb, 5, "1305031102.100000 " + row.substr(row.find(' ') + 1));
  ExpectError([&] { Open(); }, rgb +
                                   ":5: non-monotonic timestamp 1305031102100000000 ns after "
                                   "1305031102175304000 ns");
  EditLine(rgb, 5, row);

  const std::vector<std::string> depth_lines = ReadLines(depth);
  EditLine(depth, 6, depth_lines[4]);
  ExpectError([&] { Open(); }, depth + ":6: duplicate timestamp 1305031102226738000 ns");
  EditLine(depth, 6, depth_lines[5]);

  // Missing and corrupt depth images.
  const std::string depth_image = root_ + "/depth/1305031102.226738.png";
  const std::string png = ReadText(depth_image);
  fs::remove(depth_image);
  ExpectError([&] { Open(); }, depth + ":5: image '" + depth_image + "' does not exist");
  WriteText(depth_image, png.substr(0, png.size() / 3));
  const std::unique_ptr<Dataset> d = Open();
  ExpectError([&] { d->LoadFrame(1); }, depth + ":5: cannot decode image '" + depth_image +
                                            "' (missing, unreadable, truncated or corrupt)");
  // An 8-bit depth image written after the dataset opened is still caught by the decoder.
  cv::imwrite(depth_image, cv::Mat(480, 640, CV_8UC1, cv::Scalar(3)));
  ExpectError([&] { d->LoadFrame(1); },
              depth + ":5: depth image '" + depth_image + "' is not a 16-bit single-channel PNG");
  cv::imwrite(depth_image, cv::Mat(480, 640, CV_16UC1, cv::Scalar(3)));

  // Ground truth lines.
  const std::string gt = root_ + "/groundtruth.txt";
  EditLine(gt, 4, "1305031102.1858 1.3303 0.6256 1.6464 0.6579 0.6161 -0.2932");
  ExpectError([&] { Open(); }, gt + ":4: expected 8 columns, found 7");
}

TEST_F(TumRgbdSyntheticTest, MissingListsAndFolders) {
  const std::string rgb = root_ + "/rgb.txt";
  fs::remove(rgb);
  // Without rgb.txt the rgb/ folder is listed (as in the real fragment) and still associated.
  EXPECT_EQ(Open()->num_frames(), 4u);
  fs::remove_all(root_ + "/rgb");
  ExpectError([&] { Open(); },
              rgb + ": cannot open for reading (no such file, and no 'rgb/' folder)");
  ExpectError([&] { OpenDataset(DatasetKind::kTumRgbd, root_ + "/none"); },
              root_ + "/none: missing folder (dataset folder)");
  fs::create_directories(root_ + "/rgb");
  WriteText(root_ + "/rgb/frame.png", "x");
  ExpectError([&] { Open(); },
              root_ + "/rgb/frame.png: file name: 'frame' is not a time in seconds");
  DatasetOptions options;
  options.ground_truth_path = root_ + "/missing.txt";
  fs::remove(root_ + "/rgb/frame.png");
  WriteText(root_ + "/rgb.txt", "");
  ExpectError([&] { Open(options); }, rgb + ": no colour images");
}

TEST(TumRgbdOptionsTest, CheckNamesTheField) {
  DatasetOptions options;
  options.depth_scale = 0.0;
  EXPECT_THROW(
      {
        try {
          OpenDataset(DatasetKind::kTumRgbd, "/nonexistent", options);
        } catch (const std::invalid_argument& e) {
          EXPECT_THAT(e.what(), HasSubstr("depth_scale"));
          throw;
        }
      },
      std::invalid_argument);
  EXPECT_EQ(DatasetKindFromString("tum_rgbd"), DatasetKind::kTumRgbd);
  EXPECT_EQ(ToString(DatasetKind::kTumVi), "tum_vi");
  try {
    DatasetKindFromString("bonn");
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown dataset kind 'bonn' (known: euroc, tum_rgbd, tum_vi, kitti)");
  }
}

TEST(TumRgbdOptionsTest, LoadsDatasetOptionsFromYaml) {
  TempDir dir;
  const std::string path = dir / "run.yaml";
  WriteText(path,
            "dataset:\n"
            "  image_mode: gray\n"
            "  cameras: [cam0]\n"
            "  ground_truth_format: euroc\n"
            "  max_association_difference: 0.01\n"
            "  tum_intrinsics: fr2\n"
            "  use_imu: false\n");
  const ConfigNode root = ConfigNode::Load(path);
  const DatasetOptions o =
      LoadOptions<DatasetOptions>(root.RequiredChild("dataset"), BindDatasetOptions);
  EXPECT_EQ(o.image_mode, ImageMode::kGray);
  EXPECT_EQ(o.cameras, (std::vector<std::string>{"cam0"}));
  EXPECT_EQ(o.ground_truth_format, TrajectoryFormat::kEuroc);
  EXPECT_EQ(o.max_association_difference, 0.01);
  EXPECT_EQ(o.tum_intrinsics, TumIntrinsics::kFreiburg2);
  EXPECT_FALSE(o.use_imu);
  EXPECT_EQ(o.depth_scale, 5000.0);  // Default kept.

  WriteText(path, "dataset:\n  depth_scale: -1\n");
  ExpectError(
      [&] {
        LoadOptions<DatasetOptions>(ConfigNode::Load(path).RequiredChild("dataset"),
                                    BindDatasetOptions);
      },
      path + ":2: dataset.depth_scale: must be finite and positive");
  WriteText(path, "dataset:\n  depth_scal: 1000\n");
  try {
    LoadOptions<DatasetOptions>(ConfigNode::Load(path).RequiredChild("dataset"),
                                BindDatasetOptions);
    ADD_FAILURE() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ":2: unknown key 'dataset.depth_scal' (known here: "));
  }
  WriteText(path, "dataset:\n  image_mode: sepia\n");
  ExpectError(
      [&] {
        LoadOptions<DatasetOptions>(ConfigNode::Load(path).RequiredChild("dataset"),
                                    BindDatasetOptions);
      },
      path + ":2: dataset.image_mode: unknown image mode 'sepia' (known: unchanged, gray, color)");
}

}  // namespace
}  // namespace cairn::io
