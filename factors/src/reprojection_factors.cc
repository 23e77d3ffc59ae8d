// Definitions and explicit instantiations of the reprojection factors (reprojection_factors.h).
// All Ceres autodiff instantiations of the visual residuals live in this one translation unit.
#include "cairn/factors/reprojection_factors.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include <ceres/autodiff_cost_function.h>

#include "cairn/core/check.h"
#include "cairn/factors/pose_manifold.h"
#include "cairn/factors/sqrt_information.h"

namespace cairn::factors {
namespace {

using RowMatrix23 = Eigen::Matrix<double, 2, 3, Eigen::RowMajor>;

[[noreturn]] void ThrowInvalid(const char* factor, const char* field, const std::string& what) {
  core::Fail(factor, ": ", field, " ", what);
}

template <typename Derived>
const Derived& CheckFinite(const Eigen::MatrixBase<Derived>& m, const char* factor,
                           const char* field) {
  if (!m.allFinite()) ThrowInvalid(factor, field, "is not finite");
  return m.derived();
}

// Finite, and accepted by the model's CheckParams (whose message names the bad parameter).
template <typename CameraModel>
const ModelIntrinsics<CameraModel>& CheckIntrinsics(const ModelIntrinsics<CameraModel>& intrinsics,
                                                    const char* factor, const char* field) {
  CheckFinite(intrinsics, factor, field);
  const std::string message = CameraModel::CheckParams(intrinsics.data());
  if (!message.empty()) ThrowInvalid(factor, field, "(" + message + ")");
  return intrinsics;
}

const SE3d& CheckPose(const SE3d& pose, const char* factor, const char* field) {
  if (!pose.rotation().quaternion().coeffs().allFinite() || !pose.translation().allFinite()) {
    ThrowInvalid(factor, field, "is not finite");
  }
  return pose;
}

// The rotation of cam_from_body, after checking body_from_cam (the factors store R and t apart).
Eigen::Matrix3d CamFromBodyRotation(const SE3d& body_from_cam, const char* factor,
                                    const char* field) {
  return CheckPose(body_from_cam, factor, field).Inverse().rotation().Matrix();
}

const Eigen::Vector3d& CheckBearing(const Eigen::Vector3d& bearing, const char* factor) {
  CheckFinite(bearing, factor, "bearing_in_host_cam");
  if (bearing.squaredNorm() == 0.0) ThrowInvalid(factor, "bearing_in_host_cam", "is zero");
  return bearing;
}

double CheckPositive(double value, const char* factor, const char* field) {
  if (!std::isfinite(value) || value <= 0.0) {
    std::ostringstream what;
    what << "must be finite and > 0, got " << value;
    ThrowInvalid(factor, field, what.str());
  }
  return value;
}

// The sqrt information I / sigma of `size` residuals with the same sigma.
Eigen::MatrixXd IsotropicSqrtInformation(int size, double sigma, const char* factor,
                                         const char* field) {
  CheckPositive(sigma, factor, field);
  return Eigen::MatrixXd::Identity(size, size) / sigma;
}

// Writes the pose (lifted tangent) and point Jacobians of a residual r(p_b), p_b =
// world_from_body^-1 p_w, given d_r_d_p_b:
//   d p_b / d xi = [-I, hat(p_b)]  (right perturbation of world_from_body),
//   d p_b / d p_w = R_wb^T.
template <int kRows>
void WritePosePointJacobians(const Eigen::Matrix<double, kRows, 3>& d_r_d_point_in_body,
                             const Eigen::Vector3d& point_in_body,
                             const Eigen::Matrix3d& world_from_body_rotation,
                             const double* world_from_body, double** jacobians) {
  if (jacobians[0] != nullptr) {
    Eigen::Matrix<double, kRows, 6> d_r_d_tangent;
    d_r_d_tangent.template leftCols<3>() = -d_r_d_point_in_body;
    d_r_d_tangent.template rightCols<3>().noalias() =
        d_r_d_point_in_body * SO3d::Hat(point_in_body);
    LiftSE3Jacobian<kRows>(d_r_d_tangent, world_from_body, jacobians[0]);
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, kRows, 3, Eigen::RowMajor>> d_r_d_point(jacobians[1]);
    d_r_d_point.noalias() = d_r_d_point_in_body * world_from_body_rotation.transpose();
  }
}

bool WantsJacobians(double** jacobians, int num_blocks) {
  if (jacobians == nullptr) return false;
  for (int i = 0; i < num_blocks; ++i) {
    if (jacobians[i] != nullptr) return true;
  }
  return false;
}

// The front half of the pose + world-point factors (blocks [world_from_body, point_in_world]):
// p_b = T_wb^-1 p_w, p_c = cam_from_body p_b, uv = pi(p_c), with d uv / d p_c when requested.
// False outside the camera model's domain.
template <typename CameraModel>
bool ProjectWorldPoint(const double* intrinsics, const Eigen::Matrix3d& cam_from_body_rotation,
                       const Eigen::Vector3d& cam_from_body_translation,
                       double const* const* parameters, Eigen::Matrix3d* R_wb,
                       Eigen::Vector3d* point_in_body, Eigen::Vector3d* point_in_cam, double* uv,
                       RowMatrix23* d_uv_d_point_in_cam) {
  const SE3d world_from_body = SE3d::FromData(parameters[0]);
  *R_wb = world_from_body.rotation().Matrix();
  const Eigen::Map<const Eigen::Vector3d> point_in_world(parameters[1]);
  *point_in_body = R_wb->transpose() * (point_in_world - world_from_body.translation());
  *point_in_cam = cam_from_body_rotation * *point_in_body + cam_from_body_translation;
  return CameraModel::ProjectWithJacobian(
      intrinsics, point_in_cam->data(), uv,
      d_uv_d_point_in_cam != nullptr ? d_uv_d_point_in_cam->data() : nullptr, nullptr);
}

constexpr const char* kMono = "MonoReprojection";
constexpr const char* kInverseDepth = "InverseDepthReprojection";
constexpr const char* kStereo = "StereoReprojection";
constexpr const char* kDepth = "DepthReprojection";

}  // namespace

// ---- Mono ----------------------------------------------------------------------------------

template <typename CameraModel>
MonoReprojectionError<CameraModel>::MonoReprojectionError(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed)
    : intrinsics_(CheckIntrinsics<CameraModel>(intrinsics, kMono, "intrinsics")),
      cam_from_body_rotation_(CamFromBodyRotation(body_from_cam, kMono, "body_from_cam")),
      cam_from_body_translation_(body_from_cam.Inverse().translation()),
      uv_observed_(CheckFinite(uv_observed, kMono, "uv_observed")) {}

template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MonoReprojectionError<CameraModel>::Create(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed) {
  return std::make_unique<ceres::AutoDiffCostFunction<MonoReprojectionError, 2, 7, 3>>(
      new MonoReprojectionError(intrinsics, body_from_cam, uv_observed));
}

template <typename CameraModel>
MonoReprojectionCostFunction<CameraModel>::MonoReprojectionCostFunction(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed)
    : intrinsics_(CheckIntrinsics<CameraModel>(intrinsics, kMono, "intrinsics")),
      cam_from_body_rotation_(CamFromBodyRotation(body_from_cam, kMono, "body_from_cam")),
      cam_from_body_translation_(body_from_cam.Inverse().translation()),
      uv_observed_(CheckFinite(uv_observed, kMono, "uv_observed")) {}

template <typename CameraModel>
bool MonoReprojectionCostFunction<CameraModel>::Evaluate(double const* const* parameters,
                                                         double* residuals,
                                                         double** jacobians) const {
  const bool wants_jacobians = WantsJacobians(jacobians, 2);
  Eigen::Matrix3d R_wb;
  Eigen::Vector3d point_in_body, point_in_cam;
  RowMatrix23 d_uv_d_point_in_cam;
  double uv[2];
  if (!ProjectWorldPoint<CameraModel>(intrinsics_.data(), cam_from_body_rotation_,
                                      cam_from_body_translation_, parameters, &R_wb, &point_in_body,
                                      &point_in_cam, uv,
                                      wants_jacobians ? &d_uv_d_point_in_cam : nullptr)) {
    return false;
  }
  residuals[0] = uv[0] - uv_observed_[0];
  residuals[1] = uv[1] - uv_observed_[1];
  if (!wants_jacobians) return true;
  const Eigen::Matrix<double, 2, 3> d_r_d_point_in_body =
      d_uv_d_point_in_cam * cam_from_body_rotation_;
  WritePosePointJacobians<2>(d_r_d_point_in_body, point_in_body, R_wb, parameters[0], jacobians);
  return true;
}

template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeMonoReprojectionFactor(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed, double pixel_sigma) {
  Eigen::MatrixXd sqrt_information = IsotropicSqrtInformation(2, pixel_sigma, kMono, "pixel_sigma");
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<MonoReprojectionCostFunction<CameraModel>>(intrinsics, body_from_cam,
                                                                  uv_observed),
      std::move(sqrt_information));
}

