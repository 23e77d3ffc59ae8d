#include "common/synthetic_scene.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include "cairn/core/check.h"

namespace cairn::test {
namespace {

// world_from_cam for a camera at `center` looking at `target`, with world z up.
factors::SE3d LookAt(const Eigen::Vector3d& center, const Eigen::Vector3d& target) {
  const Eigen::Vector3d forward = (target - center).normalized();
  Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ());
  if (right.norm() < 1e-9) right = Eigen::Vector3d::UnitX();
  right.normalize();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d R_wc;
  R_wc.col(0) = right;
  R_wc.col(1) = down;
  R_wc.col(2) = forward;
  return {factors::SO3d::FromMatrix(R_wc), center};
}

}  // namespace

bool SyntheticCamera::Project(const Eigen::Vector3d& point_in_world, double min_depth,
                              Eigen::Vector2d* uv) const {
  const Eigen::Vector3d P = cam_from_world * point_in_world;
  if (!(P.z() >= min_depth)) return false;
  const Eigen::Vector2d p = P.head<2>() / P.z();
  const double n = p.squaredNorm();
  const double r = 1.0 + k1 * n + k2 * n * n;
  *uv = focal * r * p + Eigen::Vector2d(cx, cy);
  return true;
}

bool SyntheticCamera::InImage(const Eigen::Vector2d& uv) const {
  return uv.x() >= 0.0 && uv.y() >= 0.0 && uv.x() < width && uv.y() < height;
}

void SyntheticSceneOptions::Check() const {
  core::Require(num_cameras >= 2, "num_cameras must be >= 2");
  core::Require(num_points >= 1, "num_points must be >= 1");
  core::Require(extent > 0.0, "extent must be > 0");
  core::Require(path_radius > extent * std::sqrt(3.0),
                "path_radius must put the cameras outside the point box");
  core::Require(std::isfinite(path_height), "path_height must be finite");
  core::Require(arc_degrees > 0.0 && arc_degrees <= 360.0, "arc_degrees must be in (0, 360]");
  core::Require(focal > 0.0, "focal must be > 0");
  core::Require(std::isfinite(k1) && std::isfinite(k2), "k1/k2 must be finite");
  core::Require(width > 0 && height > 0, "width/height must be > 0");
  core::Require(min_depth > 0.0, "min_depth must be > 0");
  core::Require(min_track_length >= 1, "min_track_length must be >= 1");
}

void SyntheticNoiseOptions::Check() const {
  core::Require(pixel_sigma >= 0.0, "pixel_sigma must be >= 0");
  core::Require(rotation_sigma >= 0.0, "rotation_sigma must be >= 0");
  core::Require(translation_sigma >= 0.0, "translation_sigma must be >= 0");
  core::Require(point_sigma >= 0.0, "point_sigma must be >= 0");
  core::Require(outlier_ratio >= 0.0 && outlier_ratio <= 1.0, "outlier_ratio must be in [0, 1]");
}

SyntheticScene GenerateSyntheticScene(const SyntheticSceneOptions& options, uint32_t seed) {
  options.Check();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> box(-options.extent, options.extent);
  SyntheticScene scene;
  const double arc = options.arc_degrees * M_PI / 180.0;
  const bool closed = options.arc_degrees >= 360.0;
  for (int i = 0; i < options.num_cameras; ++i) {
    const double a =
        closed ? arc * i / options.num_cameras : -0.5 * arc + arc * i / (options.num_cameras - 1);
    const Eigen::Vector3d center(options.path_radius * std::cos(a),
                                 options.path_radius * std::sin(a), options.path_height);
    SyntheticCamera cam;
    cam.cam_from_world = LookAt(center, Eigen::Vector3d::Zero()).Inverse();
    cam.focal = options.focal;
    cam.cx = 0.5 * options.width - 0.5;
    cam.cy = 0.5 * options.height - 0.5;
    cam.k1 = options.k1;
    cam.k2 = options.k2;
    cam.width = options.width;
    cam.height = options.height;
    scene.cameras.push_back(cam);
  }
  for (int j = 0; j < options.num_points; ++j) {
    const double x = box(rng), y = box(rng), z = box(rng);
    const Eigen::Vector3d X(x, y, z);
    std::vector<SyntheticObservation> track;
    for (int i = 0; i < options.num_cameras; ++i) {
      Eigen::Vector2d uv;
      if (scene.cameras[i].Project(X, options.min_depth, &uv) && scene.cameras[i].InImage(uv)) {
        track.push_back({i, 0, uv});
      }
    }
    if (static_cast<int>(track.size()) < options.min_track_length) continue;
    const int index = static_cast<int>(scene.points.size());
    scene.points.push_back(X);
    for (SyntheticObservation& o : track) {
      o.point = index;
      scene.observations.push_back(o);
    }
  }
  return scene;
}

std::vector<int> AddSyntheticNoise(const SyntheticNoiseOptions& options, uint32_t seed,
                                   SyntheticScene* scene) {
  options.Check();
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto gauss3 = [&](double sigma) -> Eigen::Vector3d {
    // Separate statements: the evaluation order of constructor arguments is unspecified.
    const double x = normal(rng), y = normal(rng), z = normal(rng);
    return Eigen::Vector3d(x, y, z) * sigma;
  };
  for (SyntheticCamera& cam : scene->cameras) {
    Eigen::Matrix<double, 6, 1> xi;
    xi.head<3>() = gauss3(options.translation_sigma);
    xi.tail<3>() = gauss3(options.rotation_sigma);
    cam.cam_from_world = cam.cam_from_world * factors::SE3d::Exp(xi);
  }
  for (Eigen::Vector3d& X : scene->points) X += gauss3(options.point_sigma);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<int> outliers;
  for (size_t k = 0; k < scene->observations.size(); ++k) {
    SyntheticObservation& o = scene->observations[k];
    const double u = unit(rng);
    const double nu = normal(rng), nv = normal(rng);
    if (u < options.outlier_ratio) {
      const SyntheticCamera& cam = scene->cameras[o.camera];
      const double x = unit(rng) * cam.width, y = unit(rng) * cam.height;
      o.uv = Eigen::Vector2d(x - 0.5, y - 0.5);
      outliers.push_back(static_cast<int>(k));
    } else {
      o.uv += options.pixel_sigma * Eigen::Vector2d(nu, nv);
    }
  }
  return outliers;
}

}  // namespace cairn::test
