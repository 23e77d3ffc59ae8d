#include "cairn/eval/gravity.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/SVD>

namespace cairn::eval {

double GravityErrorDegrees(const factors::Trajectory& ref, const factors::Trajectory& est,
                           const Eigen::Vector3d& gravity_in_est,
                           const Eigen::Vector3d& gravity_in_ref,
                           const AssociationOptions& association) {
  for (const Eigen::Vector3d* g : {&gravity_in_est, &gravity_in_ref}) {
    if (!g->allFinite() || g->norm() <= 0.0) {
      throw std::invalid_argument("GravityErrorDegrees: gravity must be finite and non-zero");
    }
  }
  const Association matched = AssociateTrajectories(ref, est, association);
  if (matched.size() == 0) {
    throw std::invalid_argument("GravityErrorDegrees: no pose of the estimate associates");
  }
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < matched.size(); ++k) {
    sum += ref[matched.ref_indices[k]].world_from_body.rotation().Matrix() *
           est[matched.est_indices[k]].world_from_body.rotation().Matrix().transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d ref_from_est = svd.matrixU() * d * svd.matrixV().transpose();
  const double cosine = std::clamp(
      (ref_from_est * gravity_in_est).normalized().dot(gravity_in_ref.normalized()), -1.0, 1.0);
  return std::acos(cosine) * 180.0 / M_PI;
}

}  // namespace cairn::eval
