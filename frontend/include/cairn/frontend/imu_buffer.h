// ImuBuffer: the IMU samples the inertial stages have not consumed yet, and their preintegration
// between two times (image timestamps).
//
// Samples (ImuMeasurement) are body-frame (IMU frame) angular rate [rad/s] and specific force
// [m/s^2] at a timestamp [s] (factors/imu_preintegration.h has the measurement model). Add() keeps
// them in time order and refuses, with a reason, a sample that is not finite, repeats the last
// timestamp or goes back in time; nothing throws on bad data.
//
// Integrate(t0, t1) preintegrates [t0, t1] with the stream convention of
// ImuPreintegration::AddMeasurement (each interval between two samples uses their mean); the ends
// t0, t1 are linearly interpolated between the samples around them. It reports instead of
// integrating when the buffer does not cover [t0, t1] (the stream starts after t0, or has not
// reached t1 yet) and flags the largest gap between samples inside the interval, so that the
// caller can drop an IMU factor across a gap longer than it trusts (ImuBufferOptions::max_gap).
#pragma once

#include <cstddef>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/imu_preintegration.h"

namespace cairn::frontend {

// One IMU sample, body (IMU) frame.
struct ImuMeasurement {
  double timestamp = 0.0;                           // [s]
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   // angular rate [rad/s]
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // specific force [m/s^2]
};

struct ImuBufferOptions {
  // A gap between consecutive samples longer than this [s] makes an interval "gapped"
  // (ImuIntegration::gap); EuRoC samples every 5 ms.
  double max_gap = 0.05;
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

enum class ImuSampleStatus { kAccepted, kNotFinite, kDuplicateTimestamp, kOutOfOrder };
// "accepted", "not_finite", "duplicate_timestamp", "out_of_order".
const char* ToString(ImuSampleStatus status);

struct ImuIntegration {
  enum class Status {
    kOk,
    kNoData,        // no sample at or before t0 (the stream starts later, or is empty)
    kNotYetCovered  // the newest sample is before t1
  };
  Status status = Status::kNoData;
  std::shared_ptr<factors::ImuPreintegration> preintegration;  // set when kOk
  double largest_gap = 0.0;                                    // [s] between samples inside
  bool gap = false;  // largest_gap > ImuBufferOptions::max_gap
  bool ok() const { return status == Status::kOk; }
};
// "ok", "no_data", "not_yet_covered".
const char* ToString(ImuIntegration::Status status);

class ImuBuffer {
 public:
  explicit ImuBuffer(ImuBufferOptions options = ImuBufferOptions());

  // Appends a sample; refused (not stored) when a value is not finite, its timestamp equals the
  // last one, or is earlier.
  ImuSampleStatus Add(const ImuMeasurement& sample);

  // Preintegrates [t0, t1] (t0 < t1) at `linearization_bias` with `noise` (see the header).
  ImuIntegration Integrate(double t0, double t1, const factors::ImuNoise& noise,
                           const factors::ImuBias& linearization_bias) const;

  // The samples in [t0, t1] (for the static initialiser).
  std::vector<ImuMeasurement> Samples(double t0, double t1) const;

  // Drops the samples before `t`, except the last one at or before it (kept for interpolation).
  void DiscardBefore(double t);

  bool empty() const { return samples_.empty(); }
  std::size_t size() const { return samples_.size(); }
  // Timestamps of the oldest and newest stored samples (0 when empty).
  double front_time() const { return samples_.empty() ? 0.0 : samples_.front().timestamp; }
  double back_time() const { return samples_.empty() ? 0.0 : samples_.back().timestamp; }
  const ImuBufferOptions& options() const { return options_; }

 private:
  ImuBufferOptions options_;
  std::deque<ImuMeasurement> samples_;
};

}  // namespace cairn::frontend
