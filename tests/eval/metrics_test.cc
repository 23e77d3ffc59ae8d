#include "cairn/eval/metrics.h"
#include "cairn/io/trajectory_io.h"

#include <cmath>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/jacobian_check.h"

namespace cairn::eval {
namespace {

using factors::SE3d;
using factors::SO3d;

io::Trajectory RandomWalk(std::mt19937& rng, int n, double t0, double dt) {
  io::Trajectory trajectory;
  SE3d pose;
  for (int i = 0; i < n; ++i) {
    trajectory.push_back({t0 + dt * i, pose});
    pose = pose * SE3d::Exp((Eigen::Matrix<double, 6, 1>() << test::RandomVector3(rng, 0.5),
                             test::RandomVector3(rng, 0.1))
                                .finished());
  }
  return trajectory;
}

TEST(Statistics, NumpyDefinitions) {
  // numpy: rmse = sqrt(mean(e^2)), std population (ddof = 0), median of an even count averages.
  const Statistics s = ComputeStatistics({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(30.0 / 4.0));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));
  EXPECT_DOUBLE_EQ(s.sse, 30.0);
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.max, 4.0);
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(ComputeStatistics({5.0, 1.0, 3.0}).median, 3.0);
  EXPECT_THROW(ComputeStatistics({}), std::invalid_argument);
}

TEST(Association, ClosestWithinMaxDiffLikeEvo) {
  io::Trajectory ref, est;
  for (const double t : {0.0, 1.0, 2.0, 3.0, 4.0}) ref.push_back({t, SE3d()});
  for (const double t : {0.004, 1.02, 2.009, 3.5}) est.push_back({t, SE3d()});
  // est is shorter: each est stamp takes the closest ref stamp within 0.01 s.
  const Association a = AssociateTrajectories(ref, est);
  EXPECT_THAT(a.ref_indices, ::testing::ElementsAre(0u, 2u));
  EXPECT_THAT(a.est_indices, ::testing::ElementsAre(0u, 2u));
  // With an offset of -0.02 s on the estimate, 1.02 -> 1.0 matches, 0.004 and 2.009 do not.
  AssociationOptions options;
  options.offset = -0.02;
  const Association b = AssociateTrajectories(ref, est, options);
  EXPECT_THAT(b.ref_indices, ::testing::ElementsAre(1u));
  EXPECT_THAT(b.est_indices, ::testing::ElementsAre(1u));
  // est longer than ref: the ref stamps are iterated; the offset still applies to est.
  options.offset = 0.02;
  const Association c = AssociateTrajectories(est, ref, options);  // Roles swapped.
  EXPECT_THAT(c.ref_indices, ::testing::ElementsAre(1u));
  EXPECT_THAT(c.est_indices, ::testing::ElementsAre(1u));
  options.max_diff = -1.0;
  EXPECT_THROW(AssociateTrajectories(ref, est, options), std::invalid_argument);
}

TEST(Association, TieTakesTheFirstIndexLikeArgmin) {
  io::Trajectory ref, est;
  for (const double t : {0.0, 0.5, 1.0, 1.5}) ref.push_back({t, SE3d()});
  est.push_back({0.25, SE3d()});
  AssociationOptions options;
  options.max_diff = 1.0;
  const Association a = AssociateTrajectories(ref, est, options);
  EXPECT_THAT(a.ref_indices, ::testing::ElementsAre(0u));
}

TEST(Ape, OfATrajectoryAgainstItselfIsZero) {
  std::mt19937 rng(21);
  SCOPED_TRACE("seed 21");
  const io::Trajectory t = RandomWalk(rng, 200, 10.0, 0.1);
  for (const AlignmentType type :
       {AlignmentType::kNone, AlignmentType::kSE3, AlignmentType::kSim3, AlignmentType::kPosYaw}) {
    for (const PoseRelation relation :
         {PoseRelation::kTranslationPart, PoseRelation::kRotationAngleDeg,
          PoseRelation::kFullTransformation}) {
      SCOPED_TRACE(ToString(type) + " " + ToString(relation));
      ApeOptions options;
      options.alignment.type = type;
      options.relation = relation;
      const MetricResult r = ComputeApe(t, t, options);
      EXPECT_EQ(r.matched_poses, 200u);
      EXPECT_LT(r.statistics.max, 1e-9);
    }
  }
}

