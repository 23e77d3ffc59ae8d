// Camera: a projection model chosen at run time (CameraModelType), the image size and the
// intrinsic parameters, on top of the static model structs of camera_models.h.
//
// Pixel convention (camera_models.h): the origin is the centre of the top-left pixel, so the image
// covers [-0.5, width - 0.5) x [-0.5, height - 0.5) in pixels.
//
// Model names (CameraModelTypeToString / FromString, configuration files): "pinhole", "radtan",
// "equidistant", "radtan5", "rational" (camera_models.h).
//
// Residuals are written per model struct; VisitCameraModel turns a run-time type into the struct:
//   VisitCameraModel(camera.model_type(), [&](auto model) {
//     using Model = decltype(model);
//     return new ceres::AutoDiffCostFunction<Functor<Model>, 2, 7, 3, Model::kNumParams>(...);
//   });
#pragma once

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/camera_models.h"

namespace cairn::factors {

// Every model type, in enum order.
inline constexpr CameraModelType kCameraModelTypes[] = {
    CameraModelType::kPinhole, CameraModelType::kRadialTangential, CameraModelType::kEquidistant,
    CameraModelType::kRadialTangentialK3, CameraModelType::kRational};

// Calls f(Model{}) with the model struct (PinholeModel, RadialTangentialModel, EquidistantModel,
// RadialTangentialK3Model, RationalModel) of `type` and returns its result; every call must return
// the same type. Throws std::invalid_argument for a value outside the enum.
template <typename F>
auto VisitCameraModel(CameraModelType type, F&& f) {
  switch (type) {
    case CameraModelType::kPinhole:
      return std::forward<F>(f)(PinholeModel{});
    case CameraModelType::kRadialTangential:
      return std::forward<F>(f)(RadialTangentialModel{});
    case CameraModelType::kEquidistant:
      return std::forward<F>(f)(EquidistantModel{});
    case CameraModelType::kRadialTangentialK3:
      return std::forward<F>(f)(RadialTangentialK3Model{});
    case CameraModelType::kRational:
      return std::forward<F>(f)(RationalModel{});
  }
  throw std::invalid_argument("unknown CameraModelType value " +
                              std::to_string(static_cast<int>(type)));
}

// "pinhole", "radtan", "equidistant", "radtan5", "rational".
std::string CameraModelTypeToString(CameraModelType type);
// Inverse of CameraModelTypeToString; throws std::invalid_argument listing the known names.
CameraModelType CameraModelTypeFromString(const std::string& name);
// Model::kNumParams of the model.
int CameraModelNumParams(CameraModelType type);

class Camera {
 public:
  // Throws std::invalid_argument naming the bad field: width/height not positive, a parameter
  // count other than the model's (the message lists kParamsInfo), or a bad parameter
  // (Model::CheckParams).
  static Camera Create(CameraModelType model_type, int width, int height,
                       std::vector<double> params);

  CameraModelType model_type() const { return model_type_; }
  int width() const { return width_; }
  int height() const { return height_; }
  int num_params() const { return static_cast<int>(params_.size()); }
  // The model's parameters in its layout (Model::kParamsInfo).
  const std::vector<double>& params() const { return params_; }
  // Raw access, e.g. to optimise the intrinsics as a Ceres parameter block (the caller keeps them
  // valid).
  double* mutable_params() { return params_.data(); }
  // Replaces the parameters after the checks of Create.
  void SetParams(std::vector<double> params);

  // uv of a camera-frame point; false outside the model's domain (uv is then unspecified). The
  // optional Jacobians are d_uv_d_point (2x3) and d_uv_d_params (resized to 2 x num_params()).
  // Does not test whether uv is inside the image (IsInImage).
  bool Project(const Eigen::Vector3d& point_in_cam, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* d_uv_d_point = nullptr,
               Eigen::MatrixXd* d_uv_d_params = nullptr) const;
  // Unit bearing (camera frame) of pixel uv; false when uv is not the image of a point of the
  // model's domain or the iteration does not converge.
  bool Unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const;
  // True when uv is inside the image, at least `border` pixels away from its edges:
  // border - 0.5 <= u < width - 0.5 - border (the same for v and height).
  bool IsInImage(const Eigen::Vector2d& uv, double border = 0.0) const;

 private:
  Camera(CameraModelType model_type, int width, int height, std::vector<double> params)
      : model_type_(model_type), width_(width), height_(height), params_(std::move(params)) {}

  CameraModelType model_type_;
  int width_;
  int height_;
  std::vector<double> params_;
};

}  // namespace cairn::factors
