#include "cairn/frontend/local_mapper.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include "cairn/frontend/triangulation.h"

namespace cairn::frontend {

namespace {

constexpr double kChi2Mono = 5.991;
// Redundant keyframe culling: another keyframe's observation counts when at most one ORB level
// (scale factor 1.2) coarser than the keyframe's own (sigma = pixel_sigma * level scale).
constexpr double kRedundantScaleFactor = 1.2 + 1e-6;

}  // namespace

void LocalMapperOptions::Check() const {
  auto fail = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument("tracker." + field + " " + what);
  };
  if (!(pixel_sigma > 0)) fail("pixel_sigma", "must be > 0");
  if (!(max_depth_baselines > 0)) fail("max_depth_baselines", "must be > 0");
  if (!(max_depth > 0)) fail("max_depth", "must be > 0");
  if (!(depth_sigma_factor > 0)) fail("depth_sigma_factor", "must be > 0");
  if (max_new_landmarks < 1) fail("max_new_landmarks", "must be >= 1");
  if (!(min_parallax_degrees > 0)) fail("min_parallax_degrees", "must be > 0");
  if (triangulation_keyframes < 1) fail("triangulation_keyframes", "must be >= 1");
  if (local_keyframes < 1) fail("local_keyframes", "must be >= 1");
  if (!(min_found_ratio >= 0 && min_found_ratio <= 1)) fail("min_found_ratio", "must be in [0, 1]");
  if (!(redundant_keyframe_ratio > 0 && redundant_keyframe_ratio <= 1)) {
    fail("redundant_keyframe_ratio", "must be in (0, 1]");
  }
  if (redundant_keyframe_observers < 1) fail("redundant_keyframe_observers", "must be >= 1");
}

std::vector<backend::KeyframeId> LocalMapperSummary::KeyframeIds() const {
  std::vector<backend::KeyframeId> ids;
  for (const KeyframeOptimizerSummary& s : optimizations) ids.push_back(s.keyframe_id);
  return ids;
}

// What every step of InsertKeyframe needs about the new keyframe.
struct LocalMapper::KeyframeContext {
  backend::KeyframeId id = -1;
  factors::SE3d world_from_cam;
  const FeatureSet* features = nullptr;
  int keyframe_count = 0;  // local-map keyframes before this one
};

LocalMapper::LocalMapper(LocalMapperOptions options, const factors::CameraRig& rig, double baseline,
                         Matcher* matcher)
    : options_(options), rig_(rig), baseline_(baseline), matcher_(matcher) {
  options_.Check();
  if (options_.mode == SensorMode::kMono && matcher_ == nullptr) {
    throw std::invalid_argument("LocalMapper: mono needs a matcher");
  }
}

void LocalMapper::SetBackend(backend::Map* map, KeyframeOptimizer* optimizer) {
  map_ = map;
  optimizer_ = optimizer;
}

// ---- tracking thread ------------------------------------------------------------------------

InsertedKeyframe LocalMapper::InsertKeyframe(Frame* frame, LocalMap* local_map) const {
  KeyframeContext c;
  c.id = local_map->NewKeyframeId();
  c.world_from_cam = frame->world_from_body * rig_.body_from_cam(0);
  c.features = &frame->features[0];
  c.keyframe_count = local_map->keyframe_count();

  InsertedKeyframe out;
  out.id = c.id;
  KeyframeUpdate& update = out.update;
  update.keyframes.emplace_back();
  backend::Keyframe& kf = update.keyframes.back();
  kf.id = c.id;
  kf.timestamp = frame->timestamp;
  kf.SetWorldFromBody(frame->world_from_body);
  update.features.push_back(std::make_shared<const FeatureSet>(frame->features[0]));

  int tracked = 0;
  AddTrackedObservations(c, frame, local_map, &kf, &tracked);
  if (options_.mode != SensorMode::kMono) {
    CreateDepthLandmarks(c, frame, local_map, &update);
  } else {
    TriangulateMono(c, frame, local_map, &update);
  }

  auto local_kf = std::make_unique<LocalKeyframe>();
  local_kf->id = c.id;
  local_kf->world_from_body = frame->world_from_body;
  local_kf->frame = *frame;
  local_kf->frame.images.clear();
  local_kf->frame.reference_keyframe = c.id;
  local_kf->tracked = frame->NumTracked();
  local_map->AddKeyframe(std::move(local_kf), options_.local_keyframes);
  frame->reference_keyframe = c.id;
  out.tracked = std::max(tracked, frame->NumTracked());

  std::vector<backend::LandmarkId> culled = CullLandmarks(local_map);
  DropCulled(culled, &kf, frame, local_map->FindKeyframe(c.id));
  update.landmarks.removed = std::move(culled);
  return out;
}

