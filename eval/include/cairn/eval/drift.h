// Drift of an odometry estimate against its ground truth: how far from the truth the estimate has
// wandered by the end of a run (what loop closure exists to remove).
//
// After timestamp association (association.h): reference poses Q_i and estimate poses P_i,
// i = 0..n-1 (positions t(.)), reference path length L = sum |t(Q_i) - t(Q_{i-1})|.
//   final_error       |t(S P_{n-1}) - t(Q_{n-1})|, S the alignment of the whole run
//                     (DriftOptions::alignment: SE(3) for metric estimates, Sim(3) for monocular
//                     ones): the last pose's ATE.
//   end_point_error   |t(Q_0 D_{n-1}) - t(Q_{n-1})| with D_i = P_0^-1 P_i, its translation scaled
//                     by scale_start for Sim(3) (by 1 for SE(3)): the estimate started at the true
//                     first pose (evo --align_origin) with the scale of its start, i.e. the
//                     error accumulated from the start; end_point_error_percent = 100 error / L.
//   scale_start,      the Sim(3) Umeyama scales (alignment.h) of the poses in the first and in
//   scale_end         the last `window` seconds (reference times); scale_drift_percent =
//                     100 |scale_end / scale_start - 1|. About 1 and 0 for a metric estimate.
#pragma once

#include <cstddef>
#include <string>

#include "cairn/eval/alignment.h"
#include "cairn/eval/association.h"
#include "cairn/factors/trajectory.h"

namespace cairn::eval {

struct DriftOptions {
  AssociationOptions association;
  // kSE3 or kSim3.
  AlignmentType alignment = AlignmentType::kSE3;
  // Length of the start and end windows of the scale estimates [s], > 0.
  double window = 10.0;
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

struct DriftReport {
  std::size_t matched_poses = 0;
  double path_length = 0.0;              // L [m].
  double final_error = 0.0;              // [m].
  double end_point_error = 0.0;          // [m].
  double end_point_error_percent = 0.0;  // Of L.
  double scale_start = 1.0;
  double scale_end = 1.0;
  double scale_drift_percent = 0.0;
  // One line: "final 0.412 m, end point 0.530 m (0.26 % of 207.4 m), scale drift 0.3 %".
  std::string ToString() const;
};

// Throws std::invalid_argument when fewer than 3 poses match or a window holds fewer than 3
// poses, or their positions all coincide.
DriftReport ComputeDrift(const factors::Trajectory& ref, const factors::Trajectory& est,
                         const DriftOptions& options = DriftOptions());

}  // namespace cairn::eval
