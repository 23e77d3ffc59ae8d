#include "cairn/frontend/map_bootstrapper.h"

#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

namespace cairn::frontend {

namespace {
constexpr int kMinMonoFeatures = 100;
constexpr int kMinReferenceMatches = 30;
}  // namespace

void MapBootstrapperOptions::Check() const {
  auto fail = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument("tracker." + field + " " + what);
  };
  if (!(pixel_sigma > 0)) fail("pixel_sigma", "must be > 0");
  if (min_init_points < 3) fail("min_init_points", "must be >= 3");
  initializer.Check();
  if (max_init_frames < 1) fail("max_init_frames", "must be >= 1");
}

MapBootstrapper::MapBootstrapper(MapBootstrapperOptions options, const factors::CameraRig& rig,
                                 Matcher* matcher, const LocalMapper* mapper)
    : options_(std::move(options)), rig_(rig), matcher_(matcher), mapper_(mapper) {
  options_.Check();
}

std::optional<Bootstrap> MapBootstrapper::TryStereoRgbd(Frame* frame, LocalMap* local_map) const {
  int with_depth = 0;
  for (float d : frame->depth) with_depth += d > 0 ? 1 : 0;
  if (with_depth < options_.min_init_points) return std::nullopt;
  if (!frame->has_pose) {
    frame->world_from_body = options_.initial_world_from_body;
    frame->has_pose = true;
  }
  // Drop the associations a failed tracking attempt left.
  frame->ClearLandmarks();
  Bootstrap b;
  b.inserted = mapper_->InsertKeyframe(frame, local_map);
  return b;
}

void MapBootstrapper::SetReference(const Frame& frame) {
  mono_reference_ = frame;
  mono_reference_.images.clear();
}

std::optional<Bootstrap> MapBootstrapper::TryMono(Frame* frame, LocalMap* local_map) {
  if (frame->num_features() < kMinMonoFeatures) {
    mono_reference_ = Frame();
    return std::nullopt;
  }
  if (mono_reference_.num_features() < kMinMonoFeatures ||
      frame->id - mono_reference_.id > options_.max_init_frames) {
    SetReference(*frame);
    return std::nullopt;
  }
  const std::vector<FeatureMatch> matches =
      matcher_->Match(mono_reference_.features[0], frame->features[0]);
  if (static_cast<int>(matches.size()) < options_.initializer.min_triangulated) {
    if (matches.size() < kMinReferenceMatches) SetReference(*frame);
    return std::nullopt;
  }
  std::vector<Eigen::Vector2d> uv1, uv2;
  for (const FeatureMatch& m : matches) {
    const Keypoint& a = mono_reference_.features[0].keypoints[m.index_a];
    const Keypoint& b = frame->features[0].keypoints[m.index_b];
    uv1.emplace_back(a.x, a.y);
    uv2.emplace_back(b.x, b.y);
  }
  const TwoViewResult two_view = InitializeTwoView(rig_.camera(0), uv1, uv2, options_.initializer);
  if (!two_view.success) return std::nullopt;
  Bootstrap b = MakeMonoMap(matches, two_view, frame, local_map);
  mono_reference_ = Frame();
  return b;
}

