#include "cairn/eval/alignment.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <Eigen/SVD>

#include "cairn/core/enum_names.h"
#include "cairn/core/strings.h"

namespace cairn::eval {
namespace {

void CheckPointSets(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target) {
  if (source.cols() == 0 || source.cols() != target.cols()) {
    throw std::invalid_argument(
        "alignment: source and target must have the same number (>= 1) "
        "of points, got " +
        std::to_string(source.cols()) + " and " + std::to_string(target.cols()));
  }
}

Eigen::Matrix3d RotationZ(double theta) {
  return Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// theta maximising trace(Rz(theta) C).
double BestYaw(const Eigen::Matrix3d& C) {
  return std::atan2(C(0, 1) - C(1, 0), C(0, 0) + C(1, 1));
}

Eigen::Matrix3Xd Positions(const std::vector<factors::SE3d>& poses, std::size_t n) {
  Eigen::Matrix3Xd p(3, static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) p.col(static_cast<Eigen::Index>(i)) = poses[i].translation();
  return p;
}

// Root mean square distance of the points from their mean [m].
double Spread(const Eigen::Matrix3Xd& points) {
  const Eigen::Vector3d mean = points.rowwise().mean();
  return std::sqrt((points.colwise() - mean).squaredNorm() / static_cast<double>(points.cols()));
}

// Throws when the n matched positions cannot fix an alignment of `type` (see the header).
void CheckWellPosed(const Eigen::Matrix3Xd& est, const Eigen::Matrix3Xd& ref, AlignmentType type) {
  const std::string name = ToString(type);
  const Eigen::Index n = est.cols();
  if ((type == AlignmentType::kSE3 || type == AlignmentType::kSim3) && n < kMinUmeyamaPoses) {
    throw std::invalid_argument(core::StrCat("alignment: ", name, " needs at least ",
                                             kMinUmeyamaPoses, " matched poses, got ", n));
  }
  if (type == AlignmentType::kNone || n == 1) return;  // posyaw from one pose: its orientation.
  for (const auto& [points, which] : {std::pair{&ref, "reference"}, std::pair{&est, "estimate"}}) {
    const Eigen::Vector3d mean = points->rowwise().mean();
    if (Spread(*points) > kIdenticalPositionTolerance * std::max(1.0, mean.norm())) continue;
    throw std::invalid_argument(core::StrCat(
        "alignment: the ", which, " positions are all identical (", n, " matched poses at ",
        mean.x(), ", ", mean.y(), ", ", mean.z(), "): the ", name, " alignment is undefined"));
  }
}

}  // namespace

namespace {
constexpr core::EnumNames<AlignmentType, 4> kAlignmentNames("alignment type",
                                                            {{{AlignmentType::kNone, "none"},
                                                              {AlignmentType::kSE3, "se3"},
                                                              {AlignmentType::kSim3, "sim3"},
                                                              {AlignmentType::kPosYaw, "posyaw"}}});
}  // namespace

std::string ToString(AlignmentType type) { return kAlignmentNames.ToString(type); }

AlignmentType AlignmentTypeFromString(const std::string& name) {
  return kAlignmentNames.FromString(name);
}

factors::SE3d Similarity::Apply(const factors::SE3d& est_world_from_body) const {
  return factors::SE3d(
      factors::SO3d::FromMatrix(rotation * est_world_from_body.rotation().Matrix()),
      scale * (rotation * est_world_from_body.translation()) + translation);
}

Eigen::Vector3d Similarity::Apply(const Eigen::Vector3d& point_in_est) const {
  return scale * (rotation * point_in_est) + translation;
}

void AlignmentOptions::Check() const {
  if (num_poses == 0 || num_poses < -1) {
    throw std::invalid_argument("AlignmentOptions::num_poses must be -1 (all) or >= 1");
  }
}

Similarity UmeyamaAlignment(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                            bool with_scale) {
  CheckPointSets(source, target);
  const double n = static_cast<double>(source.cols());
  const Eigen::Vector3d mean_x = source.rowwise().mean();
  const Eigen::Vector3d mean_y = target.rowwise().mean();
  const Eigen::Matrix3Xd x = source.colwise() - mean_x;
  const Eigen::Matrix3Xd y = target.colwise() - mean_y;
  const double sigma_x = x.squaredNorm() / n;
  const Eigen::Matrix3d cov_yx = y * x.transpose() / n;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov_yx, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d W = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) W(2, 2) = -1.0;