template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeMonoReprojectionFactor(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed, const Eigen::Matrix2d& pixel_covariance) {
  Eigen::MatrixXd sqrt_information = SqrtInformationFromCovariance(pixel_covariance);
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<MonoReprojectionCostFunction<CameraModel>>(intrinsics, body_from_cam,
                                                                  uv_observed),
      std::move(sqrt_information));
}

// ---- Inverse depth -------------------------------------------------------------------------

template <typename CameraModel>
InverseDepthReprojectionError<CameraModel>::InverseDepthReprojectionError(
    const ModelIntrinsics<CameraModel>& target_intrinsics, const SE3d& body_from_host_cam,
    const SE3d& body_from_target_cam, const Eigen::Vector3d& bearing_in_host_cam,
    const Eigen::Vector2d& uv_observed)
    : target_intrinsics_(
          CheckIntrinsics<CameraModel>(target_intrinsics, kInverseDepth, "target_intrinsics")),
      body_from_host_cam_translation_(
          CheckPose(body_from_host_cam, kInverseDepth, "body_from_host_cam").translation()),
      target_cam_from_body_rotation_(
          CamFromBodyRotation(body_from_target_cam, kInverseDepth, "body_from_target_cam")),
      target_cam_from_body_translation_(body_from_target_cam.Inverse().translation()),
      bearing_in_host_body_(body_from_host_cam.rotation() *
                            CheckBearing(bearing_in_host_cam, kInverseDepth)),
      uv_observed_(CheckFinite(uv_observed, kInverseDepth, "uv_observed")) {}

