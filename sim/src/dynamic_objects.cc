#include "cairn/sim/dynamic_objects.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "cairn/core/check.h"
#include "random.h"

namespace cairn::sim {

namespace {

// Triangle wave of period 4: 0 at x = 0, +1 at 1, -1 at 3.
double Triangle(double x) {
  double u = std::fmod(x, 4.0);
  if (u < 0.0) u += 4.0;
  if (u < 1.0) return u;
  if (u < 3.0) return 2.0 - u;
  return u - 4.0;
}

// Sequence times 0, period, ... up to the trajectory's duration (and its end).
std::vector<double> SampleTimes(const SE3Spline& trajectory, double period) {
  std::vector<double> times;
  const double duration = trajectory.duration();
  for (int k = 0;; ++k) {
    const double t = k * period;
    if (t >= duration) break;
    times.push_back(t);
  }
  times.push_back(duration);
  return times;
}

Texture ObjectTexture(std::uint64_t seed, int k) {
  Texture t;
  t.pattern = k % 2 == 0 ? TexturePattern::kRectangles : TexturePattern::kMixed;
  t.seed = seed;
  t.scale = 0.15;
  return t;
}

}  // namespace

void WalkersOptions::Check() const {
  const core::Checker check("WalkersOptions");
  check(count >= 1, "count must be >= 1, got ", count);
  check(min_distance > 0 && max_distance >= min_distance,
        "min_distance must be > 0 and max_distance >= min_distance");
  check(speed > 0, "speed must be > 0, got ", speed);
  check(sweep > 0 && sweep <= 2, "sweep must be in (0, 2], got ", sweep);
  check(min_size > 0 && max_size >= min_size, "min_size must be > 0 and max_size >= min_size");
  check(sample_period > 0, "sample_period must be > 0, got ", sample_period);
  check(reanchor_period > sample_period, "reanchor_period must be > sample_period, got ",
        reanchor_period);
}

void AddWalkers(const SE3Spline& trajectory, const factors::SE3d& body_from_cam,
                const factors::Camera& camera, const WalkersOptions& options, World* world) {
  options.Check();
  Rng rng(Mix64(options.seed ^ 0x57414C4B455253ull));
  const double half_view = 0.5 * camera.width() / camera.params().at(0);  // tan(half fov)
  const std::vector<double> times = SampleTimes(trajectory, options.sample_period);
  for (int k = 0; k < options.count; ++k) {
    const double distance = rng.Uniform(options.min_distance, options.max_distance);
    const double amplitude = options.sweep * distance * half_view;
    const double phase = rng.Uniform(0.0, 4.0 * amplitude);
    MovingObject object;
    const double width = rng.Uniform(options.min_size, options.max_size);
    object.box.size = {width, rng.Uniform(0.3, 0.45), 1.6 * width};
    object.box.SetAllFaces(ObjectTexture(rng.Next(), k));
    object.path.type = ObjectPath::Type::kWaypoints;
    object.path.times = times;
    const double offset = options.reanchor_period * k / options.count;
    for (double t : times) {
      const double anchor = std::clamp(
          std::floor((t + offset) / options.reanchor_period) * options.reanchor_period - offset,
          0.0, trajectory.duration());
      const factors::SE3d world_from_cam =
          trajectory.Pose(trajectory.start_time() + anchor) * body_from_cam;
      const Eigen::Vector3d axis = world_from_cam.rotation() * Eigen::Vector3d::UnitZ();
      Eigen::Vector3d right = axis.cross(Eigen::Vector3d::UnitZ());  // levelled camera right
      if (right.norm() < 1e-6) right = world_from_cam.rotation() * Eigen::Vector3d::UnitX();
      right.normalize();
      const double lateral = amplitude * Triangle((options.speed * t + phase) / amplitude);
      const Eigen::Vector3d p = world_from_cam.translation() + distance * axis + lateral * right;
      const double yaw = std::atan2(axis.y(), axis.x());  // box x across, facing the camera
      object.path.poses.emplace_back(
          Eigen::Quaterniond(Eigen::AngleAxisd(yaw + M_PI / 2, Eigen::Vector3d::UnitZ())), p);
    }
    world->moving_objects.push_back(std::move(object));
  }
}

void AddEscort(const SE3Spline& trajectory, const factors::SE3d& body_from_cam,
               const factors::SE3d& cam_from_box, const Eigen::Vector3d& size, std::uint64_t seed,
               World* world, double sample_period) {
  core::Require(sample_period > 0, "AddEscort: sample_period must be > 0");
  core::Require((size.array() > 0).all(), "AddEscort: size must be > 0");
  MovingObject object;
  object.box.size = size;
  object.box.SetAllFaces(ObjectTexture(Mix64(seed ^ 0x455343ull), 1));
  object.path.type = ObjectPath::Type::kWaypoints;
  object.path.times = SampleTimes(trajectory, sample_period);
  for (double t : object.path.times) {
    object.path.poses.push_back(trajectory.Pose(trajectory.start_time() + t) * body_from_cam *
                                cam_from_box);
  }
  world->moving_objects.push_back(std::move(object));
}

SE3Spline StaticTrajectory(const factors::SE3d& world_from_body, double duration) {
  core::Require(duration > 0, "StaticTrajectory: duration must be > 0, got ", duration);
  const double spacing = 0.1;
  const int n = static_cast<int>(std::ceil(duration / spacing)) + 3;
  // Control points all equal: the pose is constant on [0, (n - 3) spacing].
  return SE3Spline(0.0, spacing, std::vector<factors::SO3d>(n, world_from_body.rotation()),
                   std::vector<Eigen::Vector3d>(n, world_from_body.translation()));
}

}  // namespace cairn::sim
