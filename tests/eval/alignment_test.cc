#include "cairn/eval/alignment.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/jacobian_check.h"

namespace cairn::eval {
namespace {

using factors::SE3d;
using factors::SO3d;

Eigen::Matrix3Xd RandomPoints(std::mt19937& rng, int n) {
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = test::RandomVector3(rng, 10.0);
  return p;
}

Eigen::Matrix3Xd Transform(const Similarity& S, const Eigen::Matrix3Xd& p) {
  Eigen::Matrix3Xd q(3, p.cols());
  for (int i = 0; i < p.cols(); ++i) q.col(i) = S.Apply(Eigen::Vector3d(p.col(i)));
  return q;
}

TEST(Umeyama, RecoversAKnownSim3Exactly) {
  for (int seed = 0; seed < 50; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    Similarity truth;
    truth.rotation = test::RandomRotation(rng).Matrix();
    truth.translation = test::RandomVector3(rng, 20.0);
    truth.scale = std::uniform_real_distribution<double>(0.1, 10.0)(rng);
    const Eigen::Matrix3Xd source = RandomPoints(rng, 3 + seed);
    const Similarity S = UmeyamaAlignment(source, Transform(truth, source), true);
    EXPECT_NEAR(S.scale, truth.scale, 1e-10 * truth.scale);
    EXPECT_TRUE(S.rotation.isApprox(truth.rotation, 1e-10));
    EXPECT_TRUE(S.translation.isApprox(truth.translation, 1e-10));
    EXPECT_NEAR(S.rotation.determinant(), 1.0, 1e-12);
  }
}

TEST(Umeyama, RecoversAKnownSE3AndKeepsUnitScale) {
  for (int seed = 0; seed < 50; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(100 + seed);
    Similarity truth;
    truth.rotation = test::RandomRotation(rng).Matrix();
    truth.translation = test::RandomVector3(rng, 20.0);
    const Eigen::Matrix3Xd source = RandomPoints(rng, 10);
    const Similarity S = UmeyamaAlignment(source, Transform(truth, source), false);
    EXPECT_EQ(S.scale, 1.0);
    EXPECT_TRUE(S.rotation.isApprox(truth.rotation, 1e-10));
    EXPECT_TRUE(S.translation.isApprox(truth.translation, 1e-10));
  }
}

TEST(Umeyama, ReflectionIsNotReturned) {
  // Target = mirror image of the source: the best ROTATION has det +1.
  std::mt19937 rng(7);
  const Eigen::Matrix3Xd source = RandomPoints(rng, 20);
  Eigen::Matrix3Xd target = source;
  target.row(2) *= -1.0;
  const Similarity S = UmeyamaAlignment(source, target, true);
  EXPECT_NEAR(S.rotation.determinant(), 1.0, 1e-12);
}

TEST(Umeyama, HandComputedCase) {
  // Unit square rotated by 90 degrees about z, scaled by 2 and shifted by (1, 2, 3).
  Eigen::Matrix3Xd source(3, 4), target(3, 4);
  source << 0, 1, 1, 0, 0, 0, 1, 1, 0, 0, 0, 0;
  // (x, y) -> 2 (-y, x) + (1, 2).
  target << 1, 1, -1, -1, 2, 4, 4, 2, 3, 3, 3, 3;
  const Similarity S = UmeyamaAlignment(source, target, true);
  EXPECT_NEAR(S.scale, 2.0, 1e-12);
  Eigen::Matrix3d Rz;
  Rz << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  EXPECT_TRUE(S.rotation.isApprox(Rz, 1e-12));
  EXPECT_TRUE(S.translation.isApprox(Eigen::Vector3d(1, 2, 3), 1e-12));
}

TEST(Umeyama, RejectsBadInput) {
  EXPECT_THROW(UmeyamaAlignment(Eigen::Matrix3Xd(3, 0), Eigen::Matrix3Xd(3, 0), false),
               std::invalid_argument);
  EXPECT_THROW(UmeyamaAlignment(Eigen::Matrix3Xd::Zero(3, 2), Eigen::Matrix3Xd::Zero(3, 3), false),
               std::invalid_argument);
  EXPECT_THROW(UmeyamaAlignment(Eigen::Matrix3Xd::Zero(3, 4), Eigen::Matrix3Xd::Ones(3, 4), true),
               std::invalid_argument);
}

TEST(PositionYaw, RecoversAKnownYawAndTranslation) {
  for (int seed = 0; seed < 50; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(200 + seed);
    const double yaw = std::uniform_real_distribution<double>(-3.1, 3.1)(rng);
    Similarity truth;
    truth.rotation = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    truth.translation = test::RandomVector3(rng, 20.0);
    const Eigen::Matrix3Xd source = RandomPoints(rng, 10);
    const Similarity S = PositionYawAlignment(source, Transform(truth, source));
    EXPECT_EQ(S.scale, 1.0);
    EXPECT_TRUE(S.rotation.isApprox(truth.rotation, 1e-10));
    EXPECT_TRUE(S.translation.isApprox(truth.translation, 1e-10));
  }
}

TEST(PositionYaw, OnlyYawIsUsedWhenTheTruthHasRollAndPitch) {
  // A tilt cannot be absorbed: the result stays a rotation about z.
  std::mt19937 rng(5);
  Similarity truth;
  truth.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3Xd source = RandomPoints(rng, 30);
  const Similarity S = PositionYawAlignment(source, Transform(truth, source));
  EXPECT_NEAR(S.rotation(2, 2), 1.0, 1e-12);
  EXPECT_NEAR(S.rotation(0, 2), 0.0, 1e-12);
  EXPECT_NEAR(S.rotation(1, 2), 0.0, 1e-12);
}

TEST(ComputeAlignment, PosYawFromOnePoseUsesTheOrientation) {
  std::mt19937 rng(9);
  const SE3d ref0 = test::RandomPose(rng);
  const SE3d yaw_shift(SO3d::Exp(Eigen::Vector3d(0, 0, 0.7)), Eigen::Vector3d(1, -2, 0.5));
  // est0 = yaw_shift^-1 ref0, so ref0 = yaw_shift * est0.
  const SE3d est0 = yaw_shift.Inverse() * ref0;
  AlignmentOptions options;
  options.type = AlignmentType::kPosYaw;
  options.num_poses = 1;
  const Similarity S = ComputeAlignment({ref0, ref0}, {est0, est0}, options);
  EXPECT_TRUE(S.rotation.isApprox(yaw_shift.rotation().Matrix(), 1e-12));
  EXPECT_TRUE(S.translation.isApprox(yaw_shift.translation(), 1e-12));
}

TEST(ComputeAlignment, AlignOriginMovesTheFirstPoseOntoTheReference) {
  std::mt19937 rng(10);
  std::vector<SE3d> ref, est;
  for (int i = 0; i < 20; ++i) {
    ref.push_back(test::RandomPose(rng, 5.0));
    est.push_back(test::RandomPose(rng, 5.0));
  }
  for (const AlignmentType type :
       {AlignmentType::kNone, AlignmentType::kSE3, AlignmentType::kSim3, AlignmentType::kPosYaw}) {
    SCOPED_TRACE(ToString(type));
    AlignmentOptions options;
    options.type = type;
    options.align_origin = true;
    const Similarity S = ComputeAlignment(ref, est, options);
    EXPECT_TRUE(S.Apply(est[0]).Matrix().isApprox(ref[0].Matrix(), 1e-10));
  }
}

TEST(ComputeAlignment, NoneIsTheIdentityAndNumPosesLimitsTheFit) {
  std::mt19937 rng(11);
  std::vector<SE3d> ref, est;
  Similarity truth;
  truth.rotation = test::RandomRotation(rng).Matrix();
  truth.translation = test::RandomVector3(rng, 3.0);
  for (int i = 0; i < 30; ++i) {
    est.push_back(test::RandomPose(rng, 5.0));
    // The first 10 follow `truth` exactly; the others are garbage.
    ref.push_back(i < 10 ? truth.Apply(est.back()) : test::RandomPose(rng, 5.0));
  }
  AlignmentOptions options;
  options.type = AlignmentType::kNone;
  const Similarity none = ComputeAlignment(ref, est, options);
  EXPECT_TRUE(none.rotation.isIdentity(0.0));
  EXPECT_TRUE(none.translation.isZero(0.0));
  options.type = AlignmentType::kSE3;
  options.num_poses = 10;
  const Similarity S = ComputeAlignment(ref, est, options);
  EXPECT_TRUE(S.rotation.isApprox(truth.rotation, 1e-10));
  EXPECT_TRUE(S.translation.isApprox(truth.translation, 1e-10));
  options.num_poses = 0;
  EXPECT_THROW(ComputeAlignment(ref, est, options), std::invalid_argument);
  options.num_poses = -1;
  EXPECT_THROW(ComputeAlignment(ref, {}, options), std::invalid_argument);
}

// Runs f() and expects std::invalid_argument with exactly `message`.
template <typename F>
void ExpectInvalid(F&& f, const std::string& message) {
  try {
    f();
    ADD_FAILURE() << "no exception, expected: " << message;
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

std::vector<SE3d> AtPositions(const std::vector<Eigen::Vector3d>& positions) {
  std::vector<SE3d> poses;
  poses.reserve(positions.size());
  for (const Eigen::Vector3d& p : positions) poses.emplace_back(SO3d(), p);
  return poses;
}

TEST(ComputeAlignment, TooFewPosesAreAnErrorForSE3AndSim3) {
  const std::vector<SE3d> two = AtPositions({{0, 0, 0}, {1, 0, 0}});
  AlignmentOptions options;
  for (const AlignmentType type : {AlignmentType::kSE3, AlignmentType::kSim3}) {
    options.type = type;
    ExpectInvalid([&] { ComputeAlignment(two, two, options); },
                  "alignment: " + ToString(type) + " needs at least 3 matched poses, got 2");
  }
  // num_poses counts: 3 poses, of which only 2 are used.
  const std::vector<SE3d> three = AtPositions({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  options.type = AlignmentType::kSE3;
  options.num_poses = 2;
  EXPECT_THROW(ComputeAlignment(three, three, options), std::invalid_argument);
  options.num_poses = 3;
  EXPECT_TRUE(ComputeAlignment(three, three, options).rotation.isIdentity(1e-12));
  // Without alignment, and position + yaw (translation and yaw only), two poses are enough.
  options.num_poses = -1;
  options.type = AlignmentType::kNone;
  EXPECT_NO_THROW(ComputeAlignment(two, two, options));
  options.type = AlignmentType::kPosYaw;
  EXPECT_TRUE(ComputeAlignment(two, two, options).rotation.isIdentity(1e-12));
}

TEST(ComputeAlignment, IdenticalPositionsOnEitherSideAreAnError) {
  const std::vector<SE3d> moving = AtPositions({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
  const std::vector<SE3d> fixed = AtPositions(std::vector<Eigen::Vector3d>(4, {2, 3, 4}));
  // Within the relative tolerance at 1 km from the origin: identical too.
  std::vector<Eigen::Vector3d> far(4, Eigen::Vector3d(1000, 0, 0));
  far[1].x() += 1e-10;
  const std::vector<SE3d> far_fixed = AtPositions(far);
  AlignmentOptions options;
  for (const AlignmentType type :
       {AlignmentType::kSE3, AlignmentType::kSim3, AlignmentType::kPosYaw}) {
    SCOPED_TRACE(ToString(type));
    options.type = type;
    ExpectInvalid([&] { ComputeAlignment(fixed, moving, options); },
                  "alignment: the reference positions are all identical (4 matched poses at 2, "
                  "3, 4): the " +
                      ToString(type) + " alignment is undefined");
    ExpectInvalid([&] { ComputeAlignment(moving, fixed, options); },
                  "alignment: the estimate positions are all identical (4 matched poses at 2, "
                  "3, 4): the " +
                      ToString(type) + " alignment is undefined");
    EXPECT_THROW(ComputeAlignment(moving, far_fixed, options), std::invalid_argument);
    EXPECT_NO_THROW(ComputeAlignment(moving, moving, options));
  }
  // A micrometre of motion is enough; kNone never looks.
  std::vector<Eigen::Vector3d> small(4, Eigen::Vector3d(2, 3, 4));
  small[1].y() += 1e-6;
  small[2].z() += 1e-6;
  options.type = AlignmentType::kSE3;
  EXPECT_NO_THROW(ComputeAlignment(moving, AtPositions(small), options));
  options.type = AlignmentType::kNone;
  EXPECT_NO_THROW(ComputeAlignment(fixed, moving, options));
}

TEST(Umeyama, Sim3WithCoincidentTargetPointsThrows) {
  Eigen::Matrix3Xd source(3, 3), target(3, 3);
  source << 0, 1, 0, 0, 0, 1, 0, 0, 0;
  target.colwise() = Eigen::Vector3d(1, 2, 3);
  EXPECT_THROW(UmeyamaAlignment(source, target, true), std::invalid_argument);
  EXPECT_NO_THROW(UmeyamaAlignment(source, target, false));
}

TEST(AlignmentType, NamesRoundTrip) {
  for (const AlignmentType t :
       {AlignmentType::kNone, AlignmentType::kSE3, AlignmentType::kSim3, AlignmentType::kPosYaw}) {
    EXPECT_EQ(AlignmentTypeFromString(ToString(t)), t);
  }
  try {
    AlignmentTypeFromString("affine");
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("none, se3, sim3, posyaw"));
  }
}

}  // namespace
}  // namespace cairn::eval