template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> InverseDepthReprojectionError<CameraModel>::Create(
    const ModelIntrinsics<CameraModel>& target_intrinsics, const SE3d& body_from_host_cam,
    const SE3d& body_from_target_cam, const Eigen::Vector3d& bearing_in_host_cam,
    const Eigen::Vector2d& uv_observed) {
  return std::make_unique<ceres::AutoDiffCostFunction<InverseDepthReprojectionError, 2, 7, 7, 1>>(
      new InverseDepthReprojectionError(target_intrinsics, body_from_host_cam, body_from_target_cam,
                                        bearing_in_host_cam, uv_observed));
}

template <typename CameraModel>
InverseDepthReprojectionCostFunction<CameraModel>::InverseDepthReprojectionCostFunction(
    const ModelIntrinsics<CameraModel>& target_intrinsics, const SE3d& body_from_host_cam,
    const SE3d& body_from_target_cam, const Eigen::Vector3d& bearing_in_host_cam,
    const Eigen::Vector2d& uv_observed)
    : target_intrinsics_(
          CheckIntrinsics<CameraModel>(target_intrinsics, kInverseDepth, "target_intrinsics")),
      body_from_host_cam_translation_(
          CheckPose(body_from_host_cam, kInverseDepth, "body_from_host_cam").translation()),
      target_cam_from_body_rotation_(
          CamFromBodyRotation(body_from_target_cam, kInverseDepth, "body_from_target_cam")),
      target_cam_from_body_translation_(body_from_target_cam.Inverse().translation()),
      bearing_in_host_body_(body_from_host_cam.rotation() *
                            CheckBearing(bearing_in_host_cam, kInverseDepth)),
      uv_observed_(CheckFinite(uv_observed, kInverseDepth, "uv_observed")) {}