backend::Observation LocalMapper::MakeObservation(const KeyframeContext& c, const Frame& frame,
                                                  int i, backend::LandmarkId lid) const {
  return {FeatureMeasurement(frame, i, options_.mode, options_.pixel_sigma,
                             options_.depth_sigma_factor),
          c.id, lid, i};
}

void LocalMapper::AddTrackedObservations(const KeyframeContext& c, Frame* frame,
                                         LocalMap* local_map, backend::Keyframe* kf,
                                         int* tracked) const {
  std::set<backend::LandmarkId> observed;
  for (int i = 0; i < frame->num_features(); ++i) {
    const backend::LandmarkId lid = frame->landmarks[i];
    if (lid < 0 || frame->outliers[i]) continue;
    LocalLandmark* l = local_map->FindLandmark(lid);
    if (l == nullptr || !observed.insert(lid).second) {
      frame->landmarks[i] = -1;
      continue;
    }
    kf->observations.push_back(MakeObservation(c, *frame, i, lid));
    ++l->keyframe_observations;
    l->last_keyframe = c.id;
    ++*tracked;
  }
}

backend::LandmarkId LocalMapper::AddLandmark(const KeyframeContext& c, int i,
                                             const Eigen::Vector3d& p, Frame* frame,
                                             LocalMap* local_map, KeyframeUpdate* update) const {
  const backend::LandmarkId lid = local_map->NewLandmarkId();
  backend::Landmark landmark;
  landmark.id = lid;
  landmark.point_in_world = p;
  update->landmarks.added.push_back(landmark);
  update->keyframes.back().observations.push_back(MakeObservation(c, *frame, i, lid));
  frame->landmarks[i] = lid;
  frame->outliers[i] = false;
  const Keypoint& kp = c.features->keypoints[i];
  auto local = std::make_unique<LocalLandmark>();
  local->point = p;
  local->descriptor = c.features->descriptors.row(i).clone();
  local->octave = kp.octave;
  local->angle = kp.angle;
  local->creation_distance = std::max(1e-3, (p - c.world_from_cam.translation()).norm());
  local->created_by = c.id;
  local->created_at_keyframe_count = c.keyframe_count + 1;
  local->keyframe_observations = 1;
  local->last_keyframe = c.id;
  local_map->AddLandmark(lid, std::move(local));
  return lid;
}

void LocalMapper::CreateDepthLandmarks(const KeyframeContext& c, Frame* frame, LocalMap* local_map,
                                       KeyframeUpdate* update) const {
  const double max_depth = options_.mode == SensorMode::kStereo
                               ? options_.max_depth_baselines * baseline_
                               : options_.max_depth;
  std::vector<std::pair<float, int>> by_depth;
  for (int i = 0; i < frame->num_features(); ++i) {
    if (frame->landmarks[i] >= 0 || frame->depth[i] <= 0 || frame->depth[i] > max_depth) {
      continue;
    }
    by_depth.emplace_back(frame->depth[i], i);
  }
  std::sort(by_depth.begin(), by_depth.end());
  const factors::Camera& camera = rig_.camera(0);
  int created = 0;
  for (const auto& [z, i] : by_depth) {
    if (created >= options_.max_new_landmarks) break;
    const Keypoint& kp = c.features->keypoints[i];
    Eigen::Vector3d f;
    if (!camera.Unproject(Eigen::Vector2d(kp.x, kp.y), &f) || f.z() <= 0) continue;
    const Eigen::Vector3d p_cam = f / f.z() * z;
    AddLandmark(c, i, c.world_from_cam * p_cam, frame, local_map, update);
    ++created;
  }
}

