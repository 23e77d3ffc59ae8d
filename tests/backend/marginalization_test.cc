// backend::LinearizeAndMarginalize against the batch Schur complement: the prior's information
// J^T J and gradient J^T r0 must equal H_kk - H_km H_mm^-1 H_mk and b_k - H_km H_mm^-1 b_m of the
// full Gauss-Newton system J^T J, J^T r that Ceres evaluates for the same residuals (in the
// tangent spaces of the manifolds), on the problems of the smoother: SE(3) poses observing
// landmarks (mono reprojection), and keyframe states (pose, velocity, bias) with IMU factors.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>
#include <string>
#include <vector>

#include <ceres/ceres.h>

#include <Eigen/Dense>

#include "cairn/backend/marginalization.h"
#include "cairn/factors/imu_factor.h"
#include "cairn/factors/pose_manifold.h"
#include "cairn/factors/reprojection_factors.h"
#include "cairn/factors/sqrt_information.h"

namespace cairn::backend {
namespace {

using factors::SE3d;
using factors::SO3d;
using MonoCost = factors::DiagonalSqrtInformationWeighted<
    factors::MonoReprojectionCostFunction<factors::PinholeModel>, 2, 7, 3>;

constexpr double kSigmaPx = 0.7;

// The batch system over `blocks` (tangent coordinates, in that order) of `residuals`, with the
// blocks in `marginalized` (a suffix of `blocks`, `num_marginalized` coordinates) removed by a
// dense Schur complement.
void BatchSchurComplement(ceres::Problem* problem,
                          const std::vector<ceres::ResidualBlockId>& residuals,
                          const std::vector<double*>& blocks, int num_marginalized,
                          Eigen::MatrixXd* H_kept, Eigen::VectorXd* b_kept) {
  ceres::Problem::EvaluateOptions options;
  options.residual_blocks = residuals;
  options.parameter_blocks = blocks;
  std::vector<double> r;
  ceres::CRSMatrix crs;
  ASSERT_TRUE(problem->Evaluate(options, nullptr, &r, nullptr, &crs));
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int row = 0; row < crs.num_rows; ++row) {
    for (int i = crs.rows[row]; i < crs.rows[row + 1]; ++i) J(row, crs.cols[i]) = crs.values[i];
  }
  const Eigen::VectorXd rv = Eigen::Map<const Eigen::VectorXd>(r.data(), r.size());
  const Eigen::MatrixXd H = J.transpose() * J;
  const Eigen::VectorXd b = J.transpose() * rv;
  const int k = crs.num_cols - num_marginalized, m = num_marginalized;
  const Eigen::MatrixXd H_mm_inv = H.bottomRightCorner(m, m).inverse();
  *H_kept = H.topLeftCorner(k, k) - H.topRightCorner(k, m) * H_mm_inv * H.bottomLeftCorner(m, k);
  *b_kept = b.head(k) - H.topRightCorner(k, m) * H_mm_inv * b.tail(m);
}

void ExpectPriorEquals(const MarginalizationResult& result, const Eigen::MatrixXd& H_batch,
                       const Eigen::VectorXd& b_batch) {
  const Eigen::MatrixXd H_prior = result.prior.J.transpose() * result.prior.J;
  const Eigen::VectorXd b_prior = result.prior.J.transpose() * result.prior.r0;
  ASSERT_EQ(H_prior.rows(), H_batch.rows());
  const double scale = H_batch.cwiseAbs().maxCoeff();
  EXPECT_LT((H_prior - H_batch).cwiseAbs().maxCoeff(), 1e-9 * scale);
  EXPECT_LT((b_prior - b_batch).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, b_batch.norm()));
  // Not trivially zero: the prior carries information and a gradient.
  EXPECT_GT(scale, 1.0);
  EXPECT_GT(b_batch.norm(), 1e-3);
}

const Eigen::Vector4d kPinhole(460.0, 460.0, 376.0, 240.0);

// `pose` moved by a seeded random tangent step of scale `sigma`.
SE3d Perturbed(const SE3d& pose, double sigma, std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, sigma);
  Eigen::Matrix<double, 6, 1> xi;
  for (int i = 0; i < 6; ++i) xi(i) = n(*rng);
  return pose * SE3d::Exp(xi);
}

