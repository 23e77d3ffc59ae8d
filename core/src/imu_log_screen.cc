#include "cairn/core/imu_log_screen.h"

#include <algorithm>
#include <cmath>

#include "cairn/core/parse_error.h"
#include "cairn/core/strings.h"

namespace cairn::core {
namespace {

constexpr std::array<const char*, 6> kColumnNames = {"w_x", "w_y", "w_z", "a_x", "a_y", "a_z"};

}  // namespace

ImuLogScreen::Verdict ImuLogScreen::Screen(std::size_t line, std::int64_t timestamp_ns,
                                           const std::array<double, 6>& values) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (std::isfinite(values[i])) continue;
    Warn(++counts_.non_finite, line,
         StrCat("non-finite value ", values[i], " in column ", i + 2, " (", kColumnNames[i],
                "): sample dropped"));
    return Verdict::kNonFinite;
  }
  if (!kept_.empty() && timestamp_ns == kept_.back().first) {
    Warn(++counts_.duplicate, line,
         StrCat("duplicate timestamp ", timestamp_ns, " ns (same as line ", kept_.back().second,
                "): sample dropped"));
    return Verdict::kDuplicate;
  }
  if (!kept_.empty() && timestamp_ns < kept_.back().first) {
    Warn(++counts_.out_of_order, line,
         StrCat("timestamp ", timestamp_ns, " ns goes back (after ", kept_.back().first,
                " ns at line ", kept_.back().second, "): sample dropped"));
    return Verdict::kOutOfOrder;
  }
  kept_.emplace_back(timestamp_ns, line);
  ++counts_.kept;
  return Verdict::kKeep;
}

void ImuLogScreen::Warn(std::size_t count, std::size_t line, const std::string& what) {
  if (count <= kMaxListedPerKind)
    warnings_.push_back(ParseError::Location(file_, line) + ": " + what);
}

void ImuLogScreen::Finish() {
  ReportGaps();
  const std::array<std::pair<std::size_t, const char*>, 3> kinds = {
      {{counts_.non_finite, "rows with non-finite values dropped"},
       {counts_.duplicate, "rows with duplicate timestamps dropped"},
       {counts_.out_of_order, "rows with timestamps going back dropped"}}};
  for (const auto& [count, what] : kinds) {
    if (count > kMaxListedPerKind) {
      warnings_.push_back(StrCat(file_, ": ", count - kMaxListedPerKind, " more ", what));
    }
  }
  if (counts_.gaps > kMaxListedPerKind) {
    warnings_.push_back(StrCat(file_, ": ", counts_.gaps - kMaxListedPerKind, " more gaps"));
  }
}

void ImuLogScreen::ReportGaps() {
  if (kept_.size() < 3) return;
  std::vector<std::int64_t> intervals(kept_.size() - 1);
  for (std::size_t i = 1; i < kept_.size(); ++i) {
    intervals[i - 1] = kept_[i].first - kept_[i - 1].first;
  }
  std::vector<std::int64_t> sorted = intervals;
  const auto middle = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
  std::nth_element(sorted.begin(), middle, sorted.end());
  const double period = static_cast<double>(*middle);
  for (std::size_t i = 0; i < intervals.size(); ++i) {
    const double interval = static_cast<double>(intervals[i]);
    if (!(interval > kGapPeriods * period)) continue;
    Warn(++counts_.gaps, kept_[i + 1].second,
         StrCat("gap of ", FormatDouble(interval * 1e-9, 4), " s before this sample (",
                std::llround(interval / period), " sample periods of ",
                FormatDouble(period * 1e-9, 4), " s; line ", kept_[i].second,
                " is the sample before)"));
  }
}

}  // namespace cairn::core
