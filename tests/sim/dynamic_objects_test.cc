// Moving objects placed relative to a camera's path (sim/dynamic_objects.h), with known answers:
// walkers stay in front of the camera, inside its view, walk along world-fixed lines at the given
// speed between re-anchorings; the escort box stays fixed in the camera frame; a static trajectory
// stands still; the scenarios name them.
#include "cairn/sim/dynamic_objects.h"

#include <cmath>

#include <gtest/gtest.h>

#include "cairn/sim/default_rig.h"
#include "cairn/sim/scenarios.h"

namespace cairn::sim {
namespace {

TEST(DynamicObjects, WalkersCrossTheViewAlongWorldFixedLines) {
  const SE3Spline trajectory = MakeProceduralTrajectory();
  const factors::CameraRig rig = EurocStereoRig();
  WalkersOptions options;
  options.count = 4;
  options.seed = 3;
  World world;
  AddWalkers(trajectory, rig.body_from_cam(0), rig.camera(0), options, &world);
  ASSERT_EQ(world.moving_objects.size(), 4u);
  int in_view = 0, samples = 0;
  for (std::size_t k = 0; k < world.moving_objects.size(); ++k) {
    const MovingObject& o = world.moving_objects[k];
    const double offset = options.reanchor_period * static_cast<double>(k) / options.count;
    for (double t = 0.5; t < trajectory.duration() - 0.5; t += 0.25) {
      // Between anchor changes the walker moves on a straight line at `speed`.
      const double phase = std::fmod(t + offset, options.reanchor_period);
      if (phase > 0.1 && phase < options.reanchor_period - 0.2) {
        const Eigen::Vector3d v =
            (o.WorldFromObject(t + 0.1).translation() - o.WorldFromObject(t).translation()) / 0.1;
        EXPECT_NEAR(v.z(), 0.0, 1e-9);
        EXPECT_LE(v.norm(), options.speed + 1e-6);
      }
      // At its anchor time the walker is 2-4 m ahead of the camera and within the view.
      const double anchor = t - phase;
      if (anchor < 0 || phase > 0.05) continue;
      const factors::SE3d cam_from_world =
          (trajectory.Pose(trajectory.start_time() + anchor + 0.05) * rig.body_from_cam(0))
              .Inverse();
      const Eigen::Vector3d p = cam_from_world * o.WorldFromObject(anchor + 0.05).translation();
      ++samples;
      EXPECT_GT(p.z(), options.min_distance - 0.1);
      EXPECT_LT(p.z(), options.max_distance + 0.1);
      Eigen::Vector2d uv;
      in_view += rig.camera(0).Project(p, &uv) && rig.camera(0).IsInImage(uv) ? 1 : 0;
    }
  }
  ASSERT_GT(samples, 0);
  EXPECT_EQ(in_view, samples);
  options.count = 0;
  EXPECT_THROW(AddWalkers(trajectory, rig.body_from_cam(0), rig.camera(0), options, &world),
               std::invalid_argument);
}

TEST(DynamicObjects, EscortRidesWithTheCameraAndStaticTrajectoryStandsStill) {
  const SE3Spline trajectory = MakeProceduralTrajectory();
  const factors::CameraRig rig = EurocStereoRig();
  World world;
  AddEscort(trajectory, rig.body_from_cam(0), EscortCamFromBox(), EscortBoxSize(), 1, &world);
  ASSERT_EQ(world.moving_objects.size(), 1u);
  for (double t : {0.0, 3.0, 17.5, 39.0}) {
    const factors::SE3d cam_from_box =
        (trajectory.Pose(trajectory.start_time() + t) * rig.body_from_cam(0)).Inverse() *
        world.moving_objects[0].WorldFromObject(t);
    EXPECT_NEAR((cam_from_box.translation() - EscortCamFromBox().translation()).norm(), 0.0, 1e-6)
        << t;
  }
  const SE3Spline still = StaticTrajectory(WalkingStaticPose(), 12.0);
  EXPECT_GE(still.duration(), 12.0);
  for (double t : {0.0, 5.0, 12.0}) {
    EXPECT_NEAR((still.Pose(t).translation() - WalkingStaticPose().translation()).norm(), 0.0,
                1e-12);
    EXPECT_NEAR((still.Pose(t).rotation().Inverse() * WalkingStaticPose().rotation()).Log().norm(),
                0.0, 1e-12);
  }
  // The standing camera looks along world +x, its body x (up) along world z.
  const Eigen::Matrix3d R = WalkingStaticPose().rotation().Matrix();
  EXPECT_NEAR((R * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((R * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  EXPECT_EQ(ScenarioTypeFromString("walking_static"), ScenarioType::kWalkingStatic);
  EXPECT_EQ(ToString(ScenarioType::kEscort), "escort");
}

}  // namespace
}  // namespace cairn::sim
