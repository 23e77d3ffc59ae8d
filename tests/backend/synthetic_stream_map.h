// Test/benchmark glue: the keyframes of a test::SyntheticStereoStream as backend types, the way a
// tracker would hand them to the smoother (header-only; used by tests/backend and
// benchmarks/backend).
#pragma once

#include <cstdint>
#include <set>
#include <vector>

#include "cairn/backend/map.h"
#include "common/synthetic_stereo_stream.h"

namespace cairn::test {

// The keyframe with its observations (stereo pairs on cameras 0 and 1, pixel sigma `sigma`) at the
// initial pose `world_from_body`. With `map` (read under its read lock), observations of landmarks
// that are neither new in this keyframe nor in the map (rejected meanwhile) are left out, as a
// tracker would.
inline backend::Keyframe ToBackendKeyframe(const StreamKeyframe& kf,
                                           const factors::SE3d& world_from_body, double sigma,
                                           const backend::Map* map = nullptr) {
  std::set<std::int64_t> fresh;
  for (const StreamLandmark& l : kf.new_landmarks) fresh.insert(l.id);
  std::set<std::int64_t> known;
  if (map != nullptr) {
    const auto lock = map->ReadLock();
    for (const StreamObservation& s : kf.observations) {
      if (map->HasLandmark(s.landmark_id)) known.insert(s.landmark_id);
    }
  }
  backend::Keyframe out;
  out.id = kf.id;
  out.timestamp = kf.timestamp;
  out.SetWorldFromBody(world_from_body);
  for (const StreamObservation& s : kf.observations) {
    if (map != nullptr && fresh.count(s.landmark_id) == 0 && known.count(s.landmark_id) == 0) {
      continue;
    }
    backend::Observation o;
    o.keyframe_id = kf.id;
    o.camera_index = s.camera_index;
    o.landmark_id = s.landmark_id;
    o.uv = s.uv;
    if (s.uv_right.has_value()) {
      o.uv_right = s.uv_right;
      o.right_camera_index = 1;
    }
    o.sigma = sigma;
    out.observations.push_back(o);
  }
  return out;
}

// The keyframe's new landmarks, triangulated points mapped to the world by `world_from_body`.
inline std::vector<backend::Landmark> ToBackendLandmarks(const StreamKeyframe& kf,
                                                         const factors::SE3d& world_from_body) {
  std::vector<backend::Landmark> out;
  for (const StreamLandmark& s : kf.new_landmarks) {
    backend::Landmark l;
    l.id = s.id;
    l.point_in_world = world_from_body * s.point_in_body_initial;
    out.push_back(l);
  }
  return out;
}

// Constant-velocity prediction of the next pose from the last two estimates.
inline factors::SE3d PredictConstantVelocity(const factors::SE3d& before_last,
                                             const factors::SE3d& last) {
  return last * (before_last.Inverse() * last);
}

}  // namespace cairn::test
