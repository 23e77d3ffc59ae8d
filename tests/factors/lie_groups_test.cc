// Tests of SO3, SE3 and Sim3 (factors/include/cairn/factors/{so3,se3,sim3}.h).
//
// Every optional Jacobian output is compared with central differences on the manifold, with the
// right-perturbation convention of so3.h: out(in * Exp(d)) = out(in) * Exp(J d) + O(|d|^2), i.e.
// J = d/dd Log(out(in)^-1 out(in * Exp(d))) at d = 0. Exp is checked against the matrix
// exponential of Hat, Sim3::W against numeric integration in long double, and the ceres::Jet
// instantiations (used by the autodiff twins of the factors) against numeric differences.
#include <algorithm>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <unsupported/Eigen/MatrixFunctions>

#include "cairn/factors/sim3.h"
#include "common/jacobian_check.h"

namespace cairn::factors {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Step and tolerance of the central differences: truncation O(h^2) ~ 1e-12, rounding ~ eps / h.
constexpr double kStep = 1e-6;
constexpr double kNumericTolerance = 1e-7;

template <int kRows, int kCols>
using Mat = Eigen::Matrix<double, kRows, kCols>;
template <int kRows>
using Vec = Eigen::Matrix<double, kRows, 1>;

// Largest absolute difference, relative to max(1, largest entry of `expected`).
template <typename A, typename B>
double RelativeError(const Eigen::MatrixBase<A>& actual, const Eigen::MatrixBase<B>& expected) {
  const double scale = std::max(1.0, expected.cwiseAbs().maxCoeff());
  return (actual - expected).cwiseAbs().maxCoeff() / scale;
}

// Central differences of f: R^kIn -> R^kOut at 0 (f returns the difference to its nominal value).
template <int kOut, int kIn, typename F>
Mat<kOut, kIn> NumericJacobian(const F& f) {
  Mat<kOut, kIn> J;
  for (int k = 0; k < kIn; ++k) {
    Vec<kIn> d = Vec<kIn>::Zero();
    d(k) = kStep;
    J.col(k) = (f(d) - f(-d)) / (2.0 * kStep);
  }
  return J;
}

// a (-) b = Log(b^-1 a), the manifold difference of the right-perturbation convention.
template <typename G>
Vec<G::kDof> BoxMinus(const G& a, const G& b) {
  return (b.Inverse() * a).Log();
}

Eigen::Vector3d RandomAxis(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

// Random group elements and tangent vectors (rotation angle below max_angle).
template <typename G>
G RandomElement(std::mt19937& rng);
template <>
SO3d RandomElement<SO3d>(std::mt19937& rng) {
  return test::RandomRotation(rng);
}
template <>
SE3d RandomElement<SE3d>(std::mt19937& rng) {
  return test::RandomPose(rng);
}
template <>
Sim3d RandomElement<Sim3d>(std::mt19937& rng) {
  return test::RandomSim3(rng);
}

template <typename G>
Vec<G::kDof> RandomTangent(std::mt19937& rng, double max_angle) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> angle(0.0, max_angle);
  Vec<G::kDof> xi;
  for (int k = 0; k < G::kDof; ++k) xi(k) = 2.0 * u(rng);
  const int phi_start = G::kDof == 3 ? 0 : 3;
  xi.template segment<3>(phi_start) = RandomAxis(rng) * angle(rng);
  return xi;
}

// The homogeneous action, as a reference for Act.
Eigen::Vector3d ActByMatrix(const SO3d& R, const Eigen::Vector3d& p) { return R.Matrix() * p; }
template <typename G>
Eigen::Vector3d ActByMatrix(const G& g, const Eigen::Vector3d& p) {
  return (g.Matrix() * p.homogeneous()).template head<3>();
}

// Exp of the Lie algebra element by Eigen's matrix exponential (Pade), in long double.
template <typename G>
Eigen::MatrixXd ReferenceExp(const Vec<G::kDof>& xi) {
  const Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic> m =
      Eigen::MatrixXd(G::Hat(xi)).cast<long double>();
  return m.exp().template cast<double>();
}

// ---------------------------------------------------------------------------------------------
// Properties shared by the three groups.

template <typename G>
class LieGroupTest : public testing::Test {};
using Groups = testing::Types<SO3d, SE3d, Sim3d>;
TYPED_TEST_SUITE(LieGroupTest, Groups);

TYPED_TEST(LieGroupTest, ExpLogRoundTrip) {
  using G = TypeParam;
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 1, trial " << trial);
    const G g = RandomElement<G>(rng);
    EXPECT_LT(RelativeError(G::Exp(g.Log()).Matrix(), g.Matrix()), 1e-12);
    const Vec<G::kDof> xi = RandomTangent<G>(rng, kPi - 1e-3);
    EXPECT_LT(RelativeError(G::Exp(xi).Log(), xi), 1e-10);
  }
}

TYPED_TEST(LieGroupTest, ExpIsMatrixExponentialOfHat) {
  using G = TypeParam;
  std::mt19937 rng(2);
  for (int trial = 0; trial < 100; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 2, trial " << trial);
    // Include tiny tangent vectors, where the Taylor branches are taken.
    const double scale = std::pow(10.0, -(trial % 10));
    const Vec<G::kDof> xi = scale * RandomTangent<G>(rng, kPi);
    EXPECT_LT(RelativeError(Eigen::MatrixXd(G::Exp(xi).Matrix()), ReferenceExp<G>(xi)), 1e-14);
  }
}