// Mono observation of `point` from `pose` with pixel noise, whitened by 1 / kSigmaPx.
ceres::ResidualBlockId AddObservation(ceres::Problem* problem, std::array<double, 7>* pose,
                                      Eigen::Vector3d* point, const SE3d& true_pose,
                                      const Eigen::Vector3d& true_point, std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, kSigmaPx);
  const Eigen::Vector3d p_c = true_pose.Inverse() * true_point;
  Eigen::Vector2d uv(kPinhole(0) * p_c.x() / p_c.z() + kPinhole(2),
                     kPinhole(1) * p_c.y() / p_c.z() + kPinhole(3));
  for (int i = 0; i < 2; ++i) uv(i) += n(*rng);
  return problem->AddResidualBlock(
      new MonoCost(Eigen::Vector2d::Constant(1.0 / kSigmaPx), kPinhole, SE3d(), uv), nullptr,
      pose->data(), point->data());
}

// Poses 0..3 (pose 0 constant: the gauge) observe 30 landmarks. Marginalised: pose 1 and landmarks
// 0..14; kept: poses 2, 3 and landmarks 15..29, which pose 1 also observes, so the prior spans
// poses AND landmarks (the information a keyframe's tracked landmarks would carry).
TEST(MarginalizationSchurTest, PriorInformationEqualsBatchSchurComplement) {
  for (unsigned seed = 0; seed < 3; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    constexpr int kPoses = 4, kLandmarks = 30;
    std::vector<SE3d> true_poses;
    std::vector<std::array<double, 7>> poses(kPoses);
    for (int i = 0; i < kPoses; ++i) {
      true_poses.emplace_back(SO3d::Exp(0.05 * Eigen::Vector3d(n(rng), n(rng), n(rng))),
                              Eigen::Vector3d(0.3 * i, 0.05 * n(rng), 0.05 * n(rng)));
      // The estimate (linearisation point): off the truth.
      Perturbed(true_poses[i], 0.01, &rng).ToData(poses[i].data());
    }
    std::vector<Eigen::Vector3d> true_points, points;
    for (int j = 0; j < kLandmarks; ++j) {
      true_points.emplace_back(2.0 * u(rng), 1.5 * u(rng), 4.0 + 2.0 * u(rng));
      points.emplace_back(true_points[j] + 0.02 * Eigen::Vector3d(n(rng), n(rng), n(rng)));
    }
    factors::SE3Manifold manifold;
    ceres::Problem::Options problem_options;
    problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    std::vector<ceres::ResidualBlockId> residuals;  // the ones touching marginalised blocks
    for (int j = 0; j < kLandmarks; ++j) {
      for (int i = 0; i < kPoses; ++i) {
        const ceres::ResidualBlockId id =
            AddObservation(&problem, &poses[i], &points[j], true_poses[i], true_points[j], &rng);
        if (j < 15 || i == 1) residuals.push_back(id);
      }
    }
    for (auto& pose : poses) problem.SetManifold(pose.data(), &manifold);
    problem.SetParameterBlockConstant(poses[0].data());

    std::vector<double*> eliminate_first;
    eliminate_first.reserve(15);
    for (int j = 0; j < 15; ++j) eliminate_first.push_back(points[j].data());
    MarginalizationResult result;
    ASSERT_TRUE(
        LinearizeAndMarginalize(&problem, residuals, eliminate_first, {poses[1].data()}, &result));
    ASSERT_EQ(result.kept_blocks.size(), 2u + 15u);
    std::vector<double*> blocks = result.kept_blocks;
    blocks.push_back(poses[1].data());
    blocks.insert(blocks.end(), eliminate_first.begin(), eliminate_first.end());
    Eigen::MatrixXd H;
    Eigen::VectorXd b;
    BatchSchurComplement(&problem, residuals, blocks, 6 + 3 * 15, &H, &b);
    ExpectPriorEquals(result, H, b);
  }
}

