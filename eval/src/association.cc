#include "cairn/eval/association.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cairn::eval {
namespace {

// Index of the first minimum of |(stamps[j] + offset) - t| (numpy argmin semantics).
std::size_t ClosestIndex(const std::vector<double>& shifted, bool sorted, double t) {
  if (!sorted) {
    std::size_t best = 0;
    for (std::size_t j = 1; j < shifted.size(); ++j) {
      if (std::abs(shifted[j] - t) < std::abs(shifted[best] - t)) best = j;
    }
    return best;
  }
  // Sorted: the minimum is at the first element >= t or the one before it. Equal values before
  // the lower bound would give the same difference, so step back to the first of a run.
  const auto it = std::lower_bound(shifted.begin(), shifted.end(), t);
  std::size_t j = static_cast<std::size_t>(it - shifted.begin());
  if (j == shifted.size()) {
    j = shifted.size() - 1;
  } else if (j > 0 && std::abs(shifted[j - 1] - t) <= std::abs(shifted[j] - t)) {
    j = j - 1;
  }
  while (j > 0 && shifted[j - 1] == shifted[j]) --j;
  return j;
}

}  // namespace

void AssociationOptions::Check() const {
  if (!(max_diff >= 0.0) || !std::isfinite(max_diff)) {
    throw std::invalid_argument("AssociationOptions::max_diff must be finite and >= 0");
  }
  if (!std::isfinite(offset)) {
    throw std::invalid_argument("AssociationOptions::offset must be finite");
  }
}

Association AssociateTrajectories(const factors::Trajectory& ref, const factors::Trajectory& est,
                                  const AssociationOptions& options) {
  options.Check();
  Association result;
  if (ref.empty() || est.empty()) return result;
  // evo: snd_longer = len(est) > len(ref); the shorter one is iterated; the offset is applied to
  // the estimate's stamps (to the iterated stamps with a minus sign when est is the shorter).
  const bool est_longer = est.size() > ref.size();
  const factors::Trajectory& shorter = est_longer ? ref : est;
  const factors::Trajectory& longer = est_longer ? est : ref;
  const double offset = est_longer ? options.offset : -options.offset;

  std::vector<double> shifted(longer.size());
  for (std::size_t j = 0; j < longer.size(); ++j) shifted[j] = longer[j].timestamp + offset;
  const bool sorted = std::is_sorted(shifted.begin(), shifted.end());

  for (std::size_t i = 0; i < shorter.size(); ++i) {
    const double t = shorter[i].timestamp;
    const std::size_t j = ClosestIndex(shifted, sorted, t);
    if (std::abs(shifted[j] - t) <= options.max_diff) {
      result.ref_indices.push_back(est_longer ? i : j);
      result.est_indices.push_back(est_longer ? j : i);
    }
  }
  return result;
}

}  // namespace cairn::eval