TYPED_TEST(LieGroupTest, VeeInvertsHat) {
  using G = TypeParam;
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 3, trial " << trial);
    const Vec<G::kDof> xi = RandomTangent<G>(rng, kPi);
    // Exact but for Sim3's sigma = trace / 3.
    EXPECT_LT(RelativeError(G::Vee(G::Hat(xi)), xi), 2e-16);
  }
}

TYPED_TEST(LieGroupTest, InverseComposeActAndMatrixAgree) {
  using G = TypeParam;
  std::mt19937 rng(4);
  for (int trial = 0; trial < 50; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 4, trial " << trial);
    const G a = RandomElement<G>(rng);
    const G b = RandomElement<G>(rng);
    const Eigen::Vector3d p = test::RandomVector3(rng, 3.0);
    EXPECT_LT(RelativeError((a * b).Matrix(), a.Matrix() * b.Matrix()), 1e-14);
    EXPECT_LT(RelativeError(a.Compose(b, nullptr, nullptr).Matrix(), (a * b).Matrix()), 1e-15);
    EXPECT_LT(RelativeError((a * a.Inverse()).Matrix(), G().Matrix()), 1e-14);
    EXPECT_LT(RelativeError(a.Inverse(nullptr).Matrix(), a.Inverse().Matrix()), 1e-15);
    EXPECT_LT(RelativeError(a * p, ActByMatrix(a, p)), 1e-14);
    EXPECT_LT(RelativeError(a.Act(p, nullptr, nullptr), a * p), 1e-15);
    EXPECT_LT(RelativeError((a * b) * p, a * (b * p)), 1e-14);
  }
}

TYPED_TEST(LieGroupTest, DataAndCastRoundTrip) {
  using G = TypeParam;
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 5, trial " << trial);
    const G g = RandomElement<G>(rng);
    double data[G::kAmbient];
    g.ToData(data);
    double again[G::kAmbient];
    G::FromData(data).ToData(again);
    for (int k = 0; k < G::kAmbient; ++k) EXPECT_DOUBLE_EQ(again[k], data[k]);
    const auto g_long = g.template Cast<long double>();
    EXPECT_LT(RelativeError(g_long.template Cast<double>().Matrix(), g.Matrix()), 1e-15);
  }
}

TYPED_TEST(LieGroupTest, AdjointConjugatesExp) {
  using G = TypeParam;
  std::mt19937 rng(6);
  for (int trial = 0; trial < 100; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 6, trial " << trial);
    const G g = RandomElement<G>(rng);
    const Vec<G::kDof> xi = RandomTangent<G>(rng, kPi);
    // g Exp(xi) g^-1 = Exp(Ad(g) xi).
    EXPECT_LT(
        RelativeError((g * G::Exp(xi) * g.Inverse()).Matrix(), G::Exp(g.Adjoint() * xi).Matrix()),
        1e-12);
    // g Hat(xi) g^-1 = Hat(Ad(g) xi) (the algebra form, exact).
    const auto M = g.Matrix();
    EXPECT_LT(RelativeError(M * G::Hat(xi) * M.inverse(), G::Hat(g.Adjoint() * xi)), 1e-13);
  }
}

TYPED_TEST(LieGroupTest, AdjointIsAHomomorphism) {
  using G = TypeParam;
  std::mt19937 rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 7, trial " << trial);
    const G a = RandomElement<G>(rng);
    const G b = RandomElement<G>(rng);
    EXPECT_LT(RelativeError((a * b).Adjoint(), a.Adjoint() * b.Adjoint()), 1e-13);
    EXPECT_LT(RelativeError(a.Inverse().Adjoint(), Mat<G::kDof, G::kDof>(a.Adjoint().inverse())),
              1e-12);
    EXPECT_EQ(G().Adjoint(), (Mat<G::kDof, G::kDof>::Identity()));
  }
}

TYPED_TEST(LieGroupTest, InverseJacobianMatchesNumeric) {
  using G = TypeParam;
  std::mt19937 rng(8);
  for (int trial = 0; trial < 100; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 8, trial " << trial);
    const G g = RandomElement<G>(rng);
    Mat<G::kDof, G::kDof> J;
    const G g_inv = g.Inverse(&J);
    const auto numeric = NumericJacobian<G::kDof, G::kDof>(
        [&](const Vec<G::kDof>& d) { return BoxMinus((g * G::Exp(d)).Inverse(), g_inv); });
    EXPECT_LT(RelativeError(J, numeric), kNumericTolerance);
  }
}

TYPED_TEST(LieGroupTest, ComposeJacobiansMatchNumeric) {
  using G = TypeParam;
  std::mt19937 rng(9);
  for (int trial = 0; trial < 100; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 9, trial " << trial);
    const G a = RandomElement<G>(rng);
    const G b = RandomElement<G>(rng);
    Mat<G::kDof, G::kDof> J_a, J_b;
    const G ab = a.Compose(b, &J_a, &J_b);
    const auto numeric_a = NumericJacobian<G::kDof, G::kDof>(
        [&](const Vec<G::kDof>& d) { return BoxMinus((a * G::Exp(d)) * b, ab); });
    const auto numeric_b = NumericJacobian<G::kDof, G::kDof>(
        [&](const Vec<G::kDof>& d) { return BoxMinus(a * (b * G::Exp(d)), ab); });
    EXPECT_LT(RelativeError(J_a, numeric_a), kNumericTolerance);
    EXPECT_LT(RelativeError(J_b, numeric_b), kNumericTolerance);
    // Each output alone.
    Mat<G::kDof, G::kDof> J_a_only;
    a.Compose(b, &J_a_only, nullptr);
    EXPECT_EQ(J_a_only, J_a);
  }
}

