#include "common/synthetic_geometry.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace cairn::test {

namespace {

double Uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// A direction uniform in the cone of half-angle half_fov about +z.
Eigen::Vector3d DirectionInCone(std::mt19937& rng, double half_fov) {
  const double cos_theta = Uniform(rng, std::cos(half_fov), 1.0);
  const double sin_theta = std::sqrt(1.0 - cos_theta * cos_theta);
  const double phi = Uniform(rng, -M_PI, M_PI);
  return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
}

// f turned by N(0, sigma^2) radians along each of two tangent axes.
Eigen::Vector3d PerturbBearing(std::mt19937& rng, const Eigen::Vector3d& f, double sigma) {
  if (sigma <= 0.0) return f;
  std::normal_distribution<double> noise(0.0, sigma);
  const Eigen::Vector3d e1 = f.unitOrthogonal();
  const Eigen::Vector3d e2 = f.cross(e1);
  return (f + noise(rng) * e1 + noise(rng) * e2).normalized();
}

factors::SO3d RandomRotation(std::mt19937& rng, double max_angle) {
  const Eigen::Vector3d axis = DirectionInCone(rng, M_PI);
  return factors::SO3d::Exp(axis * Uniform(rng, 0.0, max_angle));
}

// The indices of round(ratio * n) outliers, chosen at random.
std::vector<bool> ChooseOutliers(std::mt19937& rng, int n, double ratio) {
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<bool> outlier(n, false);
  const int count = static_cast<int>(std::lround(ratio * n));
  for (int k = 0; k < count; ++k) outlier[order[k]] = true;
  return outlier;
}

std::vector<factors::SE3d> RigExtrinsics(int num_cameras, double radius) {
  std::vector<factors::SE3d> body_from_cam;
  if (num_cameras == 1) return {factors::SE3d()};
  for (int c = 0; c < num_cameras; ++c) {
    const double yaw = 2.0 * M_PI * c / num_cameras;
    body_from_cam.emplace_back(
        factors::SO3d::Exp(Eigen::Vector3d(0.0, yaw, 0.0)),
        Eigen::Vector3d(radius * std::sin(yaw), 0.0, radius * std::cos(yaw)));
  }
  return body_from_cam;
}

}  // namespace

SyntheticAbsoluteProblem MakeSyntheticAbsoluteProblem(const SyntheticAbsoluteOptions& options,
                                                      uint32_t seed) {
  std::mt19937 rng(seed);
  SyntheticAbsoluteProblem p;
  p.world_from_body =
      factors::SE3d(RandomRotation(rng, M_PI),
                    Eigen::Vector3d(Uniform(rng, -5, 5), Uniform(rng, -5, 5), Uniform(rng, -5, 5)));
  p.body_from_cam = RigExtrinsics(options.num_cameras, options.rig_radius);
  p.is_outlier = ChooseOutliers(rng, options.num_points, options.outlier_ratio);
  const double sigma = options.pixel_sigma / options.focal;
  const Eigen::Vector3d line_start(-1.5, -0.5, 5.0), line_direction(1.0, 0.3, 0.4);
  for (int i = 0; i < options.num_points; ++i) {
    const int c = options.collinear ? 0 : i % options.num_cameras;
    Eigen::Vector3d point_in_cam;
    if (options.collinear) {
      point_in_cam = line_start + Uniform(rng, 0.0, 3.0) * line_direction.normalized();
    } else {
      point_in_cam = DirectionInCone(rng, options.half_fov) *
                     Uniform(rng, options.min_depth, options.max_depth);
    }
    const Eigen::Vector3d f = point_in_cam.normalized();
    Eigen::Vector3d bearing = PerturbBearing(rng, f, sigma);
    if (p.is_outlier[i]) {
      do {
        bearing = DirectionInCone(rng, options.half_fov);
      } while (std::acos(std::clamp(bearing.dot(f), -1.0, 1.0)) < options.min_outlier_angle);
    }
    p.points_in_world.push_back(p.world_from_body * (p.body_from_cam[c] * point_in_cam));
    p.bearings_in_cam.push_back(bearing);
    p.camera_indices.push_back(c);
  }
  return p;
}

factors::Camera SyntheticPinhole() {
  return factors::Camera::Create(factors::CameraModelType::kPinhole, 640, 480,
                                 {500.0, 500.0, 320.0, 240.0});
}