  Similarity S;
  S.rotation = svd.matrixU() * W * svd.matrixV().transpose();
  if (with_scale) {
    if (!(sigma_x > 0.0)) {
      throw std::invalid_argument("alignment: Sim(3) needs source points that are not all equal");
    }
    if (!(y.squaredNorm() > 0.0)) {
      throw std::invalid_argument("alignment: Sim(3) needs target points that are not all equal");
    }
    S.scale = (svd.singularValues().asDiagonal() * W).trace() / sigma_x;
  }
  S.translation = mean_y - S.scale * S.rotation * mean_x;
  return S;
}

Similarity PositionYawAlignment(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target) {
  CheckPointSets(source, target);
  const Eigen::Vector3d mean_x = source.rowwise().mean();
  const Eigen::Vector3d mean_y = target.rowwise().mean();
  const Eigen::Matrix3d C = (source.colwise() - mean_x) * (target.colwise() - mean_y).transpose();
  Similarity S;
  S.rotation = RotationZ(BestYaw(C));
  S.translation = mean_y - S.rotation * mean_x;
  return S;
}

Similarity ComputeAlignment(const std::vector<factors::SE3d>& ref,
                            const std::vector<factors::SE3d>& est,
                            const AlignmentOptions& options) {
  options.Check();
  if (ref.empty() || ref.size() != est.size()) {
    throw std::invalid_argument("alignment: ref and est must be matched pose by pose (sizes " +
                                std::to_string(ref.size()) + " and " + std::to_string(est.size()) +
                                ")");
  }
  const std::size_t n = options.num_poses == -1
                            ? ref.size()
                            : std::min(ref.size(), static_cast<std::size_t>(options.num_poses));
  CheckWellPosed(Positions(est, n), Positions(ref, n), options.type);
  Similarity S;
  switch (options.type) {
    case AlignmentType::kNone:
      break;
    case AlignmentType::kSE3:
    case AlignmentType::kSim3:
      S = UmeyamaAlignment(Positions(est, n), Positions(ref, n),
                           options.type == AlignmentType::kSim3);
      break;
    case AlignmentType::kPosYaw:
      if (n == 1) {
        const Eigen::Matrix3d C =
            est[0].rotation().Matrix() * ref[0].rotation().Matrix().transpose();
        S.rotation = RotationZ(BestYaw(C));
        S.translation = ref[0].translation() - S.rotation * est[0].translation();
      } else {
        S = PositionYawAlignment(Positions(est, n), Positions(ref, n));
      }
      break;
  }
  if (options.align_origin) {
    // T0 = ref_0 * aligned_est_0^-1; T0 * S = (s, R0 R, R0 t + t0).
    const factors::SE3d T0 = ref[0] * S.Apply(est[0]).Inverse();
    const Eigen::Matrix3d R0 = T0.rotation().Matrix();
    S.rotation = R0 * S.rotation;
    S.translation = R0 * S.translation + T0.translation();
  }
  return S;
}

std::vector<factors::SE3d> ApplyAlignment(const Similarity& S,
                                          const std::vector<factors::SE3d>& est) {
  std::vector<factors::SE3d> aligned;
  aligned.reserve(est.size());
  for (const factors::SE3d& T : est) aligned.push_back(S.Apply(T));
  return aligned;
}

}  // namespace cairn::eval
