#include "cairn/factors/sqrt_information.h"

#include <memory>
#include <stdexcept>

#include <ceres/sized_cost_function.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/LU>

namespace cairn::factors {
namespace {

// r = A x + c with a fixed 3x2 A, so that the whitened Jacobian is S A exactly.
class LinearCost final : public ceres::SizedCostFunction<3, 2> {
 public:
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Eigen::Vector2d> x(parameters[0]);
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = A() * x + Eigen::Vector3d(1.0, -2.0, 0.5);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 3, 2, Eigen::RowMajor>> J(jacobians[0]);
      J = A();
    }
    return true;
  }
  static Eigen::Matrix<double, 3, 2> A() {
    return (Eigen::Matrix<double, 3, 2>() << 1.0, 2.0, -1.0, 0.5, 3.0, -4.0).finished();
  }
};

Eigen::Matrix3d TestCovariance() {
  Eigen::Matrix3d m;
  m << 4.0, 1.0, 0.5, 1.0, 2.0, 0.3, 0.5, 0.3, 1.0;
  return m;
}

TEST(SqrtInformation, SquaresToTheInverseCovariance) {
  const Eigen::Matrix3d cov = TestCovariance();
  const Eigen::MatrixXd S = SqrtInformationFromCovariance(cov);
  EXPECT_TRUE((S.transpose() * S * cov).isIdentity(1e-12));
  EXPECT_TRUE(S.isUpperTriangular(1e-15));
  const Eigen::MatrixXd S2 = SqrtInformationFromInformation(cov.inverse());
  EXPECT_TRUE(S2.isApprox(S, 1e-12));
}

TEST(SqrtInformation, DiagonalCovarianceGivesInverseSigmas) {
  const Eigen::MatrixXd S = SqrtInformationFromCovariance(Eigen::Vector2d(4.0, 0.25).asDiagonal());
  EXPECT_NEAR(S(0, 0), 0.5, 1e-15);
  EXPECT_NEAR(S(1, 1), 2.0, 1e-15);
  EXPECT_NEAR(S(0, 1), 0.0, 1e-15);
}

TEST(SqrtInformation, RejectsBadCovariances) {
  EXPECT_THROW(SqrtInformationFromCovariance(Eigen::MatrixXd(2, 3)), std::invalid_argument);
  EXPECT_THROW(SqrtInformationFromCovariance(Eigen::MatrixXd(0, 0)), std::invalid_argument);
  Eigen::Matrix2d not_pd;
  not_pd << 1.0, 2.0, 2.0, 1.0;
  EXPECT_THROW(SqrtInformationFromCovariance(not_pd), std::invalid_argument);
  Eigen::Matrix2d not_symmetric;
  not_symmetric << 1.0, 0.5, 0.0, 1.0;
  EXPECT_THROW(SqrtInformationFromCovariance(not_symmetric), std::invalid_argument);
  Eigen::Matrix2d nan = Eigen::Matrix2d::Identity();
  nan(1, 1) = std::numeric_limits<double>::quiet_NaN();
  try {
    SqrtInformationFromCovariance(nan);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("non-finite"));
  }
}

TEST(SqrtInformationWeighted, WhitensResidualsAndJacobians) {
  const Eigen::MatrixXd S = SqrtInformationFromCovariance(TestCovariance());
  const SqrtInformationWeighted weighted(std::make_unique<LinearCost>(), S);
  ASSERT_EQ(weighted.num_residuals(), 3);
  ASSERT_EQ(weighted.parameter_block_sizes().size(), 1u);
  const double x[2] = {0.3, -0.7};
  const double* params[1] = {x};
  Eigen::Vector3d r;
  Eigen::Matrix<double, 3, 2, Eigen::RowMajor> J;
  double* jacobians[1] = {J.data()};
  ASSERT_TRUE(weighted.Evaluate(params, r.data(), jacobians));
  const Eigen::Vector3d raw =
      LinearCost::A() * Eigen::Vector2d(x[0], x[1]) + Eigen::Vector3d(1.0, -2.0, 0.5);
  EXPECT_TRUE(r.isApprox(S * raw, 1e-14));
  EXPECT_TRUE(J.isApprox(S * LinearCost::A(), 1e-14));
  // Cost equals the Mahalanobis norm of the raw residual.
  EXPECT_NEAR(r.squaredNorm(), raw.dot(TestCovariance().inverse() * raw), 1e-12);
  // Residuals only.
  ASSERT_TRUE(weighted.Evaluate(params, r.data(), nullptr));
  EXPECT_TRUE(r.isApprox(S * raw, 1e-14));
}