namespace {

// A point of keyframe 1 (metric) in view of both cameras; cam2_from_cam1 is rigid.
Eigen::Vector3d PointInBothViews(std::mt19937& rng, const factors::Camera& camera,
                                 const factors::SE3d& cam2_from_cam1, bool collinear) {
  const Eigen::Vector3d line_start(-1.0, -0.3, 4.5), line_direction(1.0, 0.2, 0.3);
  for (;;) {
    Eigen::Vector3d p1 =
        collinear
            ? Eigen::Vector3d(line_start + Uniform(rng, 0.0, 2.5) * line_direction.normalized())
            : Eigen::Vector3d(Uniform(rng, -3, 3), Uniform(rng, -2, 2), Uniform(rng, 3, 8));
    Eigen::Vector2d uv;
    const Eigen::Vector3d p2 = cam2_from_cam1 * p1;
    if (p2.z() > 0.5 && camera.Project(p1, &uv) && camera.IsInImage(uv) &&
        camera.Project(p2, &uv) && camera.IsInImage(uv)) {
      return p1;
    }
  }
}

// p moved along its ray by N(0, (ratio * |p|)^2): triangulation's error is mostly in depth.
Eigen::Vector3d AddPointNoise(std::mt19937& rng, const Eigen::Vector3d& p, double ratio) {
  if (ratio <= 0.0) return p;
  std::normal_distribution<double> noise(0.0, ratio);
  return p * (1.0 + noise(rng));
}

Eigen::Vector2d Pixel(const factors::Camera& camera, const Eigen::Vector3d& p) {
  Eigen::Vector2d uv;
  camera.Project(p, &uv);
  return uv;
}

}  // namespace

SyntheticKeyframePair MakeSyntheticKeyframePair(const SyntheticKeyframePairOptions& options,
                                                uint32_t seed) {
  std::mt19937 rng(seed);
  const factors::Camera camera = SyntheticPinhole();
  SyntheticKeyframePair pair;
  const factors::SO3d R = RandomRotation(rng, 0.3);
  const Eigen::Vector3d t(Uniform(rng, 0.3, 0.8), Uniform(rng, -0.2, 0.2), Uniform(rng, -0.3, 0.3));
  pair.cam1_from_cam2 = factors::Sim3d(R, t, options.scale);
  const factors::SE3d cam2_from_cam1_metric = factors::SE3d(R, t).Inverse();
  const factors::Sim3d cam2_from_cam1 = pair.cam1_from_cam2.Inverse();
  pair.is_outlier = ChooseOutliers(rng, options.num_matches, options.outlier_ratio);
  std::normal_distribution<double> pixel_noise(0.0, 1.0);
  for (int i = 0; i < options.num_matches; ++i) {
    const Eigen::Vector3d p1 =
        PointInBothViews(rng, camera, cam2_from_cam1_metric, options.collinear);
    Eigen::Vector3d p2 = cam2_from_cam1 * p1;
    frontend::KeyframeMatch m;
    m.sigma1 = std::pow(1.2, static_cast<int>(rng() % 4));
    m.sigma2 = std::pow(1.2, static_cast<int>(rng() % 4));
    m.uv1 = Pixel(camera, p1);
    if (pair.is_outlier[i]) {
      Eigen::Vector3d q1;
      do {
        q1 = PointInBothViews(rng, camera, cam2_from_cam1_metric, false);
      } while ((Pixel(camera, q1) - m.uv1).norm() < 30.0);
      p2 = cam2_from_cam1 * q1;
    }
    m.uv2 = Pixel(camera, p2);
    const double s1 = options.pixel_sigma * m.sigma1, s2 = options.pixel_sigma * m.sigma2;
    m.uv1 += Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng)) * s1;
    m.uv2 += Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng)) * s2;
    m.point_in_cam1 = AddPointNoise(rng, p1, options.point_sigma_ratio);
    m.point_in_cam2 = AddPointNoise(rng, p2, options.point_sigma_ratio);
    pair.matches.push_back(m);
  }
  return pair;
}

double RotationError(const factors::SO3d& a, const factors::SO3d& b) {
  return (a.Inverse() * b).Log().norm();
}

}  // namespace cairn::test
