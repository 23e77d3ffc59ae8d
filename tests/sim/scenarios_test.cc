#include "cairn/sim/scenarios.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "cairn/eval/revisits.h"
#include "cairn/sim/default_rig.h"
#include "cairn/sim/renderer.h"

namespace cairn::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Camera 0 of the EuRoC rig along `trajectory`, every `step` seconds.
factors::Trajectory CameraPoses(const SE3Spline& trajectory, double step) {
  const factors::SE3d body_from_cam = EurocStereoRig().body_from_cam(0);
  factors::Trajectory poses;
  const int n = static_cast<int>(std::floor(trajectory.duration() / step + 1e-9));
  for (int k = 0; k <= n; ++k) {
    const double t = trajectory.start_time() + k * step;
    poses.push_back({t, trajectory.Pose(t) * body_from_cam});
  }
  return poses;
}

// Distance from `point` to the rectangle of a plane or to a box (0 inside it).
double DistanceToPlane(const Plane& plane, const Eigen::Vector3d& point) {
  const Eigen::Vector3d local = plane.world_from_object.Inverse() * point;
  const Eigen::Vector2d half = 0.5 * plane.size;
  const Eigen::Vector2d outside = (local.head<2>().cwiseAbs() - half).cwiseMax(0.0);
  return std::hypot(outside.norm(), local.z());
}

double DistanceToBox(const Box& box, const Eigen::Vector3d& point) {
  const Eigen::Vector3d local = box.world_from_object.Inverse() * point;
  return (local.cwiseAbs() - 0.5 * box.size).cwiseMax(0.0).norm();
}

// The smallest distance from any camera position of `poses` to the world's planes and boxes.
double Clearance(const World& world, const factors::Trajectory& poses) {
  double clearance = std::numeric_limits<double>::infinity();
  for (const factors::StampedPose& pose : poses) {
    const Eigen::Vector3d c = pose.world_from_body.translation();
    for (const Plane& plane : world.planes)
      clearance = std::min(clearance, DistanceToPlane(plane, c));
    for (const Box& box : world.boxes) clearance = std::min(clearance, DistanceToBox(box, c));
  }
  return clearance;
}

TEST(Scenarios, HaveNames) {
  for (const ScenarioType type :
       {ScenarioType::kDefault, ScenarioType::kLongLoop, ScenarioType::kAliasing,
        ScenarioType::kWalkingStatic, ScenarioType::kEscort}) {
    EXPECT_EQ(ScenarioTypeFromString(ToString(type)), type);
    EXPECT_THAT(ScenarioHelp(), ::testing::HasSubstr(ToString(type) + ":"));
  }
  EXPECT_THAT([] { ScenarioTypeFromString("figure_eight"); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr(
                  "unknown scenario 'figure_eight' (known: default, long_loop, aliasing, "
                  "walking_static, escort)")));
}

TEST(LongLoop, IsAClosedWalkOfTwoLapsAtWalkingSpeed) {
  const LongLoopOptions options;
  EXPECT_NEAR(options.Perimeter(), 2.0 * 54.0 - (8.0 - 2.0 * kPi) * 2.5, 1e-12);  // 103.7 m
  EXPECT_GE(options.Perimeter(), 100.0);
  const SE3Spline trajectory = LongLoopTrajectory(options);
  EXPECT_NEAR(trajectory.duration(), 2.0 * options.Perimeter() / 1.5 + 2.0, 1e-9);
  double length = 0.0, max_speed = 0.0;
  const factors::Trajectory poses = CameraPoses(trajectory, 0.05);
  for (std::size_t k = 1; k < poses.size(); ++k) {
    const double step =
        (poses[k].world_from_body.translation() - poses[k - 1].world_from_body.translation())
            .norm();
    length += step;
    max_speed = std::max(max_speed, step / 0.05);
  }
  EXPECT_GT(length, 2.0 * options.Perimeter());         // The sway adds a little,
  EXPECT_LT(length, 1.02 * 2.0 * options.Perimeter());  // not much.
  EXPECT_LT(max_speed, 1.7);
  EXPECT_GT(length / trajectory.duration(), 1.0);
  // At rest at both ends, back where it started.
  const SplineState start = trajectory.Evaluate(trajectory.start_time());
  const SplineState end = trajectory.Evaluate(trajectory.end_time());
  EXPECT_LT(start.velocity.norm(), 0.05);
  EXPECT_LT(end.velocity.norm(), 0.05);
  EXPECT_LT((start.world_from_body.translation() - end.world_from_body.translation()).norm(), 1e-3);
  EXPECT_LT(
      (start.world_from_body.rotation().Inverse() * end.world_from_body.rotation()).Log().norm(),
      0.01);
  // --duration: the first seconds of the same walk.
  LongLoopOptions cut = options;
  cut.walk.duration = 20.0;
  const SE3Spline first = LongLoopTrajectory(cut);
  EXPECT_NEAR(first.duration(), 20.0, 1e-9);
  EXPECT_LT((first.Pose(10.0).translation() - trajectory.Pose(10.0).translation()).norm(), 1e-3);
}

