#include "cairn/factors/marginalization_prior_factor.h"

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "cairn/factors/pose_manifold.h"
#include "cairn/factors/pose_prior_factor.h"
#include "cairn/factors/relative_pose_factors.h"
#include "common/jacobian_check.h"
#include "factors/pose_factor_test_utils.h"

namespace cairn::factors {
namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr int kNumRandomStates = 120;
constexpr double kGradientPrecision = 1e-6;
constexpr double kAgreeTolerance = 1e-9;

using pose_test::Residuals;

std::vector<double> ToStd(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

Eigen::MatrixXd RandomSpd(std::mt19937& rng, int n) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd A(n + 2, n);
  for (int i = 0; i < A.rows(); ++i)
    for (int j = 0; j < A.cols(); ++j) A(i, j) = normal(rng);
  return A.transpose() * A + 0.1 * Eigen::MatrixXd::Identity(n, n);
}

Eigen::VectorXd RandomVector(std::mt19937& rng, int n) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = normal(rng);
  return v;
}

// ---- Construction
// --------------------------------------------------------------------------------

TEST(MarginalizationPrior, NominalValuesByHand) {
  // H = diag(4, 9), b = [2, 3]: J = diag(2, 3) and r0 = [1, 1] up to the order and signs of the
  // rows. At x0 + [1, 1]: r = [3, 4] (up to order and sign), cost 12.5.
  Eigen::MatrixXd H = Eigen::Vector2d(4, 9).asDiagonal();
  const Eigen::Vector2d b(2, 3);
  const Eigen::Vector2d x0(0.5, -1.0);
  const MarginalizationPrior prior =
      MarginalizationPrior::FromInformation(H, b, {MarginalizationBlock::Euclidean(x0)});
  ASSERT_EQ(prior.J.rows(), 2);
  EXPECT_TRUE((prior.J.transpose() * prior.J).isApprox(H, 1e-12));
  EXPECT_TRUE((prior.J.transpose() * prior.r0).isApprox(b, 1e-12));
  EXPECT_NEAR(prior.r0.squaredNorm(), 2.0, 1e-12);  // b^T H^-1 b
  const MarginalizationPriorCostFunction analytic(prior);
  const auto autodiff = MarginalizationPriorFactor::Create(prior);
  const std::vector<double> x = {1.5, 0.0};
  for (const ceres::CostFunction* cost :
       {static_cast<const ceres::CostFunction*>(&analytic),
        static_cast<const ceres::CostFunction*>(autodiff.get())}) {
    const Eigen::VectorXd r = Residuals(*cost, {x});
    EXPECT_NEAR(0.5 * r.squaredNorm(), 12.5, 1e-12);
    EXPECT_NEAR(r.cwiseAbs().minCoeff(), 3.0, 1e-12);
    EXPECT_NEAR(r.cwiseAbs().maxCoeff(), 4.0, 1e-12);
    EXPECT_TRUE(Residuals(*cost, {ToStd(x0)}).isApprox(prior.r0, 1e-15));
  }
}

TEST(MarginalizationPrior, RankDeficientInformationDropsDirections) {
  std::mt19937 rng(55);
  Eigen::MatrixXd A(3, 5);
  for (int i = 0; i < 3; ++i) A.row(i) = RandomVector(rng, 5).transpose();
  const Eigen::MatrixXd H = A.transpose() * A;                     // rank 3
  const Eigen::VectorXd b = A.transpose() * RandomVector(rng, 3);  // in range(H)
  const MarginalizationPrior prior = MarginalizationPrior::FromInformation(
      H, b, {MarginalizationBlock::Euclidean(Eigen::VectorXd::Zero(5))});
  EXPECT_EQ(prior.J.rows(), 3);
  EXPECT_TRUE((prior.J.transpose() * prior.J).isApprox(H, 1e-10));
  EXPECT_TRUE((prior.J.transpose() * prior.r0).isApprox(b, 1e-10));
}

// ---- Jacobians on mixed blocks
// -------------------------------------------------------------------

