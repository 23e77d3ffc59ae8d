// Visual reprojection residuals: mono, inverse-depth (host-anchored), stereo and RGB-D depth.
//
// Every residual comes twice (STYLE.md 1, 3): a functor `XxxError<CameraModel>` with a templated
// operator() (the autodiff twin; `Create` wraps it in ceres::AutoDiffCostFunction) and an analytic
// `XxxCostFunction<CameraModel>` (a ceres::SizedCostFunction) beside it. Both are UNWHITENED: the
// residuals are in pixels (and metres for the depth row). `MakeXxxFactor` builds the analytic
// cost function wrapped in SqrtInformationWeighted (sqrt_information.h) from a pixel sigma or a
// covariance; robust losses are chosen when the residual block is added.
//
// Conventions shared by all factors:
//  - CameraModel is a model struct of camera_models.h (PinholeModel, RadialTangentialModel,
//    RadialTangentialK3Model, RationalModel, EquidistantModel). Its intrinsics
//    (ModelIntrinsics<CameraModel>, in the order of CameraModel::kParamsInfo) and the extrinsics
//    body_from_cam are const members, not parameter blocks; so is the observation uv_observed
//    (pixels, origin at the centre of the top-left pixel).
//  - Pose blocks are world_from_body, [qx, qy, qz, qw, tx, ty, tz] (7), to be used with
//    SE3Manifold (right perturbation T * Exp([rho; phi])). Point blocks are point_in_world
//    [x, y, z] (3, metres, Euclidean).
//  - Analytic Jacobians: the tangent Jacobian is computed from the SE(3) action Jacobians, e.g.
//    p_b = T_wb^-1 p_w gives d p_b / d xi = [-I, hat(p_b)], d p_b / d p_w = R_wb^T; it is chained
//    with the model's d_uv_d_point and lifted to the 7 ambient columns with LiftSE3Jacobian
//    (pose_manifold.h).
//  - Numerical failure contract: Evaluate / operator() return false when a point leaves the
//    camera model's domain (camera_models.h: behind the camera, z <= kMinDepth, for pinhole and
//    the radial-tangential models, or where their radial distortion is no longer monotonic;
//    beyond 135 degrees off axis or a non-monotonic distortion for equidistant), so that
//    Ceres rejects the step.
//  - Bad construction arguments (non-finite intrinsics, observations, extrinsics; sigma <= 0;
//    covariance not SPD) throw std::invalid_argument naming the field.
//  - Explicit instantiations for every camera model (the five structs above) live in
//    src/reprojection_factors.cc, so that the Ceres autodiff code is compiled once (hence
//    `Create` is declared here and defined there, rather than inherited from the header-only
//    CRTP base of pose_factor_common.h); a new model needs one line there.
//
// Usage (Ceres takes ownership of the cost function; set SE3Manifold on every pose block):
//   problem.AddResidualBlock(
//       MakeMonoReprojectionFactor<PinholeModel>(intrinsics, body_from_cam, uv, 1.0).release(),
//       new ceres::HuberLoss(1.0), world_from_body, point_in_world);
//   problem.SetManifold(world_from_body, &se3_manifold);
// From a run-time Camera (camera.h): VisitCameraModel(camera.model_type(), [&](auto model) {
//   using Model = decltype(model);
//   const ModelIntrinsics<Model> k = Eigen::Map<const ModelIntrinsics<Model>>(
//       camera.params().data());  ... });
#pragma once

#include <memory>

#include <ceres/cost_function.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "cairn/factors/camera_models.h"
#include "cairn/factors/se3.h"

