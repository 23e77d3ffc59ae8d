#include "cairn/backend/map.h"

#include <atomic>
#include <chrono>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace cairn::backend {
namespace {

using ::testing::HasSubstr;

Keyframe MakeKeyframe(KeyframeId id, const std::vector<LandmarkId>& seen, int camera = 0) {
  Keyframe kf;
  kf.id = id;
  kf.timestamp = 0.1 * static_cast<double>(id);
  kf.world_from_body[4] = static_cast<double>(id);
  for (LandmarkId l : seen) {
    Observation o;
    o.keyframe_id = id;
    o.camera_index = camera;
    o.landmark_id = l;
    o.uv = Eigen::Vector2d(100.0 + static_cast<double>(l), 50.0);
    kf.observations.push_back(o);
  }
  return kf;
}

Observation Obs(KeyframeId k, int c, LandmarkId l) {
  Observation o;
  o.keyframe_id = k;
  o.camera_index = c;
  o.landmark_id = l;
  return o;
}

Landmark MakeLandmark(LandmarkId id) {
  Landmark l;
  l.id = id;
  l.point_in_world = Eigen::Vector3d(static_cast<double>(id), 1.0, 5.0);
  return l;
}

// Five keyframes over landmarks 0..9: kf0 {0..5}, kf1 {2..7}, kf2 {4..9}, kf3 {0,1}, kf4 {8,9}.
Map SmallMap() {
  Map map;
  for (LandmarkId l = 0; l < 10; ++l) map.AddLandmark(MakeLandmark(l));
  map.AddKeyframe(MakeKeyframe(0, {0, 1, 2, 3, 4, 5}));
  map.AddKeyframe(MakeKeyframe(1, {2, 3, 4, 5, 6, 7}));
  map.AddKeyframe(MakeKeyframe(2, {4, 5, 6, 7, 8, 9}));
  map.AddKeyframe(MakeKeyframe(3, {0, 1}));
  map.AddKeyframe(MakeKeyframe(4, {8, 9}));
  return map;
}

TEST(MapTest, CovisibilityWeightsAreSharedLandmarks) {
  const Map map = SmallMap();
  EXPECT_NO_THROW(map.Check());
  EXPECT_EQ(map.num_observations(), 22);
  EXPECT_EQ(map.CovisibilityWeight(0, 1), 4);
  EXPECT_EQ(map.CovisibilityWeight(1, 0), 4);
  EXPECT_EQ(map.CovisibilityWeight(0, 2), 2);
  EXPECT_EQ(map.CovisibilityWeight(1, 2), 4);
  EXPECT_EQ(map.CovisibilityWeight(0, 3), 2);
  EXPECT_EQ(map.CovisibilityWeight(3, 4), 0);
  // kf1: kf2 (4) and kf0 (4) tie -> larger id first; min_weight filters.
  EXPECT_EQ(map.BestCovisible(1, 5), (std::vector<KeyframeId>{2, 0}));
  EXPECT_EQ(map.BestCovisible(0, 1), (std::vector<KeyframeId>{1}));
  EXPECT_EQ(map.BestCovisible(0, 5, 3), (std::vector<KeyframeId>{1}));
  EXPECT_EQ(map.BestCovisible(0, 5, 2), (std::vector<KeyframeId>{1, 3, 2}));
}

TEST(MapTest, SecondCameraDoesNotDoubleCountCovisibility) {
  Map map;
  map.AddLandmark(MakeLandmark(0));
  map.AddKeyframe(MakeKeyframe(0, {0}, 0));
  map.AddKeyframe(MakeKeyframe(1, {0}, 0));
  Observation o;
  o.keyframe_id = 1;
  o.camera_index = 1;
  o.landmark_id = 0;
  map.AddObservation(o);
  EXPECT_EQ(map.CovisibilityWeight(0, 1), 1);
  map.RemoveObservation(1, 0, 0);
  EXPECT_EQ(map.CovisibilityWeight(0, 1), 1);  // still seen by camera 1
  map.RemoveObservation(1, 1, 0);
  EXPECT_EQ(map.CovisibilityWeight(0, 1), 0);
  EXPECT_NO_THROW(map.Check());
}

TEST(MapTest, SpanningTreeParentIsMostCovisibleEarlierKeyframe) {
  const Map map = SmallMap();
  EXPECT_EQ(map.Parent(0), -1);
  EXPECT_EQ(map.Parent(1), 0);
  EXPECT_EQ(map.Parent(2), 1);  // kf1: 4 shared, kf0: 2
  EXPECT_EQ(map.Parent(3), 0);
  EXPECT_EQ(map.Parent(4), 2);
  EXPECT_EQ(map.Children(0), (std::vector<KeyframeId>{1, 3}));
}

TEST(MapTest, RemovingKeyframeReparentsAndUpdatesCovisibility) {
  Map map = SmallMap();
  map.RemoveKeyframe(1);
  EXPECT_NO_THROW(map.Check());
  EXPECT_FALSE(map.HasKeyframe(1));
  EXPECT_EQ(map.Parent(2), 0);  // the only earlier covisible keyframe left
  EXPECT_EQ(map.CovisibilityWeight(0, 2), 2);
  EXPECT_EQ(map.num_observations(), 16);
  // Remove the root: kf2 becomes the root, kf3 and kf4 re-parent (kf3 shares nothing with kf2:
  // the largest earlier id).
  map.RemoveKeyframe(0);
  EXPECT_NO_THROW(map.Check());
  EXPECT_EQ(map.Parent(2), -1);
  EXPECT_EQ(map.Parent(3), 2);
  EXPECT_EQ(map.Parent(4), 2);
  // Landmarks 0..3 were seen by kf0 (and kf3 for 0, 1): 2 and 3 are gone now.
  EXPECT_TRUE(map.HasLandmark(0));
  EXPECT_FALSE(map.HasLandmark(2));
  EXPECT_FALSE(map.HasLandmark(3));
}

TEST(MapTest, RemovingLandmarkRemovesItsObservations) {
  Map map = SmallMap();
  map.RemoveLandmark(4);
  map.RemoveLandmark(5);
  EXPECT_NO_THROW(map.Check());
  EXPECT_EQ(map.CovisibilityWeight(0, 2), 0);
  EXPECT_EQ(map.CovisibilityWeight(0, 1), 2);
  EXPECT_EQ(map.keyframe(2).observations.size(), 4u);
}

TEST(MapTest, MergeFusesDuplicatesAndDropsCollisions) {
  Map map = SmallMap();
  // Landmark 9 (kf2, kf4) is a duplicate of landmark 0 (kf0, kf3).
  map.MergeLandmarks(0, 9);
  EXPECT_NO_THROW(map.Check());
  EXPECT_FALSE(map.HasLandmark(9));
  EXPECT_EQ(map.landmark(0).observations.size(), 4u);
  EXPECT_EQ(map.CovisibilityWeight(0, 4), 1);
  EXPECT_EQ(map.CovisibilityWeight(3, 4), 1);
  EXPECT_EQ(map.CovisibilityWeight(0, 2), 3);
  // Collision: kf1 sees both 2 and 3; merging keeps one observation per (keyframe, camera).
  const int before = map.num_observations();
  map.MergeLandmarks(2, 3);
  EXPECT_NO_THROW(map.Check());
  EXPECT_EQ(map.num_observations(), before - 2);
  EXPECT_EQ(map.CovisibilityWeight(0, 1), 3);
}

TEST(MapTest, InverseDepthLandmarkFollowsHostAndSurvivesItsRemoval) {
  Map map = SmallMap();
  Landmark l;
  l.id = 100;
  l.parameterization = LandmarkParameterization::kInverseDepth;
  l.host_keyframe_id = 2;
  l.bearing_in_host_cam = Eigen::Vector3d(0, 0, 2);  // normalised by the map
  l.inverse_depth = 0.25;
  map.AddLandmark(l);
  EXPECT_TRUE(map.landmark(100).point_in_world.isApprox(Eigen::Vector3d(2, 0, 4)));
  map.SetKeyframePose(2, factors::SE3d(factors::SO3d(), Eigen::Vector3d(1, 1, 1)));
  EXPECT_TRUE(map.landmark(100).point_in_world.isApprox(Eigen::Vector3d(1, 1, 5)));
  map.SetLandmarkInverseDepth(100, 0.5);
  EXPECT_TRUE(map.landmark(100).point_in_world.isApprox(Eigen::Vector3d(1, 1, 3)));
  map.AddObservation(Obs(0, 0, 100));
  map.RemoveKeyframe(2);
  EXPECT_EQ(map.landmark(100).parameterization, LandmarkParameterization::kWorldPoint);
  EXPECT_TRUE(map.landmark(100).point_in_world.isApprox(Eigen::Vector3d(1, 1, 3)));
  EXPECT_NO_THROW(map.Check());
}

TEST(MapTest, BadInputThrowsNamingTheIdsAndLeavesTheMapUnchanged) {
  Map map = SmallMap();
  auto expect_throw = [&](auto f, const std::string& text) {
    try {
      f();
      ADD_FAILURE() << "no exception; expected one mentioning " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(text));
    }
    EXPECT_NO_THROW(map.Check());
    EXPECT_EQ(map.num_observations(), 22);
  };
  expect_throw([&] { map.AddKeyframe(MakeKeyframe(1, {})); }, "keyframe 1: duplicate");
  expect_throw([&] { map.AddKeyframe(MakeKeyframe(7, {0, 42})); }, "unknown landmark id 42");
  expect_throw([&] { map.AddKeyframe(MakeKeyframe(7, {0, 0})); }, "landmark 0): duplicate");
  expect_throw([&] { map.AddLandmark(MakeLandmark(3)); }, "landmark 3: duplicate");
  expect_throw([&] { map.RemoveKeyframe(9); }, "unknown keyframe id 9");
  expect_throw([&] { map.RemoveLandmark(77); }, "unknown landmark id 77");
  expect_throw([&] { map.RemoveObservation(0, 0, 9); }, "(keyframe 0, camera 0, landmark 9)");
  expect_throw([&] { map.AddObservation(Obs(0, 0, 1)); }, "landmark 1): duplicate");
  expect_throw([&] { map.AddObservation(Obs(0, -1, 9)); }, "camera_index < 0");
  expect_throw([&] { map.MergeLandmarks(4, 4); }, "keep == remove == 4");
  expect_throw([&] { map.MergeLandmarks(4, 40); }, "unknown landmark id 40");
  Keyframe nan_pose = MakeKeyframe(8, {});
  nan_pose.world_from_body[5] = std::nan("");
  expect_throw([&] { map.AddKeyframe(nan_pose); }, "keyframe 8: world_from_body");
  Landmark bad = MakeLandmark(50);
  bad.parameterization = LandmarkParameterization::kInverseDepth;
  bad.host_keyframe_id = 33;
  expect_throw([&] { map.AddLandmark(bad); }, "unknown host keyframe id 33");
}