TEST(MarginalizationPrior, GradientCheckAndAutodiffAgreeOnMixedBlocks) {
  const SE3Manifold se3;
  const Sim3Manifold sim3;
  const std::vector<const ceres::Manifold*> manifolds = {&se3, &sim3, nullptr};
  std::mt19937 rng(606);
  for (int trial = 0; trial < kNumRandomStates; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 606, trial " << trial);
    const SE3d T0 = test::RandomPose(rng);
    const Sim3d S0 = pose_test::RandomSim3(rng);
    const Eigen::VectorXd e0 = RandomVector(rng, 3);
    const int n = 6 + 7 + 3;
    const Eigen::MatrixXd H = RandomSpd(rng, n);
    const Eigen::VectorXd b = RandomVector(rng, n);
    const MarginalizationPrior prior = MarginalizationPrior::FromInformation(
        H, b,
        {MarginalizationBlock::SE3Pose(T0), MarginalizationBlock::Sim3Pose(S0),
         MarginalizationBlock::Euclidean(e0)});
    ASSERT_EQ(prior.J.rows(), n);
    EXPECT_TRUE((prior.J.transpose() * prior.J).isApprox(H, 1e-10));
    EXPECT_TRUE((prior.J.transpose() * prior.r0).isApprox(b, 1e-10));

    // States from the linearisation point itself (exact trials) to 1.5 rad away from it.
    const bool exact = pose_test::IsExactTrial(trial);
    const double offset = exact ? 0.0 : 1.0;
    const SE3d T(T0.rotation() * pose_test::RandomErrorRotation(rng, trial),
                 T0.translation() + test::RandomVector3(rng, offset));
    const Sim3d S(S0.rotation() * pose_test::RandomErrorRotation(rng, trial),
                  S0.translation() + test::RandomVector3(rng, offset),
                  exact ? S0.scale() : pose_test::RandomScale(rng));
    const Eigen::VectorXd e = e0 + offset * RandomVector(rng, 3);
    const test::ParameterBlocks params = {test::ToVector(T), test::ToVector(S), ToStd(e)};
    const MarginalizationPriorCostFunction analytic(prior);
    const auto autodiff = MarginalizationPriorFactor::Create(prior);
    EXPECT_GRADIENT_CHECK(analytic, manifolds, params, kGradientPrecision);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, manifolds, params, kAgreeTolerance);
    if (exact) {
      // At x0: r = r0 and the tangent Jacobian is J itself.
      Eigen::VectorXd r;
      std::vector<Eigen::MatrixXd> J;
      ASSERT_TRUE(test::EvaluateTangent(analytic, manifolds, params, &r, &J));
      EXPECT_LT((r - prior.r0).norm(), 1e-12);
      EXPECT_LT((J[0] - prior.J.leftCols(6)).norm(), 1e-10);
      EXPECT_LT((J[1] - prior.J.middleCols(6, 7)).norm(), 1e-10);
      EXPECT_LT((J[2] - prior.J.rightCols(3)).norm(), 1e-12);
    }
  }
}

// ---- Bad input
// -----------------------------------------------------------------------------------

