#include "cairn/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include "cairn/core/enum_names.h"

namespace cairn::eval {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Matched pose lists of an association.
void MatchedPoses(const factors::Trajectory& ref, const factors::Trajectory& est,
                  const AssociationOptions& options, std::vector<factors::SE3d>* ref_poses,
                  std::vector<factors::SE3d>* est_poses, std::vector<double>* timestamps) {
  const Association a = AssociateTrajectories(ref, est, options);
  if (a.size() == 0) {
    throw std::invalid_argument("evaluation: no matching timestamps between the reference (" +
                                std::to_string(ref.size()) + " poses) and the estimate (" +
                                std::to_string(est.size()) + " poses) with max_diff " +
                                std::to_string(options.max_diff) + " s and offset " +
                                std::to_string(options.offset) + " s");
  }
  ref_poses->clear();
  est_poses->clear();
  timestamps->clear();
  for (std::size_t k = 0; k < a.size(); ++k) {
    timestamps->push_back(ref[a.ref_indices[k]].timestamp);
    ref_poses->push_back(ref[a.ref_indices[k]].world_from_body);
    est_poses->push_back(est[a.est_indices[k]].world_from_body);
  }
}

void CheckSameSize(std::size_t a, std::size_t b) {
  if (a != b) {
    throw std::invalid_argument("evaluation: ref and est must have the same number of poses (" +
                                std::to_string(a) + " and " + std::to_string(b) + ")");
  }
}

// Associates ref and est, aligns est to ref (result->alignment, result->matched_poses) and returns
// the matched reference poses and the aligned estimate poses.
void MatchAndAlign(const factors::Trajectory& ref, const factors::Trajectory& est,
                   const AssociationOptions& association, const AlignmentOptions& alignment,
                   std::vector<factors::SE3d>* ref_poses, std::vector<factors::SE3d>* aligned,
                   MetricResult* result) {
  std::vector<factors::SE3d> est_poses;
  MatchedPoses(ref, est, association, ref_poses, &est_poses, &result->timestamps);
  result->matched_poses = ref_poses->size();
  result->alignment = ComputeAlignment(*ref_poses, est_poses, alignment);
  *aligned = ApplyAlignment(result->alignment, est_poses);
  result->ref_positions.clear();
  result->est_positions.clear();
  for (std::size_t k = 0; k < aligned->size(); ++k) {
    result->ref_positions.push_back((*ref_poses)[k].translation());
    result->est_positions.push_back((*aligned)[k].translation());
  }
}

}  // namespace

namespace {
constexpr core::EnumNames<PoseRelation, 5> kRelationNames(
    "pose relation", {{{PoseRelation::kTranslationPart, "trans_part"},
                       {PoseRelation::kRotationPart, "rot_part"},
                       {PoseRelation::kRotationAngleRad, "angle_rad"},
                       {PoseRelation::kRotationAngleDeg, "angle_deg"},
                       {PoseRelation::kFullTransformation, "full"}}});
}  // namespace

std::string ToString(PoseRelation relation) { return kRelationNames.ToString(relation); }

PoseRelation PoseRelationFromString(const std::string& name) {
  return kRelationNames.FromString(name);
}

namespace {
constexpr core::EnumNames<DeltaUnit, 2> kDeltaUnitNames("delta unit",
                                                        {{{DeltaUnit::kFrames, "frames"},
                                                          {DeltaUnit::kMeters, "m"}}});
}  // namespace

std::string ToString(DeltaUnit unit) { return kDeltaUnitNames.ToString(unit); }

DeltaUnit DeltaUnitFromString(const std::string& name) { return kDeltaUnitNames.FromString(name); }

Statistics ComputeStatistics(const std::vector<double>& errors) {
  if (errors.empty()) throw std::invalid_argument("statistics: no errors");
  Statistics s;
  s.count = errors.size();
  const double n = static_cast<double>(errors.size());
  double sum = 0.0;
  for (const double e : errors) {
    sum += e;
    s.sse += e * e;
  }
  s.mean = sum / n;
  s.rmse = std::sqrt(s.sse / n);
  double var = 0.0;
  for (const double e : errors) var += (e - s.mean) * (e - s.mean);
  s.std = std::sqrt(var / n);
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  s.min = sorted.front();
  s.max = sorted.back();
  const std::size_t mid = sorted.size() / 2;
  s.median = sorted.size() % 2 == 1 ? sorted[mid] : 0.5 * (sorted[mid - 1] + sorted[mid]);
  return s;
}

double PoseRelationError(const factors::SE3d& E, PoseRelation relation) {
  switch (relation) {
    case PoseRelation::kTranslationPart:
      return E.translation().norm();
    case PoseRelation::kRotationPart:
      return (E.rotation().Matrix() - Eigen::Matrix3d::Identity()).norm();
    case PoseRelation::kRotationAngleRad:
      return E.rotation().Log().norm();
    case PoseRelation::kRotationAngleDeg:
      return E.rotation().Log().norm() * 180.0 / kPi;
    case PoseRelation::kFullTransformation:
      return (E.Matrix() - Eigen::Matrix4d::Identity()).norm();
  }
  throw std::invalid_argument("relation: unknown pose relation");
}