TYPED_TEST(LieGroupTest, ActJacobiansMatchNumeric) {
  using G = TypeParam;
  std::mt19937 rng(10);
  for (int trial = 0; trial < 100; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 10, trial " << trial);
    const G g = RandomElement<G>(rng);
    const Eigen::Vector3d p = test::RandomVector3(rng, 3.0);
    Mat<3, G::kDof> J_g;
    Mat<3, 3> J_p;
    const Eigen::Vector3d gp = g.Act(p, &J_g, &J_p);
    const auto numeric_g = NumericJacobian<3, G::kDof>(
        [&](const Vec<G::kDof>& d) -> Eigen::Vector3d { return (g * G::Exp(d)) * p - gp; });
    const auto numeric_p = NumericJacobian<3, 3>(
        [&](const Eigen::Vector3d& d) -> Eigen::Vector3d { return g * (p + d) - gp; });
    EXPECT_LT(RelativeError(J_g, numeric_g), kNumericTolerance);
    EXPECT_LT(RelativeError(J_p, numeric_p), kNumericTolerance);
  }
}

// ---------------------------------------------------------------------------------------------
// Exp and Log Jacobians and the right/left Jacobians of the three groups.

template <typename G>
class ExpLogJacobianTest : public testing::Test {};
using GroupsWithExpJacobian = testing::Types<SO3d, SE3d, Sim3d>;
TYPED_TEST_SUITE(ExpLogJacobianTest, GroupsWithExpJacobian);

// The rotation part phi of a tangent vector ([phi], [rho; phi] or [rho; phi; sigma]).
template <int kDof>
Eigen::Ref<Vec<3>> PhiOf(Vec<kDof>& xi) {
  return xi.template segment<3>(kDof == 3 ? 0 : 3);
}
template <int kDof>
Vec<3> PhiOf(const Vec<kDof>& xi) {
  return xi.template segment<3>(kDof == 3 ? 0 : 3);
}

// Tangent vectors with rotation angles on both sides of every branch switch, up to near pi.
template <typename G>
std::vector<Vec<G::kDof>> SpecialTangents(std::mt19937& rng) {
  const double angles[] = {0.0,  1e-12,       1e-9,        2e-8,     1e-5,     1e-4,
                           1e-3, 0.999999e-2, 1.000001e-2, 0.05,     0.199999, 0.200001,
                           1.0,  3.0,         kPi - 1e-4,  kPi + 0.5};
  std::vector<Vec<G::kDof>> out;
  for (double angle : angles) {
    for (int rep = 0; rep < 3; ++rep) {
      Vec<G::kDof> xi = RandomTangent<G>(rng, 1.0);
      PhiOf<G::kDof>(xi) = RandomAxis(rng) * angle;
      out.push_back(xi);
    }
  }
  return out;
}

TYPED_TEST(ExpLogJacobianTest, ExpJacobianMatchesNumeric) {
  using G = TypeParam;
  std::mt19937 rng(11);
  int trial = 0;
  for (const Vec<G::kDof>& xi : SpecialTangents<G>(rng)) {
    SCOPED_TRACE(testing::Message() << "seed 11, trial " << trial++ << ", xi " << xi.transpose());
    Mat<G::kDof, G::kDof> J;
    const G e = G::Exp(xi, &J);
    EXPECT_EQ(e.Matrix(), G::Exp(xi).Matrix());
    // Exp(xi + d) = Exp(xi) Exp(Jr d).
    const auto numeric = NumericJacobian<G::kDof, G::kDof>(
        [&](const Vec<G::kDof>& d) { return BoxMinus(G::Exp(xi + d), e); });
    EXPECT_LT(RelativeError(J, numeric), kNumericTolerance);
    EXPECT_EQ(J, G::RightJacobian(xi));
    // Left Jacobian: Exp(xi + d) = Exp(Jl d) Exp(xi), and Jl = Ad(Exp(xi)) Jr = Jr(-xi).
    const auto numeric_left = NumericJacobian<G::kDof, G::kDof>(
        [&](const Vec<G::kDof>& d) { return (G::Exp(xi + d) * e.Inverse()).Log(); });
    EXPECT_LT(RelativeError(G::LeftJacobian(xi), numeric_left), kNumericTolerance);
    EXPECT_LT(RelativeError(G::LeftJacobian(xi), e.Adjoint() * J), 1e-13);
    // Inverses.
    const Mat<G::kDof, G::kDof> I = Mat<G::kDof, G::kDof>::Identity();
    EXPECT_LT(RelativeError(J * G::RightJacobianInverse(xi), I), 1e-13);
    EXPECT_LT(RelativeError(G::LeftJacobian(xi) * G::LeftJacobianInverse(xi), I), 1e-13);
  }
}

