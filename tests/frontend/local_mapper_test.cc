// LocalMapper on small synthetic scenes with known answers: RGB-D landmarks at the known 3D
// points (closest first, within range), mono triangulation of two known views, landmark culling
// by the found ratio, and redundant keyframe culling (a keyframe whose landmarks are all seen by
// >= 3 others goes, one with landmarks of its own stays, the first keyframe stays).
#include "cairn/frontend/local_mapper.h"

#include <deque>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/frontend/registry.h"

namespace cairn {
namespace test {
void RegisterTestPlugins(frontend::PluginRegistry* registry);
}  // namespace test

namespace frontend {
namespace {

constexpr int kWidth = 640, kHeight = 480;

factors::CameraRig Rig() {
  factors::CameraRig rig;
  // A camera rotated and offset in the body frame, so the frames are exercised.
  const factors::SE3d body_from_cam(factors::SO3d::Exp(Eigen::Vector3d(0.02, -0.03, 0.01)),
                                    Eigen::Vector3d(0.05, -0.01, 0.02));
  rig.AddCamera("cam0",
                factors::Camera::Create(factors::CameraModelType::kPinhole, kWidth, kHeight,
                                        {500.0, 500.0, 319.5, 239.5}),
                body_from_cam);
  return rig;
}

// Points in front of the camera at world_from_body, depth in [min_depth, 5] m, well inside the
// image.
std::vector<Eigen::Vector3d> PointsInView(const factors::CameraRig& rig,
                                          const factors::SE3d& world_from_body, int n,
                                          std::uint32_t seed, double min_depth = 1.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(100, kWidth - 100), v(60, kHeight - 60),
      z(min_depth, 5.0);
  const factors::SE3d world_from_cam = world_from_body * rig.body_from_cam(0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d f;
    EXPECT_TRUE(rig.camera(0).Unproject(Eigen::Vector2d(u(rng), v(rng)), &f));
    points.push_back(world_from_cam * (f / f.z() * z(rng)));
  }
  return points;
}

// Unit float descriptors, one per point (the grid_test matcher pairs equal ones).
cv::Mat Descriptors(int n, std::uint32_t seed) {
  cv::Mat d(n, 16, CV_32F);
  cv::RNG rng(seed);
  rng.fill(d, cv::RNG::NORMAL, 0, 1);
  for (int i = 0; i < n; ++i) d.row(i) /= cv::norm(d.row(i));
  return d;
}

// A frame at `world_from_body` whose features are the projections of `points` (descriptor row i
// of `descriptors` for point i); depth = the point's camera z when `with_depth`.
Frame FrameOf(const factors::CameraRig& rig, const factors::SE3d& world_from_body,
              const std::vector<Eigen::Vector3d>& points, const cv::Mat& descriptors,
              bool with_depth, std::int64_t id) {
  Frame frame;
  frame.id = id;
  frame.timestamp = 0.1 * id;
  frame.world_from_body = world_from_body;
  frame.has_pose = true;
  FeatureSet set;
  set.metric = DescriptorMetric::kL2;
  set.descriptor_type = "grid_test";
  set.image_size = cv::Size(kWidth, kHeight);
  set.descriptors = descriptors.clone();
  const factors::SE3d cam_from_world = (world_from_body * rig.body_from_cam(0)).Inverse();
  std::vector<float> depths;
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d pc = cam_from_world * p;
    Eigen::Vector2d uv;
    EXPECT_TRUE(rig.camera(0).Project(pc, &uv));
    Keypoint kp;
    kp.x = static_cast<float>(uv.x());
    kp.y = static_cast<float>(uv.y());
    set.keypoints.push_back(kp);
    depths.push_back(static_cast<float>(pc.z()));
  }
  frame.features = {set};
  frame.ResetAssociations();
  if (with_depth) frame.depth = depths;
  return frame;
}

LocalMapperOptions RgbdOptions() {
  LocalMapperOptions o;
  o.mode = SensorMode::kRgbd;
  o.max_depth = 4.0;
  return o;
}

TEST(LocalMapperTest, RgbdLandmarksAtTheKnownPointsClosestFirst) {
  const factors::CameraRig rig = Rig();
  const factors::SE3d pose(factors::SO3d::Exp(Eigen::Vector3d(0.1, 0.2, -0.1)),
                           Eigen::Vector3d(1.0, -2.0, 0.5));
  const std::vector<Eigen::Vector3d> points = PointsInView(rig, pose, 60, 1);
  Frame frame = FrameOf(rig, pose, points, Descriptors(60, 2), true, 0);
  LocalMapper mapper(RgbdOptions(), rig, 0.0, nullptr);
  LocalMap local_map;
  const InsertedKeyframe k = mapper.InsertKeyframe(&frame, &local_map);
  ASSERT_EQ(k.update.keyframes.size(), 1u);
  const backend::Keyframe& kf = k.update.keyframes[0];
  EXPECT_EQ(kf.id, 0);
  int in_range = 0;
  for (int i = 0; i < 60; ++i) {
    const float z = frame.depth[i];
    if (z > 4.0f) {
      EXPECT_EQ(frame.landmarks[i], -1) << "feature " << i << " beyond max_depth";
      continue;
    }
    ++in_range;
    ASSERT_GE(frame.landmarks[i], 0) << "feature " << i;
    const LocalLandmark* l = local_map.FindLandmark(frame.landmarks[i]);
    ASSERT_NE(l, nullptr);
    EXPECT_LT((l->point - points[i]).norm(), 1e-5) << "feature " << i;
  }
  EXPECT_EQ(static_cast<int>(k.update.landmarks.added.size()), in_range);
  EXPECT_EQ(static_cast<int>(kf.observations.size()), in_range);
  for (const backend::Observation& o : kf.observations) {
    ASSERT_TRUE(o.depth.has_value());
    EXPECT_NEAR(o.depth_sigma, 0.01 * *o.depth * *o.depth, 1e-12);
  }
  EXPECT_EQ(k.tracked, in_range);
  EXPECT_EQ(local_map.keyframe_count(), 1);
  EXPECT_EQ(frame.reference_keyframe, 0);

  // max_new_landmarks: the closest ones.
  LocalMapperOptions o = RgbdOptions();
  o.max_new_landmarks = 5;
  LocalMapper capped(o, rig, 0.0, nullptr);
  LocalMap capped_map;
  Frame again = FrameOf(rig, pose, points, Descriptors(60, 2), true, 0);
  capped.InsertKeyframe(&again, &capped_map);
  std::vector<float> created, all;
  for (int i = 0; i < 60; ++i) {
    if (again.depth[i] <= 4.0f) all.push_back(again.depth[i]);
    if (again.landmarks[i] >= 0) created.push_back(again.depth[i]);
  }
  std::sort(all.begin(), all.end());
  std::sort(created.begin(), created.end());
  ASSERT_EQ(created.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(created[i], all[i]);
}

TEST(LocalMapperTest, MonoTriangulatesTwoKnownViews) {
  const factors::CameraRig rig = Rig();
  const factors::SE3d pose0;
  const factors::SE3d pose1(factors::SO3d::Exp(Eigen::Vector3d(0.0, 0.03, 0.0)),
                            Eigen::Vector3d(0.25, 0.0, 0.05));
  const std::vector<Eigen::Vector3d> points = PointsInView(rig, pose0, 40, 3, 2.5);
  const cv::Mat descriptors = Descriptors(40, 4);
  PluginRegistry plugins;
  test::RegisterTestPlugins(&plugins);
  std::unique_ptr<Matcher> matcher = plugins.CreateMatcher("grid_test", PluginOptions());
  LocalMapperOptions o;
  o.mode = SensorMode::kMono;
  LocalMapper mapper(o, rig, 0.0, matcher.get());
  LocalMap local_map;
  Frame f0 = FrameOf(rig, pose0, points, descriptors, false, 0);
  const InsertedKeyframe k0 = mapper.InsertKeyframe(&f0, &local_map);
  EXPECT_TRUE(k0.update.landmarks.added.empty());  // no partner yet
  Frame f1 = FrameOf(rig, pose1, points, descriptors, false, 1);
  const InsertedKeyframe k1 = mapper.InsertKeyframe(&f1, &local_map);
  int triangulated = 0;
  for (int i = 0; i < 40; ++i) {
    if (f1.landmarks[i] < 0) continue;
    ++triangulated;
    const LocalLandmark* l = local_map.FindLandmark(f1.landmarks[i]);
    ASSERT_NE(l, nullptr);
    EXPECT_LT((l->point - points[i]).norm(), 1e-4 * points[i].norm()) << "point " << i;
    EXPECT_EQ(l->keyframe_observations, 2);
    // The partner keyframe's feature carries the landmark too.
    EXPECT_EQ(local_map.FindKeyframe(0)->frame.landmarks[i], f1.landmarks[i]);
  }
  // Parallax exceeds 1 degree for every point (0.25 m baseline, depth <= 5 m).
  EXPECT_EQ(triangulated, 40);
  ASSERT_EQ(k1.update.earlier_observations.size(), 40u);
  for (const backend::Observation& e : k1.update.earlier_observations) {
    EXPECT_EQ(e.keyframe_id, 0);
  }
}

TEST(LocalMapperTest, CullsTheLandmarkWithALowFoundRatio) {
  const factors::CameraRig rig = Rig();
  const std::vector<Eigen::Vector3d> points = PointsInView(rig, factors::SE3d(), 30, 5);
  const cv::Mat descriptors = Descriptors(30, 6);
  LocalMapperOptions o = RgbdOptions();
  o.max_depth = 10.0;
  LocalMapper mapper(o, rig, 0.0, nullptr);
  LocalMap local_map;
  Frame f0 = FrameOf(rig, factors::SE3d(), points, descriptors, true, 0);
  mapper.InsertKeyframe(&f0, &local_map);
  ASSERT_EQ(local_map.num_landmarks(), 30);
  const backend::LandmarkId poor = f0.landmarks[3];
  for (auto& [id, l] : local_map.landmarks()) {
    l->visible = 10;
    l->found = id == poor ? 2 : 9;  // 0.2 < min_found_ratio 0.25 <= 0.9
  }
  std::vector<backend::LandmarkId> removed;
  for (int k = 1; k <= 2; ++k) {
    // The same view, every feature tracked (no depth: no new landmarks).
    Frame f = FrameOf(rig, factors::SE3d(), points, descriptors, false, k);
    f.landmarks = f0.landmarks;
    const InsertedKeyframe inserted = mapper.InsertKeyframe(&f, &local_map);
    EXPECT_TRUE(inserted.update.landmarks.added.empty());
    removed = inserted.update.landmarks.removed;
    if (k == 1) {
      EXPECT_TRUE(removed.empty()) << "too young to cull after one keyframe";
    } else {
      EXPECT_EQ(f.landmarks[3], -1);
      for (const backend::Observation& ob : inserted.update.keyframes[0].observations) {
        EXPECT_NE(ob.landmark_id, poor);
      }
    }
  }
  EXPECT_EQ(removed, std::vector<backend::LandmarkId>{poor});
  EXPECT_EQ(local_map.FindLandmark(poor), nullptr);
  EXPECT_EQ(local_map.num_landmarks(), 29);
}

// Inserts keyframes into a Map as the smoother would (no solve), with a window of `window`.
class MapInserter final : public KeyframeOptimizer {
 public:
  MapInserter(backend::Map* map, int window) : map_(map), window_size_(window) {}
  KeyframeOptimizerSummary InsertAndOptimize(backend::Keyframe keyframe) override {
    KeyframeOptimizerSummary s;
    s.keyframe_id = keyframe.id;
    {
      auto lock = map_->WriteLock();
      map_->AddKeyframe(std::move(keyframe));
    }
    window_.push_back(s.keyframe_id);
    if (static_cast<int>(window_.size()) > window_size_) {
      s.left_window.push_back(window_.front());
      window_.pop_front();
    }
    return s;
  }

 private:
  backend::Map* map_;
  int window_size_;
  std::deque<backend::KeyframeId> window_;
};

// Keyframe k at x = 0.2 k observing `shared` and `own` landmarks.
KeyframeUpdate UpdateFor(backend::KeyframeId k, const std::vector<backend::LandmarkId>& shared,
                         const std::vector<backend::LandmarkId>& own, bool add_shared) {
  KeyframeUpdate u;
  u.keyframes.emplace_back();
  backend::Keyframe& kf = u.keyframes.back();
  kf.id = k;
  kf.timestamp = k;
  kf.SetWorldFromBody(factors::SE3d(factors::SO3d::Exp(Eigen::Vector3d(0, 0.01 * k, 0)),
                                    Eigen::Vector3d(0.2 * k, 0, 0)));
  auto add = [&](backend::LandmarkId id, bool is_new) {
    if (is_new) {
      backend::Landmark l;
      l.id = id;
      l.point_in_world = Eigen::Vector3d(0.1 * id, 0.0, 5.0);
      u.landmarks.added.push_back(l);
    }
    backend::Observation o;
    o.keyframe_id = k;
    o.landmark_id = id;
    o.uv = Eigen::Vector2d(100 + id, 200);
    o.sigma = 1.0;
    kf.observations.push_back(o);
  };
  for (backend::LandmarkId id : shared) add(id, add_shared);
  for (backend::LandmarkId id : own) add(id, true);
  return u;
}

std::vector<backend::LandmarkId> Range(int begin, int end) {
  std::vector<backend::LandmarkId> ids;
  for (int i = begin; i < end; ++i) ids.push_back(i);
  return ids;
}

// Keyframes 0..4 all see landmarks S = 0..19; 0, 1, 3, 4 also see 10 landmarks of their own.
// Keyframe 2 sees only S, each seen by 4 others: redundant. Keyframe 1: 20 of 30 (67 %) seen by
// >= 3 others: kept. Keyframe 0 is the first: kept.
void RunRedundancyScene(LocalMapper* mapper, backend::Map* map,
                        std::vector<RemovedKeyframe>* removed) {
  MapInserter inserter(map, 2);
  mapper->SetBackend(map, &inserter);
  const std::vector<backend::LandmarkId> shared = Range(0, 20);
  for (int k = 0; k <= 4; ++k) {
    const std::vector<backend::LandmarkId> own =
        k == 2 ? std::vector<backend::LandmarkId>{} : Range(100 + 10 * k, 110 + 10 * k);
    const LocalMapperSummary s = mapper->Process(UpdateFor(k, shared, own, k == 0));
    EXPECT_EQ(s.KeyframeIds(), std::vector<backend::KeyframeId>{k});
    removed->insert(removed->end(), s.removed_keyframes.begin(), s.removed_keyframes.end());
  }
}

TEST(LocalMapperTest, RemovesARedundantKeyframeAndKeepsTheOthers) {
  LocalMapperOptions o = RgbdOptions();
  o.cull_redundant_keyframes = true;
  LocalMapper mapper(o, Rig(), 0.0, nullptr);
  backend::Map map;
  std::vector<RemovedKeyframe> removed;
  RunRedundancyScene(&mapper, &map, &removed);
  ASSERT_EQ(removed.size(), 1u);
  EXPECT_EQ(removed[0].id, 2);
  EXPECT_EQ(removed[0].parent, 1);  // most shared landmarks, ties to the larger id
  const factors::SE3d pose1(factors::SO3d::Exp(Eigen::Vector3d(0, 0.01, 0)),
                            Eigen::Vector3d(0.2, 0, 0));
  const factors::SE3d pose2(factors::SO3d::Exp(Eigen::Vector3d(0, 0.02, 0)),
                            Eigen::Vector3d(0.4, 0, 0));
  EXPECT_LT((removed[0].parent_from_removed.translation() - (pose1.Inverse() * pose2).translation())
                .norm(),
            1e-12);
  EXPECT_EQ(map.KeyframeIds(), (std::vector<backend::KeyframeId>{0, 1, 3, 4}));
  EXPECT_EQ(map.num_landmarks(), 20 + 40);
  EXPECT_NO_THROW(map.Check());
  // The rule itself, on the final map: nothing left to remove among the old keyframes.
  EXPECT_TRUE(mapper.FindRedundantKeyframes(map, {0, 1, 3}).empty());
}

TEST(LocalMapperTest, RedundantKeyframeCullingIsAnOption) {
  LocalMapper mapper(RgbdOptions(), Rig(), 0.0, nullptr);  // cull_redundant_keyframes = false
  backend::Map map;
  std::vector<RemovedKeyframe> removed;
  RunRedundancyScene(&mapper, &map, &removed);
  EXPECT_TRUE(removed.empty());
  EXPECT_EQ(map.num_keyframes(), 5);
  // The rule finds keyframe 2 (and only it) redundant.
  EXPECT_EQ(mapper.FindRedundantKeyframes(map, {0, 1, 2, 3}), std::vector<backend::KeyframeId>{2});
}

TEST(LocalMapperTest, ProcessAppliesTheMapUpkeep) {
  LocalMapper mapper(RgbdOptions(), Rig(), 0.0, nullptr);
  backend::Map map;
  MapInserter inserter(&map, 10);
  EXPECT_THROW(mapper.Process(UpdateFor(0, Range(0, 5), {}, true)), std::logic_error);
  mapper.SetBackend(&map, &inserter);
  mapper.Process(UpdateFor(0, Range(0, 5), {}, true));
  // Keyframe 1: landmark 4 culled, a duplicate observation of 0, an unknown landmark 99, and an
  // earlier observation of its new landmark 50 by keyframe 0.
  KeyframeUpdate u = UpdateFor(1, Range(0, 5), {50}, false);
  u.landmarks.removed = {4};
  u.keyframes[0].observations.push_back(u.keyframes[0].observations[0]);
  backend::Observation unknown = u.keyframes[0].observations[0];
  unknown.landmark_id = 99;
  u.keyframes[0].observations.push_back(unknown);
  backend::Observation earlier = u.keyframes[0].observations[0];
  earlier.keyframe_id = 0;
  earlier.landmark_id = 50;
  u.earlier_observations = {earlier};
  mapper.Process(std::move(u));
  EXPECT_FALSE(map.HasLandmark(4));
  EXPECT_TRUE(map.HasLandmark(50));
  EXPECT_EQ(map.keyframe(1).observations.size(), 5u);  // 0..3 and 50
  EXPECT_NE(map.keyframe(0).FindObservation(0, 50), nullptr);
  EXPECT_NO_THROW(map.Check());
}

}  // namespace
}  // namespace frontend
}  // namespace cairn
