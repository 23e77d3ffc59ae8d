#include "cairn/factors/imu_preintegration.h"

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

namespace cairn::factors {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// A smoothly varying, bias-free measurement sequence (rad/s, m/s^2) at time t.
Vector3d GyroAt(double t) {
  return {0.4 * std::sin(1.3 * t) + 0.1, -0.3 * std::cos(0.8 * t), 0.6 + 0.2 * std::sin(2.1 * t)};
}
Vector3d AccelAt(double t) {
  return {1.0 + 0.5 * std::cos(1.1 * t), -0.8 * std::sin(0.7 * t), 9.6 + 0.3 * std::sin(1.7 * t)};
}

// Integrates n intervals of length dt from t = 0 with the measurement at each interval's start
// plus `offset` (e.g. a bias to be removed by the linearisation bias).
void IntegrateSequence(ImuPreintegration* p, int n, double dt, const ImuBias& offset = ImuBias()) {
  for (int k = 0; k < n; ++k) {
    const double t0 = k * dt;
    p->Integrate(t0, t0 + dt, GyroAt(t0) + offset.gyro, AccelAt(t0) + offset.accel);
  }
}

double RotationDistance(const SO3d& a, const SO3d& b) { return (a.Inverse() * b).Log().norm(); }

// Expects `fn` to throw std::invalid_argument whose message contains every one of `needles`.
void ExpectInvalidArgument(const std::function<void()>& fn,
                           const std::vector<std::string>& needles) {
  try {
    fn();
    ADD_FAILURE() << "no exception thrown";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    for (const std::string& needle : needles) {
      EXPECT_NE(what.find(needle), std::string::npos) << "'" << needle << "' not in: " << what;
    }
  }
}

TEST(ImuPreintegration, ConstantRotationRateAndPureAccelerationAreExact) {
  const double dt = 0.01;
  const int n = 100;
  {
    const Vector3d w(0.3, -0.2, 0.5);
    ImuPreintegration p;
    for (int k = 0; k < n; ++k) p.Integrate(k * dt, (k + 1) * dt, w, Vector3d::Zero());
    EXPECT_NEAR(p.delta_t(), 1.0, 1e-12);
    EXPECT_LT(RotationDistance(p.DeltaR(), SO3d::Exp(w * 1.0)), 1e-12);
    EXPECT_LT(p.DeltaV().norm(), 1e-15);
    EXPECT_LT(p.DeltaP().norm(), 1e-15);
  }
  {
    const Vector3d a(0.5, -1.0, 9.81);
    ImuPreintegration p;
    for (int k = 0; k < n; ++k) p.Integrate(k * dt, (k + 1) * dt, Vector3d::Zero(), a);
    EXPECT_LT(p.DeltaR().Log().norm(), 1e-15);
    EXPECT_LT((p.DeltaV() - a).norm(), 1e-12);
    EXPECT_LT((p.DeltaP() - 0.5 * a).norm(), 1e-12);
  }
}

// Constant body rate w and specific force a over [0, T]:
//   DeltaR = Exp(w T), DeltaV = (int_0^T Exp(w u) du) a, DeltaP = (int_0^T (T - u) Exp(w u) du) a,
// with Exp(w u) = I + sin(th u) K + (1 - cos(th u)) K^2, th = |w|, K = hat(w / th).
TEST(ImuPreintegration, ConstantRateAndAccelerationMatchClosedFormToSecondOrder) {
  const Vector3d w(0.3, -0.4, 0.5);
  const Vector3d a(1.0, -2.0, 9.0);
  const double T = 1.0;
  const double th = w.norm();
  const Matrix3d K = SO3d::Hat(w / th);
  const Matrix3d int_exp = T * Matrix3d::Identity() + (1.0 - std::cos(th * T)) / th * K +
                           (T - std::sin(th * T) / th) * K * K;
  const Matrix3d int_u_exp =
      0.5 * T * T * Matrix3d::Identity() +
      (std::sin(th * T) / (th * th) - T * std::cos(th * T) / th) * K +
      (0.5 * T * T - (std::cos(th * T) - 1.0) / (th * th) - T * std::sin(th * T) / th) * K * K;
  const Vector3d v_expected = int_exp * a;
  const Vector3d p_expected = (T * int_exp - int_u_exp) * a;

  // Measurements carry a bias that the linearisation bias removes.
  ImuBias bias;
  bias.gyro = Vector3d(0.01, -0.02, 0.015);
  bias.accel = Vector3d(0.1, 0.05, -0.2);
  double previous_error = 0.0;
  for (const int n : {50, 100, 200}) {
    SCOPED_TRACE(testing::Message() << "n = " << n);
    const double dt = T / n;
    ImuPreintegration p(ImuNoise(), bias);
    for (int k = 0; k < n; ++k) p.Integrate(k * dt, (k + 1) * dt, w + bias.gyro, a + bias.accel);
    EXPECT_LT(RotationDistance(p.DeltaR(), SO3d::Exp(w * T)), 1e-12);
    const double error = (p.DeltaV() - v_expected).norm() + (p.DeltaP() - p_expected).norm();
    // Global error of the mid-rotation step, dominated by DeltaP: the step's 1/2 Exp(phi/2) vs
    // the exact int_0^1 (1 - s) Exp(s phi) ds differ by hat(phi) / 12, summing to
    // |w| |a| dt^2 T / 12 (2.2e-4 at n = 50); Forster's Euler step would be ~|w| |a| dt T^2 / 2.
    EXPECT_LT(error, w.norm() * a.norm() * dt * dt * T / 8.0);
    // Second order: halving dt divides the error by ~4 (Forster's Euler step would give ~2).
    if (previous_error > 0.0) {
      EXPECT_LT(error, 0.3 * previous_error);
      EXPECT_GT(error, 0.2 * previous_error);
    }
    previous_error = error;
  }
}

TEST(ImuPreintegration, AddMeasurementIntegratesTheMeanOfConsecutiveSamples) {
  const double dt = 0.005;
  ImuPreintegration a, b;
  for (int k = 0; k <= 40; ++k) a.AddMeasurement(10.0 + k * dt, GyroAt(k * dt), AccelAt(k * dt));
  for (int k = 0; k < 40; ++k) {
    b.Integrate(10.0 + k * dt, 10.0 + (k + 1) * dt, 0.5 * (GyroAt(k * dt) + GyroAt((k + 1) * dt)),
                0.5 * (AccelAt(k * dt) + AccelAt((k + 1) * dt)));
  }
  EXPECT_EQ(a.num_samples(), 40);
  EXPECT_DOUBLE_EQ(a.start_time(), 10.0);
  EXPECT_NEAR(a.end_time(), 10.2, 1e-12);
  EXPECT_LT(RotationDistance(a.DeltaR(), b.DeltaR()), 1e-14);
  EXPECT_LT((a.DeltaV() - b.DeltaV()).norm(), 1e-13);
  EXPECT_LT((a.DeltaP() - b.DeltaP()).norm(), 1e-13);
  EXPECT_LT((a.Covariance() - b.Covariance()).norm(), 1e-18);
}

// The propagated covariance against the scatter of Monte-Carlo runs with white noise of the
// stated densities (discrete variance density^2 / dt per interval).
TEST(ImuPreintegration, CovarianceMatchesMonteCarlo) {
  constexpr unsigned kSeed = 2017;
  SCOPED_TRACE(testing::Message() << "seed " << kSeed);
  ImuNoise noise;
  // Large gyro noise relative to the accelerometer so that the rotation error's effect on dv, dp
  // (the C blocks of A) is a large part of their covariance.
  noise.gyro_noise_density = 0.05;
  noise.accel_noise_density = 0.05;
  const double dt = 0.005;
  const int n = 50;
  const int runs = 4000;

  ImuPreintegration nominal(noise);
  IntegrateSequence(&nominal, n, dt);
  const Eigen::Matrix<double, 9, 9> cov = nominal.Covariance();

  std::mt19937 rng(kSeed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double sg = noise.gyro_noise_density / std::sqrt(dt);
  const double sa = noise.accel_noise_density / std::sqrt(dt);
  std::vector<Eigen::Matrix<double, 9, 1>> errors(runs);
  for (int r = 0; r < runs; ++r) {
    ImuPreintegration p(noise);
    for (int k = 0; k < n; ++k) {
      const double t0 = k * dt;
      const Vector3d ng(gauss(rng), gauss(rng), gauss(rng));
      const Vector3d na(gauss(rng), gauss(rng), gauss(rng));
      p.Integrate(t0, t0 + dt, GyroAt(t0) + sg * ng, AccelAt(t0) + sa * na);
    }
    errors[r] << (nominal.DeltaR().Inverse() * p.DeltaR()).Log(), p.DeltaV() - nominal.DeltaV(),
        p.DeltaP() - nominal.DeltaP();
  }
  Eigen::Matrix<double, 9, 9> sample = Eigen::Matrix<double, 9, 9>::Zero();
  const Eigen::Matrix<double, 9, 9> info = cov.inverse();
  double nees = 0.0;
  for (const auto& e : errors) {
    sample += e * e.transpose();
    nees += e.dot(info * e);
  }
  sample /= runs;
  nees /= runs;
  // Mean NEES of a 9-dof Gaussian: 9, standard error sqrt(18 / runs) = 0.07.
  EXPECT_NEAR(nees, 9.0, 0.5);
  for (int i = 0; i < 9; ++i) {
    // Relative standard error of a variance estimate: sqrt(2 / runs) = 2.2%.
    EXPECT_NEAR(sample(i, i) / cov(i, i), 1.0, 0.12) << "diagonal entry " << i;
    for (int j = 0; j < i; ++j) {
      const double rho_mc = sample(i, j) / std::sqrt(sample(i, i) * sample(j, j));
      const double rho = cov(i, j) / std::sqrt(cov(i, i) * cov(j, j));
      // Standard error of a correlation estimate: <= 1 / sqrt(runs) = 0.016.
      EXPECT_NEAR(rho_mc, rho, 0.08) << "correlation " << i << ", " << j;
    }
  }
  // A covariance off by a factor of two fails the NEES bound.
  double nees_half = 0.0;
  const Eigen::Matrix<double, 9, 9> info_double = (2.0 * cov).inverse();
  for (const auto& e : errors) nees_half += e.dot(info_double * e);
  EXPECT_GT(std::abs(nees_half / runs - 9.0), 2.0);
}

// Bias Jacobians against central differences of re-integrations with a perturbed bias.
TEST(ImuPreintegration, BiasJacobiansMatchNumericDifferences) {
  ImuBias bias;
  bias.gyro = Vector3d(0.02, -0.01, 0.03);
  bias.accel = Vector3d(-0.1, 0.2, 0.05);
  ImuPreintegration p(ImuNoise(), bias);
  IntegrateSequence(&p, 200, 0.005, bias);  // 1 s
  const double h = 1e-6;
  Matrix3d num_R_g, num_v_g, num_v_a, num_p_g, num_p_a;
  for (int c = 0; c < 6; ++c) {
    ImuBias plus = bias, minus = bias;
    if (c < 3) {
      plus.gyro[c] += h;
      minus.gyro[c] -= h;
    } else {
      plus.accel[c - 3] += h;
      minus.accel[c - 3] -= h;
    }
    ImuPreintegration pp = p, pm = p;
    pp.Reintegrate(plus);
    pm.Reintegrate(minus);
    const Vector3d dR =
        ((p.DeltaR().Inverse() * pp.DeltaR()).Log() - (p.DeltaR().Inverse() * pm.DeltaR()).Log()) /
        (2 * h);
    const Vector3d dv = (pp.DeltaV() - pm.DeltaV()) / (2 * h);
    const Vector3d dp = (pp.DeltaP() - pm.DeltaP()) / (2 * h);
    if (c < 3) {
      num_R_g.col(c) = dR;
      num_v_g.col(c) = dv;
      num_p_g.col(c) = dp;
    } else {
      EXPECT_LT(dR.norm(), 1e-9);  // the accelerometer bias does not rotate
      num_v_a.col(c - 3) = dv;
      num_p_a.col(c - 3) = dp;
    }
  }
  EXPECT_LT((p.d_R_d_bg() - num_R_g).cwiseAbs().maxCoeff(), 1e-7) << p.d_R_d_bg() << "\n"
                                                                  << num_R_g;
  EXPECT_LT((p.d_v_d_bg() - num_v_g).cwiseAbs().maxCoeff(), 1e-6) << p.d_v_d_bg() << "\n"
                                                                  << num_v_g;
  EXPECT_LT((p.d_v_d_ba() - num_v_a).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((p.d_p_d_bg() - num_p_g).cwiseAbs().maxCoeff(), 1e-6) << p.d_p_d_bg() << "\n"
                                                                  << num_p_g;
  EXPECT_LT((p.d_p_d_ba() - num_p_a).cwiseAbs().maxCoeff(), 1e-7);
  // Sanity: over 1 s the Jacobians are O(1) (dR/dbg ~ -I, dv/dba ~ -R, dp/dba ~ -R/2).
  EXPECT_GT(p.d_R_d_bg().norm(), 1.0);
  EXPECT_GT(p.d_p_d_bg().norm(), 0.5);
}

// First-order bias correction vs exact re-integration: the gap is second order in the change.
TEST(ImuPreintegration, CorrectedAgreesWithReintegrateToSecondOrder) {
  ImuPreintegration p;
  IntegrateSequence(&p, 100, 0.005);  // 0.5 s
  const Vector3d dbg(1e-3, -2e-3, 1.5e-3);
  const Vector3d dba(0.02, -0.01, 0.03);
  double previous_gap = 0.0;
  for (const double scale : {1.0, 0.5}) {
    SCOPED_TRACE(testing::Message() << "scale " << scale);
    ImuBias b;
    b.gyro = scale * dbg;
    b.accel = scale * dba;
    const ImuDelta corrected = p.Corrected(b);
    ImuPreintegration exact = p;
    exact.Reintegrate(b);
    EXPECT_EQ(exact.linearization_bias().gyro, b.gyro);
    const double first_order = RotationDistance(p.DeltaR(), exact.DeltaR()) +
                               (exact.DeltaV() - p.DeltaV()).norm() +
                               (exact.DeltaP() - p.DeltaP()).norm();
    const double gap = RotationDistance(corrected.delta_R, exact.DeltaR()) +
                       (corrected.delta_v - exact.DeltaV()).norm() +
                       (corrected.delta_p - exact.DeltaP()).norm();
    EXPECT_LT(gap, 1e-2 * first_order);
    if (previous_gap > 0.0) {
      EXPECT_LT(gap, 0.35 * previous_gap);  // ~1/4: quadratic
    }
    previous_gap = gap;
  }
  // Corrected at the linearisation point is the raw preintegration.
  const ImuDelta same = p.Corrected(ImuBias());
  EXPECT_LT(RotationDistance(same.delta_R, p.DeltaR()), 1e-15);
  EXPECT_EQ(same.delta_v, p.DeltaV());
}

TEST(ImuPreintegration, ReintegrateIfNeededUsesTheThresholds) {
  ImuPreintegrationOptions options;
  options.reintegration_gyro_bias_threshold = 0.01;
  options.reintegration_accel_bias_threshold = 0.1;
  ImuPreintegration p(ImuNoise(), ImuBias(), options);
  IntegrateSequence(&p, 60, 0.005);
  const Vector3d v0 = p.DeltaV();
  ImuBias small;
  small.gyro = Vector3d(0.005, 0.0, 0.0);
  small.accel = Vector3d(0.0, 0.05, 0.0);
  EXPECT_FALSE(p.ReintegrateIfNeeded(small));
  EXPECT_EQ(p.DeltaV(), v0);
  ImuBias far = small;
  far.accel = Vector3d(0.0, 0.2, 0.0);
  EXPECT_TRUE(p.ReintegrateIfNeeded(far));
  ImuPreintegration fresh(ImuNoise(), far, options);
  IntegrateSequence(&fresh, 60, 0.005);
  EXPECT_EQ(p.linearization_bias().accel, far.accel);
  EXPECT_EQ(p.num_samples(), 60);
  EXPECT_LT((p.DeltaV() - fresh.DeltaV()).norm(), 1e-15);
  EXPECT_LT((p.Covariance() - fresh.Covariance()).norm(), 1e-20);
  EXPECT_LT((p.d_p_d_bg() - fresh.d_p_d_bg()).norm(), 1e-15);
}

TEST(ImuPreintegration, ResetStartsAFreshIntegration) {
  ImuBias bias;
  bias.accel = Vector3d(0.1, 0.0, 0.0);
  ImuPreintegration p;
  p.Reserve(100);
  IntegrateSequence(&p, 80, 0.005);
  p.Reset(bias);
  EXPECT_EQ(p.num_samples(), 0);
  EXPECT_EQ(p.delta_t(), 0.0);
  EXPECT_EQ(p.Covariance().norm(), 0.0);
  // A new start time is accepted after Reset().
  for (int k = 0; k < 40; ++k)
    p.Integrate(7.0 + k * 0.005, 7.0 + (k + 1) * 0.005, GyroAt(0), AccelAt(0));
  ImuPreintegration fresh(ImuNoise(), bias);
  for (int k = 0; k < 40; ++k) fresh.Integrate(k * 0.005, (k + 1) * 0.005, GyroAt(0), AccelAt(0));
  EXPECT_DOUBLE_EQ(p.start_time(), 7.0);
  EXPECT_LT((p.DeltaP() - fresh.DeltaP()).norm(), 1e-12);
  EXPECT_LT((p.Covariance() - fresh.Covariance()).norm(), 1e-18);
  EXPECT_LT((p.d_v_d_bg() - fresh.d_v_d_bg()).norm(), 1e-12);
}

TEST(ImuPreintegration, PredictKeepsAStaticBodyAtRest) {
  // At rest the accelerometer measures -g in the body frame.
  const SO3d R = SO3d::Exp(Vector3d(0.3, -0.5, 0.2));
  const Vector3d g = DefaultGravity();
  ImuPreintegration p;
  for (int k = 0; k < 100; ++k)
    p.Integrate(k * 0.01, (k + 1) * 0.01, Vector3d::Zero(), -(R.Inverse() * g));
  NavState s;
  s.world_from_body = SE3d(R, Vector3d(1.0, 2.0, 3.0));
  const NavState j = p.Predict(s, g);
  EXPECT_LT((j.world_from_body.translation() - Vector3d(1.0, 2.0, 3.0)).norm(), 1e-12);
  EXPECT_LT(j.velocity.norm(), 1e-12);
  EXPECT_LT(RotationDistance(j.world_from_body.rotation(), R), 1e-12);
}

TEST(ImuPreintegration, CovarianceIsSymmetricPositiveDefinite) {
  ImuPreintegration p;
  IntegrateSequence(&p, 100, 0.005);
  const Eigen::Matrix<double, 9, 9> cov = p.Covariance();
  EXPECT_EQ(cov, cov.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> eig(cov);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  // Rotation variance ~ gyro_density^2 T per axis.
  const double expected = 1.6968e-4 * 1.6968e-4 * 0.5;
  EXPECT_NEAR(cov(0, 0) / expected, 1.0, 1e-2);
}

TEST(ImuPreintegration, RejectsBadInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const char* fields[] = {"gyro_noise_density", "accel_noise_density", "gyro_random_walk",
                          "accel_random_walk"};
  for (int f = 0; f < 4; ++f) {
    for (const double bad : {0.0, -1e-3, nan, inf}) {
      SCOPED_TRACE(testing::Message() << fields[f] << " = " << bad);
      ImuNoise noise;
      double* values[] = {&noise.gyro_noise_density, &noise.accel_noise_density,
                          &noise.gyro_random_walk, &noise.accel_random_walk};
      *values[f] = bad;
      ExpectInvalidArgument([&] { noise.Check(); }, {fields[f]});
      ExpectInvalidArgument([&] { ImuPreintegration p(noise); }, {fields[f]});
    }
  }
  ImuPreintegrationOptions options;
  options.reintegration_accel_bias_threshold = 0.0;
  ExpectInvalidArgument([&] { options.Check(); }, {"reintegration_accel_bias_threshold"});

  ImuPreintegration p;
  const Vector3d w(0.1, 0.2, 0.3), a(0.0, 0.0, 9.81);
  ExpectInvalidArgument([&] { p.Integrate(1.0, 1.0, w, a); }, {"sample 0", "non-increasing"});
  for (int k = 0; k < 3; ++k) p.Integrate(k * 0.01, (k + 1) * 0.01, w, a);
  const Vector3d v_before = p.DeltaV();
  ExpectInvalidArgument([&] { p.Integrate(0.03, 0.025, w, a); }, {"sample 3", "non-increasing"});
  ExpectInvalidArgument([&] { p.Integrate(0.05, 0.06, w, a); },
                        {"sample 3", "integration ends at"});
  ExpectInvalidArgument([&] { p.Integrate(0.03, 0.04, Vector3d(nan, 0, 0), a); },
                        {"sample 3", "gyro"});
  ExpectInvalidArgument([&] { p.Integrate(0.03, 0.04, w, Vector3d(0, inf, 0)); },
                        {"sample 3", "accel"});
  ExpectInvalidArgument([&] { p.Integrate(0.03, nan, w, a); }, {"sample 3", "timestamp"});
  // Failed calls leave the state unchanged.
  EXPECT_EQ(p.num_samples(), 3);
  EXPECT_EQ(p.DeltaV(), v_before);

  ImuPreintegration s;
  s.AddMeasurement(5.0, w, a);
  s.AddMeasurement(5.005, w, a);
  ExpectInvalidArgument([&] { s.AddMeasurement(5.005, w, a); }, {"sample 1", "non-increasing"});
  ExpectInvalidArgument([&] { s.AddMeasurement(5.01, Vector3d(0, 0, nan), a); },
                        {"sample 1", "gyro"});
  ExpectInvalidArgument(
      [&] {
        ImuPreintegration q;
        q.AddMeasurement(0.0, w, Vector3d(nan, 0, 0));
      },
      {"sample 0", "accel"});
  ExpectInvalidArgument(
      [&] {
        p.Reintegrate(ImuBias{Vector3d(nan, 0, 0), Vector3d::Zero()});
      },
      {"bias"});
}

}  // namespace
}  // namespace cairn::factors