TYPED_TEST(ExpLogJacobianTest, LogJacobianMatchesNumeric) {
  using G = TypeParam;
  std::mt19937 rng(12);
  int trial = 0;
  for (const Vec<G::kDof>& xi : SpecialTangents<G>(rng)) {
    SCOPED_TRACE(testing::Message() << "seed 12, trial " << trial++ << ", xi " << xi.transpose());
    const G g = G::Exp(xi);
    Mat<G::kDof, G::kDof> J;
    const Vec<G::kDof> log = g.Log(&J);
    if (PhiOf<G::kDof>(xi).norm() < kPi) {
      EXPECT_LT(RelativeError(log, xi), 1e-12);
    } else {  // Log takes the short way round
      EXPECT_LT(PhiOf<G::kDof>(log).norm(), kPi);
      EXPECT_LT(RelativeError(G::Exp(log).Matrix(), g.Matrix()), 1e-14);
    }
    const auto numeric = NumericJacobian<G::kDof, G::kDof>(
        [&](const Vec<G::kDof>& d) -> Vec<G::kDof> { return (g * G::Exp(d)).Log() - log; });
    EXPECT_LT(RelativeError(J, numeric), kNumericTolerance);
    EXPECT_EQ(J, G::RightJacobianInverse(log));
  }
}

// Jr(xi) = sum_k (-ad(xi))^k / (k + 1)!, for SO3 ad = Hat.
Mat<3, 3> SmallAdjointOf(const Vec<3>& phi) { return SO3d::Hat(phi); }
Mat<6, 6> SmallAdjointOf(const Vec<6>& xi) { return SE3d::SmallAdjoint(xi); }
Mat<7, 7> SmallAdjointOf(const Vec<7>& xi) { return Sim3d::SmallAdjoint(xi); }

TYPED_TEST(ExpLogJacobianTest, RightJacobianIsSeriesOfSmallAdjoint) {
  using G = TypeParam;
  std::mt19937 rng(13);
  int trial = 0;
  for (const Vec<G::kDof>& xi : SpecialTangents<G>(rng)) {
    SCOPED_TRACE(testing::Message() << "seed 13, trial " << trial++ << ", xi " << xi.transpose());
    const Eigen::Matrix<long double, G::kDof, G::kDof> minus_ad =
        -SmallAdjointOf(xi).template cast<long double>();
    Eigen::Matrix<long double, G::kDof, G::kDof> term, sum;
    term.setIdentity();
    sum.setIdentity();
    for (int k = 1; k < 60; ++k) {
      term = term * minus_ad / static_cast<long double>(k + 1);
      sum += term;
    }
    EXPECT_LT(RelativeError(G::RightJacobian(xi), sum.template cast<double>()), 1e-14);
  }
}

// ---------------------------------------------------------------------------------------------
// SO3 specifics.

// Rodrigues in long double, with no cancellation: the reference for Exp.
Eigen::Matrix3d ReferenceRotation(const Eigen::Vector3d& phi) {
  using M = Eigen::Matrix<long double, 3, 3>;
  const Eigen::Matrix<long double, 3, 1> v = phi.cast<long double>();
  const long double t = v.norm();
  M K;
  K << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  if (t == 0) return Eigen::Matrix3d::Identity();
  const long double h = std::sin(t / 2);
  const M R = M::Identity() + (std::sin(t) / t) * K + (2 * h * h / (t * t)) * K * K;
  return R.cast<double>();
}

TEST(SO3, ExpAndLogAtSpecialAngles) {
  std::mt19937 rng(14);
  const double angles[] = {0.0,  1e-300, 1e-12, 1e-9, 1e-8,       2e-8,       1e-5,
                           1e-4, 1e-3,   1e-2,  0.5,  kPi - 1e-6, kPi - 1e-9, kPi};
  for (double angle : angles) {
    for (int rep = 0; rep < 5; ++rep) {
      const Eigen::Vector3d phi = RandomAxis(rng) * angle;
      SCOPED_TRACE(testing::Message() << "seed 14, angle " << angle << ", rep " << rep);
      const SO3d R = SO3d::Exp(phi);
      EXPECT_NEAR(R.quaternion().norm(), 1.0, 1e-15);
      EXPECT_GE(R.quaternion().w(), -1e-15);
      EXPECT_LT(RelativeError(R.Matrix(), ReferenceRotation(phi)), 1e-15);
      const Eigen::Vector3d log = R.Log();
      if (angle < kPi) {
        EXPECT_LE((log - phi).norm(), 1e-15 * angle);
      } else {
        // At pi, phi and -phi are the same rotation.
        EXPECT_LT(std::min((log - phi).norm(), (log + phi).norm()), 1e-15);
      }
      EXPECT_LE(log.norm(), kPi);
    }
  }
}

TEST(SO3, LogTakesTheShortWayForNegativeW) {
  std::mt19937 rng(15);
  for (int trial = 0; trial < 100; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 15, trial " << trial);
    // Angles in (pi, 2 pi) give w < 0.
    std::uniform_real_distribution<double> u(kPi + 1e-6, 2 * kPi - 1e-6);
    const Eigen::Vector3d axis = RandomAxis(rng);
    const double angle = u(rng);
    const SO3d R = SO3d::Exp(axis * angle);
    ASSERT_LT(R.quaternion().w(), 0.0);
    const Eigen::Vector3d expected = axis * (angle - 2 * kPi);
    EXPECT_LT((R.Log() - expected).norm(), 1e-14);
    // q and -q: the same rotation, the same Log.
    const SO3d R_flipped(Eigen::Quaterniond(-R.quaternion().coeffs()));
    EXPECT_LT((R_flipped.Log() - expected).norm(), 1e-14);
  }
  // -1 is the identity.
  EXPECT_EQ(SO3d(Eigen::Quaterniond(-1, 0, 0, 0)).Log(), Eigen::Vector3d::Zero());
  const SO3d tiny_negative(Eigen::Quaterniond(-1, -1e-10, 2e-10, 0));
  EXPECT_LT((tiny_negative.Log() - Eigen::Vector3d(2e-10, -4e-10, 0)).norm(), 1e-24);
}

