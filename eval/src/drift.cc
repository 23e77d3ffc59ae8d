#include "cairn/eval/drift.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cairn/core/check.h"

namespace cairn::eval {
namespace {

// The Sim(3) scale of the matched poses with reference times in [t0, t1].
double WindowScale(const factors::Trajectory& ref, const factors::Trajectory& est,
                   const Association& matches, double t0, double t1, const char* which) {
  std::vector<Eigen::Vector3d> source, target;
  for (std::size_t k = 0; k < matches.size(); ++k) {
    const double t = ref[matches.ref_indices[k]].timestamp;
    if (t < t0 || t > t1) continue;
    source.push_back(est[matches.est_indices[k]].world_from_body.translation());
    target.push_back(ref[matches.ref_indices[k]].world_from_body.translation());
  }
  core::Require(source.size() >= 3, "ComputeDrift: the ", which, " window holds ", source.size(),
                " matched poses (need >= 3; lengthen DriftOptions.window)");
  Eigen::Matrix3Xd s(3, source.size()), r(3, target.size());
  for (std::size_t k = 0; k < source.size(); ++k) {
    s.col(k) = source[k];
    r.col(k) = target[k];
  }
  return UmeyamaAlignment(s, r, /*with_scale=*/true).scale;
}

}  // namespace

void DriftOptions::Check() const {
  association.Check();
  core::Require(alignment == AlignmentType::kSE3 || alignment == AlignmentType::kSim3,
                "DriftOptions.alignment must be se3 or sim3, got ", ToString(alignment));
  core::RequirePositive("DriftOptions", "window", window);
}

std::string DriftReport::ToString() const {
  char line[200];
  std::snprintf(
      line, sizeof(line), "final %.3f m, end point %.3f m (%.2f %% of %.1f m), scale drift %.1f %%",
      final_error, end_point_error, end_point_error_percent, path_length, scale_drift_percent);
  return line;
}

DriftReport ComputeDrift(const factors::Trajectory& ref, const factors::Trajectory& est,
                         const DriftOptions& options) {
  options.Check();
  const Association matches = AssociateTrajectories(ref, est, options.association);
  core::Require(matches.size() >= 3, "ComputeDrift: ", matches.size(),
                " poses match by timestamp (need >= 3)");
  std::vector<factors::SE3d> q, p;
  for (std::size_t k = 0; k < matches.size(); ++k) {
    q.push_back(ref[matches.ref_indices[k]].world_from_body);
    p.push_back(est[matches.est_indices[k]].world_from_body);
  }
  DriftReport report;
  report.matched_poses = matches.size();
  for (std::size_t k = 1; k < q.size(); ++k) {
    report.path_length += (q[k].translation() - q[k - 1].translation()).norm();
  }
  AlignmentOptions whole;
  whole.type = options.alignment;
  const Similarity S = ComputeAlignment(q, p, whole);
  report.final_error = (S.Apply(p.back()).translation() - q.back().translation()).norm();

  const double first = ref[matches.ref_indices.front()].timestamp;
  const double last = ref[matches.ref_indices.back()].timestamp;
  report.scale_start = WindowScale(ref, est, matches, first, first + options.window, "start");
  report.scale_end = WindowScale(ref, est, matches, last - options.window, last, "end");
  report.scale_drift_percent = 100.0 * std::abs(report.scale_end / report.scale_start - 1.0);

  const double scale = options.alignment == AlignmentType::kSim3 ? report.scale_start : 1.0;
  const factors::SE3d relative = p.front().Inverse() * p.back();
  const factors::SE3d scaled(relative.rotation(), scale * relative.translation());
  report.end_point_error = ((q.front() * scaled).translation() - q.back().translation()).norm();
  report.end_point_error_percent =
      report.path_length > 0.0 ? 100.0 * report.end_point_error / report.path_length : 0.0;
  return report;
}

}  // namespace cairn::eval
