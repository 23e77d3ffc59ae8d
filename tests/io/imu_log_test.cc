// IMU logs with bad rows in the EuRoC and TUM-VI readers (dataset.h "IMU logs"): dropped rows and
// their warnings, gaps, a log that starts after the first image, malformed rows; and an image
// whose size is not the calibration's. Every sequence is generated in a temp folder.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cairn/io/calibration.h"
#include "cairn/io/dataset.h"
#include "io/io_test_util.h"

namespace cairn::io {
namespace {

namespace fs = std::filesystem;
using test::ExpectError;
using test::TempDir;
using test::WriteText;
using ::testing::ElementsAre;

constexpr std::int64_t kStart = 1'000'000'000'000;
constexpr std::int64_t kFramePeriod = 50'000'000;  // 20 Hz
constexpr std::int64_t kImuPeriod = 5'000'000;     // 200 Hz
constexpr int kFrames = 4;
constexpr const char* kImuHeader = "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n";

std::string ImuRow(std::int64_t t, const std::string& values = "0.01,-0.02,0.03,9.7,0.1,-0.2") {
  return std::to_string(t) + "," + values + "\n";
}

// A mono EuRoC sequence: kFrames 32x24 images of cam0 at 20 Hz, its sensor.yaml (resolution
// `calibrated_width` x 24), and mav0/imu0/data.csv = `imu_csv`.
class ImuLogTest : public ::testing::Test {
 protected:
  void Write(const std::string& imu_csv, int calibrated_width = 32) const {
    const fs::path cam0 = dir_.path() / "mav0" / "cam0";
    fs::create_directories(cam0 / "data");
    std::string rows = "#timestamp [ns],filename\n";
    for (int i = 0; i < kFrames; ++i) {
      const std::string t = std::to_string(kStart + i * kFramePeriod);
      rows.append(t).append(",").append(t).append(".png\n");
      ASSERT_TRUE(cv::imwrite((cam0 / "data" / (t + ".png")).string(),
                              cv::Mat(24, 32, CV_8UC1, cv::Scalar(20 * i))));
    }
    WriteText((cam0 / "data.csv").string(), rows);
    CameraCalibration calibration;
    calibration.name = "cam0";
    calibration.camera = factors::Camera::Create(factors::CameraModelType::kPinhole,
                                                 calibrated_width, 24, {30.0, 30.0, 16.0, 12.0});
    WriteEurocCameraYaml((cam0 / "sensor.yaml").string(), calibration, "generated cam0");
    WriteText(Imu(), imu_csv);
  }
  // Rows every 5 ms over the frames' interval, from `first` (default: the first frame's time).
  static std::string CleanRows(std::int64_t first = kStart) {
    std::string rows;
    for (std::int64_t t = first; t <= kStart + (kFrames - 1) * kFramePeriod; t += kImuPeriod) {
      rows += ImuRow(t);
    }
    return rows;
  }
  std::unique_ptr<Dataset> Open(DatasetKind kind = DatasetKind::kEuroc) const {
    return OpenDataset(kind, dir_.path().string());
  }
  std::string Imu() const { return dir_ / "mav0/imu0/data.csv"; }

