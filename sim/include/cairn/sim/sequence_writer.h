// Rendering a whole simulated sequence to disk in the EuRoC/ASL layout (and, with depth, the TUM
// RGB-D layout), with exact ground truth, so that io::OpenDataset reads it back.
//
// Clock. Every timestamp is an integer nanosecond on the trajectory's clock
// (SE3Spline::start_ns()): camera frames at start_ns + round(k * 1e9 / camera_rate_hz), IMU
// samples and ground truth at start_ns + round(k * 1e9 / imu.rate_hz) (or the aligned times of a
// real IMU log), while <= SE3Spline::end_ns(). The time handed to the renderer (moving objects,
// motion blur) is the SEQUENCE time, seconds since the trajectory's start, so moving objects move
// the same way whatever the trajectory's epoch. Camera i's pose is
// world_from_cam = spline.Pose(t) * rig.body_from_cam(i) (body = IMU).
//
// Layout written under `output_dir` (created; see SequenceWriterOptions::force):
//   mav0/body.yaml
//   mav0/camN/data/<ns>.png           8-bit grey images, one per frame, N = rig camera index
//   mav0/camN/data.csv                "#timestamp [ns],filename" then "<ns>,<ns>.png"
//   mav0/camN/sensor.yaml             EuRoC format (T_BS = body_from_cam, rate_hz, resolution,
//                                     camera_model pinhole, intrinsics, distortion_model
//                                     radial-tangential | rational_polynomial | equidistant,
//                                     distortion_coefficients in OpenCV's order)
//   mav0/camN/mask/<ns>.png           dynamic mask (255 where a moving object is seen), if masks
//   mav0/imu0/data.csv                "#timestamp [ns],w_RS_S_x [rad s^-1],...,a_RS_S_z [m s^-2]"
//   mav0/imu0/sensor.yaml             EuRoC format (T_BS identity, rate_hz, the 4 noise densities)
//   mav0/state_groundtruth_estimate0/data.csv
//                                     the 17 EuRoC columns: ns, p_RS_R (world position of the
//                                     body), q_RS (w, x, y, z), v_RS_R (world velocity), b_w_RS_S,
//                                     b_a_RS_S (the true biases; 0 for a real IMU log)
//   mav0/state_groundtruth_estimate0/sensor.yaml
//   groundtruth.txt                   TUM format "t tx ty tz qx qy qz qw" of world_from_body
//                                     (IMU) at the IMU times
//   rig.yaml                          Cairn rig YAML (io/calibration.h) of the cameras and the IMU
//   blackouts.csv                     with blackouts (blackout.h) only: "#start [s],duration [s],
//                                     first dark frame [ns],last dark frame [ns],dark frames"
//                                     per interval (sequence seconds; ns on the file clock)
// Frames inside a blackout interval (SequenceWriterOptions::blackouts) are written all black, with
// zero depth and mask, and are not rendered.
// With write_depth (TUM RGB-D layout of camera 0, whose pose is the "body" there):
//   rgbd/rgb/<s>.png, rgbd/depth/<s>.png  grey image and 16-bit depth (metres * 5000, 0 = none;
//                                     depths beyond 13.1 m saturate at 65535), <s> = seconds with
//                                     9 decimals
//   rgbd/rgb.txt, rgbd/depth.txt      "# ..." header lines, then "<s> rgb/<s>.png"
//   rgbd/groundtruth.txt              TUM format world_from_cam0 at the frame times
//   rgbd/mask/<s>.png                 dynamic masks of camera 0, if masks
//   rgbd/rig.yaml                     Cairn rig YAML of camera 0 with body_from_cam = identity
// Numbers are written with the fewest of 15-17 significant digits that read back exactly.
//
// Determinism: the same inputs and seed give identical bytes in every file (render noise and IMU
// noise are seeded; PNG encoding is deterministic; nothing depends on the thread count or the
// wall clock).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cairn/factors/camera_rig.h"
#include "cairn/sim/blackout.h"
#include "cairn/sim/imu_synthesis.h"
#include "cairn/sim/renderer.h"
#include "cairn/sim/se3_spline.h"
#include "cairn/sim/world.h"

namespace cairn::sim {

struct SequenceWriterOptions {
  // Camera frame rate [Hz], > 0.
  double camera_rate_hz = 20.0;
  // IMU synthesis (rate, noise, initial bias, gravity). Its seed is replaced by one derived from
  // `seed`.
  ImuSynthesisOptions imu;
  // Rendering (anti-aliasing, sensor noise, low light, motion blur, threads). Its seed is replaced
  // by `seed`; its depth flag by write_depth.
  RenderOptions render;
  // Seed of all noise (render and IMU).
  std::uint64_t seed = 0;
  // Also write the TUM RGB-D layout with depth images of camera 0.
  bool write_depth = false;
  // Write the dynamic masks.
  bool write_masks = true;
  // Intervals of all-black frames (blackout.h), sequence seconds; must end within the trajectory.
  std::vector<BlackoutInterval> blackouts;
  // An existing non-empty output folder is an error unless force is set; with force the entries
  // this writer creates (mav0/, rgbd/, groundtruth.txt, rig.yaml) are removed first, other files
  // are left alone.
  bool force = false;
  // Throws std::invalid_argument naming the first bad field.
  void Check() const;
};

// Passed to the progress callback after every frame (and once with frames_done = 0 first).
struct SequenceProgress {
  int frames_done = 0;
  int num_frames = 0;
};
using SequenceProgressCallback = std::function<void(const SequenceProgress&)>;

struct SequenceSummary {
  std::string output_dir;
  int num_cameras = 0;
  int num_frames = 0;  // Per camera.
  int num_imu_samples = 0;
  int num_dark_frames = 0;  // Per camera, inside the blackouts.
  double duration = 0.0;    // [s]
  bool imu_from_log = false;
  std::int64_t imu_log_offset_ns = 0;  // Shift applied to the real IMU log's timestamps.
  std::string ToString() const;        // One line.
};

// Renders and writes the sequence (see the header comment). `imu_log`, when not null, is a real
// IMU log used instead of synthesis (aligned by AlignImuLog with `imu_log_alignment`). Throws
// std::invalid_argument for bad options or arguments (an empty rig, a trajectory shorter than one
// camera period), std::runtime_error naming the path when the output folder exists and is not
// empty (without force) or a file cannot be written.
SequenceSummary WriteSequence(const std::string& output_dir, const World& world,
                              const factors::CameraRig& rig, const SE3Spline& trajectory,
                              const SequenceWriterOptions& options = SequenceWriterOptions(),
                              const std::vector<ImuSample>* imu_log = nullptr,
                              ImuLogAlignment imu_log_alignment = ImuLogAlignment::kAuto,
                              const SequenceProgressCallback& progress = nullptr);

// Seconds with 9 decimals from integer nanoseconds, exactly ("1403715273.262142976").
std::string NanosecondsToSecondsString(std::int64_t ns);

}  // namespace cairn::sim