TEST(MarginalizationPrior, BadInputThrows) {
  const auto euclid2 = [] { return MarginalizationBlock::Euclidean(Eigen::Vector2d(0, 0)); };
  const Eigen::MatrixXd I2 = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::VectorXd b2 = Eigen::VectorXd::Zero(2);
  using MP = MarginalizationPrior;
  // Sizes.
  EXPECT_THROW(MP::FromInformation(Eigen::MatrixXd::Identity(3, 3), b2, {euclid2()}),
               std::invalid_argument);
  EXPECT_THROW(MP::FromInformation(I2, Eigen::VectorXd::Zero(3), {euclid2()}),
               std::invalid_argument);
  EXPECT_THROW(MP::FromInformation(Eigen::MatrixXd::Identity(2, 3), b2, {euclid2()}),
               std::invalid_argument);
  EXPECT_THROW(MP::FromInformation(I2, b2, {}), std::invalid_argument);
  // Not symmetric, indefinite, no information, not finite.
  Eigen::MatrixXd asym = I2;
  asym(0, 1) = 0.5;
  EXPECT_THROW(MP::FromInformation(asym, b2, {euclid2()}), std::invalid_argument);
  Eigen::MatrixXd indefinite = I2;
  indefinite(1, 1) = -0.5;
  EXPECT_THROW(MP::FromInformation(indefinite, b2, {euclid2()}), std::invalid_argument);
  EXPECT_THROW(MP::FromInformation(Eigen::MatrixXd::Zero(2, 2), b2, {euclid2()}),
               std::invalid_argument);
  Eigen::MatrixXd nan = I2;
  nan(0, 0) = std::nan("");
  EXPECT_THROW(MP::FromInformation(nan, b2, {euclid2()}), std::invalid_argument);
  // Malformed blocks.
  MarginalizationBlock bad_se3 = MarginalizationBlock::SE3Pose(SE3d());
  bad_se3.linearization_point.resize(6);
  EXPECT_THROW(
      MP::FromInformation(Eigen::MatrixXd::Identity(6, 6), Eigen::VectorXd::Zero(6), {bad_se3}),
      std::invalid_argument);
  EXPECT_THROW(MarginalizationBlock::Sim3Pose(Sim3d(SO3d(), Eigen::Vector3d::Zero(), -2.0)),
               std::invalid_argument);
  // Inconsistent J / r0 handed to the cost functions directly.
  MarginalizationPrior prior = MP::FromInformation(I2, b2, {euclid2()});
  prior.r0.resize(1);
  EXPECT_THROW(MarginalizationPriorCostFunction{prior}, std::invalid_argument);
  EXPECT_THROW(MarginalizationPriorFactor{prior}, std::invalid_argument);
  // Options and Schur complement arguments.
  MarginalizationOptions options;
  options.relative_eigenvalue_threshold = -1.0;
  EXPECT_THROW(MP::FromInformation(I2, b2, {euclid2()}, options), std::invalid_argument);
  Eigen::MatrixXd Hk;
  Eigen::VectorXd bk;
  EXPECT_THROW(SchurComplement(I2, b2, {2}, &Hk, &bk), std::invalid_argument);
  EXPECT_THROW(SchurComplement(I2, b2, {0, 0}, &Hk, &bk), std::invalid_argument);
  EXPECT_THROW(SchurComplement(I2, b2, {0, 1}, &Hk, &bk), std::invalid_argument);
  EXPECT_THROW(SchurComplement(I2, Eigen::VectorXd::Zero(1), {0}, &Hk, &bk), std::invalid_argument);
}

// ---- Marginalisation reproduces the batch solution
// -----------------------------------------------

// r = sum_k A_k x_k - z over Euclidean blocks: a linear factor with unit weight.
class LinearFactor final : public ceres::CostFunction {
 public:
  LinearFactor(std::vector<Eigen::MatrixXd> A, Eigen::VectorXd z)
      : A_(std::move(A)), z_(std::move(z)) {
    set_num_residuals(static_cast<int>(z_.size()));
    for (const auto& a : A_) mutable_parameter_block_sizes()->push_back(static_cast<int>(a.cols()));
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, num_residuals());
    r = -z_;
    for (size_t k = 0; k < A_.size(); ++k) {
      r += A_[k] * Eigen::Map<const Eigen::VectorXd>(parameters[k], A_[k].cols());
      if (jacobians != nullptr && jacobians[k] != nullptr) {
        Eigen::Map<RowMajorMatrix>(jacobians[k], A_[k].rows(), A_[k].cols()) = A_[k];
      }
    }
    return true;
  }

 private:
  const std::vector<Eigen::MatrixXd> A_;
  const Eigen::VectorXd z_;
};

ceres::Solver::Options TightOptions() {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  options.max_num_iterations = 50;
  return options;
}

// Accumulates H += J^T J, b += J^T r of `cost` over the stacked variables; `columns[k]` is the
// first column of block k of the factor and `manifolds[k]` its manifold (Jacobians in tangent
// space).
void Accumulate(const ceres::CostFunction& cost, const test::ParameterBlocks& params,
                const std::vector<const ceres::Manifold*>& manifolds,
                const std::vector<int>& columns, Eigen::MatrixXd* H, Eigen::VectorXd* b) {
  Eigen::VectorXd r;
  std::vector<Eigen::MatrixXd> J;
  ASSERT_TRUE(test::EvaluateTangent(cost, manifolds, params, &r, &J));
  Eigen::MatrixXd J_full = Eigen::MatrixXd::Zero(r.size(), H->cols());
  for (size_t k = 0; k < J.size(); ++k) J_full.middleCols(columns[k], J[k].cols()) = J[k];
  *H += J_full.transpose() * J_full;
  *b += J_full.transpose() * r;
}

