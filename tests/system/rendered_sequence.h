// Small rendered sequences for the pipeline tests: the default world, the procedural trajectory
// and the EuRoC stereo rig scaled down, rendered in memory (no files).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "cairn/factors/camera_rig.h"
#include "cairn/io/trajectory_io.h"
#include "cairn/sim/default_rig.h"
#include "cairn/sim/renderer.h"
#include "cairn/sim/se3_spline.h"
#include "cairn/sim/world.h"

namespace cairn::test {

struct RenderedSequence {
  factors::CameraRig rig;  // body = IMU, two cameras
  std::vector<double> times;
  std::vector<std::vector<cv::Mat>> images;  // per frame, per camera
  std::vector<cv::Mat> depths;               // camera 0, when rendered
  io::Trajectory ground_truth;               // world_from_body at the frame times
};

inline RenderedSequence RenderSequence(double duration, double rate_hz, double scale, bool depth,
                                       double phase = 0.0) {
  RenderedSequence seq;
  seq.rig = sim::ScaleRigImages(sim::EurocStereoRig(), scale);
  const sim::World world = sim::DefaultWorld(0);
  sim::RenderOptions render;
  render.depth = depth;
  render.num_threads = 2;
  const sim::Renderer renderer(world, render);
  sim::ProceduralTrajectoryOptions traj;
  traj.duration = duration + 0.5;
  traj.phase = phase;
  const sim::SE3Spline spline = sim::MakeProceduralTrajectory(traj);
  const int n = static_cast<int>(duration * rate_hz);
  for (int k = 0; k < n; ++k) {
    const double t = spline.start_time() + k / rate_hz;
    const factors::SE3d world_from_body = spline.Pose(t);
    std::vector<cv::Mat> images;
    for (int c = 0; c < seq.rig.num_cameras(); ++c) {
      sim::RenderedFrame f =
          renderer.Render(seq.rig.camera(c), world_from_body * seq.rig.body_from_cam(c), t);
      images.push_back(f.image);
      if (c == 0 && depth) seq.depths.push_back(f.depth);
    }
    seq.times.push_back(t);
    seq.images.push_back(std::move(images));
    seq.ground_truth.push_back({t, world_from_body});
  }
  return seq;
}

}  // namespace cairn::test