TEST(SO3, HatIsCrossProduct) {
  std::mt19937 rng(16);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d v = test::RandomVector3(rng, 2.0);
    const Eigen::Vector3d p = test::RandomVector3(rng, 2.0);
    EXPECT_LT((SO3d::Hat(v) * p - v.cross(p)).norm(), 1e-15);
    EXPECT_EQ(SO3d::Hat(v).transpose(), -SO3d::Hat(v));
  }
}

TEST(SO3, JacobiansAtSpecialAngles) {
  std::mt19937 rng(17);
  const double angles[] = {0.0, 1e-9, 1e-5,       1e-3,       0.999999e-2, 1.000001e-2,
                           0.3, 2.0,  kPi - 1e-6, kPi - 1e-9, kPi,         kPi + 0.5};
  for (double angle : angles) {
    const Eigen::Vector3d phi = RandomAxis(rng) * angle;
    SCOPED_TRACE(testing::Message() << "seed 17, angle " << angle);
    const Eigen::Matrix3d Jr = SO3d::RightJacobian(phi);
    const Eigen::Matrix3d Jl = SO3d::LeftJacobian(phi);
    const Eigen::Matrix3d R = SO3d::Exp(phi).Matrix();
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    EXPECT_LT(RelativeError(Jl, R * Jr), 1e-15);
    EXPECT_LT(RelativeError(Jr * SO3d::RightJacobianInverse(phi), I), 1e-14);
    EXPECT_LT(RelativeError(SO3d::RightJacobianInverse(phi) * Jr, I), 1e-14);
    EXPECT_LT(RelativeError(Jl * SO3d::LeftJacobianInverse(phi), I), 1e-14);
    // Coefficients of Jr = I - a hat + b hat^2 against their series in long double,
    // a = sum (-1)^k t^2k / (2k+2)!, b = sum (-1)^k t^2k / (2k+3)!.
    long double a = 0, b = 0, term_a = 0.5L, term_b = 1.0L / 6;
    const long double t2 = static_cast<long double>(phi.squaredNorm());
    for (int k = 0; k < 30; ++k) {
      a += term_a;
      b += term_b;
      term_a *= -t2 / ((2 * k + 3) * (2 * k + 4));
      term_b *= -t2 / ((2 * k + 4) * (2 * k + 5));
    }
    double a_d, b_d;
    SO3d::JacobianCoefficients(phi, &a_d, &b_d);
    EXPECT_NEAR(a_d, static_cast<double>(a), 2e-16);
    // b's closed form (t - sin t) / t^3 loses ~6 eps / t^2 just above kSmallAngle; b hat^2 is
    // still accurate to ~1e-16 there.
    EXPECT_NEAR(b_d, static_cast<double>(b), angle < 1e-2 ? 2e-16 : 2e-12);
    // The definition: Exp(phi + d) = Exp(phi) Exp(Jr d).
    const auto numeric = NumericJacobian<3, 3>(
        [&](const Eigen::Vector3d& d) { return BoxMinus(SO3d::Exp(phi + d), SO3d::Exp(phi)); });
    EXPECT_LT(RelativeError(Jr, numeric), kNumericTolerance);
  }
}

// ---------------------------------------------------------------------------------------------
// SE3 and Sim3 specifics.

template <typename G>
class SmallAdjointTest : public testing::Test {};
using MatrixGroups = testing::Types<SE3d, Sim3d>;
TYPED_TEST_SUITE(SmallAdjointTest, MatrixGroups);

TYPED_TEST(SmallAdjointTest, IsTheLieBracketAndGeneratesAdjoint) {
  using G = TypeParam;
  std::mt19937 rng(18);
  for (int trial = 0; trial < 50; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 18, trial " << trial);
    const Vec<G::kDof> x = RandomTangent<G>(rng, kPi);
    const Vec<G::kDof> y = RandomTangent<G>(rng, kPi);
    const auto X = G::Hat(x);
    const auto Y = G::Hat(y);
    EXPECT_LT(RelativeError(G::Hat(G::SmallAdjoint(x) * y), X * Y - Y * X), 1e-14);
    const Eigen::Matrix<long double, G::kDof, G::kDof> ad =
        G::SmallAdjoint(x).template cast<long double>();
    const Mat<G::kDof, G::kDof> exp_ad = ad.exp().template cast<double>();
    EXPECT_LT(RelativeError(G::Exp(x).Adjoint(), exp_ad), 1e-13);
  }
}