std::vector<double> AbsolutePoseErrors(const std::vector<factors::SE3d>& ref,
                                       const std::vector<factors::SE3d>& est,
                                       PoseRelation relation) {
  CheckSameSize(ref.size(), est.size());
  std::vector<double> errors(ref.size());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    if (relation == PoseRelation::kTranslationPart) {
      errors[i] = (est[i].translation() - ref[i].translation()).norm();
    } else {
      errors[i] = PoseRelationError(est[i].Inverse() * ref[i], relation);
    }
  }
  return errors;
}

std::vector<std::pair<std::size_t, std::size_t>> RelativePosePairs(
    const std::vector<factors::SE3d>& poses, double delta, DeltaUnit unit, bool all_pairs) {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  if (!(delta > 0.0) || !std::isfinite(delta)) {
    throw std::invalid_argument("RPE: delta must be positive");
  }
  if (unit == DeltaUnit::kFrames) {
    if (delta != std::floor(delta)) {
      throw std::invalid_argument("RPE: delta must be an integer for delta unit frames");
    }
    const std::size_t d = static_cast<std::size_t>(delta);
    if (all_pairs) {
      for (std::size_t i = 0; i + d < poses.size(); ++i) pairs.emplace_back(i, i + d);
    } else {
      for (std::size_t i = 0; i + d < poses.size(); i += d) pairs.emplace_back(i, i + d);
    }
  } else {
    if (all_pairs) {
      throw std::invalid_argument("RPE: all_pairs is only supported for delta unit frames");
    }
    std::vector<std::size_t> ids;
    double path = 0.0;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      if (i > 0) path += (poses[i].translation() - poses[i - 1].translation()).norm();
      if (path >= delta) {
        ids.push_back(i);
        path = 0.0;
      }
    }
    for (std::size_t k = 0; k + 1 < ids.size(); ++k) pairs.emplace_back(ids[k], ids[k + 1]);
  }
  if (pairs.empty()) {
    throw std::invalid_argument("RPE: delta = " + std::to_string(delta) + " (" + ToString(unit) +
                                ") produced no pairs among " + std::to_string(poses.size()) +
                                " poses");
  }
  return pairs;
}

std::vector<double> RelativePoseErrors(
    const std::vector<factors::SE3d>& ref, const std::vector<factors::SE3d>& est,
    const std::vector<std::pair<std::size_t, std::size_t>>& pairs, PoseRelation relation) {
  CheckSameSize(ref.size(), est.size());
  std::vector<double> errors;
  errors.reserve(pairs.size());
  for (const auto& [i, j] : pairs) {
    if (i >= ref.size() || j >= ref.size()) {
      throw std::invalid_argument("RPE: pair index out of range");
    }
    const factors::SE3d ref_rel = ref[i].Inverse() * ref[j];
    const factors::SE3d est_rel = est[i].Inverse() * est[j];
    errors.push_back(PoseRelationError(ref_rel.Inverse() * est_rel, relation));
  }
  return errors;
}

void ApeOptions::Check() const {
  association.Check();
  alignment.Check();
}

void RpeOptions::Check() const {
  association.Check();
  alignment.Check();
  if (!(delta > 0.0) || !std::isfinite(delta)) {
    throw std::invalid_argument("RpeOptions::delta must be positive");
  }
  if (delta_unit == DeltaUnit::kFrames && delta != std::floor(delta)) {
    throw std::invalid_argument("RpeOptions::delta must be an integer for delta_unit frames");
  }
  if (all_pairs && delta_unit != DeltaUnit::kFrames) {
    throw std::invalid_argument("RpeOptions::all_pairs is only supported for delta_unit frames");
  }
}

MetricResult ComputeApe(const factors::Trajectory& ref, const factors::Trajectory& est,
                        const ApeOptions& options) {
  options.Check();
  std::vector<factors::SE3d> ref_poses, aligned;
  MetricResult result;
  MatchAndAlign(ref, est, options.association, options.alignment, &ref_poses, &aligned, &result);
  result.errors = AbsolutePoseErrors(ref_poses, aligned, options.relation);
  result.statistics = ComputeStatistics(result.errors);
  return result;
}

MetricResult ComputeRpe(const factors::Trajectory& ref, const factors::Trajectory& est,
                        const RpeOptions& options) {
  options.Check();
  std::vector<factors::SE3d> ref_poses, aligned;
  MetricResult result;
  MatchAndAlign(ref, est, options.association, options.alignment, &ref_poses, &aligned, &result);
  result.pairs = RelativePosePairs(options.pairs_from_reference ? ref_poses : aligned,
                                   options.delta, options.delta_unit, options.all_pairs);
  result.errors = RelativePoseErrors(ref_poses, aligned, result.pairs, options.relation);
  result.statistics = ComputeStatistics(result.errors);
  return result;
}

}  // namespace cairn::eval