TEST(SqrtInformationWeighted, RejectsMismatchedSizes) {
  EXPECT_THROW(
      SqrtInformationWeighted(std::make_unique<LinearCost>(), Eigen::MatrixXd::Identity(2, 2)),
      std::invalid_argument);
  EXPECT_THROW(SqrtInformationWeighted(nullptr, Eigen::MatrixXd::Identity(3, 3)),
               std::invalid_argument);
}

// Two blocks (sizes 2 and 1) to check that every Jacobian block is whitened.
class TwoBlockCost final : public ceres::SizedCostFunction<3, 2, 1> {
 public:
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    double* first[1] = {jacobians != nullptr ? jacobians[0] : nullptr};
    if (!linear_.Evaluate(parameters, residuals, jacobians != nullptr ? first : nullptr)) {
      return false;
    }
    const double z = parameters[1][0];
    for (int i = 0; i < 3; ++i) residuals[i] += (i + 1.0) * z;
    if (jacobians != nullptr && jacobians[1] != nullptr) {
      for (int i = 0; i < 3; ++i) jacobians[1][i] = i + 1.0;
    }
    return true;
  }

 private:
  LinearCost linear_;
};

TEST(DiagonalSqrtInformationWeighted, EqualsTheDenseWhiteningOfTheSameDiagonal) {
  const Eigen::Vector3d w(2.0, 0.5, 1.0 / 0.7);
  const DiagonalSqrtInformationWeighted<TwoBlockCost, 3, 2, 1> diagonal(w);
  const SqrtInformationWeighted dense(std::make_unique<TwoBlockCost>(),
                                      Eigen::MatrixXd(w.asDiagonal()));
  const double x[2] = {0.3, -0.7};
  const double z[1] = {1.5};
  const double* params[2] = {x, z};
  Eigen::Vector3d r_diagonal, r_dense;
  Eigen::Matrix<double, 3, 2, Eigen::RowMajor> J0_diagonal, J0_dense;
  Eigen::Vector3d J1_diagonal, J1_dense;
  double* jacobians_diagonal[2] = {J0_diagonal.data(), J1_diagonal.data()};
  double* jacobians_dense[2] = {J0_dense.data(), J1_dense.data()};
  ASSERT_TRUE(diagonal.Evaluate(params, r_diagonal.data(), jacobians_diagonal));
  ASSERT_TRUE(dense.Evaluate(params, r_dense.data(), jacobians_dense));
  EXPECT_TRUE(r_diagonal.isApprox(r_dense, 1e-15));
  EXPECT_TRUE(J0_diagonal.isApprox(J0_dense, 1e-15));
  EXPECT_TRUE(J1_diagonal.isApprox(J1_dense, 1e-15));
  // By hand: row i scaled by w_i.
  const Eigen::Vector3d raw = LinearCost::A() * Eigen::Vector2d(x[0], x[1]) +
                              Eigen::Vector3d(1.0, -2.0, 0.5) + z[0] * Eigen::Vector3d(1, 2, 3);
  EXPECT_TRUE(r_diagonal.isApprox(w.cwiseProduct(raw), 1e-15));
  EXPECT_TRUE(J1_diagonal.isApprox(w.cwiseProduct(Eigen::Vector3d(1, 2, 3)), 1e-15));
  // A null Jacobian block is skipped.
  double* only_second[2] = {nullptr, J1_diagonal.data()};
  ASSERT_TRUE(diagonal.Evaluate(params, r_diagonal.data(), only_second));
  EXPECT_TRUE(J1_diagonal.isApprox(J1_dense, 1e-15));
}

TEST(Whiten, ScalesRowsOrMultipliesByTheDenseRoot) {
  const Eigen::Matrix3d S = SqrtInformationFromCovariance(TestCovariance());
  Eigen::Matrix<double, 3, 2> J = LinearCost::A();
  Whiten(S, J);
  EXPECT_TRUE(J.isApprox(S * LinearCost::A(), 1e-15));
  Eigen::Vector4d r(1.0, 2.0, 3.0, 4.0);
  Whiten(Eigen::Vector2d(10.0, 0.5).asDiagonal(), r.head(2));  // a block expression
  EXPECT_EQ(r, Eigen::Vector4d(10.0, 1.0, 3.0, 4.0));
}

}  // namespace
}  // namespace cairn::factors