void LocalMapper::TriangulateMono(const KeyframeContext& c, Frame* frame, LocalMap* local_map,
                                  KeyframeUpdate* update) const {
  // Newest partners first (ORB-SLAM searches its covisible keyframes; older ones add baseline).
  const std::vector<backend::KeyframeId>& order = local_map->keyframe_order();
  const int num_partners = std::min<int>(options_.triangulation_keyframes, order.size());
  int created = 0;
  for (int k = 0; k < num_partners; ++k) {
    LocalKeyframe* partner = local_map->FindKeyframe(order[order.size() - 1 - k]);
    created +=
        TriangulateWith(c, partner, options_.max_new_landmarks - created, frame, local_map, update);
  }
}

int LocalMapper::TriangulateWith(const KeyframeContext& c, LocalKeyframe* partner, int budget,
                                 Frame* frame, LocalMap* local_map, KeyframeUpdate* update) const {
  const factors::Camera& camera = rig_.camera(0);
  const factors::SE3d prev_world_from_cam = partner->world_from_body * rig_.body_from_cam(0);
  const factors::SE3d& world_from_cam = c.world_from_cam;
  const Frame& prev = partner->frame;
  std::vector<int> free_prev, free_cur;
  for (int i = 0; i < prev.num_features(); ++i) {
    if (prev.landmarks[i] < 0) free_prev.push_back(i);
  }
  for (int i = 0; i < frame->num_features(); ++i) {
    if (frame->landmarks[i] < 0) free_cur.push_back(i);
  }
  const double baseline = (prev_world_from_cam.translation() - world_from_cam.translation()).norm();
  if (free_prev.empty() || free_cur.empty() || !(baseline > 0)) return 0;
  const FeatureSet a = FeatureSubset(prev.features[0], free_prev);
  const FeatureSet b = FeatureSubset(*c.features, free_cur);
  const std::vector<FeatureMatch> matches = matcher_->Match(a, b);
  const double cos_min = std::cos(options_.min_parallax_degrees * M_PI / 180.0);
  int created = 0;
  for (const FeatureMatch& m : matches) {
    if (created >= budget) break;
    const int ip = free_prev[m.index_a];
    const int ic = free_cur[m.index_b];
    const Keypoint& kp1 = prev.features[0].keypoints[ip];
    const Keypoint& kp2 = c.features->keypoints[ic];
    Eigen::Vector3d f1, f2;
    if (!camera.Unproject(Eigen::Vector2d(kp1.x, kp1.y), &f1) ||
        !camera.Unproject(Eigen::Vector2d(kp2.x, kp2.y), &f2)) {
      continue;
    }
    const Eigen::Vector3d r1 = prev_world_from_cam.rotation() * f1;
    const Eigen::Vector3d r2 = world_from_cam.rotation() * f2;
    if (r1.normalized().dot(r2.normalized()) > cos_min) continue;
    const std::optional<Eigen::Vector3d> p =
        TriangulateDlt(prev_world_from_cam, f1, world_from_cam, f2);
    if (!p) continue;
    if (ParallaxCosine(*p, prev_world_from_cam.translation(), world_from_cam.translation()) >
        cos_min) {
      continue;
    }
    const Eigen::Vector3d p1 = prev_world_from_cam.Inverse() * *p;
    const Eigen::Vector3d p2 = world_from_cam.Inverse() * *p;
    if (p1.z() <= 0 || p2.z() <= 0) continue;
    Eigen::Vector2d uv1, uv2;
    if (!camera.Project(p1, &uv1) || !camera.Project(p2, &uv2)) continue;
    const double s1 = options_.pixel_sigma * kp1.scale, s2 = options_.pixel_sigma * kp2.scale;
    if ((uv1 - Eigen::Vector2d(kp1.x, kp1.y)).squaredNorm() > kChi2Mono * s1 * s1) continue;
    if ((uv2 - Eigen::Vector2d(kp2.x, kp2.y)).squaredNorm() > kChi2Mono * s2 * s2) continue;
    const backend::LandmarkId lid = AddLandmark(c, ic, *p, frame, local_map, update);
    local_map->FindLandmark(lid)->keyframe_observations = 2;
    backend::Observation o;
    o.keyframe_id = partner->id;
    o.camera_index = 0;
    o.landmark_id = lid;
    o.uv = Eigen::Vector2d(kp1.x, kp1.y);
    o.sigma = s1;
    o.feature_index = ip;
    update->earlier_observations.push_back(o);
    partner->frame.landmarks[ip] = lid;
    ++created;
  }
  return created;
}

