#include "cairn/factors/camera.h"

#include <string>

namespace cairn::factors {
namespace {

// Throws std::invalid_argument unless `params` suits `model_type`.
void CheckCameraParams(CameraModelType model_type, const std::vector<double>& params) {
  VisitCameraModel(model_type, [&](auto model) {
    using Model = decltype(model);
    const std::string name = Model::kName;
    if (static_cast<int>(params.size()) != Model::kNumParams) {
      throw std::invalid_argument("camera params: the " + name + " model expects " +
                                  std::to_string(Model::kNumParams) + " parameters (" +
                                  Model::kParamsInfo + "), got " + std::to_string(params.size()));
    }
    const std::string message = Model::CheckParams(params.data());
    if (!message.empty()) {
      throw std::invalid_argument("camera params (" + name + "): " + message);
    }
  });
}

}  // namespace

std::string CameraModelTypeToString(CameraModelType type) {
  return VisitCameraModel(type, [](auto model) { return std::string(decltype(model)::kName); });
}

CameraModelType CameraModelTypeFromString(const std::string& name) {
  std::string known;
  for (const CameraModelType type : kCameraModelTypes) {
    const std::string type_name = CameraModelTypeToString(type);
    if (type_name == name) return type;
    known += (known.empty() ? "" : ", ") + type_name;
  }
  throw std::invalid_argument("unknown camera model '" + name + "'; known models: " + known);
}

int CameraModelNumParams(CameraModelType type) {
  return VisitCameraModel(type, [](auto model) { return decltype(model)::kNumParams; });
}

Camera Camera::Create(CameraModelType model_type, int width, int height,
                      std::vector<double> params) {
  if (width <= 0) {
    throw std::invalid_argument("camera width must be positive, got " + std::to_string(width));
  }
  if (height <= 0) {
    throw std::invalid_argument("camera height must be positive, got " + std::to_string(height));
  }
  CheckCameraParams(model_type, params);
  return {model_type, width, height, std::move(params)};
}

void Camera::SetParams(std::vector<double> params) {
  CheckCameraParams(model_type_, params);
  params_ = std::move(params);
}

bool Camera::Project(const Eigen::Vector3d& point_in_cam, Eigen::Vector2d* uv,
                     Eigen::Matrix<double, 2, 3>* d_uv_d_point,
                     Eigen::MatrixXd* d_uv_d_params) const {
  return VisitCameraModel(model_type_, [&](auto model) {
    using Model = decltype(model);
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_point;
    Eigen::Matrix<double, 2, Model::kNumParams, Eigen::RowMajor> J_params;
    if (!Model::ProjectWithJacobian(params_.data(), point_in_cam.data(), uv->data(),
                                    d_uv_d_point != nullptr ? J_point.data() : nullptr,
                                    d_uv_d_params != nullptr ? J_params.data() : nullptr)) {
      return false;
    }
    if (d_uv_d_point != nullptr) *d_uv_d_point = J_point;
    if (d_uv_d_params != nullptr) *d_uv_d_params = J_params;
    return true;
  });
}

bool Camera::Unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const {
  return VisitCameraModel(model_type_, [&](auto model) {
    return decltype(model)::Unproject(params_.data(), uv.data(), bearing->data());
  });
}

bool Camera::IsInImage(const Eigen::Vector2d& uv, double border) const {
  return uv.x() >= border - 0.5 && uv.x() < width_ - 0.5 - border && uv.y() >= border - 0.5 &&
         uv.y() < height_ - 0.5 - border;
}

}  // namespace cairn::factors