TEST(Ape, SE3AlignmentRemovesARigidMotionAndSim3AScale) {
  std::mt19937 rng(22);
  SCOPED_TRACE("seed 22");
  const io::Trajectory ref = RandomWalk(rng, 100, 0.0, 0.1);
  const SE3d offset(test::RandomRotation(rng), test::RandomVector3(rng, 10.0));
  io::Trajectory est = ref;
  for (io::StampedPose& p : est) p.world_from_body = offset * p.world_from_body;
  ApeOptions options;
  EXPECT_LT(ComputeApe(ref, est, options).statistics.max, 1e-9);
  options.relation = PoseRelation::kRotationAngleRad;
  EXPECT_LT(ComputeApe(ref, est, options).statistics.max, 1e-9);
  options.alignment.type = AlignmentType::kNone;
  EXPECT_GT(ComputeApe(ref, est, options).statistics.max, 1e-3);
  // Scaled positions: SE(3) leaves an error, Sim(3) removes it.
  for (io::StampedPose& p : est) p.world_from_body.translation() *= 0.5;
  options.relation = PoseRelation::kTranslationPart;
  options.alignment.type = AlignmentType::kSE3;
  EXPECT_GT(ComputeApe(ref, est, options).statistics.rmse, 1e-3);
  options.alignment.type = AlignmentType::kSim3;
  const MetricResult sim3 = ComputeApe(ref, est, options);
  EXPECT_LT(sim3.statistics.max, 1e-9);
  EXPECT_NEAR(sim3.alignment.scale, 2.0, 1e-12);
}

TEST(Ape, KnownTranslationAndRotationErrors) {
  // est = ref shifted by (3, 4, 0) and rotated by 0.2 rad about x: APE 5 m and 0.2 rad everywhere.
  io::Trajectory ref, est;
  std::mt19937 rng(23);
  for (int i = 0; i < 10; ++i) {
    const SE3d p = test::RandomPose(rng);
    ref.push_back({i * 1.0, p});
    est.push_back({i * 1.0, SE3d(p.rotation() * SO3d::Exp(Eigen::Vector3d(0.2, 0, 0)),
                                 p.translation() + Eigen::Vector3d(3, 4, 0))});
  }
  ApeOptions options;
  options.alignment.type = AlignmentType::kNone;
  const MetricResult t = ComputeApe(ref, est, options);
  EXPECT_NEAR(t.statistics.min, 5.0, 1e-12);
  EXPECT_NEAR(t.statistics.max, 5.0, 1e-12);
  options.relation = PoseRelation::kRotationAngleRad;
  EXPECT_NEAR(ComputeApe(ref, est, options).statistics.rmse, 0.2, 1e-12);
  options.relation = PoseRelation::kRotationAngleDeg;
  EXPECT_NEAR(ComputeApe(ref, est, options).statistics.mean, 0.2 * 180.0 / M_PI, 1e-10);
  options.relation = PoseRelation::kRotationPart;
  // |R_x(a) - I|_F = 2 sqrt(2) sin(a / 2).
  EXPECT_NEAR(ComputeApe(ref, est, options).statistics.mean, 2.0 * std::sqrt(2.0) * std::sin(0.1),
              1e-12);
}

TEST(Ape, NoMatchesThrows) {
  io::Trajectory ref{{0.0, SE3d()}}, est{{5.0, SE3d()}};
  EXPECT_THROW(ComputeApe(ref, est), std::invalid_argument);
}

TEST(Rpe, PairsByFramesLikeEvo) {
  const std::vector<SE3d> poses(10);
  // ids 0, 3, 6, 9 -> (0,3) (3,6) (6,9).
  EXPECT_THAT(RelativePosePairs(poses, 3, DeltaUnit::kFrames, false),
              ::testing::ElementsAre(std::make_pair(0u, 3u), std::make_pair(3u, 6u),
                                     std::make_pair(6u, 9u)));
  EXPECT_EQ(RelativePosePairs(poses, 3, DeltaUnit::kFrames, true).size(), 7u);
  EXPECT_THROW(RelativePosePairs(poses, 10, DeltaUnit::kFrames, false), std::invalid_argument);
  EXPECT_THROW(RelativePosePairs(poses, 1.5, DeltaUnit::kFrames, false), std::invalid_argument);
}

TEST(Rpe, PairsByPathLikeEvoFilterPairsByPath) {
  // Positions along x: 0, 1, 2, ..., 9 (1 m steps). delta = 2.5 m: the path reaches 3 at index
  // 3 (emit, reset), then 3 more metres at 6, then 9. Index 0 is never emitted.
  std::vector<SE3d> poses;
  poses.reserve(10);
  for (int i = 0; i < 10; ++i) poses.emplace_back(SO3d(), Eigen::Vector3d(i, 0, 0));
  EXPECT_THAT(RelativePosePairs(poses, 2.5, DeltaUnit::kMeters, false),
              ::testing::ElementsAre(std::make_pair(3u, 6u), std::make_pair(6u, 9u)));
  // delta = 2: emitted at 2, 4, 6, 8.
  EXPECT_EQ(RelativePosePairs(poses, 2.0, DeltaUnit::kMeters, false).size(), 3u);
  EXPECT_THROW(RelativePosePairs(poses, 2.0, DeltaUnit::kMeters, true), std::invalid_argument);
}

