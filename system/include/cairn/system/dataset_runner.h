// Running a whole dataset through the System and writing the outputs of `cairn run`.
//
// Frames are read one at a time with Dataset::LoadFrame (so that one unreadable image costs one
// frame: it is recorded as lost, its message kept in RunSummary::warnings, and the run goes on).
// An image whose size differs from the calibration (io::ImageSizeError, naming the image and the
// calibration file) ends the run with that error: the calibration does not belong to the images.
// Outputs written into `output_dir` (created; a non-empty folder is refused unless force):
//   trajectory.txt  TUM "t tx ty tz qx qy qz qw", world_from_body of every frame with a pose
//   keyframes.txt   TUM, the keyframes' final poses
//   frames.csv      index,timestamp,state,tx,ty,tz,qx,qy,qz,qw: every frame as tracked (state ok,
//                   lost, not_initialized or unreadable; the pose at tracking time, empty without
//                   one), so frozen poses can be told from tracked ones. Written as the run goes
//                   into frames.csv.partial (whole lines, flushed every journal_every frames: a
//                   crash keeps what was done), renamed to frames.csv with the other outputs
//   timing.csv      kind,index,timestamp,extraction_ms,matching_ms,pose_optimization_ms,
//                   mapping_ms,total_ms,smoother_ms,dynamic_ms,dynamic_rejected (kind = frame |
//                   keyframe; the columns that do not apply are empty; dynamic_ms: mask provider +
//                   dynamic filter, part of extraction_ms; dynamic_rejected: features removed)
//   dynamic_debug/<index>.png  with dynamic.debug_every > 0: every that many frames, the tracking
//                   image with its features coloured static / rejected
//                   (frontend::DrawDynamicReport)
//   summary.json    status (complete | interrupted | error) and error, frames, tracked_frames,
//                   inertial_only_frames, "inertial" {initialized, method, gravity,
//                   gravity_error_deg, biases, rejected samples, ...} in the inertial modes,
//   tracked_ratio, lost_frames, unreadable_frames, relocalizations (frames relocalised in the
//                   existing map after a loss), keyframes, landmarks, median/p95 tracking ms,
//                   median/p95 smoother ms, wall_seconds, realtime_rate, dropped_frames, and "ate"
//                   {rmse, mean, median, max, matched_poses, alignment} when the dataset has ground
//                   truth (SE(3) alignment; Sim(3) for mono), "dynamic" (DynamicRunSummary) with
//                   dynamic.enabled; written with nlohmann-json
// With dynamic.enabled and a dataset read with load_masks (NeedsDatasetMasks), each frame's
// masks go to the tracker (System::SetDatasetMasks).
// Real-time feeding (RunOptions::realtime_rate > 0): frame i arrives at wall time
// start + (t_i - t_first) / realtime_rate, as from a camera driver that keeps only the newest
// frame: the runner sleeps until the next frame arrives, and when tracking fell behind, the frames
// that arrived meanwhile and were superseded by a newer one are dropped (counted in
// dropped_frames, never tracked). Combine it with the System's real-time mode.
// Every output file is written whole or not at all (io::OutputFile: a temporary file renamed into
// place), summary.json last. A run that stops on an error after its first frame writes the
// outputs of what was tracked, with status "error" and the message in summary.json, and rethrows;
// one that fails before its first frame writes nothing, so an earlier run's outputs stay as they
// were. RunOptions::stop ends the input early (status "interrupted"). A run that tracked no frame
// at all returns with status "error" and the reason (frames unreadable, lost, not initialised).
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "cairn/eval/metrics.h"
#include "cairn/io/dataset.h"
#include "cairn/system/system.h"