namespace cairn::factors {

// The intrinsics of one camera of model CameraModel, in the model's parameter order.
template <typename CameraModel>
using ModelIntrinsics = Eigen::Matrix<double, CameraModel::kNumParams, 1>;

namespace reprojection_internal {
// Copies double intrinsics into the scalar type of an autodiff evaluation.
template <typename CameraModel, typename T>
void CastIntrinsics(const ModelIntrinsics<CameraModel>& intrinsics, T* out) {
  for (int i = 0; i < CameraModel::kNumParams; ++i) out[i] = T(intrinsics[i]);
}
// p_b = world_from_body^-1 * p_w for a pose block [qx, qy, qz, qw, tx, ty, tz] (normalised).
template <typename T>
Eigen::Matrix<T, 3, 1> BodyFromWorld(const T* world_from_body, const T* point_in_world) {
  const SE3<T> T_wb = SE3<T>::FromData(world_from_body);
  const Eigen::Matrix<T, 3, 1> p_w(point_in_world[0], point_in_world[1], point_in_world[2]);
  return T_wb.rotation().Inverse() * (p_w - T_wb.translation());
}
}  // namespace reprojection_internal

// ---- 1. Mono reprojection -------------------------------------------------------------------
//
//   r = pi(p_c) - uv_observed  (2, pixels),   p_c = cam_from_body * body_from_world * p_w,
//
// with cam_from_body = body_from_cam^-1 and body_from_world = world_from_body^-1.
// Parameter blocks: world_from_body (7, SE3Manifold), point_in_world (3).
template <typename CameraModel>
class MonoReprojectionError {
 public:
  static constexpr int kNumResiduals = 2;

  MonoReprojectionError(const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
                        const Eigen::Vector2d& uv_observed);

  template <typename T>
  bool operator()(const T* world_from_body, const T* point_in_world, T* residuals) const {
    using Vector3 = Eigen::Matrix<T, 3, 1>;
    const Vector3 point_in_cam = cam_from_body_rotation_ * reprojection_internal::BodyFromWorld(
                                                               world_from_body, point_in_world) +
                                 cam_from_body_translation_;
    T params[CameraModel::kNumParams];
    reprojection_internal::CastIntrinsics<CameraModel>(intrinsics_, params);
    T uv[2];
    if (!CameraModel::Project(params, point_in_cam.data(), uv)) return false;
    residuals[0] = uv[0] - uv_observed_[0];
    residuals[1] = uv[1] - uv_observed_[1];
    return true;
  }

  // The autodiff cost function (ceres::AutoDiffCostFunction<MonoReprojectionError, 2, 7, 3>).
  static std::unique_ptr<ceres::CostFunction> Create(const ModelIntrinsics<CameraModel>& intrinsics,
                                                     const SE3d& body_from_cam,
                                                     const Eigen::Vector2d& uv_observed);