TEST(Rpe, PairsComeFromTheEstimateUnlessAskedOtherwise) {
  // ref moves 1 m per step, est 2 m per step: with delta = 4 m the estimate's path gives pairs
  // every 2 poses, the reference's every 4.
  io::Trajectory ref, est;
  for (int i = 0; i < 17; ++i) {
    ref.push_back({i * 1.0, SE3d(SO3d(), Eigen::Vector3d(i, 0, 0))});
    est.push_back({i * 1.0, SE3d(SO3d(), Eigen::Vector3d(2.0 * i, 0, 0))});
  }
  RpeOptions options;
  options.delta = 4.0;
  options.delta_unit = DeltaUnit::kMeters;
  const MetricResult from_est = ComputeRpe(ref, est, options);
  EXPECT_EQ(from_est.pairs.front(), std::make_pair(std::size_t{2}, std::size_t{4}));
  // Relative motion 4 m (est) vs 2 m (ref): error 2 m per pair.
  EXPECT_NEAR(from_est.statistics.mean, 2.0, 1e-12);
  options.pairs_from_reference = true;
  const MetricResult from_ref = ComputeRpe(ref, est, options);
  EXPECT_EQ(from_ref.pairs.front(), std::make_pair(std::size_t{4}, std::size_t{8}));
  EXPECT_NEAR(from_ref.statistics.mean, 4.0, 1e-12);
}

TEST(Rpe, OfATrajectoryAgainstARigidlyMovedCopyIsZero) {
  std::mt19937 rng(24);
  SCOPED_TRACE("seed 24");
  const io::Trajectory ref = RandomWalk(rng, 100, 0.0, 0.1);
  const SE3d offset(test::RandomRotation(rng), test::RandomVector3(rng, 10.0));
  io::Trajectory est = ref;
  for (io::StampedPose& p : est) p.world_from_body = offset * p.world_from_body;
  for (const PoseRelation relation :
       {PoseRelation::kTranslationPart, PoseRelation::kRotationAngleDeg}) {
    RpeOptions options;
    options.relation = relation;
    EXPECT_LT(ComputeRpe(ref, est, options).statistics.max, 1e-9);
  }
}

TEST(Rpe, KnownRelativeError) {
  // est drifts by an extra 0.1 m along body x per frame: RPE(1 frame) = 0.1 m for every pair.
  io::Trajectory ref, est;
  SE3d r, e;
  const SE3d step(SO3d::Exp(Eigen::Vector3d(0, 0, 0.05)), Eigen::Vector3d(1, 0, 0));
  const SE3d extra(SO3d(), Eigen::Vector3d(0.1, 0, 0));
  for (int i = 0; i < 20; ++i) {
    ref.push_back({i * 1.0, r});
    est.push_back({i * 1.0, e});
    r = r * step;
    e = e * step * extra;
  }
  RpeOptions options;
  const MetricResult result = ComputeRpe(ref, est, options);
  EXPECT_EQ(result.errors.size(), 19u);
  EXPECT_NEAR(result.statistics.min, 0.1, 1e-12);
  EXPECT_NEAR(result.statistics.max, 0.1, 1e-12);
  EXPECT_NEAR(result.statistics.std, 0.0, 1e-12);
}

TEST(Options, CheckNamesTheField) {
  RpeOptions rpe;
  rpe.delta = 0.0;
  EXPECT_THROW(rpe.Check(), std::invalid_argument);
  rpe.delta = 2.5;
  EXPECT_THROW(rpe.Check(), std::invalid_argument);  // Frames must be integral.
  rpe.delta_unit = DeltaUnit::kMeters;
  rpe.Check();
  rpe.all_pairs = true;
  try {
    rpe.Check();
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("all_pairs"));
  }
  EXPECT_EQ(PoseRelationFromString("angle_deg"), PoseRelation::kRotationAngleDeg);
  EXPECT_EQ(DeltaUnitFromString("m"), DeltaUnit::kMeters);
  EXPECT_THROW(PoseRelationFromString("x"), std::invalid_argument);
  EXPECT_THROW(DeltaUnitFromString("km"), std::invalid_argument);
}

}  // namespace
}  // namespace cairn::eval