TEST(SE3, ExpOfPureTranslationAndPureRotation) {
  Vec<6> xi;
  xi << 1.0, -2.0, 3.0, 0.0, 0.0, 0.0;
  EXPECT_EQ(SE3d::Exp(xi).translation(), Eigen::Vector3d(1.0, -2.0, 3.0));
  EXPECT_EQ(SE3d::Exp(xi).rotation().Matrix(), Eigen::Matrix3d::Identity());
  xi << 0.0, 0.0, 0.0, 0.0, 0.0, kPi / 2;
  const SE3d T = SE3d::Exp(xi);
  EXPECT_LT((T * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-15);
  EXPECT_EQ(T.translation(), Eigen::Vector3d::Zero());
  // A screw: rotation pi/2 about z with velocity 1 along z moves the origin by 1 along z.
  xi << 0.0, 0.0, 1.0, 0.0, 0.0, kPi / 2;
  EXPECT_LT((SE3d::Exp(xi).translation() - Eigen::Vector3d(0, 0, 1)).norm(), 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Sim3::W against numeric integration of exp(sigma u) Exp(phi u) over u in [0, 1].

Eigen::Matrix3d IntegratedW(const Eigen::Vector3d& phi, double sigma) {
  using M = Eigen::Matrix<long double, 3, 3>;
  // 5-point Gauss-Legendre on 64 panels: exact to long double precision for |sigma|, t <= 20.
  const long double x[5] = {-0.906179845938663992797627L, -0.538469310105683091036314L, 0.0L,
                            0.538469310105683091036314L, 0.906179845938663992797627L};
  const long double w[5] = {0.236926885056189087514264L, 0.478628670499366468041292L,
                            0.568888888888888888888889L, 0.478628670499366468041292L,
                            0.236926885056189087514264L};
  const Eigen::Matrix<long double, 3, 1> v = phi.cast<long double>();
  const long double t = v.norm();
  M K;
  K << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  M sum = M::Zero();
  constexpr int kPanels = 64;
  for (int panel = 0; panel < kPanels; ++panel) {
    const long double mid = (panel + 0.5L) / kPanels;
    const long double half = 0.5L / kPanels;
    for (int k = 0; k < 5; ++k) {
      const long double u = mid + half * x[k];
      M R = M::Identity();
      if (t > 0) {
        const long double h = std::sin(t * u / 2);
        R += (std::sin(t * u) / t) * K + (2 * h * h / (t * t)) * K * K;
      }
      sum += (w[k] * half * std::exp(static_cast<long double>(sigma) * u)) * R;
    }
  }
  return sum.cast<double>();
}

TEST(Sim3, WMatchesNumericIntegrationInAllBranches) {
  std::mt19937 rng(19);
  const double angles[] = {0.0,         1e-9, 1e-5, 1e-3,       0.999999e-2, 1e-2,
                           1.000001e-2, 0.05, 1.0,  kPi - 1e-9, kPi,         5.0};
  const double sigmas[] = {0.0,      1e-12, 1e-5,     -1e-5,     1e-2, 0.5,       -0.5,
                           0.999999, 1.0,   1.000001, -0.999999, -1.0, -1.000001, 2.0,
                           -2.0,     7.0,   -7.0,     15.0,      -15.0};
  for (double angle : angles) {
    for (double sigma : sigmas) {
      const Eigen::Vector3d phi = RandomAxis(rng) * angle;
      SCOPED_TRACE(testing::Message() << "seed 19, angle " << angle << ", sigma " << sigma);
      const Eigen::Matrix3d W = Sim3d::W(phi, sigma);
      // The closed forms just above kSmallAngle lose ~2 digits to cancellation (see sim3.h).
      EXPECT_LT(RelativeError(W, IntegratedW(phi, sigma)), 3e-14);
    }
  }
}

TEST(Sim3, WReducesToLeftJacobianAtUnitScale) {
  std::mt19937 rng(20);
  for (int trial = 0; trial < 50; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 20, trial " << trial);
    const Eigen::Vector3d phi = RandomAxis(rng) * (trial * kPi / 50);
    EXPECT_LT(RelativeError(Sim3d::W(phi, 0.0), SO3d::LeftJacobian(phi)), 1e-14);
  }
  // Pure scale: W = (e^sigma - 1) / sigma I.
  EXPECT_LT(RelativeError(Sim3d::W(Eigen::Vector3d::Zero(), 2.0),
                          Eigen::Matrix3d(std::expm1(2.0) / 2.0 * Eigen::Matrix3d::Identity())),
            1e-15);
}

TEST(Sim3, ExpAndLogAtSpecialValues) {
  std::mt19937 rng(21);
  const double angles[] = {0.0, 1e-9, 1e-4, 1e-2, 0.5, 3.0, kPi - 1e-6};
  const double sigmas[] = {0.0, 1e-9, -1e-4, 0.3, -1.0, 1.0, -3.0, 4.0};
  for (double angle : angles) {
    for (double sigma : sigmas) {
      SCOPED_TRACE(testing::Message() << "seed 21, angle " << angle << ", sigma " << sigma);
      Vec<7> xi;
      xi << test::RandomVector3(rng, 2.0), RandomAxis(rng) * angle, sigma;
      const Sim3d S = Sim3d::Exp(xi);
      EXPECT_NEAR(S.scale(), std::exp(sigma), 1e-15 * std::exp(sigma));
      EXPECT_LT(RelativeError(Eigen::MatrixXd(S.Matrix()), ReferenceExp<Sim3d>(xi)), 1e-14);
      EXPECT_LT(RelativeError(S.Log(), xi), 1e-12);
    }
  }
}

TEST(Sim3, RigidPartAndConstructionFromSE3) {
  std::mt19937 rng(22);
  const SE3d T = test::RandomPose(rng);
  const Sim3d S(T);
  EXPECT_EQ(S.scale(), 1.0);
  EXPECT_EQ(S.Rigid().Matrix(), T.Matrix());
  EXPECT_EQ(S.Matrix(), T.Matrix());
}

// ---------------------------------------------------------------------------------------------
// ceres::Jet instantiations: derivative parts against numeric differences of the double code.

template <int N>
using Jet = ceres::Jet<double, N>;

// Seeds x as the N infinitesimal parts.
template <int N>
Eigen::Matrix<Jet<N>, N, 1> Seed(const Vec<N>& x) {
  Eigen::Matrix<Jet<N>, N, 1> out;
  for (int k = 0; k < N; ++k) out(k) = Jet<N>(x(k), k);
  return out;
}

// Value and Jacobian of a Jet-valued matrix expression, flattened column-major.
template <int N, typename Derived>
std::pair<Eigen::VectorXd, Eigen::MatrixXd> Split(const Eigen::MatrixBase<Derived>& m) {
  const Eigen::Index size = m.size();
  Eigen::VectorXd value(size);
  Eigen::MatrixXd jacobian(size, N);
  for (Eigen::Index k = 0; k < size; ++k) {
    value(k) = m(k % m.rows(), k / m.rows()).a;
    jacobian.row(k) = m(k % m.rows(), k / m.rows()).v.transpose();
  }
  return {value, jacobian};
}

template <int N, typename F>
Eigen::MatrixXd NumericFlatJacobian(const F& f, const Vec<N>& x) {
  const Eigen::Index size = f(x).size();
  Eigen::MatrixXd J(size, N);
  for (int k = 0; k < N; ++k) {
    Vec<N> d = Vec<N>::Zero();
    d(k) = kStep;
    const Eigen::MatrixXd plus = f(x + d), minus = f(x - d);
    J.col(k) = Eigen::Map<const Eigen::VectorXd>(plus.data(), size) -
               Eigen::Map<const Eigen::VectorXd>(minus.data(), size);
    J.col(k) /= 2.0 * kStep;
  }
  return J;
}

// Checks that the Jet version of f (templated functor) has the double value and the numeric
// derivative at x.
template <int N, typename F>
void ExpectJetMatchesNumeric(const F& f, const Vec<N>& x) {
  const auto jet = Split<N>(f(Seed<N>(x)));
  const Eigen::MatrixXd value = f(x);
  EXPECT_LT(RelativeError(jet.first, Eigen::Map<const Eigen::VectorXd>(value.data(), value.size())),
            1e-15);
  const Eigen::MatrixXd numeric =
      NumericFlatJacobian<N>([&](const Vec<N>& y) -> Eigen::MatrixXd { return f(y); }, x);
  EXPECT_LT(RelativeError(jet.second, numeric), kNumericTolerance);
}

const double kJetAngles[] = {0.0,  1e-9, 1e-5, 1e-3,       0.999999e-2, 1.000001e-2,
                             0.15, 1.0,  3.0,  kPi - 1e-4, kPi + 0.5};

struct SO3ExpMatrix {
  template <typename T>
  Eigen::Matrix<T, 3, 3> operator()(const Eigen::Matrix<T, 3, 1>& phi) const {
    return SO3<T>::Exp(phi).Matrix();
  }
};
// Log(R0 Exp(d)) - its derivative is Jr^-1(Log R0).
struct SO3LogOfPerturbed {
  SO3d R0;
  template <typename T>
  Eigen::Matrix<T, 3, 1> operator()(const Eigen::Matrix<T, 3, 1>& d) const {
    return (R0.Cast<T>() * SO3<T>::Exp(d)).Log();
  }
};
// Act(R0 Exp(d), p0): the derivative is the analytic d_rp_d_r.
struct SO3ActOfPerturbed {
  SO3d R0;
  Eigen::Vector3d p0;
  template <typename T>
  Eigen::Matrix<T, 3, 1> operator()(const Eigen::Matrix<T, 3, 1>& d) const {
    return (R0.Cast<T>() * SO3<T>::Exp(d)).Act(p0.cast<T>(), nullptr, nullptr);
  }
};
struct SO3ActOnPoint {
  SO3d R0;
  template <typename T>
  Eigen::Matrix<T, 3, 1> operator()(const Eigen::Matrix<T, 3, 1>& p) const {
    return R0.Cast<T>() * p;
  }
};

TEST(SO3Jet, ExpLogActMatchNumeric) {
  std::mt19937 rng(23);
  for (double angle : kJetAngles) {
    SCOPED_TRACE(testing::Message() << "seed 23, angle " << angle);
    const Eigen::Vector3d phi = RandomAxis(rng) * angle;
    ExpectJetMatchesNumeric<3>(SO3ExpMatrix(), phi);
    const SO3d R0 = SO3d::Exp(phi);
    const SO3LogOfPerturbed log{R0};
    ExpectJetMatchesNumeric<3>(log, Eigen::Vector3d::Zero());
    EXPECT_LT(RelativeError(Split<3>(log(Seed<3>(Eigen::Vector3d::Zero()))).second,
                            SO3d::RightJacobianInverse(R0.Log())),
              1e-12);
    const Eigen::Vector3d p0 = test::RandomVector3(rng, 3.0);
    const SO3ActOfPerturbed act{R0, p0};
    ExpectJetMatchesNumeric<3>(act, Eigen::Vector3d::Zero());
    Eigen::Matrix3d J_r;
    R0.Act(p0, &J_r, nullptr);
    EXPECT_LT(RelativeError(Split<3>(act(Seed<3>(Eigen::Vector3d::Zero()))).second, J_r), 1e-14);
    ExpectJetMatchesNumeric<3>(SO3ActOnPoint{R0}, p0);
  }
  // A stored quaternion with w < 0 (Log flips its sign).
  const SO3d negative(Eigen::Quaterniond(-0.3, 0.5, 0.1, -0.2));
  ASSERT_LT(negative.quaternion().w(), 0.0);
  ExpectJetMatchesNumeric<3>(SO3LogOfPerturbed{negative}, Eigen::Vector3d::Zero());
  ExpectJetMatchesNumeric<3>(SO3LogOfPerturbed{SO3d(Eigen::Quaterniond(-1, 0, 0, 0))},
                             Eigen::Vector3d::Zero());
}

struct SE3ExpMatrix {
  template <typename T>
  Eigen::Matrix<T, 4, 4> operator()(const Eigen::Matrix<T, 6, 1>& xi) const {
    return SE3<T>::Exp(xi).Matrix();
  }
};
struct SE3LogOfPerturbed {
  SE3d T0;
  template <typename T>
  Eigen::Matrix<T, 6, 1> operator()(const Eigen::Matrix<T, 6, 1>& d) const {
    return (T0.Cast<T>() * SE3<T>::Exp(d)).Log();
  }
};
struct SE3ActOfPerturbed {
  SE3d T0;
  Eigen::Vector3d p0;
  template <typename T>
  Eigen::Matrix<T, 3, 1> operator()(const Eigen::Matrix<T, 6, 1>& d) const {
    return (T0.Cast<T>() * SE3<T>::Exp(d)).Act(p0.cast<T>(), nullptr, nullptr);
  }
};

TEST(SE3Jet, ExpLogActMatchNumeric) {
  std::mt19937 rng(24);
  for (double angle : kJetAngles) {
    SCOPED_TRACE(testing::Message() << "seed 24, angle " << angle);
    Vec<6> xi;
    xi << test::RandomVector3(rng, 2.0), RandomAxis(rng) * angle;
    ExpectJetMatchesNumeric<6>(SE3ExpMatrix(), xi);
    const SE3d T0 = SE3d::Exp(xi);
    const SE3LogOfPerturbed log{T0};
    ExpectJetMatchesNumeric<6>(log, Vec<6>::Zero());
    EXPECT_LT(RelativeError(Split<6>(log(Seed<6>(Vec<6>::Zero()))).second,
                            SE3d::RightJacobianInverse(T0.Log())),
              1e-11);
    const Eigen::Vector3d p0 = test::RandomVector3(rng, 3.0);
    ExpectJetMatchesNumeric<6>(SE3ActOfPerturbed{T0, p0}, Vec<6>::Zero());
  }
}

struct Sim3W {
  template <typename T>
  Eigen::Matrix<T, 3, 3> operator()(const Eigen::Matrix<T, 4, 1>& x) const {
    return Sim3<T>::W(x.template head<3>(), x(3));
  }
};
struct Sim3ExpMatrix {
  template <typename T>
  Eigen::Matrix<T, 4, 4> operator()(const Eigen::Matrix<T, 7, 1>& xi) const {
    return Sim3<T>::Exp(xi).Matrix();
  }
};
struct Sim3LogOfPerturbed {
  Sim3d S0;
  template <typename T>
  Eigen::Matrix<T, 7, 1> operator()(const Eigen::Matrix<T, 7, 1>& d) const {
    return (S0.Cast<T>() * Sim3<T>::Exp(d)).Log();
  }
};
struct Sim3ActOfPerturbed {
  Sim3d S0;
  Eigen::Vector3d p0;
  template <typename T>
  Eigen::Matrix<T, 3, 1> operator()(const Eigen::Matrix<T, 7, 1>& d) const {
    return (S0.Cast<T>() * Sim3<T>::Exp(d)).Act(p0.cast<T>(), nullptr, nullptr);
  }
};

TEST(Sim3Jet, WExpLogActMatchNumeric) {
  std::mt19937 rng(25);
  const double sigmas[] = {0.0, 1e-9, -1e-4, 0.5, -0.999999, 1.000001, -2.5, 4.0};
  for (double angle : kJetAngles) {
    for (double sigma : sigmas) {
      SCOPED_TRACE(testing::Message() << "seed 25, angle " << angle << ", sigma " << sigma);
      const Eigen::Vector3d phi = RandomAxis(rng) * angle;
      Vec<4> x;
      x << phi, sigma;
      ExpectJetMatchesNumeric<4>(Sim3W(), x);
      Vec<7> xi;
      xi << test::RandomVector3(rng, 2.0), phi, sigma;
      ExpectJetMatchesNumeric<7>(Sim3ExpMatrix(), xi);
      const Sim3d S0 = Sim3d::Exp(xi);
      ExpectJetMatchesNumeric<7>(Sim3LogOfPerturbed{S0}, Vec<7>::Zero());
      ExpectJetMatchesNumeric<7>(Sim3ActOfPerturbed{S0, test::RandomVector3(rng, 3.0)},
                                 Vec<7>::Zero());
    }
  }
}

}  // namespace
}  // namespace cairn::factors