// With rho the inverse depth and every vector rho times the landmark in its frame:
//   a = R_bh f + rho t_bh,  b = R_wh a + rho t_wh,  c = R_wt^T (b - rho t_wt),  q = R_ct c + rho
//   t_ct d q / d xi_h = R_ct R_wt^T R_wh [rho I, -hat(a)]   (right perturbation of world_from_host)
//   d q / d xi_t = R_ct [-rho I, hat(c)]               (right perturbation of world_from_target)
//   d q / d rho  = R_ct R_wt^T (R_wh t_bh + t_wh - t_wt) + t_ct
template <typename CameraModel>
bool InverseDepthReprojectionCostFunction<CameraModel>::Evaluate(double const* const* parameters,
                                                                 double* residuals,
                                                                 double** jacobians) const {
  const double rho = parameters[2][0];
  if (!std::isfinite(rho)) return false;
  const SE3d world_from_host = SE3d::FromData(parameters[0]);
  const SE3d world_from_target = SE3d::FromData(parameters[1]);
  const Eigen::Matrix3d R_wh = world_from_host.rotation().Matrix();
  const Eigen::Matrix3d R_wt = world_from_target.rotation().Matrix();
  const Eigen::Vector3d a = bearing_in_host_body_ + rho * body_from_host_cam_translation_;
  const Eigen::Vector3d b = R_wh * a + rho * world_from_host.translation();
  const Eigen::Vector3d c = R_wt.transpose() * (b - rho * world_from_target.translation());
  const Eigen::Vector3d q =
      target_cam_from_body_rotation_ * c + rho * target_cam_from_body_translation_;
  const bool wants_jacobians = WantsJacobians(jacobians, 3);
  RowMatrix23 d_uv_d_q;
  double uv[2];
  if (!CameraModel::ProjectWithJacobian(target_intrinsics_.data(), q.data(), uv,
                                        wants_jacobians ? d_uv_d_q.data() : nullptr, nullptr)) {
    return false;
  }
  residuals[0] = uv[0] - uv_observed_[0];
  residuals[1] = uv[1] - uv_observed_[1];
  if (!wants_jacobians) return true;
  const Eigen::Matrix<double, 2, 3> A = d_uv_d_q * target_cam_from_body_rotation_;
  const Eigen::Matrix<double, 2, 3> B = A * R_wt.transpose();
  const Eigen::Matrix<double, 2, 3> C = B * R_wh;
  if (jacobians[0] != nullptr) {
    Eigen::Matrix<double, 2, 6> d_r_d_host;
    d_r_d_host.leftCols<3>() = rho * C;
    d_r_d_host.rightCols<3>().noalias() = -C * SO3d::Hat(a);
    LiftSE3Jacobian<2>(d_r_d_host, parameters[0], jacobians[0]);
  }
  if (jacobians[1] != nullptr) {
    Eigen::Matrix<double, 2, 6> d_r_d_target;
    d_r_d_target.leftCols<3>() = -rho * A;
    d_r_d_target.rightCols<3>().noalias() = A * SO3d::Hat(c);
    LiftSE3Jacobian<2>(d_r_d_target, parameters[1], jacobians[1]);
  }
  if (jacobians[2] != nullptr) {
    Eigen::Map<Eigen::Vector2d> d_r_d_rho(jacobians[2]);
    d_r_d_rho.noalias() = C * body_from_host_cam_translation_ +
                          B * (world_from_host.translation() - world_from_target.translation()) +
                          d_uv_d_q * target_cam_from_body_translation_;
  }
  return true;
}