// Keyframes 0..2 with pose, velocity and bias, IMU factors 0 -> 1 -> 2 (constant rates over
// 0.2 s at 200 Hz) and 12 landmarks seen by all three. Marginalised: keyframe 0's pose, velocity
// and bias and every landmark; kept: keyframe 1's state and keyframe 2's pose (the prior over IMU
// states that the smoother's kMarginalize policy leaves).
TEST(MarginalizationSchurTest, ImuStatesMarginaliseToTheBatchSchurComplement) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto random3 = [&](double sigma) {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v(i) = sigma * n(rng);
    return v;
  };
  const Eigen::Vector3d gravity = factors::DefaultGravity();
  const Eigen::Vector3d gyro(0.2, -0.1, 0.3), accel(0.5, 0.2, 9.9);
  factors::ImuBias true_bias;
  true_bias.gyro = Eigen::Vector3d(2e-3, -1e-3, 5e-4);
  true_bias.accel = Eigen::Vector3d(0.05, -0.02, 0.03);
  std::vector<factors::ImuPreintegration> preintegrations;
  for (int k = 0; k < 2; ++k) {
    factors::ImuPreintegration p;  // linearised at zero bias
    for (int i = 0; i < 40; ++i) {
      p.Integrate(0.2 * k + 0.005 * i, 0.2 * k + 0.005 * (i + 1), gyro + true_bias.gyro,
                  accel + true_bias.accel);
    }
    preintegrations.push_back(std::move(p));
  }
  // True states by prediction, estimates perturbed from them.
  std::vector<factors::NavState> truth(3);
  truth[0].world_from_body =
      SE3d(SO3d::Exp(Eigen::Vector3d(0.1, -0.2, 0.3)), Eigen::Vector3d(1, 2, 0.5));
  truth[0].velocity = Eigen::Vector3d(0.5, -0.3, 0.1);
  for (int k = 0; k < 2; ++k)
    truth[k + 1] = preintegrations[k].Predict(truth[k], true_bias, gravity);
  std::vector<std::array<double, 7>> poses(3);
  std::vector<Eigen::Vector3d> velocities(3);
  std::vector<Eigen::Matrix<double, 6, 1>> biases(3);
  for (int k = 0; k < 3; ++k) {
    Perturbed(truth[k].world_from_body, 0.01, &rng).ToData(poses[k].data());
    velocities[k] = truth[k].velocity + random3(0.02);
    biases[k] << true_bias.gyro + random3(1e-3), true_bias.accel + random3(0.02);
  }
  factors::SE3Manifold manifold;
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  std::vector<ceres::ResidualBlockId> residuals;
  for (int k = 0; k < 2; ++k) {
    const ceres::ResidualBlockId id = problem.AddResidualBlock(
        factors::MakeImuFactor(preintegrations[k], gravity).release(), nullptr, poses[k].data(),
        velocities[k].data(), biases[k].data(), poses[k + 1].data(), velocities[k + 1].data(),
        biases[k + 1].data());
    if (k == 0) residuals.push_back(id);
  }
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> true_points;
  for (int j = 0; j < 12; ++j) {
    true_points.push_back(truth[0].world_from_body *
                          Eigen::Vector3d(2.0 * u(rng), 1.5 * u(rng), 5.0));
    points.emplace_back(true_points[j] + random3(0.02));
  }
  for (int j = 0; j < 12; ++j) {
    for (int k = 0; k < 3; ++k) {
      residuals.push_back(AddObservation(&problem, &poses[k], &points[j], truth[k].world_from_body,
                                         true_points[j], &rng));
    }
  }
  for (auto& pose : poses) problem.SetManifold(pose.data(), &manifold);

  std::vector<double*> eliminate_first;
  eliminate_first.reserve(points.size());
  for (auto& p : points) eliminate_first.push_back(p.data());
  const std::vector<double*> marginalized = {poses[0].data(), velocities[0].data(),
                                             biases[0].data()};
  MarginalizationResult result;
  ASSERT_TRUE(LinearizeAndMarginalize(&problem, residuals, eliminate_first, marginalized, &result));
  // Keyframe 2's velocity and bias are only in the IMU factor 1 -> 2, which stays.
  const std::vector<double*> kept = {poses[1].data(), velocities[1].data(), biases[1].data(),
                                     poses[2].data()};
  ASSERT_EQ(result.kept_blocks.size(), kept.size());
  for (double* x : kept) {
    EXPECT_NE(std::find(result.kept_blocks.begin(), result.kept_blocks.end(), x),
              result.kept_blocks.end());
  }
  std::vector<double*> blocks = result.kept_blocks;
  blocks.insert(blocks.end(), marginalized.begin(), marginalized.end());
  blocks.insert(blocks.end(), eliminate_first.begin(), eliminate_first.end());
  Eigen::MatrixXd H;
  Eigen::VectorXd b;
  BatchSchurComplement(&problem, residuals, blocks, 15 + 3 * 12, &H, &b);
  ExpectPriorEquals(result, H, b);
  // The prior constrains the kept velocities and biases (not only the poses).
  const Eigen::MatrixXd H_prior = result.prior.J.transpose() * result.prior.J;
  EXPECT_GT((H_prior.block<3, 3>(6, 6).trace()), 1.0);  // velocity of keyframe 1
  EXPECT_GT((H_prior.block<6, 6>(9, 9).trace()), 1.0);  // bias of keyframe 1
}

}  // namespace
}  // namespace cairn::backend
