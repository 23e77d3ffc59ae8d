#include "common/synthetic_stereo_stream.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <stdexcept>
#include <string>

#include "cairn/core/check.h"
#include "cairn/factors/camera.h"

namespace cairn::test {
namespace {

using factors::SE3d;
using factors::SO3d;

Eigen::Vector3d PathPosition(double s) {
  return Eigen::Vector3d(s, 3.0 * std::sin(s / 15.0), 0.6 * std::sin(s / 7.0));
}

SE3d PathPose(double s) {
  const Eigen::Vector3d p = PathPosition(s);
  const Eigen::Vector3d z = (PathPosition(s + 0.01) - PathPosition(s - 0.01)).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R << x, y, z;
  const Eigen::Vector3d wobble(0.03 * std::sin(s / 3.0), 0.0, 0.02 * std::sin(s / 5.0));
  return SE3d(SO3d::FromMatrix(R) * SO3d::Exp(wobble), p);
}

}  // namespace

SyntheticStereoStream SyntheticStereoStream::Generate(const StereoStreamOptions& o) {
  const core::Checker require("StereoStreamOptions");
  require(o.num_keyframes >= 1, "num_keyframes must be >= 1");
  require(o.width > 0 && o.height > 0, "width/height must be > 0");
  require(o.focal > 0.0, "focal must be > 0");
  require(o.baseline > 0.0, "baseline must be > 0");
  require(o.pixel_sigma >= 0.0, "pixel_sigma must be >= 0");
  require(o.target_observations >= 1, "target_observations must be >= 1");
  require(o.keyframe_spacing > 0.0, "keyframe_spacing must be > 0");
  require(o.min_depth > 0.0 && o.max_depth > o.min_depth,
          "min_depth/max_depth must satisfy 0 < min_depth < max_depth");
  require(o.outlier_fraction >= 0.0 && o.outlier_fraction < 1.0,
          "outlier_fraction must be in [0, 1)");
  require(o.border >= 0.0 && 2 * o.border < std::min(o.width, o.height),
          "border must be >= 0 and leave an image");

  SyntheticStereoStream out;
  out.options = o;
  const double cx = 0.5 * (o.width - 1), cy = 0.5 * (o.height - 1);
  const factors::Camera camera = factors::Camera::Create(
      factors::CameraModelType::kPinhole, o.width, o.height, {o.focal, o.focal, cx, cy});
  out.rig.AddCamera("left", camera, SE3d());
  out.rig.AddCamera("right", camera, SE3d(SO3d(), Eigen::Vector3d(o.baseline, 0, 0)));

  std::mt19937 rng(o.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto in_image = [&](const Eigen::Vector2d& uv) {
    return uv.x() >= o.border && uv.x() <= o.width - 1 - o.border && uv.y() >= o.border &&
           uv.y() <= o.height - 1 - o.border;
  };
  auto project = [&](const Eigen::Vector3d& p_c, Eigen::Vector2d* uv) {
    if (p_c.z() < o.min_depth || p_c.z() > o.max_depth) return false;
    *uv = Eigen::Vector2d(o.focal * p_c.x() / p_c.z() + cx, o.focal * p_c.y() / p_c.z() + cy);
    return in_image(*uv);
  };
  auto noisy = [&](const Eigen::Vector2d& uv) {
    return Eigen::Vector2d(uv.x() + o.pixel_sigma * noise(rng),
                           uv.y() + o.pixel_sigma * noise(rng));
  };
  const Eigen::Vector3d right_offset(o.baseline, 0, 0);  // p_right = p_left - offset

  std::vector<std::int64_t> tracked;  // observed in the previous keyframe
  for (int k = 0; k < o.num_keyframes; ++k) {
    StreamKeyframe kf;
    kf.id = k;
    kf.timestamp = kKeyframePeriod * k;
    kf.world_from_body_true = PathPose(o.keyframe_spacing * k);
    const SE3d body_from_world = kf.world_from_body_true.Inverse();
    std::vector<std::int64_t> now_tracked;
    // Re-observations of tracked points (5 % track loss per keyframe).
    for (std::int64_t id : tracked) {
      if (static_cast<int>(kf.observations.size()) >= o.target_observations) break;
      if (unit(rng) < 0.05) continue;
      const Eigen::Vector3d p_c = body_from_world * out.points_in_world[id];
      Eigen::Vector2d uv, uv_r;
      if (!project(p_c, &uv)) continue;
      StreamObservation obs;
      obs.landmark_id = id;
      if (unit(rng) < o.outlier_fraction) {
        obs.is_outlier = true;
        obs.uv = Eigen::Vector2d(o.border + unit(rng) * (o.width - 1 - 2 * o.border),
                                 o.border + unit(rng) * (o.height - 1 - 2 * o.border));
        obs.uv_right = Eigen::Vector2d(obs.uv.x() - 2.0 - 40.0 * unit(rng), obs.uv.y());
      } else {
        obs.uv = noisy(uv);
        if (project(p_c - right_offset, &uv_r)) obs.uv_right = noisy(uv_r);
      }
      kf.observations.push_back(obs);
      now_tracked.push_back(id);
    }
    // New points, visible in both images, until the target is reached.
    while (static_cast<int>(kf.observations.size()) < o.target_observations) {
      const Eigen::Vector2d uv(o.border + unit(rng) * (o.width - 1 - 2 * o.border),
                               o.border + unit(rng) * (o.height - 1 - 2 * o.border));
      const double inv = 1.0 / o.max_depth + unit(rng) * (1.0 / o.min_depth - 1.0 / o.max_depth);
      const double z = 1.0 / inv;
      const Eigen::Vector3d p_c((uv.x() - cx) / o.focal * z, (uv.y() - cy) / o.focal * z, z);
      Eigen::Vector2d uv_r;
      if (!project(p_c - right_offset, &uv_r)) continue;
      const std::int64_t id = static_cast<std::int64_t>(out.points_in_world.size());
      out.points_in_world.push_back(kf.world_from_body_true * p_c);
      StreamObservation obs;
      obs.landmark_id = id;
      obs.uv = noisy(uv);
      obs.uv_right = noisy(uv_r);
      // Triangulate the noisy pair (rectified: depth = f b / disparity).
      const double disparity = std::max(obs.uv.x() - obs.uv_right->x(), 0.5);
      const double depth = o.focal * o.baseline / disparity;
      StreamLandmark landmark;
      landmark.id = id;
      landmark.point_in_body_initial = Eigen::Vector3d((obs.uv.x() - cx) / o.focal * depth,
                                                       (obs.uv.y() - cy) / o.focal * depth, depth);
      kf.new_landmarks.push_back(landmark);
      kf.observations.push_back(obs);
      now_tracked.push_back(id);
    }
    tracked = std::move(now_tracked);
    out.keyframes.push_back(std::move(kf));
  }
  return out;
}

SE3d SyntheticStereoStream::TruePose(double t) const {
  return PathPose(options.keyframe_spacing * t / kKeyframePeriod);
}

}  // namespace cairn::test
