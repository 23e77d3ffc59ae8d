// Terminal output shared by `cairn run` and `cairn demo`: a progress bar and the run summary.
#pragma once

#include <algorithm>
#include <csignal>
#include <cstddef>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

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

// Prints the run's warnings, identical ones once with their count ("warning: X (81 times)"),
// and at most kMaxPrinted distinct ones; summary.json keeps every one.
inline void PrintWarnings(const std::vector<std::string>& warnings) {
  constexpr std::size_t kMaxPrinted = 10;
  std::vector<std::pair<std::string, std::size_t>> distinct;  // in first-seen order
  for (const std::string& w : warnings) {
    auto it =
        std::find_if(distinct.begin(), distinct.end(), [&](const auto& d) { return d.first == w; });
    if (it == distinct.end()) {
      distinct.emplace_back(w, 1);
    } else {
      ++it->second;
    }
  }
  for (std::size_t i = 0; i < distinct.size() && i < kMaxPrinted; ++i) {
    if (distinct[i].second == 1) {
      std::printf("warning: %s\n", distinct[i].first.c_str());
    } else {
      std::printf("warning: %s (%zu times)\n", distinct[i].first.c_str(), distinct[i].second);
    }
  }
  if (distinct.size() > kMaxPrinted) {
    std::printf("warning: ... and %zu more (every warning is in summary.json)\n",
                distinct.size() - kMaxPrinted);
  }
}

inline void PrintRunSummary(const cairn::system::RunSummary& s) {
  std::printf(
      "frames %d, tracked %d (%.1f %%), lost %d, unreadable %d, not initialised %d, "
      "relocalisations %d\n",
      s.frames, s.tracked_frames, 100.0 * s.tracked_ratio, s.lost_frames, s.unreadable_frames,
      s.not_initialized_frames, s.relocalizations);
  if (s.realtime_rate > 0.0) {
    std::printf("real-time feeding at %.2fx camera rate: %d frames dropped\n", s.realtime_rate,
                s.dropped_frames);
  }
  std::printf("keyframes %d, landmarks %d\n", s.keyframes, s.landmarks);
  if (s.inertial) {
    const cairn::system::InertialStatus& in = *s.inertial;
    if (in.initialized) {
      std::printf(
          "IMU: initialised (%s) at t=%.3f s; inertial-only frames %d; gyro bias [%.5f %.5f "
          "%.5f] rad/s, accel bias [%.4f %.4f %.4f] m/s^2",
          in.method.c_str(), in.initialized_at, s.inertial_only_frames, in.bias.gyro.x(),
          in.bias.gyro.y(), in.bias.gyro.z(), in.bias.accel.x(), in.bias.accel.y(),
          in.bias.accel.z());
      if (s.gravity_error_deg) std::printf("; gravity error %.3f deg", *s.gravity_error_deg);
      std::printf("\n");
      if (s.inertial_only_frames > 0 && s.ate) {
        std::printf(
            "IMU: inertial-only position error max %.3f m, at the end of a stretch %.3f m\n",
            s.inertial_only_max_error, s.inertial_only_end_error);
      }
    } else {
      std::printf("IMU: not initialised after %d attempts (%s)\n", in.attempts,
                  in.last_refusal.c_str());
    }
    if (in.rejected_samples > 0 || in.unlinked_keyframes > 0) {
      std::printf("IMU: %d samples refused (last: %s), %d keyframes without an IMU factor\n",
                  in.rejected_samples, in.last_rejection.c_str(), in.unlinked_keyframes);
    }
  }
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
  PrintWarnings(s.warnings);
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