template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeInverseDepthReprojectionFactor(
    const ModelIntrinsics<CameraModel>& target_intrinsics, const SE3d& body_from_host_cam,
    const SE3d& body_from_target_cam, const Eigen::Vector3d& bearing_in_host_cam,
    const Eigen::Vector2d& uv_observed, double pixel_sigma) {
  Eigen::MatrixXd sqrt_information =
      IsotropicSqrtInformation(2, pixel_sigma, kInverseDepth, "pixel_sigma");
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<InverseDepthReprojectionCostFunction<CameraModel>>(
          target_intrinsics, body_from_host_cam, body_from_target_cam, bearing_in_host_cam,
          uv_observed),
      std::move(sqrt_information));
}

template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeInverseDepthReprojectionFactor(
    const ModelIntrinsics<CameraModel>& target_intrinsics, const SE3d& body_from_host_cam,
    const SE3d& body_from_target_cam, const Eigen::Vector3d& bearing_in_host_cam,
    const Eigen::Vector2d& uv_observed, const Eigen::Matrix2d& pixel_covariance) {
  Eigen::MatrixXd sqrt_information = SqrtInformationFromCovariance(pixel_covariance);
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<InverseDepthReprojectionCostFunction<CameraModel>>(
          target_intrinsics, body_from_host_cam, body_from_target_cam, bearing_in_host_cam,
          uv_observed),
      std::move(sqrt_information));
}

// ---- Stereo --------------------------------------------------------------------------------

template <typename CameraModel>
StereoReprojectionError<CameraModel>::StereoReprojectionError(
    const ModelIntrinsics<CameraModel>& left_intrinsics, const SE3d& body_from_left_cam,
    const ModelIntrinsics<CameraModel>& right_intrinsics, const SE3d& body_from_right_cam,
    const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right)
    : left_intrinsics_(CheckIntrinsics<CameraModel>(left_intrinsics, kStereo, "left_intrinsics")),
      right_intrinsics_(
          CheckIntrinsics<CameraModel>(right_intrinsics, kStereo, "right_intrinsics")),
      left_from_body_rotation_(
          CamFromBodyRotation(body_from_left_cam, kStereo, "body_from_left_cam")),
      left_from_body_translation_(body_from_left_cam.Inverse().translation()),
      right_from_body_rotation_(
          CamFromBodyRotation(body_from_right_cam, kStereo, "body_from_right_cam")),
      right_from_body_translation_(body_from_right_cam.Inverse().translation()),
      uv_left_(CheckFinite(uv_left, kStereo, "uv_left")),
      uv_right_(CheckFinite(uv_right, kStereo, "uv_right")) {}

template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> StereoReprojectionError<CameraModel>::Create(
    const ModelIntrinsics<CameraModel>& left_intrinsics, const SE3d& body_from_left_cam,
    const ModelIntrinsics<CameraModel>& right_intrinsics, const SE3d& body_from_right_cam,
    const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right) {
  return std::make_unique<ceres::AutoDiffCostFunction<StereoReprojectionError, 4, 7, 3>>(
      new StereoReprojectionError(left_intrinsics, body_from_left_cam, right_intrinsics,
                                  body_from_right_cam, uv_left, uv_right));
}

