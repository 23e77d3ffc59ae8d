#include "cairn/backend/loop_correction.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace cairn::backend {
namespace {

using factors::SE3d;
using factors::Sim3d;
using factors::SO3d;

constexpr int kKeyframes = 40;
constexpr int kPointsPerKeyframe = 12;
constexpr double kPi = 3.14159265358979323846;

// Keyframes on a circle of radius 5 m, looking outwards; the last one is back near the first.
SE3d TruePose(int i) {
  const double a = 2.0 * kPi * i / kKeyframes;
  return SE3d(SO3d::Exp(Eigen::Vector3d(0, 0, a)),
              Eigen::Vector3d(5 * std::cos(a), 5 * std::sin(a), 0));
}

// A drifted map: odometry with a yaw bias (and, for monocular maps, a scale drift per step).
// Landmarks created by keyframe i (ids i * kPointsPerKeyframe + k) are observed by i, i+1, i+2;
// the last two keyframes also observe landmarks of keyframe 0 through duplicates (to be fused),
// created by the second last.
struct DriftedMap {
  Map map;
  std::vector<SE3d> truth;
  std::vector<Sim3d> drifted;  // the drift as a similarity (scale 1 for metric maps)
  std::vector<Eigen::Vector3d> true_points;
  std::vector<std::pair<LandmarkId, LandmarkId>> duplicates;  // (keep: old, remove: new)
};

Eigen::Vector3d PointOf(int i, int k) {
  const SE3d T = TruePose(i);
  const int column = k % 4, row = k / 4;  // a 4-wide grid
  return T * Eigen::Vector3d(0.4 * column - 0.6, 0.3 * row - 0.3, 3.0 + 0.1 * k);
}

Observation Obs(KeyframeId kf, LandmarkId lid) {
  Observation o;
  o.keyframe_id = kf;
  o.landmark_id = lid;
  return o;
}

DriftedMap MakeDriftedMap(double yaw_bias, double scale_drift) {
  DriftedMap d;
  const Sim3d bias(SO3d::Exp(Eigen::Vector3d(0, 0, yaw_bias)), Eigen::Vector3d::Zero(),
                   scale_drift);
  for (int i = 0; i < kKeyframes; ++i) {
    d.truth.push_back(TruePose(i));
    d.drifted.push_back(i == 0 ? Sim3d(d.truth[0])
                               : d.drifted[i - 1] * Sim3d(d.truth[i - 1].Inverse() * d.truth[i]) *
                                     bias);
  }
  auto add_landmark = [&](LandmarkId id, int creator, const Eigen::Vector3d& p_true) {
    Landmark l;
    l.id = id;
    const SE3d creator_pose(d.drifted[creator].rotation(), d.drifted[creator].translation());
    // The drifted map holds the point where the drifted creator would have triangulated it.
    l.point_in_world =
        creator_pose * (d.drifted[creator].scale() * (d.truth[creator].Inverse() * p_true));
    d.map.AddLandmark(l);
    if (static_cast<int>(d.true_points.size()) <= id) d.true_points.resize(id + 1);
    d.true_points[id] = p_true;
  };
  const LandmarkId duplicate_base = kKeyframes * kPointsPerKeyframe;
  for (int i = 0; i < kKeyframes; ++i) {
    for (int k = 0; k < kPointsPerKeyframe; ++k)
      add_landmark(i * kPointsPerKeyframe + k, i, PointOf(i, k));
    if (i == kKeyframes - 2) {  // the revisit re-creates keyframe 0's first points
      for (int k = 0; k < kPointsPerKeyframe / 2; ++k) {
        add_landmark(duplicate_base + k, i, PointOf(0, k));
        d.duplicates.emplace_back(k, duplicate_base + k);
      }
    }
    Keyframe kf;
    kf.id = i;
    kf.SetWorldFromBody(SE3d(d.drifted[i].rotation(), d.drifted[i].translation()));
    for (int j = std::max(0, i - 2); j <= i; ++j) {
      for (int k = 0; k < kPointsPerKeyframe; ++k)
        kf.observations.push_back(Obs(i, j * kPointsPerKeyframe + k));
    }
    if (i >= kKeyframes - 2) {
      for (int k = 0; k < kPointsPerKeyframe / 2; ++k)
        kf.observations.push_back(Obs(i, duplicate_base + k));
    }
    d.map.AddKeyframe(kf);
  }
  return d;
}

// The loop as a perfect place recogniser would measure it: the query body in the match body frame,
// in the query's (drifted) map scale.
LoopConstraint TrueLoop(const DriftedMap& d) {
  LoopConstraint loop;
  loop.query = kKeyframes - 1;
  loop.match = 0;
  const double s_q = d.drifted[loop.query].scale() / d.drifted[loop.match].scale();
  loop.match_S_query = Sim3d(d.truth[0].Inverse() * d.truth[loop.query]) *
                       Sim3d(SO3d(), Eigen::Vector3d::Zero(), 1.0 / s_q);
  return loop;
}

double MaxPositionError(const DriftedMap& d) {
  double worst = 0.0;
  for (int i = 0; i < kKeyframes; ++i) {
    const Eigen::Vector3d t = d.map.keyframe(i).WorldFromBody().translation();
    worst = std::max(worst, (t - d.truth[i].translation()).norm());
  }
  return worst;
}

double MaxPointError(const DriftedMap& d) {
  double worst = 0.0;
  for (LandmarkId id : d.map.LandmarkIds()) {
    worst = std::max(worst, (d.map.landmark(id).point_in_world - d.true_points[id]).norm());
  }
  return worst;
}

TEST(CorrectLoop, MetricLoopRemovesTheYawDriftAndFusesTheRevisit) {
  DriftedMap d = MakeDriftedMap(/*yaw_bias=*/0.004, /*scale_drift=*/1.0);
  const double before = MaxPositionError(d);
  const double points_before = MaxPointError(d);
  ASSERT_GT(before, 0.5);
  const int landmarks_before = d.map.num_landmarks();

  LoopCorrectionOptions options;  // metric: SE(3)
  options.min_loop_link_weight = 6;
  const LoopCorrectionSummary s = CorrectLoop(TrueLoop(d), {}, d.duplicates, options, &d.map);
  d.map.Check();

  EXPECT_EQ(s.fused_landmarks, kPointsPerKeyframe / 2);
  EXPECT_EQ(d.map.num_landmarks(), landmarks_before - kPointsPerKeyframe / 2);
  EXPECT_EQ(s.keyframes, kKeyframes);
  EXPECT_EQ(s.tree_edges, kKeyframes - 1);
  // The loop (39 - 0) and the links fusion created: 38 and 39 now share the fused points with
  // their observers 0, 1, 2 (38 - 0, 38 - 1, 38 - 2, 39 - 1, 39 - 2).
  EXPECT_EQ(s.loop_edges, 6);
  EXPECT_EQ(s.propagated_keyframes, 3);  // the query and its two covisible predecessors
  EXPECT_TRUE(s.pose_graph.converged);
  // The match keyframe is the fixed end of the loop.
  EXPECT_LT((d.map.keyframe(0).WorldFromBody().translation() - d.truth[0].translation()).norm(),
            1e-12);
  const double after = MaxPositionError(d);
  EXPECT_LT(after, before / 5.0) << "before " << before << " m, after " << after << " m";
  EXPECT_LT(MaxPointError(d), points_before / 4.0);
}

TEST(CorrectLoop, LandmarksMoveRigidlyWithTheirReferenceKeyframe) {
  DriftedMap d = MakeDriftedMap(0.004, 1.0);
  const Map before = d.map;
  CorrectLoop(TrueLoop(d), {}, {}, LoopCorrectionOptions(), &d.map);
  for (LandmarkId id : d.map.LandmarkIds()) {
    // The creator is the first observer; the duplicates were created by the second last keyframe.
    const KeyframeId ref =
        id >= kKeyframes * kPointsPerKeyframe ? kKeyframes - 2 : id / kPointsPerKeyframe;
    const Eigen::Vector3d in_ref_before =
        before.keyframe(ref).WorldFromBody().Inverse() * before.landmark(id).point_in_world;
    const Eigen::Vector3d in_ref_after =
        d.map.keyframe(ref).WorldFromBody().Inverse() * d.map.landmark(id).point_in_world;
    ASSERT_LT((in_ref_after - in_ref_before).norm(), 1e-9) << "landmark " << id;
  }
}

TEST(CorrectLoop, MonocularLoopCorrectsTheScaleDrift) {
  DriftedMap d = MakeDriftedMap(0.003, 1.01);  // 1 % scale drift per keyframe: 1.47x at the end
  const double before = MaxPositionError(d);
  ASSERT_GT(before, 1.0);
  LoopCorrectionOptions options;
  options.fix_scale = false;
  CorrectLoop(TrueLoop(d), {}, d.duplicates, options, &d.map);
  d.map.Check();
  const double after = MaxPositionError(d);
  EXPECT_LT(after, before / 5.0) << "before " << before << " m, after " << after << " m";
  // The query's points are back at their true scale: distances between them match the truth.
  const Eigen::Vector3d a = d.map.landmark((kKeyframes - 1) * kPointsPerKeyframe).point_in_world;
  const Eigen::Vector3d b =
      d.map.landmark((kKeyframes - 1) * kPointsPerKeyframe + 11).point_in_world;
  const double true_distance = (d.true_points[(kKeyframes - 1) * kPointsPerKeyframe] -
                                d.true_points[(kKeyframes - 1) * kPointsPerKeyframe + 11])
                                   .norm();
  EXPECT_NEAR((a - b).norm() / true_distance, 1.0, 0.05);
}

TEST(CorrectLoop, PreviousLoopsStayInTheGraph) {
  DriftedMap d = MakeDriftedMap(0.004, 1.0);
  LoopConstraint earlier;  // an exact loop between keyframes 20 and 2
  earlier.query = 20;
  earlier.match = 2;
  earlier.match_S_query = Sim3d(d.truth[2].Inverse() * d.truth[20]);
  const LoopCorrectionSummary s =
      CorrectLoop(TrueLoop(d), {earlier}, {}, LoopCorrectionOptions(), &d.map);
  EXPECT_GE(s.loop_edges, 2);
  const SE3d rel = d.map.keyframe(2).WorldFromBody().Inverse() * d.map.keyframe(20).WorldFromBody();
  EXPECT_LT((rel.translation() - earlier.match_S_query.translation()).norm(), 0.1);
}

TEST(CorrectLoop, RejectsBadLoopsBeforeChangingTheMap) {
  DriftedMap d = MakeDriftedMap(0.004, 1.0);
  const Map before = d.map;
  LoopConstraint loop = TrueLoop(d);
  loop.match = loop.query;
  EXPECT_THROW(CorrectLoop(loop, {}, d.duplicates, LoopCorrectionOptions(), &d.map),
               std::invalid_argument);
  loop = TrueLoop(d);
  loop.match = 1000;
  EXPECT_THROW(CorrectLoop(loop, {}, d.duplicates, LoopCorrectionOptions(), &d.map),
               std::invalid_argument);
  loop = TrueLoop(d);
  loop.information(0, 0) = std::nan("");
  EXPECT_THROW(CorrectLoop(loop, {}, d.duplicates, LoopCorrectionOptions(), &d.map),
               std::invalid_argument);
  LoopCorrectionOptions bad;
  bad.min_covisibility_weight = 0;
  EXPECT_THROW(CorrectLoop(TrueLoop(d), {}, d.duplicates, bad, &d.map), std::invalid_argument);
  EXPECT_EQ(d.map.num_landmarks(), before.num_landmarks());
  for (KeyframeId id : d.map.KeyframeIds()) {
    EXPECT_EQ(d.map.keyframe(id).world_from_body, before.keyframe(id).world_from_body);
  }
}

// A finite loop measurement whose residual overflows (1e200 m): the solve fails, the summary
// says so and the Map's poses stay (issue 14 item 7).
TEST(CorrectLoop, AFailedSolveLeavesThePosesAndSaysSo) {
  for (const bool fix_scale : {true, false}) {
    SCOPED_TRACE(fix_scale ? "metric" : "sim3");
    DriftedMap d = MakeDriftedMap(0.004, 1.0);
    const Map before = d.map;
    LoopConstraint loop = TrueLoop(d);
    loop.match_S_query =
        Sim3d(loop.match_S_query.rotation(), Eigen::Vector3d(1e200, 0.0, 0.0), 1.0);
    LoopCorrectionOptions options;
    options.fix_scale = fix_scale;
    const LoopCorrectionSummary s = CorrectLoop(loop, {}, {}, options, &d.map);
    EXPECT_FALSE(s.pose_graph.usable) << s.pose_graph.ceres_report;
    EXPECT_TRUE(s.corrections.empty());
    EXPECT_EQ(s.landmarks_moved, 0);
    for (KeyframeId id : d.map.KeyframeIds()) {
      EXPECT_EQ(d.map.keyframe(id).world_from_body, before.keyframe(id).world_from_body);
    }
    // The same loop, measured right, is usable.
    EXPECT_TRUE(CorrectLoop(TrueLoop(d), {}, {}, options, &d.map).pose_graph.usable);
  }
}

}  // namespace
}  // namespace cairn::backend