std::vector<backend::LandmarkId> LocalMapper::CullLandmarks(LocalMap* local_map) const {
  std::vector<backend::LandmarkId> culled;
  // Ages count the local window's keyframes, which stop growing at local_keyframes: measured,
  // counting every keyframe added instead doubles the eager rule's RGB-D keyframes (MH_01 176 ->
  // 382) and costs 10-37 % ATE (docs/pipeline.md), so the saturating age stays.
  const int count = local_map->keyframe_count();
  const backend::KeyframeId oldest = local_map->oldest_keyframe();
  auto& landmarks = local_map->landmarks();
  for (auto it = landmarks.begin(); it != landmarks.end();) {
    const LocalLandmark& l = *it->second;
    const int age = count - l.created_at_keyframe_count;
    bool cull = false;
    bool forget = false;
    const bool rarely_found =
        l.visible > 0 && static_cast<double>(l.found) / l.visible < options_.min_found_ratio;
    if (l.seen_moving ||
        (!l.revived && age >= 2 && (rarely_found || l.keyframe_observations < 2))) {
      cull = true;
    } else if (l.last_keyframe < oldest) {
      forget = true;  // out of the local window: stays in the Map (and the archive)
    }
    if (cull) culled.push_back(it->first);
    if (cull || forget) {
      it = local_map->Forget(it, forget && options_.archive_landmarks);
    } else {
      ++it;
    }
  }
  return culled;
}

void LocalMapper::DropCulled(const std::vector<backend::LandmarkId>& culled, backend::Keyframe* kf,
                             Frame* frame, LocalKeyframe* local_kf) const {
  // A culled landmark may be observed by this keyframe: drop those observations.
  if (culled.empty()) return;
  const std::set<backend::LandmarkId> culled_set(culled.begin(), culled.end());
  auto& obs = kf->observations;
  obs.erase(std::remove_if(
                obs.begin(), obs.end(),
                [&](const backend::Observation& o) { return culled_set.count(o.landmark_id) > 0; }),
            obs.end());
  for (auto& lid : frame->landmarks) {
    if (lid >= 0 && culled_set.count(lid)) lid = -1;
  }
  if (local_kf == nullptr) return;
  for (auto& lid : local_kf->frame.landmarks) {
    if (lid >= 0 && culled_set.count(lid)) lid = -1;
  }
}

// ---- mapping thread -------------------------------------------------------------------------

LocalMapperSummary LocalMapper::Process(KeyframeUpdate update) {
  if (map_ == nullptr || optimizer_ == nullptr) {
    throw std::logic_error("LocalMapper::Process: no backend (SetBackend)");
  }
  LocalMapperSummary summary;
  InsertIntoBackend(std::move(update), &summary);
  if (options_.cull_redundant_keyframes && !summary.optimizations.empty()) {
    CullRedundantKeyframes(summary.optimizations.back().keyframe_id, &summary);
  }
  return summary;
}