template <typename CameraModel>
StereoReprojectionCostFunction<CameraModel>::StereoReprojectionCostFunction(
    const ModelIntrinsics<CameraModel>& left_intrinsics, const SE3d& body_from_left_cam,
    const ModelIntrinsics<CameraModel>& right_intrinsics, const SE3d& body_from_right_cam,
    const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right)
    : left_intrinsics_(CheckIntrinsics<CameraModel>(left_intrinsics, kStereo, "left_intrinsics")),
      right_intrinsics_(
          CheckIntrinsics<CameraModel>(right_intrinsics, kStereo, "right_intrinsics")),
      left_from_body_rotation_(
          CamFromBodyRotation(body_from_left_cam, kStereo, "body_from_left_cam")),
      left_from_body_translation_(body_from_left_cam.Inverse().translation()),
      right_from_body_rotation_(
          CamFromBodyRotation(body_from_right_cam, kStereo, "body_from_right_cam")),
      right_from_body_translation_(body_from_right_cam.Inverse().translation()),
      uv_left_(CheckFinite(uv_left, kStereo, "uv_left")),
      uv_right_(CheckFinite(uv_right, kStereo, "uv_right")) {}

template <typename CameraModel>
bool StereoReprojectionCostFunction<CameraModel>::Evaluate(double const* const* parameters,
                                                           double* residuals,
                                                           double** jacobians) const {
  const SE3d world_from_body = SE3d::FromData(parameters[0]);
  const Eigen::Matrix3d R_wb = world_from_body.rotation().Matrix();
  const Eigen::Map<const Eigen::Vector3d> point_in_world(parameters[1]);
  const Eigen::Vector3d point_in_body =
      R_wb.transpose() * (point_in_world - world_from_body.translation());
  const Eigen::Vector3d point_in_left =
      left_from_body_rotation_ * point_in_body + left_from_body_translation_;
  const Eigen::Vector3d point_in_right =
      right_from_body_rotation_ * point_in_body + right_from_body_translation_;
  const bool wants_jacobians = WantsJacobians(jacobians, 2);
  RowMatrix23 d_uv_d_left, d_uv_d_right;
  double uv[2];
  if (!CameraModel::ProjectWithJacobian(left_intrinsics_.data(), point_in_left.data(), uv,
                                        wants_jacobians ? d_uv_d_left.data() : nullptr, nullptr)) {
    return false;
  }
  residuals[0] = uv[0] - uv_left_[0];
  residuals[1] = uv[1] - uv_left_[1];
  if (!CameraModel::ProjectWithJacobian(right_intrinsics_.data(), point_in_right.data(), uv,
                                        wants_jacobians ? d_uv_d_right.data() : nullptr, nullptr)) {
    return false;
  }
  residuals[2] = uv[0] - uv_right_[0];
  residuals[3] = uv[1] - uv_right_[1];
  if (!wants_jacobians) return true;
  Eigen::Matrix<double, 4, 3> d_r_d_point_in_body;
  d_r_d_point_in_body.topRows<2>().noalias() = d_uv_d_left * left_from_body_rotation_;
  d_r_d_point_in_body.bottomRows<2>().noalias() = d_uv_d_right * right_from_body_rotation_;
  WritePosePointJacobians<4>(d_r_d_point_in_body, point_in_body, R_wb, parameters[0], jacobians);
  return true;
}

template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeStereoReprojectionFactor(
    const ModelIntrinsics<CameraModel>& left_intrinsics, const SE3d& body_from_left_cam,
    const ModelIntrinsics<CameraModel>& right_intrinsics, const SE3d& body_from_right_cam,
    const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right, double pixel_sigma) {
  Eigen::MatrixXd sqrt_information =
      IsotropicSqrtInformation(4, pixel_sigma, kStereo, "pixel_sigma");
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<StereoReprojectionCostFunction<CameraModel>>(
          left_intrinsics, body_from_left_cam, right_intrinsics, body_from_right_cam, uv_left,
          uv_right),
      std::move(sqrt_information));
}

template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeStereoReprojectionFactor(
    const ModelIntrinsics<CameraModel>& left_intrinsics, const SE3d& body_from_left_cam,
    const ModelIntrinsics<CameraModel>& right_intrinsics, const SE3d& body_from_right_cam,
    const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right,
    const Eigen::Matrix4d& covariance) {
  Eigen::MatrixXd sqrt_information = SqrtInformationFromCovariance(covariance);
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<StereoReprojectionCostFunction<CameraModel>>(
          left_intrinsics, body_from_left_cam, right_intrinsics, body_from_right_cam, uv_left,
          uv_right),
      std::move(sqrt_information));
}