 private:
  const ModelIntrinsics<CameraModel> intrinsics_;
  const Eigen::Matrix3d cam_from_body_rotation_;
  const Eigen::Vector3d cam_from_body_translation_;
  const Eigen::Vector2d uv_observed_;
};

// Analytic twin of MonoReprojectionError.
template <typename CameraModel>
class MonoReprojectionCostFunction final : public ceres::SizedCostFunction<2, 7, 3> {
 public:
  MonoReprojectionCostFunction(const ModelIntrinsics<CameraModel>& intrinsics,
                               const SE3d& body_from_cam, const Eigen::Vector2d& uv_observed);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const ModelIntrinsics<CameraModel> intrinsics_;
  const Eigen::Matrix3d cam_from_body_rotation_;
  const Eigen::Vector3d cam_from_body_translation_;
  const Eigen::Vector2d uv_observed_;
};

// Whitened mono factor, isotropic pixel noise: r_w = r / pixel_sigma (pixel_sigma > 0, pixels).
template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeMonoReprojectionFactor(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed, double pixel_sigma);
// Whitened mono factor with a 2x2 pixel covariance (pixels^2, SPD).
template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeMonoReprojectionFactor(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed, const Eigen::Matrix2d& pixel_covariance);

// ---- 2. Inverse-depth reprojection, anchored in a host keyframe ------------------------------
//
// The landmark is a fixed ray f = bearing_in_host_cam in the host camera and an inverse depth rho
// (parameter block, 1): p_hc = f / rho. The normalisation of f fixes the meaning of rho: for a
// unit bearing rho is the inverse DISTANCE along the ray, for a z = 1 ray [x/z, y/z, 1] it is the
// inverse DEPTH z^-1; both are accepted (f must be finite and non-zero). Its image in the target
// camera is
//
//   r = pi_t(p_tc) - uv_observed (2, pixels),
//   p_tc = target_cam_from_body * world_from_target_body^-1 * world_from_host_body
//          * body_from_host_cam * p_hc.
//
// Host and target may be different cameras of a rig (separate body_from_host_cam and
// body_from_target_cam); only the target camera's model and intrinsics enter the residual.
// Implementation: every camera model is central (pi(s p) = pi(p) for s > 0), so the residual is
// evaluated in homogeneous form, pi_t(rho p_tc) = pi_t(R f + rho t) with (R, t) =
// target_cam_from_host_cam, which equals the formula above for rho > 0 and stays finite and smooth
// at rho = 0 (a point at infinity, whose image depends on the rotations only). rho < 0 (a point
// behind the host camera) is NOT rejected: the residual is its smooth projective continuation
// pi_t(R f + rho t), so that a solver step that crosses rho = 0 for a distant landmark is not
// refused; callers discard landmarks that converge to rho < 0. Evaluate returns false for a
// non-finite rho and when R f + rho t is outside the target camera model's domain.
//
// Parameter blocks: world_from_host_body (7, SE3Manifold), world_from_target_body (7,
// SE3Manifold), inverse_depth (1, 1/metres).
//
// HOST == TARGET BODY is not allowed: the two pose blocks must be different parameter blocks.
// Ceres forbids the same pointer twice in one residual block (AddResidualBlock aborts), so the
// caller must not add an observation made by the host keyframe itself with this factor. In the
// host camera it carries no information on rho (r does not depend on rho). In another camera of
// the host keyframe's rig (the right image of a stereo pair) it does constrain rho, but then
// world_from_target^-1 * world_from_host = I and the residual depends on rho alone: it needs a
// factor on the inverse_depth block only (not provided here). Never pass a constant copy of the
// host pose as the target block instead: that would tie the host pose to the stale copy.
template <typename CameraModel>
class InverseDepthReprojectionError {
 public:
  static constexpr int kNumResiduals = 2;

  InverseDepthReprojectionError(const ModelIntrinsics<CameraModel>& target_intrinsics,
                                const SE3d& body_from_host_cam, const SE3d& body_from_target_cam,
                                const Eigen::Vector3d& bearing_in_host_cam,
                                const Eigen::Vector2d& uv_observed);

  template <typename T>
  bool operator()(const T* world_from_host_body, const T* world_from_target_body,
                  const T* inverse_depth, T* residuals) const {
    using Vector3 = Eigen::Matrix<T, 3, 1>;
    using std::isfinite;
    const T rho = inverse_depth[0];
    if (!isfinite(rho)) return false;
    const SE3<T> world_from_host = SE3<T>::FromData(world_from_host_body);
    const SE3<T> world_from_target = SE3<T>::FromData(world_from_target_body);
    // Every vector below is rho times the landmark in the named frame.
    const Vector3 in_host_body = bearing_in_host_body_ + body_from_host_cam_translation_ * rho;
    const Vector3 in_world =
        world_from_host.rotation() * in_host_body + world_from_host.translation() * rho;
    const Vector3 in_target_body =
        world_from_target.rotation().Inverse() * (in_world - world_from_target.translation() * rho);
    const Vector3 in_target_cam =
        target_cam_from_body_rotation_ * in_target_body + target_cam_from_body_translation_ * rho;
    T params[CameraModel::kNumParams];
    reprojection_internal::CastIntrinsics<CameraModel>(target_intrinsics_, params);
    T uv[2];
    if (!CameraModel::Project(params, in_target_cam.data(), uv)) return false;
    residuals[0] = uv[0] - T(uv_observed_[0]);
    residuals[1] = uv[1] - T(uv_observed_[1]);
    return true;
  }