void LocalMapper::InsertIntoBackend(KeyframeUpdate update, LocalMapperSummary* summary) {
  {
    auto lock = map_->WriteLock();
    map_->ApplyLandmarkUpdate(std::move(update.landmarks));
  }
  const std::size_t n = update.keyframes.size();
  for (std::size_t k = 0; k < n; ++k) {
    if (k + 1 == n && !update.earlier_observations.empty()) {
      auto lock = map_->WriteLock();
      map_->AddMissingObservations(update.earlier_observations);
    }
    backend::Keyframe& kf = update.keyframes[k];
    // This thread is the only writer: reads without the lock are safe here.
    map_->KeepKnownUniqueObservations(&kf);
    KeyframeOptimizerSummary s = optimizer_->InsertAndOptimize(std::move(kf));
    outside_window_.insert(s.left_window.begin(), s.left_window.end());
    summary->optimizations.push_back(std::move(s));
  }
}

std::vector<backend::KeyframeId> LocalMapper::FindRedundantKeyframes(
    const backend::Map& map, const std::vector<backend::KeyframeId>& candidates) const {
  std::vector<backend::KeyframeId> redundant;
  const std::vector<backend::KeyframeId> ids = map.KeyframeIds();
  if (ids.empty()) return redundant;
  for (backend::KeyframeId k : candidates) {
    if (k == ids.front() || !map.HasKeyframe(k)) continue;  // the first keyframe stays
    const backend::Keyframe& kf = map.keyframe(k);
    int points = 0, redundant_points = 0;
    for (const backend::Observation& o : kf.observations) {
      if (!map.HasLandmark(o.landmark_id)) continue;
      ++points;
      std::set<backend::KeyframeId> observers;
      for (const backend::ObservationRef& ref : map.landmark(o.landmark_id).observations) {
        if (ref.keyframe_id == k || observers.count(ref.keyframe_id)) continue;
        const backend::Observation* other =
            map.keyframe(ref.keyframe_id).FindObservation(ref.camera_index, o.landmark_id);
        if (other != nullptr && other->sigma <= kRedundantScaleFactor * o.sigma) {
          observers.insert(ref.keyframe_id);
        }
      }
      if (static_cast<int>(observers.size()) >= options_.redundant_keyframe_observers) {
        ++redundant_points;
      }
    }
    if (points > 0 && redundant_points >= options_.redundant_keyframe_ratio * points) {
      redundant.push_back(k);
    }
  }
  return redundant;
}

void LocalMapper::CullRedundantKeyframes(backend::KeyframeId newest, LocalMapperSummary* summary) {
  std::vector<backend::KeyframeId> candidates;
  if (!map_->HasKeyframe(newest)) return;
  for (const auto& [k, weight] : map_->Covisible(newest)) {
    if (outside_window_.count(k)) candidates.push_back(k);
  }
  std::sort(candidates.begin(), candidates.end());
  for (backend::KeyframeId k : FindRedundantKeyframes(*map_, candidates)) {
    // Re-checked one at a time: removing one keyframe changes the others' observer counts.
    if (FindRedundantKeyframes(*map_, {k}).empty()) continue;
    RemovedKeyframe removed;
    removed.id = k;
    removed.parent = map_->Parent(k);
    if (removed.parent < 0) continue;
    removed.parent_from_removed = map_->keyframe(removed.parent).WorldFromBody().Inverse() *
                                  map_->keyframe(k).WorldFromBody();
    {
      auto lock = map_->WriteLock();
      map_->RemoveKeyframe(k);
    }
    outside_window_.erase(k);
    summary->removed_keyframes.push_back(removed);
  }
}

}  // namespace cairn::frontend
