// The keyframe decision, as a pure function of what the tracker measured on the frame, so each
// rule can be tested on its own. n = the frame's tracked inliers, n_ref = the reference count.
//
// Both rules: none before c0 (frames_since_keyframe >= min_frames); one at c3.
//
// KeyframeRule::kEager (the default): any condition alone makes a keyframe: frames_since_keyframe
// >= max_frames, seconds_since_keyframe >= max_interval, n < tracked_ratio * n_ref with n_ref =
// every landmark the last keyframe tracked (new ones included), or the close-point rule. Dense
// keyframes: the most accurate maps of the rendered benchmarks (docs/pipeline.md).
//
// KeyframeRule::kOrbSlam (ORB-SLAM's Tracking::NeedNewKeyFrame): n_ref = the reference keyframe's
// landmarks with >= reference_min_observations observations (nRefMatches; a stereo or RGB-D
// keyframe counts two), and a keyframe is made when
//   c0, and
//   c3: seconds_since_keyframe >= forced_interval (> 0; inertial modes: the IMU factors need short
//       preintegration intervals, ORB-SLAM3's 0.5 s), or
//   (c1a || c1b || c1c) && c2, where
//     c1a: frames_since_keyframe >= max_frames or seconds_since_keyframe >= max_interval
//     c1b: the mapper is idle (deterministic mode: always)
//     c1c: (stereo / RGB-D) n < weak_ratio * n_ref or the close-point rule
//     c2:  (n < tracked_ratio * n_ref or the close-point rule) and n > min_tracked
// The close-point rule (stereo / RGB-D): fewer than 100 close points tracked while more than 70
// close points are untracked; it is evaluated only when its answer matters (it may need the
// right image's features).
// A camera at rest makes no keyframes, and a busy mapper (real-time mode) thins them.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace cairn::frontend {

enum class KeyframeRule { kEager, kOrbSlam };
const char* ToString(KeyframeRule rule);
// "eager" or "orbslam"; anything else throws std::invalid_argument listing both.
KeyframeRule KeyframeRuleFromString(const std::string& name);

struct KeyframeRules {
  KeyframeRule rule = KeyframeRule::kEager;
  int min_frames = 0;           // c0
  int max_frames = 20;          // c1a
  double max_interval = 1.0;    // c1a [s]
  double forced_interval = 0;   // c3 [s], 0 = off
  double tracked_ratio = 0.75;  // c2
  double weak_ratio = 0.25;     // c1c
  int min_tracked = 15;         // c2
};

struct KeyframeEvidence {
  std::int64_t frames_since_keyframe = 0;
  double seconds_since_keyframe = 0.0;
  int tracked = 0;            // n
  int reference_tracked = 0;  // n_ref
  bool mapper_idle = true;
  // The close-point rule; empty for mono (never true).
  std::function<bool()> need_close_points;
};

// True when `evidence` calls for a keyframe under `rules` (see above).
bool NeedKeyframe(const KeyframeRules& rules, const KeyframeEvidence& evidence);

}  // namespace cairn::frontend
