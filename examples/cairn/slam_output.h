// Terminal output shared by `cairn run` and `cairn demo`: a progress bar and the run summary.
#pragma once

#include <csignal>
#include <cstddef>
#include <cstdio>
#include <string>

#include "cairn/system/dataset_runner.h"
#include "commands.h"

// A one-line progress bar on stderr (only when enabled, i.e. on a terminal).
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled) {}
  void Update(std::size_t done, std::size_t total) {
    if (!enabled_ || total == 0) return;
    const int width = 40;
    const int filled = static_cast<int>(width * done / total);
    std::fprintf(stderr, "\r[");
    for (int i = 0; i < width; ++i) std::fputc(i < filled ? '#' : '.', stderr);
    std::fprintf(stderr, "] %zu/%zu", done, total);
    std::fflush(stderr);
  }
  void Finish() {
    if (enabled_) std::fprintf(stderr, "\n");
  }

 private:
  bool enabled_;
};

inline void PrintRunSummary(const cairn::system::RunSummary& s) {
  std::printf("frames %d, tracked %d (%.1f %%), lost %d, unreadable %d, not initialised %d\n",
              s.frames, s.tracked_frames, 100.0 * s.tracked_ratio, s.lost_frames,
              s.unreadable_frames, s.not_initialized_frames);
  if (s.realtime_rate > 0.0) {
    std::printf("real-time feeding at %.2fx camera rate: %d frames dropped\n", s.realtime_rate,
                s.dropped_frames);
  }
  std::printf("keyframes %d, landmarks %d\n", s.keyframes, s.landmarks);
  if (s.loops_detected > 0) {
    std::printf("loops: %d detected, %d accepted, %d rejected (loops.csv)\n", s.loops_detected,
                s.loops_accepted, s.loops_rejected);
  }
  std::printf(
      "tracking per frame: median %.2f ms, p95 %.2f ms (extraction median %.2f ms); "
      "smoother per keyframe: median %.2f ms, p95 %.2f ms; wall %.1f s\n",
      s.median_tracking_ms, s.p95_tracking_ms, s.median_extraction_ms, s.median_smoother_ms,
      s.p95_smoother_ms, s.wall_seconds);
  if (s.ate) {
    std::printf("ATE (%s aligned): rmse %.4f m, median %.4f m, max %.4f m over %zu poses\n",
                s.ate_alignment.c_str(), s.ate->statistics.rmse, s.ate->statistics.median,
                s.ate->statistics.max, s.ate->matched_poses);
  } else if (s.has_ground_truth) {
    std::printf("ATE: not computed (%zu estimated poses)\n", s.trajectory.size());
  } else {
    std::printf("ATE: no ground truth\n");
  }
  for (const std::string& w : s.warnings) std::printf("warning: %s\n", w.c_str());
}

// Ends the command with a non-zero status when the run did not complete: 1 with the reason
// for an error (e.g. no frame tracked), 128 + signal after an interrupt (`signal` 0: SIGINT).
inline void CheckRunStatus(const cairn::system::RunSummary& s, const std::string& out,
                           int signal = 0) {
  if (s.status == "interrupted") {
    throw CommandExit(128 + (signal > 0 ? signal : SIGINT),
                      "interrupted after " + std::to_string(s.frames) +
                          " frames; the outputs of those frames are in " + out);
  }
  if (s.status != "complete") throw CommandExit(1, s.error);
}
