// Screening of the rows of a recorded IMU log, shared by the readers of io/ (EuRoC, TUM-VI
// imu0/data.csv) and sim/ (ReadAslImuCsv): which well-formed rows are kept, and a warning for
// every other one. Malformed rows (wrong column count, text that is not a number) are not its
// business: the readers throw ParseError for them before calling Screen().
//
// A row is DROPPED, with a warning naming "<file>:<line>", when
//   - one of its six values (gyro x y z [rad/s], accel x y z [m/s^2]) is NaN or infinite,
//   - its timestamp equals the last kept one (the first of the equal rows is kept),
//   - its timestamp is earlier than the last kept one (the log went back in time; the rows are
//     dropped until the log passes the last kept time again).
// A gap is only REPORTED (the samples are kept; the pipeline decides what to do with it):
// Finish() warns about every interval between consecutive kept samples longer than
// kGapPeriods = 10 sample periods, the period being the median interval of the kept samples
// (gaps are not looked for with fewer than 3 kept samples).
//
// Warnings are kept verbatim for the first kMaxListedPerKind rows of each kind; the rest of a
// kind is summed up in one line at the end ("<file>: 120 more rows with non-finite values
// dropped"), so that a badly broken log gives a readable list. counts() has every number.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace cairn::core {

// How many rows of an IMU log were kept, dropped (by reason) and how many gaps were reported.
struct ImuLogCounts {
  std::size_t kept = 0;
  std::size_t non_finite = 0;    // dropped: a NaN or infinite value
  std::size_t duplicate = 0;     // dropped: the same timestamp as the last kept row
  std::size_t out_of_order = 0;  // dropped: a timestamp before the last kept row's
  std::size_t gaps = 0;          // reported, not dropped
  std::size_t dropped() const { return non_finite + duplicate + out_of_order; }
};

class ImuLogScreen {
 public:
  enum class Verdict { kKeep, kNonFinite, kDuplicate, kOutOfOrder };

  static constexpr double kGapPeriods = 10.0;
  static constexpr std::size_t kMaxListedPerKind = 10;

  // `file` names the log in every warning.
  explicit ImuLogScreen(std::string file) : file_(std::move(file)) {}

  // The verdict on the row at `line` (1-based) with its timestamp and its six values (gyro, then
  // accel); a row that is not kept gets a warning.
  Verdict Screen(std::size_t line, std::int64_t timestamp_ns, const std::array<double, 6>& values);

  // Reports the gaps and sums up the rows not listed; call once, after the last row.
  void Finish();

  const std::vector<std::string>& warnings() const { return warnings_; }
  const ImuLogCounts& counts() const { return counts_; }

 private:
  // Adds "<file>:<line>: <what>" unless `count` (the rows of that kind so far, this one
  // included) is past kMaxListedPerKind.
  void Warn(std::size_t count, std::size_t line, const std::string& what);
  void ReportGaps();

  std::string file_;
  std::vector<std::string> warnings_;
  ImuLogCounts counts_;
  // Timestamp [ns] and line of every kept row.
  std::vector<std::pair<std::int64_t, std::size_t>> kept_;
};

}  // namespace cairn::core