  // ceres::AutoDiffCostFunction<InverseDepthReprojectionError, 2, 7, 7, 1>.
  static std::unique_ptr<ceres::CostFunction> Create(
      const ModelIntrinsics<CameraModel>& target_intrinsics, const SE3d& body_from_host_cam,
      const SE3d& body_from_target_cam, const Eigen::Vector3d& bearing_in_host_cam,
      const Eigen::Vector2d& uv_observed);

 private:
  const ModelIntrinsics<CameraModel> target_intrinsics_;
  const Eigen::Vector3d body_from_host_cam_translation_;
  const Eigen::Matrix3d target_cam_from_body_rotation_;
  const Eigen::Vector3d target_cam_from_body_translation_;
  // body_from_host_cam.rotation() * bearing_in_host_cam, precomputed.
  const Eigen::Vector3d bearing_in_host_body_;
  const Eigen::Vector2d uv_observed_;
};

// Analytic twin of InverseDepthReprojectionError.
template <typename CameraModel>
class InverseDepthReprojectionCostFunction final : public ceres::SizedCostFunction<2, 7, 7, 1> {
 public:
  InverseDepthReprojectionCostFunction(const ModelIntrinsics<CameraModel>& target_intrinsics,
                                       const SE3d& body_from_host_cam,
                                       const SE3d& body_from_target_cam,
                                       const Eigen::Vector3d& bearing_in_host_cam,
                                       const Eigen::Vector2d& uv_observed);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const ModelIntrinsics<CameraModel> target_intrinsics_;
  const Eigen::Vector3d body_from_host_cam_translation_;
  const Eigen::Matrix3d target_cam_from_body_rotation_;
  const Eigen::Vector3d target_cam_from_body_translation_;
  // body_from_host_cam.rotation() * bearing_in_host_cam, precomputed.
  const Eigen::Vector3d bearing_in_host_body_;
  const Eigen::Vector2d uv_observed_;
};

// Whitened inverse-depth factor, isotropic pixel noise in the target image: r / pixel_sigma.
template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeInverseDepthReprojectionFactor(
    const ModelIntrinsics<CameraModel>& target_intrinsics, const SE3d& body_from_host_cam,
    const SE3d& body_from_target_cam, const Eigen::Vector3d& bearing_in_host_cam,
    const Eigen::Vector2d& uv_observed, double pixel_sigma);
// Whitened inverse-depth factor with a 2x2 pixel covariance (pixels^2, SPD).
template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeInverseDepthReprojectionFactor(
    const ModelIntrinsics<CameraModel>& target_intrinsics, const SE3d& body_from_host_cam,
    const SE3d& body_from_target_cam, const Eigen::Vector3d& bearing_in_host_cam,
    const Eigen::Vector2d& uv_observed, const Eigen::Matrix2d& pixel_covariance);

// ---- 3. Stereo reprojection ---------------------------------------------------------------
//
// One landmark seen at the same time by two cameras of a rig (a general rig: any body_from_left
// and body_from_right, not only a rectified pair; both of model CameraModel, each with its own
// intrinsics):
//
//   r = [pi_L(p_L) - uv_left; pi_R(p_R) - uv_right]  (4, pixels),
//   p_L = left_from_body * body_from_world * p_w,  p_R = right_from_body * body_from_world * p_w.
//
// Returns false if the point is outside EITHER camera's domain.
// Parameter blocks: world_from_body (7, SE3Manifold), point_in_world (3).
template <typename CameraModel>
class StereoReprojectionError {
 public:
  static constexpr int kNumResiduals = 4;

  StereoReprojectionError(const ModelIntrinsics<CameraModel>& left_intrinsics,
                          const SE3d& body_from_left_cam,
                          const ModelIntrinsics<CameraModel>& right_intrinsics,
                          const SE3d& body_from_right_cam, const Eigen::Vector2d& uv_left,
                          const Eigen::Vector2d& uv_right);

