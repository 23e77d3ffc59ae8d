#include "cairn/sim/blackout.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "cairn/core/check.h"
#include "cairn/core/strings.h"

namespace cairn::sim {
namespace {

// Frame times within 1 ns of an interval's end points count as equal to them (frame times are
// integer nanoseconds, the ends decimal seconds).
constexpr double kTimeTolerance = 1e-9;

// The whole of `text` as a finite decimal number; throws naming `item` and `what`.
double ParseSeconds(const std::string& text, const std::string& item, const char* what) {
  const char* begin = text.c_str();
  char* end = nullptr;
  const double value = text.empty() ? 0.0 : std::strtod(begin, &end);
  const bool ok = !text.empty() && end == begin + text.size() && std::isfinite(value) &&
                  text.find_first_of("xXnNiI") == std::string::npos;  // no hex, nan, inf
  core::Require(ok, "blackout '", item, "': the ", what, " '", text,
                "' is not a number of seconds (expected START:DURATION, e.g. 12.5:2)");
  return value;
}

}  // namespace

std::vector<BlackoutInterval> ParseBlackoutIntervals(const std::string& text) {
  std::vector<BlackoutInterval> intervals;
  std::size_t from = 0;
  while (from <= text.size()) {
    const std::size_t comma = std::min(text.find(',', from), text.size());
    const std::string item = text.substr(from, comma - from);
    const std::size_t colon = item.find(':');
    core::Require(colon != std::string::npos && item.find(':', colon + 1) == std::string::npos,
                  "blackout '", item, "': expected START:DURATION in seconds (e.g. 12.5:2)");
    BlackoutInterval interval;
    interval.start = ParseSeconds(item.substr(0, colon), item, "start");
    interval.duration = ParseSeconds(item.substr(colon + 1), item, "duration");
    core::Require(interval.start >= 0.0, "blackout '", item,
                  "': the start must be >= 0 (seconds from the sequence start)");
    core::Require(interval.duration > 0.0, "blackout '", item, "': the duration must be > 0");
    intervals.push_back(interval);
    from = comma + 1;
  }
  return intervals;
}

void CheckBlackoutIntervals(const std::vector<BlackoutInterval>& intervals,
                            double sequence_duration) {
  std::vector<std::size_t> order(intervals.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    const BlackoutInterval& b = intervals[i];
    const std::string what = core::StrCat("blackout ", i, " (", ToString(b), ")");
    core::Require(std::isfinite(b.start) && b.start >= 0.0, what,
                  ": the start must be finite and >= 0");
    core::Require(std::isfinite(b.duration) && b.duration > 0.0, what,
                  ": the duration must be finite and > 0");
    core::Require(sequence_duration < 0.0 || b.end() <= sequence_duration + 1e-9, what,
                  ": ends at ", b.end(), " s, after the end of the sequence (", sequence_duration,
                  " s)");
    order[i] = i;
  }
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return intervals[a].start < intervals[b].start; });
  for (std::size_t k = 1; k < order.size(); ++k) {
    const BlackoutInterval& earlier = intervals[order[k - 1]];
    const BlackoutInterval& later = intervals[order[k]];
    core::Require(later.start >= earlier.end(), "blackout ", order[k], " (", ToString(later),
                  ") overlaps blackout ", order[k - 1], " (", ToString(earlier), ")");
  }
}

bool InBlackout(const std::vector<BlackoutInterval>& intervals, double sequence_time) {
  return std::any_of(intervals.begin(), intervals.end(), [&](const BlackoutInterval& b) {
    return sequence_time >= b.start - kTimeTolerance && sequence_time < b.end() - kTimeTolerance;
  });
}

std::string ToString(const BlackoutInterval& interval) {
  return core::StrCat(core::FormatDouble(interval.start, 15), ":",
                      core::FormatDouble(interval.duration, 15));
}

}  // namespace cairn::sim