TEST(MapTest, SnapshotHoldsTheSubMap) {
  const Map map = SmallMap();
  EXPECT_THROW(map.Snapshot({0, 12}), std::invalid_argument);
  const Map sub = map.Snapshot({1, 2});
  EXPECT_NO_THROW(sub.Check());
  EXPECT_EQ(sub.num_keyframes(), 2);
  EXPECT_EQ(sub.num_landmarks(), 8);
  EXPECT_EQ(sub.CovisibilityWeight(1, 2), 4);
  EXPECT_EQ(sub.Parent(2), 1);
}

// Random add/remove/merge sequences keep every invariant (Check recomputes covisibility).
TEST(MapTest, RandomEditsKeepInvariants) {
  for (unsigned seed = 0; seed < 20; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    Map map;
    LandmarkId next_landmark = 0;
    KeyframeId next_keyframe = 0;
    for (int step = 0; step < 200; ++step) {
      const int action = std::uniform_int_distribution<int>(0, 9)(rng);
      const auto kfs = map.KeyframeIds();
      const auto lms = map.LandmarkIds();
      if (action < 3 || lms.size() < 5) {
        map.AddLandmark(MakeLandmark(next_landmark++));
      } else if (action < 6) {
        std::vector<LandmarkId> seen;
        for (LandmarkId l : lms) {
          if (std::bernoulli_distribution(0.3)(rng)) seen.push_back(l);
        }
        map.AddKeyframe(MakeKeyframe(next_keyframe++, seen, static_cast<int>(rng() % 2)));
      } else if (action == 6 && kfs.size() > 1) {
        map.RemoveKeyframe(kfs[rng() % kfs.size()]);
      } else if (action == 7 && lms.size() > 5) {
        const LandmarkId a = lms[rng() % lms.size()], b = lms[rng() % lms.size()];
        if (a != b) map.MergeLandmarks(a, b);
      } else if (action == 8 && !lms.empty()) {
        map.RemoveLandmark(lms[rng() % lms.size()]);
      } else if (!kfs.empty() && !lms.empty()) {
        const KeyframeId k = kfs[rng() % kfs.size()];
        const LandmarkId l = lms[rng() % lms.size()];
        const int c = static_cast<int>(rng() % 2);
        if (map.keyframe(k).FindObservation(c, l) == nullptr) {
          map.AddObservation(Obs(k, c, l));
        } else {
          map.RemoveObservation(k, c, l);
        }
      }
      ASSERT_NO_THROW(map.Check()) << "step " << step;
    }
  }
}