  template <typename T>
  bool operator()(const T* world_from_body, const T* point_in_world, T* residuals) const {
    using Vector3 = Eigen::Matrix<T, 3, 1>;
    const Vector3 point_in_body =
        reprojection_internal::BodyFromWorld(world_from_body, point_in_world);
    const Vector3 point_in_left =
        left_from_body_rotation_ * point_in_body + left_from_body_translation_;
    const Vector3 point_in_right =
        right_from_body_rotation_ * point_in_body + right_from_body_translation_;
    T params[CameraModel::kNumParams];
    T uv[2];
    reprojection_internal::CastIntrinsics<CameraModel>(left_intrinsics_, params);
    if (!CameraModel::Project(params, point_in_left.data(), uv)) return false;
    residuals[0] = uv[0] - uv_left_[0];
    residuals[1] = uv[1] - uv_left_[1];
    reprojection_internal::CastIntrinsics<CameraModel>(right_intrinsics_, params);
    if (!CameraModel::Project(params, point_in_right.data(), uv)) return false;
    residuals[2] = uv[0] - uv_right_[0];
    residuals[3] = uv[1] - uv_right_[1];
    return true;
  }

  // ceres::AutoDiffCostFunction<StereoReprojectionError, 4, 7, 3>.
  static std::unique_ptr<ceres::CostFunction> Create(
      const ModelIntrinsics<CameraModel>& left_intrinsics, const SE3d& body_from_left_cam,
      const ModelIntrinsics<CameraModel>& right_intrinsics, const SE3d& body_from_right_cam,
      const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right);

 private:
  const ModelIntrinsics<CameraModel> left_intrinsics_;
  const ModelIntrinsics<CameraModel> right_intrinsics_;
  const Eigen::Matrix3d left_from_body_rotation_;
  const Eigen::Vector3d left_from_body_translation_;
  const Eigen::Matrix3d right_from_body_rotation_;
  const Eigen::Vector3d right_from_body_translation_;
  const Eigen::Vector2d uv_left_;
  const Eigen::Vector2d uv_right_;
};

// Analytic twin of StereoReprojectionError.
template <typename CameraModel>
class StereoReprojectionCostFunction final : public ceres::SizedCostFunction<4, 7, 3> {
 public:
  StereoReprojectionCostFunction(const ModelIntrinsics<CameraModel>& left_intrinsics,
                                 const SE3d& body_from_left_cam,
                                 const ModelIntrinsics<CameraModel>& right_intrinsics,
                                 const SE3d& body_from_right_cam, const Eigen::Vector2d& uv_left,
                                 const Eigen::Vector2d& uv_right);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const ModelIntrinsics<CameraModel> left_intrinsics_;
  const ModelIntrinsics<CameraModel> right_intrinsics_;
  const Eigen::Matrix3d left_from_body_rotation_;
  const Eigen::Vector3d left_from_body_translation_;
  const Eigen::Matrix3d right_from_body_rotation_;
  const Eigen::Vector3d right_from_body_translation_;
  const Eigen::Vector2d uv_left_;
  const Eigen::Vector2d uv_right_;
};

// Whitened stereo factor, the same isotropic pixel sigma in both images.
template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeStereoReprojectionFactor(
    const ModelIntrinsics<CameraModel>& left_intrinsics, const SE3d& body_from_left_cam,
    const ModelIntrinsics<CameraModel>& right_intrinsics, const SE3d& body_from_right_cam,
    const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right, double pixel_sigma);
// Whitened stereo factor with a 4x4 covariance of [uv_left; uv_right] (pixels^2, SPD).
template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeStereoReprojectionFactor(
    const ModelIntrinsics<CameraModel>& left_intrinsics, const SE3d& body_from_left_cam,
    const ModelIntrinsics<CameraModel>& right_intrinsics, const SE3d& body_from_right_cam,
    const Eigen::Vector2d& uv_left, const Eigen::Vector2d& uv_right,
    const Eigen::Matrix4d& covariance);

// ---- 4. Depth (RGB-D) reprojection --------------------------------------------------------
//
//   r = [pi(p_c) - uv_observed; z_c - depth_observed]  (3: pixels, pixels, METRES),
//   p_c = cam_from_body * body_from_world * p_w,  z_c = p_c.z (depth along the optical axis, as a
//   registered depth image stores it).
//
// The residual mixes units, so the whitening must carry them: a pixel sigma for the first two
// rows and a depth sigma in metres for the third that grows with depth, e.g. the quadratic
// structured-light model sigma_d = k * d^2 (k ~ 1.4e-3 / m for a Kinect v1, Khoshelham and
// Elberink, Sensors 2012) evaluated at the observed depth. Parameter blocks: world_from_body (7,
// SE3Manifold), point_in_world (3).
template <typename CameraModel>
class DepthReprojectionError {
 public:
  static constexpr int kNumResiduals = 3;