// ---- Depth ---------------------------------------------------------------------------------

template <typename CameraModel>
DepthReprojectionError<CameraModel>::DepthReprojectionError(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed, double depth_observed)
    : intrinsics_(CheckIntrinsics<CameraModel>(intrinsics, kDepth, "intrinsics")),
      cam_from_body_rotation_(CamFromBodyRotation(body_from_cam, kDepth, "body_from_cam")),
      cam_from_body_translation_(body_from_cam.Inverse().translation()),
      uv_observed_(CheckFinite(uv_observed, kDepth, "uv_observed")),
      depth_observed_(CheckPositive(depth_observed, kDepth, "depth_observed")) {}

template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> DepthReprojectionError<CameraModel>::Create(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed, double depth_observed) {
  return std::make_unique<ceres::AutoDiffCostFunction<DepthReprojectionError, 3, 7, 3>>(
      new DepthReprojectionError(intrinsics, body_from_cam, uv_observed, depth_observed));
}

template <typename CameraModel>
DepthReprojectionCostFunction<CameraModel>::DepthReprojectionCostFunction(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed, double depth_observed)
    : intrinsics_(CheckIntrinsics<CameraModel>(intrinsics, kDepth, "intrinsics")),
      cam_from_body_rotation_(CamFromBodyRotation(body_from_cam, kDepth, "body_from_cam")),
      cam_from_body_translation_(body_from_cam.Inverse().translation()),
      uv_observed_(CheckFinite(uv_observed, kDepth, "uv_observed")),
      depth_observed_(CheckPositive(depth_observed, kDepth, "depth_observed")) {}

template <typename CameraModel>
bool DepthReprojectionCostFunction<CameraModel>::Evaluate(double const* const* parameters,
                                                          double* residuals,
                                                          double** jacobians) const {
  const bool wants_jacobians = WantsJacobians(jacobians, 2);
  Eigen::Matrix3d R_wb;
  Eigen::Vector3d point_in_body, point_in_cam;
  RowMatrix23 d_uv_d_point_in_cam;
  double uv[2];
  if (!ProjectWorldPoint<CameraModel>(intrinsics_.data(), cam_from_body_rotation_,
                                      cam_from_body_translation_, parameters, &R_wb, &point_in_body,
                                      &point_in_cam, uv,
                                      wants_jacobians ? &d_uv_d_point_in_cam : nullptr)) {
    return false;
  }
  residuals[0] = uv[0] - uv_observed_[0];
  residuals[1] = uv[1] - uv_observed_[1];
  residuals[2] = point_in_cam.z() - depth_observed_;
  if (!wants_jacobians) return true;
  Eigen::Matrix<double, 3, 3> d_r_d_point_in_body;
  d_r_d_point_in_body.topRows<2>().noalias() = d_uv_d_point_in_cam * cam_from_body_rotation_;
  d_r_d_point_in_body.row(2) = cam_from_body_rotation_.row(2);
  WritePosePointJacobians<3>(d_r_d_point_in_body, point_in_body, R_wb, parameters[0], jacobians);
  return true;
}

template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeDepthReprojectionFactor(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed, double depth_observed, double pixel_sigma,
    double depth_sigma) {
  CheckPositive(pixel_sigma, kDepth, "pixel_sigma");
  CheckPositive(depth_sigma, kDepth, "depth_sigma");
  Eigen::MatrixXd sqrt_information = Eigen::MatrixXd::Zero(3, 3);
  sqrt_information(0, 0) = sqrt_information(1, 1) = 1.0 / pixel_sigma;
  sqrt_information(2, 2) = 1.0 / depth_sigma;
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<DepthReprojectionCostFunction<CameraModel>>(intrinsics, body_from_cam,
                                                                   uv_observed, depth_observed),
      std::move(sqrt_information));
}