  TempDir dir_;
};

// The whole stream: frames and IMU samples in non-decreasing time order.
void Drain(Dataset* dataset, std::size_t* frames, std::size_t* imu) {
  *frames = *imu = 0;
  std::int64_t last = 0;
  while (std::optional<Measurement> m = dataset->Next()) {
    ASSERT_GE(m->timestamp_ns(), last);
    last = m->timestamp_ns();
    ++*(m->frame() != nullptr ? frames : imu);
  }
}

TEST_F(ImuLogTest, ACleanLogHasNoWarnings) {
  Write(kImuHeader + CleanRows());
  const std::unique_ptr<Dataset> d = Open();
  EXPECT_EQ(d->num_imu_samples(), 31u);
  EXPECT_TRUE(d->warnings().empty());
  EXPECT_EQ(d->imu_log_counts().kept, 31u);
  EXPECT_EQ(d->imu_log_counts().dropped(), 0u);
}

TEST_F(ImuLogTest, NonFiniteDuplicateAndBackwardRowsAreDroppedWithWarnings) {
  // Lines: 1 header, 2..5 good, 6 NaN gyro, 7 inf accel, 8 duplicate of line 5, 9 goes back,
  // then the rest.
  std::string csv = kImuHeader;
  for (int i = 0; i < 4; ++i) csv += ImuRow(kStart + i * kImuPeriod);
  csv += ImuRow(kStart + 4 * kImuPeriod, "0.01,nan,0.03,9.7,0.1,-0.2");
  csv += ImuRow(kStart + 5 * kImuPeriod, "0.01,-0.02,0.03,9.7,inf,-0.2");
  csv += ImuRow(kStart + 3 * kImuPeriod);
  csv += ImuRow(kStart + kImuPeriod);
  csv += CleanRows(kStart + 4 * kImuPeriod);
  Write(csv);
  for (const DatasetKind kind : {DatasetKind::kEuroc, DatasetKind::kTumVi}) {
    SCOPED_TRACE(ToString(kind));
    const std::unique_ptr<Dataset> d = Open(kind);
    EXPECT_EQ(d->num_imu_samples(), 31u);
    const ImuLogCounts& c = d->imu_log_counts();
    EXPECT_EQ(c.kept, 31u);
    EXPECT_EQ(c.non_finite, 2u);
    EXPECT_EQ(c.duplicate, 1u);
    EXPECT_EQ(c.out_of_order, 1u);
    const std::string t3 = std::to_string(kStart + 3 * kImuPeriod);
    EXPECT_THAT(d->warnings(),
                ElementsAre(Imu() + ":6: non-finite value nan in column 3 (w_y): sample dropped",
                            Imu() + ":7: non-finite value inf in column 6 (a_y): sample dropped",
                            Imu() + ":8: duplicate timestamp " + t3 +
                                " ns (same as line 5): sample dropped",
                            Imu() + ":9: timestamp " + std::to_string(kStart + kImuPeriod) +
                                " ns goes back (after " + t3 + " ns at line 5): sample dropped"));
    std::size_t frames = 0, imu = 0;
    Drain(d.get(), &frames, &imu);
    EXPECT_EQ(frames, static_cast<std::size_t>(kFrames));
    EXPECT_EQ(imu, 31u);
  }
}

TEST_F(ImuLogTest, AGapIsReportedAndItsSamplesKept) {
  // The rows after 50 ms and before 145 ms are missing: 95 ms (19 periods) between the samples
  // around the hole.
  std::string csv = kImuHeader;
  std::size_t line = 1, line_after = 0;
  for (std::int64_t t = kStart; t <= kStart + 150'000'000; t += kImuPeriod) {
    if (t > kStart + 50'000'000 && t < kStart + 145'000'000) continue;
    csv += ImuRow(t);
    ++line;
    if (t == kStart + 145'000'000) line_after = line;
  }
  Write(csv);
  const std::unique_ptr<Dataset> d = Open();
  EXPECT_EQ(d->imu_log_counts().gaps, 1u);
  EXPECT_EQ(d->imu_log_counts().dropped(), 0u);
  EXPECT_EQ(d->num_imu_samples(), 13u);
  EXPECT_THAT(d->warnings(),
              ElementsAre(Imu() + ":" + std::to_string(line_after) +
                          ": gap of 0.095 s before this sample (19 sample "
                          "periods of 0.005 s; line " +
                          std::to_string(line_after - 1) + " is the sample before)"));
}

TEST_F(ImuLogTest, ALogThatStartsAfterTheFirstImageIsLegal) {
  // The IMU starts at the third frame: the stream opens with two frames, then IMU before frame 2.
  Write(kImuHeader + CleanRows(kStart + 2 * kFramePeriod));
  const std::unique_ptr<Dataset> d = Open();
  EXPECT_TRUE(d->warnings().empty());
  for (int i = 0; i < 2; ++i) {
    std::optional<Measurement> m = d->Next();
    ASSERT_TRUE(m && m->frame());
    EXPECT_EQ(m->frame()->index, static_cast<std::size_t>(i));
  }
  std::optional<Measurement> m = d->Next();
  ASSERT_TRUE(m && m->imu());
  EXPECT_EQ(m->imu()->timestamp_ns, kStart + 2 * kFramePeriod);
  d->Rewind();
  std::size_t frames = 0, imu = 0;
  Drain(d.get(), &frames, &imu);
  EXPECT_EQ(frames, static_cast<std::size_t>(kFrames));
  EXPECT_EQ(imu, 11u);
}

TEST_F(ImuLogTest, MalformedRowsAreStillErrors) {
  Write(kImuHeader + ImuRow(kStart) + ImuRow(kStart + kImuPeriod, "0.01,-0.02,0.03,9.7,0.1"));
  ExpectError([&] { Open(); }, Imu() + ":3: expected 7 columns, found 6");
  Write(kImuHeader + ImuRow(kStart) + ImuRow(kStart + kImuPeriod, "0.01,-0.02,abc,9.7,0.1,-0.2"));
  ExpectError([&] { Open(); }, Imu() + ":3: column 4: 'abc' is not a number");
  Write(std::string(kImuHeader) + "12x,0.01,-0.02,0.03,9.7,0.1,-0.2\n");
  ExpectError([&] { Open(); },
              Imu() + ":2: column 1: '12x' is not a timestamp in integer nanoseconds");
}

TEST_F(ImuLogTest, AnImageOfAnotherSizeThanTheCalibrationNamesBothFiles) {
  Write(kImuHeader + CleanRows(), /*calibrated_width=*/40);
  const std::unique_ptr<Dataset> d = Open();  // Opening does not decode images.
  const std::string t0 = std::to_string(kStart);
  const std::string image = dir_ / ("mav0/cam0/data/" + t0 + ".png");
  const std::string message = (dir_ / "mav0/cam0/data.csv") + ":2: image '" + image +
                              "' is 32x24, the calibration of camera 'cam0' (" +
                              (dir_ / "mav0/cam0/sensor.yaml") + ") says 40x24";
  ExpectError([&] { d->LoadFrame(0); }, message);
  EXPECT_THROW(d->LoadFrame(0), ImageSizeError);
  std::optional<Measurement> m = d->Next();  // The IMU sample at the frame's time comes first.
  ASSERT_TRUE(m && m->imu());
  ExpectError([&] { d->Next(); }, message);
}

}  // namespace
}  // namespace cairn::io