  // depth_observed > 0 (metres).
  DepthReprojectionError(const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
                         const Eigen::Vector2d& uv_observed, double depth_observed);

  template <typename T>
  bool operator()(const T* world_from_body, const T* point_in_world, T* residuals) const {
    using Vector3 = Eigen::Matrix<T, 3, 1>;
    const Vector3 point_in_cam = cam_from_body_rotation_ * reprojection_internal::BodyFromWorld(
                                                               world_from_body, point_in_world) +
                                 cam_from_body_translation_;
    T params[CameraModel::kNumParams];
    reprojection_internal::CastIntrinsics<CameraModel>(intrinsics_, params);
    T uv[2];
    if (!CameraModel::Project(params, point_in_cam.data(), uv)) return false;
    residuals[0] = uv[0] - uv_observed_[0];
    residuals[1] = uv[1] - uv_observed_[1];
    residuals[2] = point_in_cam.z() - depth_observed_;
    return true;
  }

  // ceres::AutoDiffCostFunction<DepthReprojectionError, 3, 7, 3>.
  static std::unique_ptr<ceres::CostFunction> Create(const ModelIntrinsics<CameraModel>& intrinsics,
                                                     const SE3d& body_from_cam,
                                                     const Eigen::Vector2d& uv_observed,
                                                     double depth_observed);

 private:
  const ModelIntrinsics<CameraModel> intrinsics_;
  const Eigen::Matrix3d cam_from_body_rotation_;
  const Eigen::Vector3d cam_from_body_translation_;
  const Eigen::Vector2d uv_observed_;
  const double depth_observed_;
};

// Analytic twin of DepthReprojectionError.
template <typename CameraModel>
class DepthReprojectionCostFunction final : public ceres::SizedCostFunction<3, 7, 3> {
 public:
  DepthReprojectionCostFunction(const ModelIntrinsics<CameraModel>& intrinsics,
                                const SE3d& body_from_cam, const Eigen::Vector2d& uv_observed,
                                double depth_observed);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const ModelIntrinsics<CameraModel> intrinsics_;
  const Eigen::Matrix3d cam_from_body_rotation_;
  const Eigen::Vector3d cam_from_body_translation_;
  const Eigen::Vector2d uv_observed_;
  const double depth_observed_;
};

// Whitened depth factor: r_w = [r_uv / pixel_sigma; r_z / depth_sigma] (pixels; metres; > 0).
template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeDepthReprojectionFactor(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed, double depth_observed, double pixel_sigma,
    double depth_sigma);
// Whitened depth factor with a 3x3 covariance of [u, v, depth] (pixels^2, pixel metres, metres^2).
template <typename CameraModel>
std::unique_ptr<ceres::CostFunction> MakeDepthReprojectionFactor(
    const ModelIntrinsics<CameraModel>& intrinsics, const SE3d& body_from_cam,
    const Eigen::Vector2d& uv_observed, double depth_observed, const Eigen::Matrix3d& covariance);

}  // namespace cairn::factors
