#include "cairn/factors/imu_gravity_factor.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "cairn/factors/sqrt_information.h"

namespace cairn::factors {

SO3d GravityReferenceRotation(const Eigen::Vector3d& gravity) {
  if (!gravity.allFinite() || gravity.norm() <= 0.0) {
    throw std::invalid_argument("GravityReferenceRotation: gravity must be finite and non-zero");
  }
  const Eigen::Quaterniond q =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(0, 0, -1), gravity.normalized());
  return SO3d(q);
}

Eigen::Vector3d TiltedGravity(const Eigen::Vector3d& gravity, const double* tilt) {
  return GravityReferenceRotation(gravity) * (SO3d::Exp(Eigen::Vector3d(tilt[0], tilt[1], 0.0)) *
                                              Eigen::Vector3d(0, 0, -gravity.norm()));
}

ImuGravityFactor::ImuGravityFactor(const ImuPreintegration& preintegration,
                                   const Eigen::Vector3d& gravity)
    : measurement_(preintegration),
      reference_(GravityReferenceRotation(gravity)),
      magnitude_(gravity.norm()) {}

std::unique_ptr<ceres::CostFunction> MakeImuGravityFactor(const ImuPreintegration& preintegration,
                                                          const Eigen::Vector3d& gravity) {
  auto cost =
      std::make_unique<ceres::AutoDiffCostFunction<ImuGravityFactor, 15, 7, 3, 6, 7, 3, 6, 2>>(
          new ImuGravityFactor(preintegration, gravity));
  return std::make_unique<SqrtInformationWeighted>(
      std::move(cost), SqrtInformationFromCovariance(ImuFactorCovariance(preintegration)));
}

}  // namespace cairn::factors
