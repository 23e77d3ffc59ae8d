// ImuBuffer: bad samples refused with a reason; integration over image times with interpolated
// ends equals the preintegration of the same piecewise-linear signal; uncovered intervals and
// gaps are reported.
#include "cairn/frontend/imu_buffer.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace cairn::frontend {
namespace {

ImuMeasurement Sample(double t) {
  ImuMeasurement s;
  s.timestamp = t;
  s.gyro = Eigen::Vector3d(0.1 * t, -0.2, 0.3);
  s.accel = Eigen::Vector3d(0.5, 9.81, -0.1 * t);
  return s;
}

ImuBuffer FilledBuffer(double t_end, double dt = 0.005) {
  ImuBuffer buffer;
  for (int k = 0; k * dt <= t_end + 1e-12; ++k) {
    EXPECT_EQ(buffer.Add(Sample(k * dt)), ImuSampleStatus::kAccepted);
  }
  return buffer;
}

TEST(ImuBufferTest, RefusesBadSamplesWithAReason) {
  ImuBuffer buffer;
  EXPECT_EQ(buffer.Add(Sample(1.0)), ImuSampleStatus::kAccepted);
  EXPECT_EQ(buffer.Add(Sample(1.0)), ImuSampleStatus::kDuplicateTimestamp);
  EXPECT_EQ(buffer.Add(Sample(0.5)), ImuSampleStatus::kOutOfOrder);
  ImuMeasurement nan = Sample(2.0);
  nan.accel.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(buffer.Add(nan), ImuSampleStatus::kNotFinite);
  ImuMeasurement inf_time = Sample(3.0);
  inf_time.timestamp = std::numeric_limits<double>::infinity();
  EXPECT_EQ(buffer.Add(inf_time), ImuSampleStatus::kNotFinite);
  EXPECT_EQ(buffer.size(), 1u);
  EXPECT_STREQ(ToString(ImuSampleStatus::kOutOfOrder), "out_of_order");
}

TEST(ImuBufferTest, IntegratesBetweenSampleTimesWithInterpolatedEnds) {
  const ImuBuffer buffer = FilledBuffer(1.0);
  const double t0 = 0.1234, t1 = 0.5678;
  const ImuIntegration integration = buffer.Integrate(t0, t1, factors::ImuNoise(), {});
  ASSERT_TRUE(integration.ok());
  EXPECT_NEAR(integration.preintegration->start_time(), t0, 1e-12);
  EXPECT_NEAR(integration.preintegration->delta_t(), t1 - t0, 1e-12);
  EXPECT_FALSE(integration.gap);
  EXPECT_NEAR(integration.largest_gap, 0.005, 1e-9);

  // The same signal fed directly: interpolated ends (the signal is linear in t) and the samples.
  factors::ImuPreintegration expected;
  expected.AddMeasurement(t0, Sample(t0).gyro, Sample(t0).accel);
  for (int k = 25; k * 0.005 < t1; ++k) {
    expected.AddMeasurement(k * 0.005, Sample(k * 0.005).gyro, Sample(k * 0.005).accel);
  }
  expected.AddMeasurement(t1, Sample(t1).gyro, Sample(t1).accel);
  EXPECT_EQ(integration.preintegration->num_samples(), expected.num_samples());
  EXPECT_LT((integration.preintegration->DeltaV() - expected.DeltaV()).norm(), 1e-12);
  EXPECT_LT((integration.preintegration->DeltaP() - expected.DeltaP()).norm(), 1e-12);
}

TEST(ImuBufferTest, IntegratesAnIntervalOnSampleTimes) {
  const ImuBuffer buffer = FilledBuffer(1.0);
  const ImuIntegration integration = buffer.Integrate(0.1, 0.2, factors::ImuNoise(), {});
  ASSERT_TRUE(integration.ok());
  EXPECT_NEAR(integration.preintegration->delta_t(), 0.1, 1e-12);
}

TEST(ImuBufferTest, ReportsIntervalsItDoesNotCover) {
  ImuBuffer buffer;
  EXPECT_EQ(buffer.Integrate(0.0, 1.0, factors::ImuNoise(), {}).status,
            ImuIntegration::Status::kNoData);
  for (int k = 10; k <= 20; ++k) buffer.Add(Sample(k * 0.01));
  // The stream starts after the first image.
  EXPECT_EQ(buffer.Integrate(0.05, 0.15, factors::ImuNoise(), {}).status,
            ImuIntegration::Status::kNoData);
  EXPECT_EQ(buffer.Integrate(0.15, 0.25, factors::ImuNoise(), {}).status,
            ImuIntegration::Status::kNotYetCovered);
  EXPECT_THROW(buffer.Integrate(0.15, 0.15, factors::ImuNoise(), {}), std::invalid_argument);
}

TEST(ImuBufferTest, FlagsAGapLongerThanTheOption) {
  ImuBuffer buffer;
  for (int k = 0; k <= 10; ++k) buffer.Add(Sample(k * 0.005));
  for (int k = 0; k <= 10; ++k) buffer.Add(Sample(0.5 + k * 0.005));
  const ImuIntegration integration = buffer.Integrate(0.01, 0.52, factors::ImuNoise(), {});
  ASSERT_TRUE(integration.ok());
  EXPECT_TRUE(integration.gap);
  EXPECT_NEAR(integration.largest_gap, 0.45, 1e-9);
}

TEST(ImuBufferTest, DiscardKeepsTheSampleBeforeTheCut) {
  ImuBuffer buffer = FilledBuffer(1.0, 0.01);
  buffer.DiscardBefore(0.505);
  EXPECT_NEAR(buffer.front_time(), 0.50, 1e-12);
  EXPECT_TRUE(buffer.Integrate(0.505, 0.6, factors::ImuNoise(), {}).ok());
  EXPECT_EQ(buffer.Samples(0.5, 0.52).size(), 3u);
}

}  // namespace
}  // namespace cairn::frontend
