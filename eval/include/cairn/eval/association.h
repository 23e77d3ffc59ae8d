// Timestamp association of two trajectories, as evo's core/sync.py associate_trajectories.
//
// evo's rule (replicated exactly): let `short` be the trajectory with fewer poses (the
// estimate when both have the same size) and `long` the other. For every pose i of `short`, in
// order, take the pose j of `long` whose shifted time t_est + offset is closest to t_short
// (the first such j on a tie, numpy argmin); keep the pair (i, j) when the absolute difference is
// <= max_diff. Like evo, this does not force uniqueness: two poses of `short` closer together than
// the sampling of `long` can match the same pose of `long` (with the usual max_diff below half
// the sampling period of both trajectories this cannot happen).
#pragma once

#include <cstddef>
#include <vector>

#include "cairn/factors/trajectory.h"

namespace cairn::eval {

struct AssociationOptions {
  // Largest accepted |t_ref - (t_est + offset)| in seconds (evo --t_max_diff, default 0.01).
  double max_diff = 0.01;
  // Added to every estimate timestamp before matching (evo --t_offset), seconds.
  double offset = 0.0;
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// Matched index pairs, in increasing order of the shorter trajectory's index.
struct Association {
  std::vector<std::size_t> ref_indices;
  std::vector<std::size_t> est_indices;
  std::size_t size() const { return ref_indices.size(); }
};

// Associates ref and est by timestamp; an empty result when nothing matches.
Association AssociateTrajectories(const factors::Trajectory& ref, const factors::Trajectory& est,
                                  const AssociationOptions& options = {});

}  // namespace cairn::eval