Bootstrap MapBootstrapper::MakeMonoMap(const std::vector<FeatureMatch>& matches,
                                       const TwoViewResult& two_view, Frame* frame,
                                       LocalMap* local_map) {
  const factors::SE3d& body_from_cam = rig_.body_from_cam(0);
  const factors::SE3d world_from_body0 = options_.initial_world_from_body;
  const factors::SE3d world_from_cam1 = world_from_body0 * body_from_cam;
  const factors::SE3d world_from_cam2 = world_from_cam1 * two_view.cam1_from_cam2;
  const factors::SE3d world_from_body1 = world_from_cam2 * body_from_cam.Inverse();

  Frame& ref = mono_reference_;
  ref.ResetAssociations();
  ref.world_from_body = world_from_body0;
  ref.has_pose = true;
  frame->world_from_body = world_from_body1;
  frame->has_pose = true;

  Bootstrap b;
  KeyframeUpdate& update = b.inserted.update;
  const backend::KeyframeId id0 = local_map->NewKeyframeId();
  const backend::KeyframeId id1 = local_map->NewKeyframeId();
  update.keyframes.resize(2);
  backend::Keyframe& kf0 = update.keyframes[0];
  backend::Keyframe& kf1 = update.keyframes[1];
  kf0.id = id0;
  kf0.timestamp = ref.timestamp;
  kf0.SetWorldFromBody(world_from_body0);
  kf1.id = id1;
  kf1.timestamp = frame->timestamp;
  kf1.SetWorldFromBody(world_from_body1);
  update.features = {std::make_shared<const FeatureSet>(ref.features[0]),
                     std::make_shared<const FeatureSet>(frame->features[0])};
  for (std::size_t k = 0; k < matches.size(); ++k) {
    if (!two_view.points_in_cam1[k]) continue;
    AddTwoViewLandmark(matches[k], world_from_cam1 * *two_view.points_in_cam1[k],
                       world_from_cam2.translation(), frame, &update, local_map);
  }
  for (backend::KeyframeId id : {id0, id1}) {
    auto local = std::make_unique<LocalKeyframe>();
    local->id = id;
    local->world_from_body = id == id0 ? world_from_body0 : world_from_body1;
    local->frame = id == id0 ? ref : *frame;
    local->frame.images.clear();
    local->frame.reference_keyframe = id;
    local->tracked = two_view.num_triangulated;
    local_map->AddKeyframe(std::move(local), 2);
  }
  frame->reference_keyframe = id1;
  b.inserted.id = id1;
  b.inserted.tracked = two_view.num_triangulated;
  b.first_id = id0;
  return b;
}

void MapBootstrapper::AddTwoViewLandmark(const FeatureMatch& match, const Eigen::Vector3d& p,
                                         const Eigen::Vector3d& cam2_centre, Frame* frame,
                                         KeyframeUpdate* update, LocalMap* local_map) {
  Frame& ref = mono_reference_;
  backend::Keyframe& kf0 = update->keyframes[0];
  backend::Keyframe& kf1 = update->keyframes[1];
  const int ia = match.index_a, ib = match.index_b;
  const backend::LandmarkId lid = local_map->NewLandmarkId();
  backend::Landmark landmark;
  landmark.id = lid;
  landmark.point_in_world = p;
  update->landmarks.added.push_back(landmark);
  const Keypoint& ka = ref.features[0].keypoints[ia];
  const Keypoint& kb = frame->features[0].keypoints[ib];
  backend::Observation o0;
  o0.keyframe_id = kf0.id;
  o0.landmark_id = lid;
  o0.uv = Eigen::Vector2d(ka.x, ka.y);
  o0.sigma = options_.pixel_sigma * ka.scale;
  o0.feature_index = ia;
  kf0.observations.push_back(o0);
  backend::Observation o1 = o0;
  o1.keyframe_id = kf1.id;
  o1.uv = Eigen::Vector2d(kb.x, kb.y);
  o1.sigma = options_.pixel_sigma * kb.scale;
  o1.feature_index = ib;
  kf1.observations.push_back(o1);
  ref.landmarks[ia] = lid;
  frame->landmarks[ib] = lid;
  auto local = std::make_unique<LocalLandmark>();
  local->point = p;
  local->descriptor = frame->features[0].descriptors.row(ib).clone();
  local->octave = kb.octave;
  local->angle = kb.angle;
  local->creation_distance = (p - cam2_centre).norm();
  local->created_by = kf1.id;
  local->created_at_keyframe_count = 2;
  local->keyframe_observations = 2;
  local->last_keyframe = kf1.id;
  local_map->AddLandmark(lid, std::move(local));
}

}  // namespace cairn::frontend
