#include "cairn/sim/blackout.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cairn/sim/default_rig.h"
#include "cairn/sim/sequence_writer.h"
#include "cairn/sim/world.h"

namespace cairn::sim {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// The message of the std::invalid_argument that `f` throws ("" when it throws none).
template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(BlackoutIntervals, ParsesAList) {
  const std::vector<BlackoutInterval> b = ParseBlackoutIntervals("2:1.5,20:2,0:0.05");
  ASSERT_EQ(b.size(), 3u);
  EXPECT_DOUBLE_EQ(b[0].start, 2.0);
  EXPECT_DOUBLE_EQ(b[0].duration, 1.5);
  EXPECT_DOUBLE_EQ(b[0].end(), 3.5);
  EXPECT_DOUBLE_EQ(b[1].start, 20.0);
  EXPECT_DOUBLE_EQ(b[2].duration, 0.05);
  EXPECT_EQ(ToString(b[0]), "2:1.5");
  EXPECT_NO_THROW(CheckBlackoutIntervals(b, 22.0));
}

TEST(BlackoutIntervals, RejectsMalformedItemsNamingThem) {
  EXPECT_THAT(ErrorOf([] { ParseBlackoutIntervals(""); }), HasSubstr("expected START:DURATION"));
  EXPECT_THAT(ErrorOf([] { ParseBlackoutIntervals("2"); }), HasSubstr("blackout '2'"));
  EXPECT_THAT(ErrorOf([] { ParseBlackoutIntervals("2:1:3"); }), HasSubstr("blackout '2:1:3'"));
  EXPECT_THAT(ErrorOf([] { ParseBlackoutIntervals("1:1,a:1"); }),
              HasSubstr("blackout 'a:1': the start 'a' is not a number"));
  EXPECT_THAT(ErrorOf([] { ParseBlackoutIntervals("1:2s"); }),
              HasSubstr("the duration '2s' is not a number"));
  EXPECT_THAT(ErrorOf([] { ParseBlackoutIntervals("1:nan"); }), HasSubstr("is not a number"));
  EXPECT_THAT(ErrorOf([] { ParseBlackoutIntervals("inf:1"); }), HasSubstr("is not a number"));
  EXPECT_THAT(ErrorOf([] { ParseBlackoutIntervals("0x10:1"); }), HasSubstr("is not a number"));
  EXPECT_THAT(ErrorOf([] { ParseBlackoutIntervals("-1:2"); }),
              HasSubstr("blackout '-1:2': the start must be >= 0"));
  EXPECT_THAT(ErrorOf([] { ParseBlackoutIntervals("3:0"); }),
              HasSubstr("blackout '3:0': the duration must be > 0"));
  EXPECT_THAT(ErrorOf([] { ParseBlackoutIntervals("3:1,"); }), HasSubstr("blackout ''"));
}

TEST(BlackoutIntervals, RejectsOverlapsAndIntervalsPastTheEnd) {
  EXPECT_THAT(ErrorOf([] {
                CheckBlackoutIntervals({{5.0, 2.0}, {1.0, 4.5}});
              }),
              HasSubstr("blackout 0 (5:2) overlaps blackout 1 (1:4.5)"));
  EXPECT_NO_THROW(CheckBlackoutIntervals({{5.0, 2.0}, {1.0, 4.0}}));  // Touching is fine.
  EXPECT_THAT(ErrorOf([] {
                CheckBlackoutIntervals({{1.0, 1.0}, {9.0, 2.0}}, 10.0);
              }),
              HasSubstr("blackout 1 (9:2): ends at 11 s, after the end of the sequence (10 s)"));
  EXPECT_THAT(ErrorOf([] {
                CheckBlackoutIntervals({{-1.0, 1.0}});
              }),
              HasSubstr("start must be finite and >= 0"));
  EXPECT_THAT(ErrorOf([] {
                CheckBlackoutIntervals({{1.0, 0.0}});
              }),
              HasSubstr("duration must be finite and > 0"));
}

TEST(BlackoutIntervals, CoverHalfOpenIntervals) {
  const std::vector<BlackoutInterval> b = {{1.0, 0.5}, {3.0, 1.0}};
  EXPECT_FALSE(InBlackout(b, 0.999));
  EXPECT_TRUE(InBlackout(b, 1.0));
  EXPECT_TRUE(InBlackout(b, 1.49));
  EXPECT_FALSE(InBlackout(b, 1.5));
  EXPECT_TRUE(InBlackout(b, 3.7));
  EXPECT_FALSE(InBlackout({}, 3.7));
  // "2:1" at 20 Hz: the 20 frames 2.00 ... 2.95 s, whatever the rounding of k * 0.05.
  int dark = 0;
  for (int k = 0; k < 200; ++k) dark += InBlackout({{2.0, 1.0}}, k * 50000000LL * 1e-9) ? 1 : 0;
  EXPECT_EQ(dark, 20);
  EXPECT_TRUE(InBlackout({{2.0, 1.0}}, 40 * 50000000LL * 1e-9));
  EXPECT_FALSE(InBlackout({{2.0, 1.0}}, 60 * 50000000LL * 1e-9));
}

// A fresh temporary folder (removed at the end).
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() /
              ("cairn_blackout_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

struct TinySequence {
  World world = DefaultWorld(5);
  factors::CameraRig rig = ScaleRigImages(EurocStereoRig(), 0.125);  // 94 x 60
  SE3Spline trajectory = [] {
    ProceduralTrajectoryOptions options;
    options.duration = 0.5;
    options.start_time = 10.0;
    return MakeProceduralTrajectory(options);
  }();
  SequenceWriterOptions options = [] {
    SequenceWriterOptions o;
    o.seed = 2;
    o.write_depth = true;
    o.render.num_threads = 2;
    return o;
  }();
};

// Frames at sequence times 0.2 and 0.25 s (ns 10.2e9, 10.25e9) fall in [0.2, 0.3); 0.3 does not.
TEST(BlackoutSequence, DarkFramesInsideAndUnchangedFramesOutside) {
  TinySequence s;
  const TempDir lit("lit"), dark("dark");
  WriteSequence(lit.path().string(), s.world, s.rig, s.trajectory, s.options);
  s.options.blackouts = {{0.2, 0.1}};
  const SequenceSummary summary =
      WriteSequence(dark.path().string(), s.world, s.rig, s.trajectory, s.options);
  EXPECT_EQ(summary.num_dark_frames, 2);
  EXPECT_THAT(summary.ToString(), HasSubstr("2 dark frames"));
  EXPECT_EQ(ReadFile(dark.path() / "blackouts.csv"),
            "#start [s],duration [s],first dark frame [ns],last dark frame [ns],dark frames\n"
            "0.2,0.1,10200000000,10250000000,2\n");
  int dark_frames = 0;
  for (int k = 0; k <= 10; ++k) {
    const std::string ns = std::to_string(10000000000LL + 50000000LL * k);
    const bool inside = k == 4 || k == 5;
    for (const char* cam : {"cam0", "cam1"}) {
      SCOPED_TRACE(std::string(cam) + " frame " + ns);
      const fs::path image = fs::path("mav0") / cam / "data" / (ns + ".png");
      if (inside) {
        const cv::Mat grey = cv::imread((dark.path() / image).string(), cv::IMREAD_UNCHANGED);
        ASSERT_EQ(grey.type(), CV_8UC1);
        EXPECT_EQ(grey.size(), cv::Size(94, 60));
        EXPECT_EQ(cv::countNonZero(grey), 0);
        ++dark_frames;
      } else {
        EXPECT_EQ(ReadFile(dark.path() / image), ReadFile(lit.path() / image));
      }
    }
    const std::string seconds = NanosecondsToSecondsString(std::stoll(ns));
    const fs::path depth = fs::path("rgbd") / "depth" / (seconds + ".png");
    if (inside) {
      const cv::Mat d = cv::imread((dark.path() / depth).string(), cv::IMREAD_UNCHANGED);
      ASSERT_EQ(d.type(), CV_16UC1);
      EXPECT_EQ(cv::countNonZero(d), 0) << "depth is invalid (0) during a blackout";
    } else {
      EXPECT_EQ(ReadFile(dark.path() / depth), ReadFile(lit.path() / depth));
    }
  }
  EXPECT_EQ(dark_frames, 4);
  // The IMU and the ground truth do not see the blackout.
  for (const char* file : {"mav0/imu0/data.csv", "mav0/state_groundtruth_estimate0/data.csv",
                           "groundtruth.txt", "rgbd/groundtruth.txt", "mav0/cam0/data.csv"}) {
    EXPECT_EQ(ReadFile(dark.path() / file), ReadFile(lit.path() / file)) << file;
  }
}

TEST(BlackoutSequence, RejectsAnIntervalPastTheEndBeforeWritingAnything) {
  TinySequence s;
  const TempDir out("past_end");
  s.options.blackouts = {{0.4, 0.2}};
  EXPECT_THAT(
      ErrorOf([&] { WriteSequence(out.path().string(), s.world, s.rig, s.trajectory, s.options); }),
      HasSubstr("blackout 0 (0.4:0.2): ends at 0.6 s, after the end of the sequence"));
  EXPECT_FALSE(fs::exists(out.path()));
  s.options.blackouts = {{0.1, 0.2}, {0.2, 0.1}};
  EXPECT_THAT(ErrorOf([&] { s.options.Check(); }), HasSubstr("overlaps"));
}

}  // namespace
}  // namespace cairn::sim
