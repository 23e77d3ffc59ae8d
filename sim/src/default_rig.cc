#include "cairn/sim/default_rig.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace cairn::sim {
namespace {

factors::SE3d FromRowMajor(const double (&m)[12]) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) T(r, c) = m[4 * r + c];
  }
  return factors::SE3d::FromMatrix(T);
}

}  // namespace

factors::CameraRig EurocStereoRig() {
  // mav0/cam0/sensor.yaml and mav0/cam1/sensor.yaml (T_BS rows 1-3).
  const double cam0_T_BS[12] = {0.0148655429818,  -0.999880929698, 0.00414029679422,
                                -0.0216401454975, 0.999557249008,  0.0149672133247,
                                0.025715529948,   -0.064676986768, -0.0257744366974,
                                0.00375618835797, 0.999660727178,  0.00981073058949};
  const double cam1_T_BS[12] = {0.0125552670891,  -0.999755099723, 0.0182237714554,
                                -0.0198435579556, 0.999598781151,  0.0130119051815,
                                0.0251588363115,  0.0453689425024, -0.0253898008918,
                                0.0179005838253,  0.999517347078,  0.00786212447038};
  factors::CameraRig rig;
  rig.AddCamera("cam0",
                factors::Camera::Create(factors::CameraModelType::kRadialTangential, 752, 480,
                                        {458.654, 457.296, 367.215, 248.375, -0.28340811,
                                         0.07395907, 0.00019359, 1.76187114e-05}),
                FromRowMajor(cam0_T_BS));
  rig.AddCamera("cam1",
                factors::Camera::Create(factors::CameraModelType::kRadialTangential, 752, 480,
                                        {457.587, 456.134, 379.999, 255.238, -0.28368365,
                                         0.07451284, -0.00010473, -3.55590700e-05}),
                FromRowMajor(cam1_T_BS));
  return rig;
}

factors::CameraRig ScaleRigImages(const factors::CameraRig& rig, double scale) {
  if (!(scale > 0.0) || !std::isfinite(scale)) {
    throw std::invalid_argument("ScaleRigImages: scale must be finite and > 0 (got " +
                                std::to_string(scale) + ")");
  }
  factors::CameraRig scaled;
  for (int i = 0; i < rig.num_cameras(); ++i) {
    const factors::Camera& camera = rig.camera(i);
    const int width = std::max(1, static_cast<int>(std::lround(camera.width() * scale)));
    const int height = std::max(1, static_cast<int>(std::lround(camera.height() * scale)));
    const double sx = static_cast<double>(width) / camera.width();
    const double sy = static_cast<double>(height) / camera.height();
    std::vector<double> params = camera.params();
    params[0] *= sx;
    params[1] *= sy;
    params[2] = (params[2] + 0.5) * sx - 0.5;
    params[3] = (params[3] + 0.5) * sy - 0.5;
    scaled.AddCamera(rig.name(i),
                     factors::Camera::Create(camera.model_type(), width, height, params),
                     rig.body_from_cam(i));
  }
  return scaled;
}

}  // namespace cairn::sim