template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeDepthReprojectionFactor(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed, double depth_observed, const Eigen::Matrix3d& covariance) {
  Eigen::MatrixXd sqrt_information = SqrtInformationFromCovariance(covariance);
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<DepthReprojectionCostFunction<CameraModel>>(intrinsics, body_from_cam,
                                                                   uv_observed, depth_observed),
      std::move(sqrt_information));
}

// ---- Explicit instantiations, one line per camera model -----------------------------------

#define CAIRN_INSTANTIATE_REPROJECTION_FACTORS(Model)                                              \
  template class MonoReprojectionError<Model>;                                                     \
  template class MonoReprojectionCostFunction<Model>;                                              \
  template std::unique_ptr<ceres::CostFunction> MakeMonoReprojectionFactor<Model>(                 \
      const ModelIntrinsics<Model>&, const SE3d&, const Eigen::Vector2d&, double);                 \
  template std::unique_ptr<ceres::CostFunction> MakeMonoReprojectionFactor<Model>(                 \
      const ModelIntrinsics<Model>&, const SE3d&, const Eigen::Vector2d&, const Eigen::Matrix2d&); \
  template class InverseDepthReprojectionError<Model>;                                             \
  template class InverseDepthReprojectionCostFunction<Model>;                                      \
  template std::unique_ptr<ceres::CostFunction> MakeInverseDepthReprojectionFactor<Model>(         \
      const ModelIntrinsics<Model>&, const SE3d&, const SE3d&, const Eigen::Vector3d&,             \
      const Eigen::Vector2d&, double);                                                             \
  template std::unique_ptr<ceres::CostFunction> MakeInverseDepthReprojectionFactor<Model>(         \
      const ModelIntrinsics<Model>&, const SE3d&, const SE3d&, const Eigen::Vector3d&,             \
      const Eigen::Vector2d&, const Eigen::Matrix2d&);                                             \
  template class StereoReprojectionError<Model>;                                                   \
  template class StereoReprojectionCostFunction<Model>;                                            \
  template std::unique_ptr<ceres::CostFunction> MakeStereoReprojectionFactor<Model>(               \
      const ModelIntrinsics<Model>&, const SE3d&, const ModelIntrinsics<Model>&, const SE3d&,      \
      const Eigen::Vector2d&, const Eigen::Vector2d&, double);                                     \
  template std::unique_ptr<ceres::CostFunction> MakeStereoReprojectionFactor<Model>(               \
      const ModelIntrinsics<Model>&, const SE3d&, const ModelIntrinsics<Model>&, const SE3d&,      \
      const Eigen::Vector2d&, const Eigen::Vector2d&, const Eigen::Matrix4d&);                     \
  template class DepthReprojectionError<Model>;                                                    \
  template class DepthReprojectionCostFunction<Model>;                                             \
  template std::unique_ptr<ceres::CostFunction> MakeDepthReprojectionFactor<Model>(                \
      const ModelIntrinsics<Model>&, const SE3d&, const Eigen::Vector2d&, double, double, double); \
  template std::unique_ptr<ceres::CostFunction> MakeDepthReprojectionFactor<Model>(                \
      const ModelIntrinsics<Model>&, const SE3d&, const Eigen::Vector2d&, double,                  \
      const Eigen::Matrix3d&);

CAIRN_INSTANTIATE_REPROJECTION_FACTORS(PinholeModel)
CAIRN_INSTANTIATE_REPROJECTION_FACTORS(RadialTangentialModel)
CAIRN_INSTANTIATE_REPROJECTION_FACTORS(EquidistantModel)
CAIRN_INSTANTIATE_REPROJECTION_FACTORS(RadialTangentialK3Model)
CAIRN_INSTANTIATE_REPROJECTION_FACTORS(RationalModel)

#undef CAIRN_INSTANTIATE_REPROJECTION_FACTORS

}  // namespace cairn::factors
