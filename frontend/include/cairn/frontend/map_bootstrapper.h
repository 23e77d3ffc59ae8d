// MapBootstrapper: starts the map (the first keyframe(s) and landmarks) from the first frames.
//
//  - stereo / RGB-D: the first frame with >= min_init_points features with depth becomes the
//    first keyframe (through LocalMapper::InsertKeyframe, so its close points become the first
//    landmarks) at its pose, or at initial_world_from_body when it has none;
//  - mono: the first frame with >= 100 features is the reference; every later frame is matched
//    to it with the plugin Matcher and InitializeTwoView (map_initializer.h) is tried; on success
//    the reference (at initial_world_from_body) and the frame (at reference * cam1_from_cam2,
//    median depth 1) become keyframes 0 and 1 with the triangulated landmarks. A reference older
//    than max_init_frames frames, or one with < 30 matches, is replaced by the current frame.
#pragma once

#include <optional>

#include "cairn/factors/camera_rig.h"
#include "cairn/frontend/frame.h"
#include "cairn/frontend/local_map.h"
#include "cairn/frontend/local_mapper.h"
#include "cairn/frontend/map_initializer.h"
#include "cairn/frontend/matcher.h"

namespace cairn::frontend {

struct MapBootstrapperOptions {
  SensorMode mode = SensorMode::kStereo;
  double pixel_sigma = 1.0;   // pixels at level 0 (times the level scale), > 0
  int min_init_points = 100;  // stereo / RGB-D: features with depth (>= 3)
  MapInitializerOptions initializer;
  int max_init_frames = 30;  // mono: frames a reference may wait (>= 1)
  factors::SE3d initial_world_from_body;
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// A started map.
struct Bootstrap {
  InsertedKeyframe inserted;          // the keyframe(s) for the back-end, the newest's id
  backend::KeyframeId first_id = -1;  // mono: keyframe 0 (the reference); -1 otherwise
};

class MapBootstrapper {
 public:
  // `rig`: the tracking rig; `matcher` (mono; not owned) and `mapper` (stereo / RGB-D; not
  // owned) must outlive it. Calls options.Check().
  MapBootstrapper(MapBootstrapperOptions options, const factors::CameraRig& rig, Matcher* matcher,
                  const LocalMapper* mapper);

  // Tries to start the map with `frame` (stereo: completed matching). On success the local map
  // holds the first keyframe(s) and landmarks, `frame` has a pose and associations. A failed
  // stereo / RGB-D attempt leaves everything unchanged.
  std::optional<Bootstrap> TryStereoRgbd(Frame* frame, LocalMap* local_map) const;
  std::optional<Bootstrap> TryMono(Frame* frame, LocalMap* local_map);
  // Forgets the mono reference.
  void Reset() { mono_reference_ = Frame(); }

 private:
  // Keeps `frame` (without images) as the mono reference.
  void SetReference(const Frame& frame);
  Bootstrap MakeMonoMap(const std::vector<FeatureMatch>& matches, const TwoViewResult& two_view,
                        Frame* frame, LocalMap* local_map);
  // One triangulated match: the landmark at `p` (world), observed by both keyframes of `update`.
  void AddTwoViewLandmark(const FeatureMatch& match, const Eigen::Vector3d& p,
                          const Eigen::Vector3d& cam2_centre, Frame* frame, KeyframeUpdate* update,
                          LocalMap* local_map);

  MapBootstrapperOptions options_;
  factors::CameraRig rig_;
  Matcher* matcher_ = nullptr;
  const LocalMapper* mapper_ = nullptr;
  Frame mono_reference_;
};

}  // namespace cairn::frontend