namespace cairn::system {

// The dynamic-scene stage over a run (config `dynamic:`, docs/dynamic.md), summary.json "dynamic".
struct DynamicRunSummary {
  int frames = 0;      // frames the stage ran on
  long extracted = 0;  // camera-0 features before the filter
  long rejected = 0;   // removed by the filter: every test, propagation, region
  long rejected_flow = 0;
  long rejected_epipolar = 0;
  long rejected_depth = 0;
  long rejected_propagated = 0;
  long rejected_region = 0;
  long moving_landmarks = 0;          // landmarks culled as seen moving
  double mean_masked_fraction = 0.0;  // of the image, mask provider
  double median_filter_ms = 0.0;      // geometric filter per frame (LK included)
  double p95_filter_ms = 0.0;
  double median_mask_ms = 0.0;  // mask provider per frame
  // Against the dataset's ground-truth masks (dynamic.ground_truth_counts): features extracted on
  // moving objects and those rejected, the same for the rest, and the two rates.
  bool has_truth = false;
  double mean_truth_fraction = 0.0;  // of the image the ground-truth masks cover
  long truth_dynamic = 0;
  long truth_dynamic_rejected = 0;
  long truth_static = 0;
  long truth_static_rejected = 0;
  double DynamicRejectedRate() const;  // truth_dynamic_rejected / truth_dynamic (0 when none)
  double StaticRejectedRate() const;   // truth_static_rejected / truth_static
};

struct RunSummary {
  // "complete", "interrupted" (RunOptions::stop) or "error" (then `error` holds the message).
  std::string status = "complete";
  std::string error;
  std::string dataset;  // the sequence name
  std::string mode;
  int frames = 0;
  int tracked_frames = 0;  // state OK
  int lost_frames = 0;     // lost or unreadable
  int unreadable_frames = 0;
  int not_initialized_frames = 0;
  int inertial_only_frames = 0;  // carried by the IMU while vision failed (inertial modes)
  // With ground truth: the largest ATE-aligned position error of those frames, and of the last
  // frame of each stretch of them (the end of a blackout) [m].
  double inertial_only_max_error = 0.0;
  double inertial_only_end_error = 0.0;
  int relocalizations = 0;     // frames relocalised in the existing map (FrameResult::relocalized)
  int dropped_frames = 0;      // real-time feeding: superseded before tracking took them
  double realtime_rate = 0.0;  // RunOptions::realtime_rate (0: as fast as possible)
  double first_timestamp = 0.0;  // of the first frame fed [s]
  int keyframes = 0;
  int landmarks = 0;
  // Loop closing (zero without it): candidates verified, accepted and rejected (loops.csv).
  int loops_detected = 0;
  int loops_accepted = 0;
  int loops_rejected = 0;
  double tracked_ratio = 0.0;
  double median_tracking_ms = 0.0;
  double p95_tracking_ms = 0.0;
  double median_extraction_ms = 0.0;
  double median_smoother_ms = 0.0;
  double p95_smoother_ms = 0.0;
  double median_smoother_cpu_ms = 0.0;  // the updates' thread CPU time (SmootherSummary)
  double p95_smoother_cpu_ms = 0.0;
  double smoother_seconds = 0.0;  // all smoother updates together [s]
  double smoother_cpu_seconds = 0.0;
  double sequence_seconds = 0.0;             // from the first to the last frame tracked [s]
  double keyframes_per_minute = 0.0;         // keyframes made / sequence minutes
  double smoother_seconds_per_minute = 0.0;  // smoother_seconds / sequence minutes
  double smoother_cpu_seconds_per_minute = 0.0;
  double wall_seconds = 0.0;
  bool has_ground_truth = false;          // the dataset has ground truth
  std::optional<eval::MetricResult> ate;  // against the dataset's ground truth
  std::string ate_alignment;              // "se3" or "sim3"
  // Inertial modes: the IMU stage's state at the end, and the angle between the estimated
  // gravity and the ground truth's (0, 0, -1) (eval::GravityErrorDegrees) [degrees].
  std::optional<InertialStatus> inertial;
  std::optional<double> gravity_error_deg;
  std::vector<std::string> warnings;         // the dataset's (Dataset::warnings), unreadable frames
  std::optional<DynamicRunSummary> dynamic;  // with dynamic.enabled
  io::Trajectory trajectory;
  // The summary.json text.
  std::string ToJson() const;
};

struct RunOptions {
  std::string output_dir;  // empty: nothing written
  bool force = false;
  // Frames [first_frame, first_frame + max_frames) (max_frames < 0: to the end).
  std::size_t first_frame = 0;
  long max_frames = -1;
  // Real-time feeding at this multiple of the camera rate (1 = camera rate; see the header
  // comment); 0 = every frame, as fast as possible. >= 0.
  double realtime_rate = 0.0;
  // When set and true (e.g. from a signal handler), input stops: the frames fed so far are
  // drained through the System, the outputs written, and the summary's status is "interrupted".
  const std::atomic<bool>* stop = nullptr;
  // frames.csv.partial is flushed every this many frames (>= 1).
  int journal_every = 20;
  // Called after every frame (done, total) and with the frame's result.
  std::function<void(std::size_t done, std::size_t total)> progress;
};

// Throws std::invalid_argument for a non-empty output folder without force, a mode the dataset
// cannot feed (stereo with one camera, RGB-D without depth), or bad options.
RunSummary RunDataset(io::Dataset* dataset, const SystemOptions& options,
                      const RunOptions& run_options);

// Whether a run with `options` needs the dataset opened with DatasetOptions::load_masks (the
// ground_truth_mask provider or dynamic.ground_truth_counts).
bool NeedsDatasetMasks(const SystemOptions& options);

// p-quantile (0..1) of values by nearest rank (0 for none).
double Quantile(std::vector<double> values, double p);

}  // namespace cairn::system
