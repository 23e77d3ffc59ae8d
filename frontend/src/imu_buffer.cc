#include "cairn/frontend/imu_buffer.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "cairn/core/check.h"
#include "cairn/core/enum_names.h"

namespace cairn::frontend {
namespace {

constexpr core::EnumNames<ImuSampleStatus, 4> kSampleStatusNames(
    "IMU sample status", {{{ImuSampleStatus::kAccepted, "accepted"},
                           {ImuSampleStatus::kNotFinite, "not_finite"},
                           {ImuSampleStatus::kDuplicateTimestamp, "duplicate_timestamp"},
                           {ImuSampleStatus::kOutOfOrder, "out_of_order"}}});
constexpr core::EnumNames<ImuIntegration::Status, 3> kIntegrationStatusNames(
    "IMU integration status", {{{ImuIntegration::Status::kOk, "ok"},
                                {ImuIntegration::Status::kNoData, "no_data"},
                                {ImuIntegration::Status::kNotYetCovered, "not_yet_covered"}}});

// The sample linearly interpolated at time t between a (t_a <= t) and b (t <= t_b).
ImuMeasurement Interpolate(const ImuMeasurement& a, const ImuMeasurement& b, double t) {
  const double span = b.timestamp - a.timestamp;
  const double w = span > 0.0 ? (t - a.timestamp) / span : 0.0;
  ImuMeasurement s;
  s.timestamp = t;
  s.gyro = (1.0 - w) * a.gyro + w * b.gyro;
  s.accel = (1.0 - w) * a.accel + w * b.accel;
  return s;
}

bool Finite(const ImuMeasurement& s) {
  return std::isfinite(s.timestamp) && s.gyro.allFinite() && s.accel.allFinite();
}

}  // namespace

const char* ToString(ImuSampleStatus status) { return kSampleStatusNames.ToString(status); }
const char* ToString(ImuIntegration::Status status) {
  return kIntegrationStatusNames.ToString(status);
}

void ImuBufferOptions::Check() const {
  core::RequirePositive("ImuBufferOptions", "max_gap", max_gap);
}

ImuBuffer::ImuBuffer(ImuBufferOptions options) : options_(options) { options_.Check(); }

ImuSampleStatus ImuBuffer::Add(const ImuMeasurement& sample) {
  if (!Finite(sample)) return ImuSampleStatus::kNotFinite;
  if (!samples_.empty()) {
    if (sample.timestamp == samples_.back().timestamp) return ImuSampleStatus::kDuplicateTimestamp;
    if (sample.timestamp < samples_.back().timestamp) return ImuSampleStatus::kOutOfOrder;
  }
  samples_.push_back(sample);
  return ImuSampleStatus::kAccepted;
}

ImuIntegration ImuBuffer::Integrate(double t0, double t1, const factors::ImuNoise& noise,
                                    const factors::ImuBias& linearization_bias) const {
  core::Require(std::isfinite(t0) && std::isfinite(t1) && t0 < t1,
                "ImuBuffer::Integrate: needs t0 < t1, got ", t0, ", ", t1);
  ImuIntegration out;
  if (samples_.empty() || samples_.front().timestamp > t0) {
    out.status = ImuIntegration::Status::kNoData;
    return out;
  }
  if (samples_.back().timestamp < t1) {
    out.status = ImuIntegration::Status::kNotYetCovered;
    return out;
  }
  // first: the last sample at or before t0; last: the first sample at or after t1.
  const auto by_time = [](const ImuMeasurement& s, double t) { return s.timestamp < t; };
  auto after_t0 =
      std::upper_bound(samples_.begin(), samples_.end(), t0,
                       [](double t, const ImuMeasurement& s) { return t < s.timestamp; });
  auto first = std::prev(after_t0);
  auto last = std::lower_bound(samples_.begin(), samples_.end(), t1, by_time);

  auto preintegration = std::make_shared<factors::ImuPreintegration>(noise, linearization_bias);
  preintegration->Reserve(static_cast<int>(std::distance(first, last)) + 2);
  const ImuMeasurement start = Interpolate(*first, *std::next(first), t0);
  preintegration->AddMeasurement(start.timestamp, start.gyro, start.accel);
  double previous = first->timestamp;
  for (auto it = std::next(first); it != last; ++it) {
    out.largest_gap = std::max(out.largest_gap, it->timestamp - previous);
    previous = it->timestamp;
    preintegration->AddMeasurement(it->timestamp, it->gyro, it->accel);  // in (t0, t1)
  }
  out.largest_gap = std::max(out.largest_gap, last->timestamp - previous);
  const ImuMeasurement end = Interpolate(*std::prev(last), *last, t1);
  preintegration->AddMeasurement(end.timestamp, end.gyro, end.accel);
  out.gap = out.largest_gap > options_.max_gap;
  out.preintegration = std::move(preintegration);
  out.status = ImuIntegration::Status::kOk;
  return out;
}

std::vector<ImuMeasurement> ImuBuffer::Samples(double t0, double t1) const {
  std::vector<ImuMeasurement> out;
  for (const ImuMeasurement& s : samples_) {
    if (s.timestamp >= t0 && s.timestamp <= t1) out.push_back(s);
  }
  return out;
}

void ImuBuffer::DiscardBefore(double t) {
  while (samples_.size() >= 2 && samples_[1].timestamp <= t) samples_.pop_front();
}

}  // namespace cairn::frontend