// The threading contract: one writer (smoother-like: writes poses and points, inserts and removes
// keyframes, all under WriteLock) and two readers (tracker-like: read under ReadLock, take
// snapshots). Readers must always see a consistent map. Run under the ASan/UBSan build too.
TEST(MapTest, ConcurrentReadersSeeConsistentMap) {
  Map map = SmallMap();
  std::atomic<bool> done{false};
  std::atomic<int> reads{0};
  std::atomic<int> failures{0};
  auto reader = [&] {
    while (!done.load()) {
      Map copy;
      {
        const auto lock = map.ReadLock();
        try {
          map.Check();
        } catch (const std::exception&) {
          ++failures;
        }
        const auto ids = map.KeyframeIds();
        copy = map.Snapshot({ids.back()});
        // Every point written by the writer has x == y (see below) once written.
        for (LandmarkId l : map.LandmarkIds()) {
          const Eigen::Vector3d& p = map.landmark(l).point_in_world;
          if (p.z() == -1.0 && p.x() != p.y()) ++failures;
        }
      }
      try {
        copy.Check();
      } catch (const std::exception&) {
        ++failures;
      }
      ++reads;
    }
  };
  std::thread r1(reader), r2(reader);
  KeyframeId next = 5;
  LandmarkId next_landmark = 10;
  // At least 300 writes, and on until the readers have checked the map 20 times (short pauses
  // let them take the lock).
  for (int step = 0; step < 300 || (reads.load() < 20 && step < 100000); ++step) {
    if (step % 10 == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
    const auto lock = map.WriteLock();
    const double v = static_cast<double>(step);
    for (LandmarkId l : map.LandmarkIds()) map.SetLandmarkPoint(l, Eigen::Vector3d(v, v, -1.0));
    for (KeyframeId k : map.KeyframeIds()) {
      map.SetKeyframePose(k, factors::SE3d(factors::SO3d(), Eigen::Vector3d(v, 0, 0)));
    }
    map.AddLandmark(MakeLandmark(next_landmark));
    const auto lms = map.LandmarkIds();
    map.AddKeyframe(MakeKeyframe(next++, {lms[0], lms[lms.size() / 2], next_landmark}));
    ++next_landmark;
    if (map.num_keyframes() > 8) map.RemoveKeyframe(map.KeyframeIds().front());
  }
  done = true;
  r1.join();
  r2.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_GE(reads.load(), 20);
  EXPECT_NO_THROW(map.Check());
}

}  // namespace
}  // namespace cairn::backend