TEST(LongLoop, RevisitsTheWholeFirstLapOnTheSecond) {
  const LongLoopOptions options;
  const SE3Spline trajectory = LongLoopTrajectory(options);
  const std::vector<eval::Revisit> revisits = eval::FindRevisits(CameraPoses(trajectory, 0.05));
  ASSERT_FALSE(revisits.empty());
  const double lap = options.Perimeter() / 1.5;
  double covered = 0.0;
  for (const eval::Revisit& r : revisits) {
    EXPECT_GE(r.duration(), 1.0);
    EXPECT_GT(r.start, 0.9 * lap);
    EXPECT_LT(r.earlier_end, 1.1 * lap);
    covered += r.duration();
  }
  // Everything but the first metres of the first lap (walked while the speed ramps up).
  EXPECT_GT(covered, 0.95 * lap) << eval::RevisitsToCsv(revisits);
}

TEST(LongLoop, KeepsClearOfEveryWallAndPillar) {
  const LongLoopOptions options;
  const World world = LongLoopWorld(options);
  EXPECT_NO_THROW(world.Check());
  EXPECT_EQ(world.planes.size(), 56u + 84u);  // Wall panels, floor and ceiling tiles.
  EXPECT_EQ(world.boxes.size(), 10u + 6u);    // Pillars and crates.
  EXPECT_GE(Clearance(world, CameraPoses(LongLoopTrajectory(options), 0.1)), 0.5);
  LongLoopOptions narrow = options;
  narrow.corridor_width = 2.5;
  EXPECT_THAT([&] { narrow.Check(); }, ::testing::ThrowsMessage<std::invalid_argument>(
                                           ::testing::HasSubstr("LongLoopOptions.corridor_width")));
}

// Every view along the circuit is textured to its edges: rays hit a surface everywhere and FAST
// finds corners all over the image (half the EuRoC resolution, as the benchmark renders).
TEST(LongLoop, IsTexturedEverywhere) {
  const LongLoopOptions options;
  const World world = LongLoopWorld(options);
  const SE3Spline trajectory = LongLoopTrajectory(options);
  RenderOptions render;
  render.depth = true;
  render.num_threads = 2;
  const Renderer renderer(world, render);
  const factors::CameraRig rig = ScaleRigImages(EurocStereoRig(), 0.5);
  for (double t = 0.0; t < 0.5 * trajectory.duration(); t += 2.5) {
    SCOPED_TRACE("t = " + std::to_string(t));
    const RenderedFrame frame =
        renderer.Render(rig.camera(0), trajectory.Pose(t) * rig.body_from_cam(0), t);
    EXPECT_EQ(cv::countNonZero(frame.depth), frame.depth.rows * frame.depth.cols);
    std::vector<cv::KeyPoint> corners;
    cv::FAST(frame.image, corners, 20, true);
    EXPECT_GT(corners.size(), 300u);
    // Corners in every quarter of the image.
    int quarters[4] = {0, 0, 0, 0};
    const int half_width = frame.image.cols / 2, half_height = frame.image.rows / 2;
    for (const cv::KeyPoint& k : corners) {
      ++quarters[(k.pt.x > half_width ? 1 : 0) + (k.pt.y > half_height ? 2 : 0)];
    }
    for (const int count : quarters) EXPECT_GT(count, 30);
  }
}

TEST(Aliasing, WalksOnceThroughTheRoomsWithoutRevisiting) {
  const AliasingOptions options;
  const World world = AliasingWorld(options);
  const SE3Spline trajectory = AliasingTrajectory(options);
  EXPECT_NEAR(trajectory.duration(), 7 * 6.0 / 1.5 + 2.0, 1e-9);
  const factors::Trajectory poses = CameraPoses(trajectory, 0.05);
  EXPECT_GE(Clearance(world, poses), 0.5);
  for (std::size_t k = 1; k < poses.size(); ++k) {
    EXPECT_GE(poses[k].world_from_body.translation().x(),
              poses[k - 1].world_from_body.translation().x());
  }
  EXPECT_TRUE(eval::FindRevisits(poses).empty());
  eval::RevisitOptions loose;
  loose.max_distance = 2.5;
  loose.max_angle_deg = 60.0;
  loose.min_time_gap = 3.0;
  loose.min_path_gap = 3.0;
  EXPECT_TRUE(eval::FindRevisits(poses, loose).empty());
}

// The same pose one room further on sees the same image, up to sensor noise; a pose in the same
// room 1.5 m on does not.
TEST(Aliasing, RoomsLookAlike) {
  const AliasingOptions options;
  const SE3Spline trajectory = AliasingTrajectory(options);
  RenderOptions render;
  render.num_threads = 2;
  render.noise_sigma = 0.0;  // Only the views differ.
  render.shot_noise = 0.0;
  const Renderer renderer(AliasingWorld(options), render);
  const factors::CameraRig rig = ScaleRigImages(EurocStereoRig(), 0.5);
  const double room_time = options.room_length / options.walk.speed;
  const auto image_at = [&](double t) {
    return renderer.Render(rig.camera(0), trajectory.Pose(t) * rig.body_from_cam(0), t).image;
  };
  for (const double t : {5.0, 9.3, 14.1}) {
    SCOPED_TRACE("t = " + std::to_string(t));
    const cv::Mat here = image_at(t);
    const double next_room = cv::mean(cv::abs(here - image_at(t + room_time)) +
                                      cv::abs(image_at(t + room_time) - here))[0];
    const double same_room =
        cv::mean(cv::abs(here - image_at(t + 1.0)) + cv::abs(image_at(t + 1.0) - here))[0];
    EXPECT_LT(next_room, 6.0);
    EXPECT_GT(same_room, 30.0);
  }
}

}  // namespace
}  // namespace cairn::sim
