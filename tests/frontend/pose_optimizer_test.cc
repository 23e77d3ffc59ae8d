// Pose-only optimisation on synthetic 2D-3D correspondences with a known pose: mono, stereo and
// depth observations with pixel noise and 20 % gross outliers; the pose is recovered within the
// noise and the outliers are classified as such. The hand-written residuals equal those of the
// factors library, and their Jacobians pass the numeric check.
#include "cairn/frontend/pose_optimizer.h"

#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <ceres/sized_cost_function.h>

#include "cairn/factors/camera.h"
#include "cairn/factors/camera_rig.h"
#include "cairn/factors/pose_manifold.h"
#include "cairn/factors/reprojection_factors.h"
#include "common/jacobian_check.h"

namespace cairn::frontend {
namespace {

enum class Kind { kMono, kStereo, kDepth };

factors::CameraRig MakeRig() {
  const factors::Camera camera = factors::Camera::Create(factors::CameraModelType::kPinhole, 640,
                                                         480, {450, 450, 319.5, 239.5});
  factors::CameraRig rig;
  // body = IMU; the left camera 5 cm ahead of it, the right one 11 cm to its right.
  const factors::SE3d body_from_left(factors::SO3d::Exp(Eigen::Vector3d(0.01, -0.02, 0.0)),
                                     Eigen::Vector3d(0.05, 0.0, 0.0));
  rig.AddCamera("left", camera, body_from_left);
  rig.AddCamera("right", camera,
                body_from_left * factors::SE3d(factors::SO3d(), Eigen::Vector3d(0.11, 0, 0)));
  return rig;
}

struct Problem {
  std::vector<PoseObservation> observations;
  std::vector<bool> is_outlier;
  factors::SE3d world_from_body;
};

Problem MakeProblem(const factors::CameraRig& rig, Kind kind, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> xy(-3.0, 3.0), z(2.0, 10.0), u(0.0, 639.0), v(0.0, 479.0);
  std::normal_distribution<double> pixel(0.0, 1.0), metre(0.0, 0.01);
  Problem p;
  p.world_from_body = factors::SE3d(factors::SO3d::Exp(Eigen::Vector3d(0.3, -0.2, 0.1)),
                                    Eigen::Vector3d(1.0, -0.5, 0.3));
  const factors::SE3d left_from_world = (p.world_from_body * rig.body_from_cam(0)).Inverse();
  const factors::SE3d right_from_world = (p.world_from_body * rig.body_from_cam(1)).Inverse();
  while (p.observations.size() < 300) {
    const Eigen::Vector3d point_in_left(xy(rng), xy(rng), z(rng));
    const Eigen::Vector3d point = left_from_world.Inverse() * point_in_left;
    Eigen::Vector2d uv, uv_right;
    if (!rig.camera(0).Project(point_in_left, &uv) || !rig.camera(0).IsInImage(uv)) continue;
    if (!rig.camera(1).Project(right_from_world * point, &uv_right)) continue;
    PoseObservation o;
    o.point_in_world = point;
    o.uv = uv + Eigen::Vector2d(pixel(rng), pixel(rng));
    if (kind == Kind::kStereo) o.SetStereo(uv_right + Eigen::Vector2d(pixel(rng), pixel(rng)), 1);
    if (kind == Kind::kDepth) o.depth = point_in_left.z() + metre(rng);
    const bool outlier = p.observations.size() % 5 == 0;
    if (outlier) o.uv = Eigen::Vector2d(u(rng), v(rng));
    p.observations.push_back(o);
    p.is_outlier.push_back(outlier);
  }
  return p;
}

class PoseOptimizerTest : public ::testing::TestWithParam<Kind> {};

TEST_P(PoseOptimizerTest, RecoversThePoseAndClassifiesTheOutliers) {
  const factors::CameraRig rig = MakeRig();
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    const Problem p = MakeProblem(rig, GetParam(), seed);
    // Start 10 cm and ~3 degrees away.
    factors::SE3d pose =
        p.world_from_body * factors::SE3d(factors::SO3d::Exp(Eigen::Vector3d(0.03, 0.04, -0.02)),
                                          Eigen::Vector3d(0.06, -0.05, 0.06));
    std::vector<bool> inliers;
    const PoseOptimizerSummary summary =
        OptimizePose(rig, p.observations, PoseOptimizerOptions(), &pose, &inliers);
    ASSERT_TRUE(summary.success);
    EXPECT_EQ(summary.num_observations, 300);
    const factors::SE3d error = p.world_from_body.Inverse() * pose;
    EXPECT_LT(error.translation().norm(), 0.02);
    EXPECT_LT(error.rotation().Log().norm(), 0.002);
    int wrong = 0, missed = 0;
    for (std::size_t i = 0; i < inliers.size(); ++i) {
      if (p.is_outlier[i] && inliers[i]) ++wrong;
      if (!p.is_outlier[i] && !inliers[i]) ++missed;
    }
    EXPECT_EQ(wrong, 0);
    // chi2 at 95 %: about 5 % of the good ones fall outside.
    EXPECT_LT(missed, 30);
    EXPECT_EQ(summary.num_inliers, 300 - 60 - missed);
    EXPECT_GT(summary.iterations, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(AllKinds, PoseOptimizerTest,
                         ::testing::Values(Kind::kMono, Kind::kStereo, Kind::kDepth));

// The evaluator as a one-block cost function (the point is part of the observation), with the
// ambient Jacobian J_tangent * MinusJacobian(x) that Ceres' gradient checker expects.
class EvaluatorCost final : public ceres::CostFunction {
 public:
  EvaluatorCost(const factors::CameraRig& rig, const PoseObservation& o)
      : evaluator_(rig), observation_(o) {
    set_num_residuals(o.uv_right ? 4 : (o.depth ? 3 : 2));
    mutable_parameter_block_sizes()->push_back(7);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const factors::SE3d T = factors::SE3d::FromData(parameters[0]);
    internal::PoseResidual r;
    const bool want = jacobians != nullptr && jacobians[0] != nullptr;
    if (!evaluator_.Evaluate(observation_, T.rotation().Matrix().transpose(), T.translation(), &r,
                             want)) {
      return false;
    }
    for (int i = 0; i < r.rows; ++i) residuals[i] = r.residual(i);
    if (want) {
      Eigen::Matrix<double, 6, 7, Eigen::RowMajor> lift;
      factors::SE3Manifold().MinusJacobian(parameters[0], lift.data());
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>>(
          jacobians[0], r.rows, 7) = r.jacobian.topRows(r.rows) * lift;
    }
    return true;
  }

 private:
  const internal::PoseResidualEvaluator evaluator_;
  const PoseObservation observation_;
};

TEST_P(PoseOptimizerTest, ResidualsMatchTheFactorsAndPassTheGradientCheck) {
  const factors::CameraRig rig = MakeRig();
  const Problem p = MakeProblem(rig, GetParam(), 7);
  const factors::SE3Manifold manifold;
  const std::vector<double> pose = test::ToVector(p.world_from_body);
  for (int i = 1; i < 6; ++i) {  // good observations (i % 5 != 0)
    PoseObservation o = p.observations[i];
    // Non-unit sigmas, so that the whitening is compared too.
    o.sigma = 0.5 + 0.3 * i;
    o.depth_sigma = 0.005 * i;
    const factors::ModelIntrinsics<factors::PinholeModel> k =
        Eigen::Map<const factors::ModelIntrinsics<factors::PinholeModel>>(
            rig.camera(0).params().data());
    std::unique_ptr<ceres::CostFunction> factor;
    if (GetParam() == Kind::kStereo) {
      factor = factors::MakeStereoReprojectionFactor<factors::PinholeModel>(
          k, rig.body_from_cam(0), k, rig.body_from_cam(1), o.uv, *o.uv_right, o.sigma);
    } else if (GetParam() == Kind::kDepth) {
      factor = factors::MakeDepthReprojectionFactor<factors::PinholeModel>(
          k, rig.body_from_cam(0), o.uv, *o.depth, o.sigma, o.depth_sigma);
    } else {
      factor = factors::MakeMonoReprojectionFactor<factors::PinholeModel>(k, rig.body_from_cam(0),
                                                                          o.uv, o.sigma);
    }
    const test::ParameterBlocks blocks = {
        pose, {o.point_in_world.x(), o.point_in_world.y(), o.point_in_world.z()}};
    Eigen::VectorXd expected;
    std::vector<Eigen::MatrixXd> expected_jacobians;
    ASSERT_TRUE(test::EvaluateTangent(*factor, {&manifold, nullptr}, blocks, &expected,
                                      &expected_jacobians));
    const EvaluatorCost cost(rig, o);
    Eigen::VectorXd actual;
    std::vector<Eigen::MatrixXd> actual_jacobians;
    ASSERT_TRUE(test::EvaluateTangent(cost, {&manifold}, {pose}, &actual, &actual_jacobians));
    EXPECT_LT((actual - expected).norm(), 1e-9 * (1.0 + expected.norm()));
    EXPECT_LT((actual_jacobians[0] - expected_jacobians[0]).norm(),
              1e-8 * (1.0 + expected_jacobians[0].norm()));
    const std::vector<const ceres::Manifold*> manifolds = {&manifold};
    const test::ParameterBlocks pose_only = {pose};
    EXPECT_GRADIENT_CHECK(cost, manifolds, pose_only, 1e-6);
  }
}

TEST(PoseOptimizer, EmptyAndBadInput) {
  const factors::CameraRig rig = MakeRig();
  factors::SE3d pose;
  std::vector<bool> inliers;
  EXPECT_FALSE(OptimizePose(rig, {}, PoseOptimizerOptions(), &pose, &inliers).success);
  PoseObservation bad;
  bad.camera_index = 5;
  EXPECT_THROW(OptimizePose(rig, {bad}, PoseOptimizerOptions(), &pose, &inliers),
               std::invalid_argument);
  PoseOptimizerOptions options;
  options.rounds = 0;
  EXPECT_THROW(OptimizePose(rig, {}, options, &pose, &inliers), std::invalid_argument);
  options = PoseOptimizerOptions();
  options.solver.max_iterations = 0;
  EXPECT_THROW(OptimizePose(rig, {}, options, &pose, &inliers), std::invalid_argument);
}

// The shared solver options drive the hand-written LM: the iteration cap per round and the loss.
TEST(PoseOptimizer, FollowsTheSharedSolverOptions) {
  const factors::CameraRig rig = MakeRig();
  const Problem p = MakeProblem(rig, Kind::kStereo, 4);
  const factors::SE3d start =
      p.world_from_body * factors::SE3d(factors::SO3d::Exp(Eigen::Vector3d(0.01, 0.02, -0.01)),
                                        Eigen::Vector3d(0.03, -0.02, 0.02));
  std::vector<bool> inliers;
  PoseOptimizerOptions capped;
  capped.solver.max_iterations = 1;
  factors::SE3d pose = start;
  const PoseOptimizerSummary one = OptimizePose(rig, p.observations, capped, &pose, &inliers);
  EXPECT_LE(one.iterations, capped.rounds);
  for (factors::RobustLoss loss : {factors::RobustLoss::kCauchy, factors::RobustLoss::kHuber}) {
    SCOPED_TRACE(factors::ToString(loss));
    PoseOptimizerOptions options;
    options.solver.loss = loss;
    pose = start;
    const PoseOptimizerSummary s = OptimizePose(rig, p.observations, options, &pose, &inliers);
    ASSERT_TRUE(s.success);
    EXPECT_LT((p.world_from_body.Inverse() * pose).translation().norm(), 0.02);
    int wrong = 0;
    for (std::size_t i = 0; i < inliers.size(); ++i) wrong += p.is_outlier[i] && inliers[i];
    EXPECT_EQ(wrong, 0);
  }
  // Without any robust loss the 20 % outliers of the first round pull the pose further away than
  // Huber's first round does: the loss choice reaches the solver.
  PoseOptimizerOptions no_loss, huber;
  no_loss.rounds = huber.rounds = 1;
  no_loss.rounds_without_loss = huber.rounds_without_loss = 0;
  no_loss.solver.loss = factors::RobustLoss::kNone;
  factors::SE3d pose_none = start, pose_huber = start;
  OptimizePose(rig, p.observations, no_loss, &pose_none, &inliers);
  OptimizePose(rig, p.observations, huber, &pose_huber, &inliers);
  EXPECT_GT((p.world_from_body.Inverse() * pose_none).translation().norm(),
            (p.world_from_body.Inverse() * pose_huber).translation().norm());
}

}  // namespace
}  // namespace cairn::frontend
