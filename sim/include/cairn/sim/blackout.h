// Blackouts of a simulated sequence: intervals of all-black frames (lights out, a lens cap), for
// relocalisation tests.
//
// An interval covers the SEQUENCE times [start, start + duration) (seconds since the trajectory's
// start, sequence_writer.h); a camera frame at sequence time t is dark when some interval holds
// t (to within 1 ns: "2:1" at 20 Hz darkens the 20 frames at 2.00, 2.05, ..., 2.95 s). A dark frame
// is grey 0 in every camera, its RGB-D depth is 0 (invalid, the TUM convention for "no depth") and
// its dynamic mask is 0; the IMU and the ground truth are unaffected.
#pragma once

#include <string>
#include <vector>

namespace cairn::sim {

struct BlackoutInterval {
  double start = 0.0;     // [s] since the sequence start, >= 0.
  double duration = 0.0;  // [s], > 0.
  double end() const { return start + duration; }
};

// Parses "START:DURATION" items separated by commas ("2:1.5,20:2"); the seconds are decimal
// numbers. Throws std::invalid_argument naming the item and what is wrong with it (not a
// number, a negative start, a duration <= 0); the order and overlaps are checked by
// CheckBlackoutIntervals.
std::vector<BlackoutInterval> ParseBlackoutIntervals(const std::string& text);

// Throws std::invalid_argument naming the first bad interval (by index and value): a start that
// is negative or not finite, a duration that is not finite and > 0, two intervals that overlap,
// or, when sequence_duration >= 0, an interval that ends after the sequence (sequence_duration
// seconds).
void CheckBlackoutIntervals(const std::vector<BlackoutInterval>& intervals,
                            double sequence_duration = -1.0);

// True when a frame at `sequence_time` (seconds since the sequence start) is dark.
bool InBlackout(const std::vector<BlackoutInterval>& intervals, double sequence_time);

// "START:DURATION" (shortest round-trip decimals).
std::string ToString(const BlackoutInterval& interval);

}  // namespace cairn::sim