TEST(MarginalizationPrior, LinearGaussianMarginalisationMatchesBatchSolution) {
  // Three 2-D states x0, x1, x2: a prior on x0, odometry x0-x1, x1-x2 and a loop x0-x2, all
  // linear with general (non-diagonal) matrices. Marginalising x0 (Schur complement) and solving
  // for x1, x2 with the prior gives exactly the batch solution, from any linearisation point.
  std::mt19937 rng(77);
  const auto M = [&rng] {
    Eigen::MatrixXd m = Eigen::MatrixXd::Identity(2, 2) + 0.3 * RandomSpd(rng, 2);
    m(0, 1) += 0.2;
    return m;
  };
  const auto z = [&rng] { return RandomVector(rng, 2); };
  const Eigen::MatrixXd P0 = M(), A01 = M(), A12 = M(), A02 = M();
  const LinearFactor prior0({P0}, z());
  const LinearFactor odom01({-A01, A01}, z());
  const LinearFactor odom12({-A12, A12}, z());
  const LinearFactor loop02({-A02, A02}, z());

  // Batch.
  std::vector<double> x0 = {0, 0}, x1 = {0, 0}, x2 = {0, 0};
  {
    ceres::Problem::Options problem_options;
    problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    problem.AddResidualBlock(const_cast<LinearFactor*>(&prior0), nullptr, x0.data());
    problem.AddResidualBlock(const_cast<LinearFactor*>(&odom01), nullptr, x0.data(), x1.data());
    problem.AddResidualBlock(const_cast<LinearFactor*>(&odom12), nullptr, x1.data(), x2.data());
    problem.AddResidualBlock(const_cast<LinearFactor*>(&loop02), nullptr, x0.data(), x2.data());
    ceres::Solver::Summary summary;
    ceres::Solve(TightOptions(), &problem, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  }

  for (int trial = 0; trial < 3; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 77, linearisation point " << trial);
    // Linearise the factors touching x0 at a random point, variables [x0, x1, x2].
    const test::ParameterBlocks lin = {ToStd(RandomVector(rng, 2)), ToStd(RandomVector(rng, 2)),
                                       ToStd(RandomVector(rng, 2))};
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(6, 6);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(6);
    Accumulate(prior0, {lin[0]}, {}, {0}, &H, &b);
    Accumulate(odom01, {lin[0], lin[1]}, {}, {0, 2}, &H, &b);
    Accumulate(loop02, {lin[0], lin[2]}, {}, {0, 4}, &H, &b);
    Eigen::MatrixXd H_kept;
    Eigen::VectorXd b_kept;
    SchurComplement(H, b, {0, 1}, &H_kept, &b_kept);
    ASSERT_EQ(H_kept.rows(), 4);
    const MarginalizationPrior marginal = MarginalizationPrior::FromInformation(
        H_kept, b_kept,
        {MarginalizationBlock::Euclidean(Eigen::Vector2d(lin[1][0], lin[1][1])),
         MarginalizationBlock::Euclidean(Eigen::Vector2d(lin[2][0], lin[2][1]))});

    std::vector<double> y1 = {5, -5}, y2 = {-3, 2};
    ceres::Problem::Options problem_options;
    problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    MarginalizationPriorCostFunction prior_cost(marginal);
    problem.AddResidualBlock(&prior_cost, nullptr, y1.data(), y2.data());
    problem.AddResidualBlock(const_cast<LinearFactor*>(&odom12), nullptr, y1.data(), y2.data());
    ceres::Solver::Summary summary;
    ceres::Solve(TightOptions(), &problem, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(y1[i], x1[i], 1e-8);
      EXPECT_NEAR(y2[i], x2[i], 1e-8);
    }
  }
}

TEST(MarginalizationPrior, PoseGraphOptimumIsStationaryAfterMarginalisation) {
  // SE(3) pose graph: prior on T0, relative factors 0-1, 1-2, 0-2. At the batch optimum x*,
  // marginalising T0 with tangent-space Jacobians (SE3Manifold) at x* leaves x* as the optimum of
  // the reduced problem (prior + 1-2): checks that the SE(3) chart matches the manifold's tangent.
  std::mt19937 rng(88);
  const SE3d P = test::RandomPose(rng);
  const SE3d Z01 = test::RandomPose(rng, 1.0), Z12 = test::RandomPose(rng, 1.0);
  const SE3d Z02 =
      Z01 * Z12 *
      SE3d::Exp((Eigen::Matrix<double, 6, 1>() << 0.1, -0.1, 0.05, 0.02, -0.03, 0.04).finished());
  const SE3PriorCostFunction prior0(P);
  const RelativeSE3CostFunction f01(Z01), f12(Z12), f02(Z02);
  std::vector<double> x0 = test::ToVector(P), x1 = test::ToVector(P * Z01),
                      x2 = test::ToVector(P * Z01 * Z12);
  const SE3Manifold manifold;
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  {
    ceres::Problem problem(problem_options);
    problem.AddResidualBlock(const_cast<SE3PriorCostFunction*>(&prior0), nullptr, x0.data());
    problem.AddResidualBlock(const_cast<RelativeSE3CostFunction*>(&f01), nullptr, x0.data(),
                             x1.data());
    problem.AddResidualBlock(const_cast<RelativeSE3CostFunction*>(&f12), nullptr, x1.data(),
                             x2.data());
    problem.AddResidualBlock(const_cast<RelativeSE3CostFunction*>(&f02), nullptr, x0.data(),
                             x2.data());
    for (double* x : {x0.data(), x1.data(), x2.data()})
      problem.SetManifold(x, const_cast<SE3Manifold*>(&manifold));
    ceres::Solver::Summary summary;
    ceres::Solve(TightOptions(), &problem, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(18, 18);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(18);
  Accumulate(prior0, {x0}, {&manifold}, {0}, &H, &b);
  Accumulate(f01, {x0, x1}, {&manifold, &manifold}, {0, 6}, &H, &b);
  Accumulate(f02, {x0, x2}, {&manifold, &manifold}, {0, 12}, &H, &b);
  Eigen::MatrixXd H_kept;
  Eigen::VectorXd b_kept;
  SchurComplement(H, b, {0, 1, 2, 3, 4, 5}, &H_kept, &b_kept);
  const MarginalizationPrior marginal = MarginalizationPrior::FromInformation(
      H_kept, b_kept,
      {MarginalizationBlock::SE3Pose(SE3d::FromData(x1.data())),
       MarginalizationBlock::SE3Pose(SE3d::FromData(x2.data()))});
  MarginalizationPriorCostFunction prior_cost(marginal);
  // Start away from the optimum.
  std::vector<double> y1(7), y2(7);
  Eigen::Matrix<double, 6, 1> d1, d2;
  d1 << 0.2, -0.1, 0.3, 0.1, 0.2, -0.1;
  d2 << -0.3, 0.2, 0.1, -0.2, 0.1, 0.15;
  manifold.Plus(x1.data(), d1.data(), y1.data());
  manifold.Plus(x2.data(), d2.data(), y2.data());
  ceres::Problem problem(problem_options);
  problem.AddResidualBlock(&prior_cost, nullptr, y1.data(), y2.data());
  problem.AddResidualBlock(const_cast<RelativeSE3CostFunction*>(&f12), nullptr, y1.data(),
                           y2.data());
  for (double* y : {y1.data(), y2.data()})
    problem.SetManifold(y, const_cast<SE3Manifold*>(&manifold));
  ceres::Solver::Summary summary;
  ceres::Solve(TightOptions(), &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  Eigen::Matrix<double, 6, 1> e1, e2;
  manifold.Minus(y1.data(), x1.data(), e1.data());
  manifold.Minus(y2.data(), x2.data(), e2.data());
  EXPECT_LT(e1.norm(), 1e-6) << e1.transpose();
  EXPECT_LT(e2.norm(), 1e-6) << e2.transpose();
}

}  // namespace
}  // namespace cairn::factors
