// Trajectory metrics with evo's definitions (MichaelGrupp/evo, core/metrics.py, core/filters.py):
// the absolute pose error (APE, also called ATE) and the relative pose error (RPE).
//
// Notation: Q_i reference poses world_from_body, P_i estimate poses (after alignment), matched
// by index (after timestamp association, association.h).
//
// APE (evo APE.process_data): E_i = P_i^-1 Q_i, and per pose
//   kTranslationPart    |t(P_i) - t(Q_i)|                      (metres; = |t(E_i)|)
//   kRotationPart       |R(E_i) - I|_F                         (chordal, no unit)
//   kRotationAngleRad   |angle(R(E_i))|                        (radians, in [0, pi])
//   kRotationAngleDeg   the same in degrees
//   kFullTransformation |E_i - I_4|_F
// RPE (evo RPE.rpe_base, TUM RGB-D notation): for every index pair (i, j)
//   E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j)
// and the same pose relations applied to E_ij (kTranslationPart is |t(E_ij)|).
// Pairs (evo id_pairs_from_delta with all_pairs = false, consecutive pairs):
//   kFrames: ids 0, delta, 2 delta, ... (< n); pairs (ids[k], ids[k+1]).
//   kMeters (evo filter_pairs_by_path): walk the poses accumulating |t_k - t_{k-1}|; when the sum
//            reaches >= delta, emit k and reset the sum to 0 (index 0 is not emitted); pairs
//            (ids[k], ids[k+1]).
//   all_pairs = true (kFrames only): every (i, i + delta).
// The path is that of the ESTIMATE (evo's default) unless pairs_from_reference is set (evo
// --pairs_from_reference). An empty pair list throws std::invalid_argument, as evo raises.
//
// Statistics (evo get_all_statistics, numpy): rmse = sqrt(mean(e^2)), mean, median (mean of the
// two middle values for an even count), std = POPULATION standard deviation (numpy.std, ddof = 0),
// min, max, sse = sum(e^2).
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "cairn/eval/alignment.h"
#include "cairn/eval/association.h"
#include "cairn/factors/se3.h"
#include "cairn/factors/trajectory.h"

namespace cairn::eval {

enum class PoseRelation {
  kTranslationPart,
  kRotationPart,
  kRotationAngleRad,
  kRotationAngleDeg,
  kFullTransformation
};
// "trans_part", "rot_part", "angle_rad", "angle_deg", "full" (evo's --pose_relation names).
std::string ToString(PoseRelation relation);
PoseRelation PoseRelationFromString(const std::string& name);

enum class DeltaUnit { kFrames, kMeters };
// "frames", "m".
std::string ToString(DeltaUnit unit);
DeltaUnit DeltaUnitFromString(const std::string& name);

struct Statistics {
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;  // Population standard deviation.
  double min = 0.0;
  double max = 0.0;
  double sse = 0.0;
  std::size_t count = 0;
};

// Statistics of `errors`; throws std::invalid_argument when it is empty.
Statistics ComputeStatistics(const std::vector<double>& errors);

// The error of one relative/absolute error transform E for `relation` (see above).
double PoseRelationError(const factors::SE3d& E, PoseRelation relation);

// Per-pose APE of matched, already aligned poses (equal sizes, else std::invalid_argument).
std::vector<double> AbsolutePoseErrors(const std::vector<factors::SE3d>& ref,
                                       const std::vector<factors::SE3d>& est,
                                       PoseRelation relation);

// RPE index pairs on `poses` (see above); throws std::invalid_argument when there are none or
// delta is not positive (kFrames: a positive integer).
std::vector<std::pair<std::size_t, std::size_t>> RelativePosePairs(
    const std::vector<factors::SE3d>& poses, double delta, DeltaUnit unit, bool all_pairs);

// Per-pair RPE of matched poses.
std::vector<double> RelativePoseErrors(
    const std::vector<factors::SE3d>& ref, const std::vector<factors::SE3d>& est,
    const std::vector<std::pair<std::size_t, std::size_t>>& pairs, PoseRelation relation);

struct ApeOptions {
  AssociationOptions association;  // Timestamp matching of ref and est.
  AlignmentOptions alignment;      // Default: SE(3) Umeyama on all poses.
  PoseRelation relation = PoseRelation::kTranslationPart;
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

struct RpeOptions {
  AssociationOptions association;
  // Default: not aligned (evo's default for RPE; SE(3) alignment does not change the RPE).
  AlignmentOptions alignment{AlignmentType::kNone};
  PoseRelation relation = PoseRelation::kTranslationPart;
  double delta = 1.0;  // Pair distance, in delta_unit.
  DeltaUnit delta_unit = DeltaUnit::kFrames;
  bool all_pairs = false;             // kFrames only: every (i, i + delta).
  bool pairs_from_reference = false;  // Choose the pairs on the reference's path.
  void Check() const;
};

struct MetricResult {
  std::vector<double> errors;  // One per matched pose (APE) or pair (RPE).
  Statistics statistics;
  std::size_t matched_poses = 0;  // Poses associated by timestamp.
  Similarity alignment;           // Applied to the estimate.
  // RPE only: the index pairs into the matched poses.
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  // Per matched pose (matched_poses entries, association order): the reference timestamp
  // (seconds), the reference position and the ALIGNED estimate position (metres, reference world
  // frame). For plots (plot.h).
  std::vector<double> timestamps;
  std::vector<Eigen::Vector3d> ref_positions;
  std::vector<Eigen::Vector3d> est_positions;
};

// Associates, aligns and evaluates. Throws std::invalid_argument when no poses match.
MetricResult ComputeApe(const factors::Trajectory& ref, const factors::Trajectory& est,
                        const ApeOptions& options = {});
MetricResult ComputeRpe(const factors::Trajectory& ref, const factors::Trajectory& est,
                        const RpeOptions& options = {});

}  // namespace cairn::eval
