#include "cairn/backend/smoother.h"

#include <cmath>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "backend/synthetic_stream_map.h"
#include "cairn/backend/marginalization.h"
#include "common/synthetic_stereo_stream.h"

namespace cairn::backend {
namespace {

using factors::SE3d;
using ::testing::HasSubstr;

// ---- Options -------------------------------------------------------------------------------

TEST(SmootherOptionsTest, DefaultsPassAndBadFieldsAreNamed) {
  EXPECT_NO_THROW(SmootherOptions().Check());
  auto expect_bad = [](auto mutate, const std::string& field) {
    SmootherOptions o;
    mutate(o);
    try {
      o.Check();
      ADD_FAILURE() << "no exception for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("SmootherOptions." + field));
    }
  };
  expect_bad([](SmootherOptions& o) { o.window_size = 1; }, "window_size");
  expect_bad([](SmootherOptions& o) { o.num_covisible_keyframes = -1; }, "num_covisible_keyframes");
  expect_bad(
      [](SmootherOptions& o) {
        o.num_covisible_keyframes = 2;
        o.leave_policy = LeavePolicy::kMarginalize;
      },
      "num_covisible_keyframes");
  expect_bad([](SmootherOptions& o) { o.min_covisibility_weight = 0; }, "min_covisibility_weight");
  expect_bad([](SmootherOptions& o) { o.max_fixed_keyframes = -1; }, "max_fixed_keyframes");
  expect_bad([](SmootherOptions& o) { o.solver.linear_solver = ceres::DENSE_QR; },
             "solver.linear_solver");
  expect_bad([](SmootherOptions& o) { o.solver.loss_scale = 0.0; }, "solver.loss_scale");
  expect_bad([](SmootherOptions& o) { o.chi2_mono = -1.0; }, "chi2_mono");
  expect_bad([](SmootherOptions& o) { o.chi2_stereo = std::nan(""); }, "chi2_stereo");
  expect_bad([](SmootherOptions& o) { o.chi2_depth = 0.0; }, "chi2_depth");
  expect_bad([](SmootherOptions& o) { o.solver.max_iterations = 0; }, "solver.max_iterations");
  expect_bad([](SmootherOptions& o) { o.max_resolve_iterations = 0; }, "max_resolve_iterations");
  expect_bad([](SmootherOptions& o) { o.solver.function_tolerance = -1.0; },
             "solver.function_tolerance");
  expect_bad([](SmootherOptions& o) { o.solver.num_threads = 0; }, "solver.num_threads");
  expect_bad([](SmootherOptions& o) { o.solver.gradient_tolerance = -1.0; },
             "solver.gradient_tolerance");
  expect_bad([](SmootherOptions& o) { o.gravity.x() = INFINITY; }, "gravity");
  expect_bad(
      [](SmootherOptions& o) { o.tracked_landmarks = static_cast<TrackedLandmarkPolicy>(7); },
      "tracked_landmarks");
  SmootherOptions bad;
  bad.window_size = 1;
  EXPECT_THROW(Smoother(bad, factors::CameraRig()), std::invalid_argument);
  EXPECT_THROW(Smoother(SmootherOptions(), factors::CameraRig()), std::invalid_argument);
}

TEST(SmootherOptionsTest, EnumNamesRoundTrip) {
  for (LeavePolicy p : {LeavePolicy::kFix, LeavePolicy::kMarginalize}) {
    EXPECT_EQ(LeavePolicyFromString(ToString(p)), p);
  }
  try {
    LeavePolicyFromString("drop");
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("fix, marginalize"));
  }
  for (TrackedLandmarkPolicy p :
       {TrackedLandmarkPolicy::kCondition, TrackedLandmarkPolicy::kMarginalize,
        TrackedLandmarkPolicy::kDrop}) {
    EXPECT_EQ(TrackedLandmarkPolicyFromString(ToString(p)), p);
  }
  EXPECT_THROW(TrackedLandmarkPolicyFromString("fix"), std::invalid_argument);
  // The robust loss names are factors::SolverOptions' (tests/factors/solver_options_test.cc).
  EXPECT_EQ(RobustLossFromString("cauchy"), RobustLoss::kCauchy);
}

// ---- Linear-Gaussian marginalisation -------------------------------------------------------

// A linear residual A_1 x_1 + ... - z, whitened by 1/sigma (Euclidean blocks of size 3).
class LinearFactor final : public ceres::CostFunction {
 public:
  LinearFactor(std::vector<Eigen::Matrix3d> A, const Eigen::Vector3d& z, double sigma)
      : A_(std::move(A)), z_(z), w_(1.0 / sigma) {
    set_num_residuals(3);
    for (size_t i = 0; i < A_.size(); ++i) mutable_parameter_block_sizes()->push_back(3);
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = -z_;
    for (size_t i = 0; i < A_.size(); ++i) r += A_[i] * Eigen::Map<const Eigen::Vector3d>(x[i]);
    r *= w_;
    if (jacobians != nullptr) {
      for (size_t i = 0; i < A_.size(); ++i) {
        if (jacobians[i] == nullptr) continue;
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> J(jacobians[i]);
        J = w_ * A_[i];
      }
    }
    return true;
  }

 private:
  const std::vector<Eigen::Matrix3d> A_;
  const Eigen::Vector3d z_;
  const double w_;
};

struct LinearTerm {
  std::vector<int> vars;  // indices into the variable list
  std::vector<Eigen::Matrix3d> A;
  Eigen::Vector3d z;
  double sigma;
};

ceres::Solver::Options ExactSolverOptions() {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = 50;
  o.function_tolerance = 1e-16;
  o.gradient_tolerance = 1e-16;
  o.parameter_tolerance = 1e-16;
  // Nearly undamped: Gauss-Newton steps solve a linear problem exactly.
  o.initial_trust_region_radius = 1e8;
  o.max_trust_region_radius = 1e12;
  // At the optimum round-off makes the model decrease <= 0 ("invalid" steps): not a failure.
  o.max_num_consecutive_invalid_steps = 100;
  o.logging_type = ceres::SILENT;
  return o;
}

// A chain of 3D positions x_i (absolute prior on x_0, odometry x_{i+1} - x_i, skip edges
// x_{i+2} - x_i, absolute "GPS" terms every 4th) and landmarks l_j = x_j + m_j seen from x_j,
// x_{j+1}, x_{j+2} through random linear maps. Sliding window of 5 positions: the oldest position
// and the landmarks it sees are marginalised (landmarks eliminated first) after each window solve.
// For a linear-Gaussian problem the marginal is exact, so the final window equals the batch.
TEST(MarginalizationTest, MarginalizeThenSolveEqualsBatchOnLinearGaussianChain) {
  for (unsigned seed = 0; seed < 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    auto random_vector = [&] { return Eigen::Vector3d(n(rng), n(rng), n(rng)); };
    auto random_matrix = [&] {
      Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
      for (int i = 0; i < 9; ++i) A.data()[i] += 0.3 * n(rng);
      return A;
    };
    const int num_positions = 30;
    const int window = 5;
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    // Variables 0..29: positions, 30 + j: landmark j (seen by positions j, j+1, j+2).
    const int num_landmarks = num_positions - 2;
    std::vector<std::vector<LinearTerm>> terms_at(num_positions);  // by newest position
    terms_at[0].push_back({{0}, {I}, random_vector(), 0.1});
    for (int i = 1; i < num_positions; ++i) {
      terms_at[i].push_back({{i - 1, i}, {-I, I}, random_vector(), 0.05});
      if (i >= 2) terms_at[i].push_back({{i - 2, i}, {-I, I}, random_vector(), 0.2});
      if (i % 4 == 0) terms_at[i].push_back({{i}, {I}, random_vector(), 1.0});
    }
    for (int j = 0; j < num_landmarks; ++j) {
      for (int k = j; k < j + 3; ++k) {
        terms_at[k].push_back(
            {{k, num_positions + j}, {-random_matrix(), random_matrix()}, random_vector(), 0.3});
      }
    }
    // Batch.
    std::vector<Eigen::Vector3d> batch(num_positions + num_landmarks, Eigen::Vector3d::Zero());
    {
      ceres::Problem problem;
      for (const auto& terms : terms_at) {
        for (const LinearTerm& t : terms) {
          std::vector<double*> blocks;
          for (int v : t.vars) blocks.push_back(batch[v].data());
          problem.AddResidualBlock(new LinearFactor(t.A, t.z, t.sigma), nullptr, blocks);
        }
      }
      ceres::Solver::Summary summary;
      ceres::Solve(ExactSolverOptions(), &problem, &summary);
      ASSERT_TRUE(summary.IsSolutionUsable());
    }
    // Sliding window with marginalisation.
    std::vector<Eigen::Vector3d> x(num_positions + num_landmarks, Eigen::Vector3d::Zero());
    std::set<int> marginalized;
    std::vector<LinearTerm> active;
    std::vector<MarginalizationResult> priors;
    auto solve_window = [&](ceres::Problem* problem,
                            std::vector<std::pair<ceres::ResidualBlockId, int>>* ids) {
      for (size_t t = 0; t < active.size(); ++t) {
        std::vector<double*> blocks;
        for (int v : active[t].vars) blocks.push_back(x[v].data());
        ids->push_back(
            {problem->AddResidualBlock(new LinearFactor(active[t].A, active[t].z, active[t].sigma),
                                       nullptr, blocks),
             static_cast<int>(t)});
      }
      for (const MarginalizationResult& p : priors) {
        ids->push_back(
            {problem->AddResidualBlock(new factors::MarginalizationPriorCostFunction(p.prior),
                                       nullptr, p.kept_blocks),
             -1});
      }
      ceres::Solver::Summary summary;
      ceres::Solve(ExactSolverOptions(), problem, &summary);
      ASSERT_TRUE(summary.IsSolutionUsable());
    };
    for (int i = 0; i < num_positions; ++i) {
      for (const LinearTerm& t : terms_at[i]) active.push_back(t);
      ceres::Problem problem;
      std::vector<std::pair<ceres::ResidualBlockId, int>> ids;
      solve_window(&problem, &ids);
      if (i + 1 < window || i + 1 == num_positions) continue;
      // Marginalise position `oldest` and its landmarks with every term touching them.
      const int oldest = i + 1 - window;
      std::set<int> leaving = {oldest};
      for (int j = std::max(0, oldest - 2); j <= oldest; ++j) {
        if (j < num_landmarks && marginalized.count(num_positions + j) == 0) {
          leaving.insert(num_positions + j);
        }
      }
      std::vector<ceres::ResidualBlockId> residuals;
      std::vector<LinearTerm> remaining;
      for (const auto& [id, t] : ids) {
        bool touches = t < 0;  // the single prior always touches the oldest position
        if (t >= 0) {
          for (int v : active[t].vars) touches = touches || leaving.count(v) > 0;
        }
        if (touches) {
          residuals.push_back(id);
        } else {
          remaining.push_back(active[t]);
        }
      }
      std::vector<double*> first, others;
      for (int v : leaving) (v >= num_positions ? first : others).push_back(x[v].data());
      MarginalizationResult result;
      ASSERT_TRUE(LinearizeAndMarginalize(&problem, residuals, first, others, &result));
      // The prior is over blocks of this problem; store values, re-point to x (same storage).
      priors = {result};
      active = remaining;
      marginalized.insert(leaving.begin(), leaving.end());
    }
    // Compare the variables never marginalised with the batch solution.
    int compared = 0;
    for (int v = 0; v < num_positions + num_landmarks; ++v) {
      if (marginalized.count(v) > 0) continue;
      EXPECT_LT((x[v] - batch[v]).cwiseAbs().maxCoeff(), 1e-8) << "variable " << v;
      ++compared;
    }
    EXPECT_GE(compared, window);
  }
}

TEST(MarginalizationTest, RejectsMalformedInput) {
  ceres::Problem problem;
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero(),
                  c = Eigen::Vector3d::Zero();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const auto id =
      problem.AddResidualBlock(new LinearFactor({I, I, I}, Eigen::Vector3d::Ones(), 1.0), nullptr,
                               a.data(), b.data(), c.data());
  MarginalizationResult result;
  // Two eliminate_first blocks in one residual.
  EXPECT_THROW(LinearizeAndMarginalize(&problem, {id}, {a.data(), b.data()}, {}, &result),
               std::invalid_argument);
  // A block in both lists.
  EXPECT_THROW(LinearizeAndMarginalize(&problem, {id}, {a.data()}, {a.data()}, &result),
               std::invalid_argument);
  Eigen::Vector3d unknown;
  EXPECT_THROW(LinearizeAndMarginalize(&problem, {id}, {}, {unknown.data()}, &result),
               std::invalid_argument);
  // Nothing kept.
  EXPECT_FALSE(LinearizeAndMarginalize(&problem, {id}, {a.data()}, {b.data(), c.data()}, &result));
  // One residual over a, b, c: after eliminating a it carries no information on c.
  EXPECT_FALSE(LinearizeAndMarginalize(&problem, {id}, {a.data()}, {b.data()}, &result));
  // A second residual on c alone: the prior on c is its information, H* = I (J^T J = I).
  const auto id2 = problem.AddResidualBlock(new LinearFactor({I}, Eigen::Vector3d::Ones(), 1.0),
                                            nullptr, c.data());
  ASSERT_TRUE(LinearizeAndMarginalize(&problem, {id, id2}, {a.data()}, {b.data()}, &result));
  EXPECT_EQ(result.kept_blocks, std::vector<double*>{c.data()});
  EXPECT_TRUE((result.prior.J.transpose() * result.prior.J).isApprox(I, 1e-12));
}

// The prior must not depend on where the landmark blocks live in memory (the elimination follows
// the eliminate_first order), so that a run gives the same bits in every process.
TEST(MarginalizationTest, PriorDoesNotDependOnBlockAddresses) {
  std::mt19937 rng(17);
  std::normal_distribution<double> n(0.0, 1.0);
  auto random_matrix = [&] {
    Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
    for (int i = 0; i < 9; ++i) A.data()[i] += 0.3 * n(rng);
    return A;
  };
  constexpr int kLandmarks = 12;
  struct Term {
    Eigen::Matrix3d A0, A1, A_landmark;
    Eigen::Vector3d z;
  };
  std::vector<Term> terms;  // two per landmark, each A0 x0 + A1 x1 + A l_j - z
  terms.reserve(2 * kLandmarks);
  for (int j = 0; j < 2 * kLandmarks; ++j) {
    terms.push_back({random_matrix(), random_matrix(), random_matrix(),
                     Eigen::Vector3d(n(rng), n(rng), n(rng))});
  }
  // `reversed`: landmark j is stored at slot kLandmarks - 1 - j (addresses in the opposite order).
  auto marginalize = [&](bool reversed) {
    std::vector<Eigen::Vector3d> poses(2, Eigen::Vector3d(0.1, -0.2, 0.3));
    std::vector<Eigen::Vector3d> storage(kLandmarks, Eigen::Vector3d(1.0, 2.0, 3.0));
    auto landmark = [&](int j) { return storage[reversed ? kLandmarks - 1 - j : j].data(); };
    ceres::Problem problem;
    std::vector<ceres::ResidualBlockId> ids;
    for (int j = 0; j < 2 * kLandmarks; ++j) {
      const Term& t = terms[j];
      ids.push_back(problem.AddResidualBlock(new LinearFactor({t.A0, t.A1, t.A_landmark}, t.z, 0.5),
                                             nullptr, poses[0].data(), poses[1].data(),
                                             landmark(j / 2)));
    }
    std::vector<double*> first;
    first.reserve(kLandmarks);
    for (int j = 0; j < kLandmarks; ++j) first.push_back(landmark(j));
    MarginalizationResult result;
    EXPECT_TRUE(LinearizeAndMarginalize(&problem, ids, first, {poses[1].data()}, &result));
    return result.prior;
  };
  const factors::MarginalizationPrior a = marginalize(false);
  const factors::MarginalizationPrior b = marginalize(true);
  ASSERT_EQ(a.J.rows(), b.J.rows());
  ASSERT_EQ(a.J.cols(), 3);
  EXPECT_TRUE((a.J.array() == b.J.array()).all()) << a.J - b.J;  // bit for bit
  EXPECT_TRUE((a.r0.array() == b.r0.array()).all()) << a.r0 - b.r0;
}

// ---- The smoother on a synthetic stereo stream ---------------------------------------------

struct RunResult {
  std::vector<SE3d> estimate;
  int outliers_removed = 0;
  int marginalized = 0;
  double max_window = 0;
  int priors = 0;
  int max_fixed = 0;  // largest SmootherSummary::num_fixed_keyframes
};

RunResult RunStream(const test::SyntheticStereoStream& stream, const SmootherOptions& options) {
  Smoother smoother(options, stream.rig);
  RunResult out;
  const double sigma = stream.options.pixel_sigma;
  for (size_t k = 0; k < stream.keyframes.size(); ++k) {
    const test::StreamKeyframe& kf = stream.keyframes[k];
    SE3d init = kf.world_from_body_true;  // the first keyframe defines the gauge
    if (k == 1) {
      init = out.estimate[0] *
             (stream.keyframes[0].world_from_body_true.Inverse() * kf.world_from_body_true);
    } else if (k >= 2) {
      init = test::PredictConstantVelocity(out.estimate[k - 2], out.estimate[k - 1]);
    }
    const SmootherSummary s =
        smoother.InsertKeyframe(test::ToBackendKeyframe(kf, init, sigma, &smoother.map()),
                                test::ToBackendLandmarks(kf, init));
    EXPECT_EQ(s.keyframe_id, kf.id);
    EXPECT_LE(s.window_size, options.window_size + options.num_covisible_keyframes);
    EXPECT_LE(s.final_cost, s.initial_cost + 1e-9);
    out.outliers_removed += s.outliers_removed;
    out.marginalized += s.marginalized_keyframes;
    out.max_window = std::max<double>(out.max_window, s.window_size);
    out.max_fixed = std::max(out.max_fixed, s.num_fixed_keyframes);
    out.estimate.clear();
    const auto lock = smoother.map().ReadLock();
    for (size_t j = 0; j <= k; ++j) {
      out.estimate.push_back(smoother.map().keyframe(static_cast<KeyframeId>(j)).WorldFromBody());
    }
  }
  smoother.map().Check();
  out.priors = smoother.num_priors();
  return out;
}

double PositionRmse(const test::SyntheticStereoStream& stream, const std::vector<SE3d>& est) {
  double sse = 0.0;
  for (size_t k = 0; k < est.size(); ++k) {
    sse += (est[k].translation() - stream.keyframes[k].world_from_body_true.translation())
               .squaredNorm();
  }
  return std::sqrt(sse / static_cast<double>(est.size()));
}

// Drift bound. Each keyframe is registered against ~60 stereo landmarks at a median depth of ~3 m;
// with sigma = 0.7 px and f = 460 px one landmark fixes its bearing to ~1.5e-3 rad, so a keyframe's
// rotation relative to the window is known to ~1.5e-3 / sqrt(60) ~ 2e-4 rad and its translation to
// ~3 m * 2e-4 ~ 0.6 mm. Landmarks are tracked for ~15 keyframes, so over K = 200 keyframes (60 m)
// the window "hands over" ~13 times: a random walk of ~13 steps of ~2e-4 rad gives ~7e-4 rad of
// heading drift, i.e. ~2-4 cm of position error at the end of 60 m (the lever arm grows along the
// path), plus ~2 mm from the translation walk. No loop closure, and the gauge is the first
// keyframe, so the error is measured without alignment: we require a final position error < 15 cm
// and an RMSE over the trajectory < 6 cm (3-4 x the estimate; kMarginalize with VINS-style
// tracked landmarks loses some information, see smoother.h). Constant-velocity dead reckoning (no
// optimisation) leaves the path by metres.
TEST(SmootherTest, StereoSequenceStaysWithinDriftBoundForBothPolicies) {
  test::StereoStreamOptions so;
  so.num_keyframes = 200;
  so.target_observations = 60;
  so.pixel_sigma = 0.7;
  so.seed = 3;
  const test::SyntheticStereoStream stream = test::SyntheticStereoStream::Generate(so);
  struct Variant {
    LeavePolicy policy;
    TrackedLandmarkPolicy tracked;
  };
  double fix_rmse = 0.0;
  for (const Variant v :
       {Variant{LeavePolicy::kFix, TrackedLandmarkPolicy::kCondition},
        Variant{LeavePolicy::kMarginalize, TrackedLandmarkPolicy::kCondition},
        Variant{LeavePolicy::kMarginalize, TrackedLandmarkPolicy::kMarginalize}}) {
    const std::string name =
        v.policy == LeavePolicy::kFix ? "fix" : std::string("marginalize/") + ToString(v.tracked);
    SCOPED_TRACE(name);
    SmootherOptions options;
    options.leave_policy = v.policy;
    options.tracked_landmarks = v.tracked;
    const RunResult r = RunStream(stream, options);
    const double rmse = PositionRmse(stream, r.estimate);
    const double final_error = (r.estimate.back().translation() -
                                stream.keyframes.back().world_from_body_true.translation())
                                   .norm();
    EXPECT_LT(rmse, 0.06);
    EXPECT_LT(final_error, 0.15);
    EXPECT_EQ(r.max_window, options.window_size);
    if (v.policy == LeavePolicy::kFix) {
      EXPECT_EQ(r.marginalized, 0);
      fix_rmse = rmse;
    } else {
      EXPECT_EQ(r.marginalized, so.num_keyframes - options.window_size + 1);
    }
    if (v.policy == LeavePolicy::kMarginalize && v.tracked == TrackedLandmarkPolicy::kCondition) {
      // Every observation kept: as accurate as kFix (which is as accurate as the batch solve on
      // this stream, cairn_bench_smoother). Without IMU nothing but the conditioned observations
      // links a leaving keyframe to the window, so no prior is left.
      EXPECT_LT(rmse, 1.05 * fix_rmse);
      EXPECT_EQ(r.priors, 0);
    } else if (v.policy == LeavePolicy::kMarginalize) {
      EXPECT_EQ(r.priors, 1);
    }
    std::printf("[ %s ] position RMSE %.4f m, final error %.4f m, %d outliers removed\n",
                name.c_str(), rmse, final_error, r.outliers_removed);
  }
}

TEST(SmootherTest, SparseSchurAndCovisibleKeyframesAgreeWithDefaults) {
  test::StereoStreamOptions so;
  so.num_keyframes = 25;
  so.target_observations = 60;
  so.seed = 5;
  const test::SyntheticStereoStream stream = test::SyntheticStereoStream::Generate(so);
  SmootherOptions dense;
  SmootherOptions sparse;
  sparse.solver.linear_solver = ceres::SPARSE_SCHUR;
  SmootherOptions covisible;
  covisible.num_covisible_keyframes = 3;
  covisible.window_size = 5;
  const double e_dense = PositionRmse(stream, RunStream(stream, dense).estimate);
  const double e_sparse = PositionRmse(stream, RunStream(stream, sparse).estimate);
  const RunResult r_covisible = RunStream(stream, covisible);
  EXPECT_NEAR(e_dense, e_sparse, 1e-3);
  EXPECT_LT(e_dense, 0.02);
  EXPECT_LT(PositionRmse(stream, r_covisible.estimate), 0.02);
  EXPECT_GT(r_covisible.max_window, covisible.window_size);  // extras were selected
}

// max_fixed_keyframes bounds the fixed keyframes of each problem (a short window whose landmarks
// long-lived keyframes also see); holding only the most covisible ones keeps the accuracy.
TEST(SmootherTest, MaxFixedKeyframesBoundsTheProblemAndKeepsTheAccuracy) {
  test::StereoStreamOptions so;
  so.num_keyframes = 40;
  so.target_observations = 60;
  so.seed = 7;
  const test::SyntheticStereoStream stream = test::SyntheticStereoStream::Generate(so);
  SmootherOptions all;
  all.window_size = 4;
  all.max_fixed_keyframes = 0;
  SmootherOptions few = all;
  few.max_fixed_keyframes = 2;
  const RunResult r_all = RunStream(stream, all);
  const RunResult r_few = RunStream(stream, few);
  const double e_all = PositionRmse(stream, r_all.estimate);
  const double e_few = PositionRmse(stream, r_few.estimate);
  std::printf("fixed keyframes: all %d (RMSE %.4f m), at most 2 (RMSE %.4f m)\n", r_all.max_fixed,
              e_all, e_few);
  EXPECT_GT(r_all.max_fixed, 2);  // the limit binds
  EXPECT_LE(r_few.max_fixed, 2);
  EXPECT_GE(r_few.max_fixed, 1);
  EXPECT_LT(e_few, std::max(1.5 * e_all, 0.01));
}

// 5 % of the re-observations are replaced by random pixels: they must be rejected by the
// chi-square test (and removed from the map), and the estimate must stay as good as without them.
TEST(SmootherTest, InjectedOutliersAreRejected) {
  test::StereoStreamOptions so;
  so.num_keyframes = 40;
  so.target_observations = 80;
  so.outlier_fraction = 0.05;
  so.seed = 11;
  const test::SyntheticStereoStream stream = test::SyntheticStereoStream::Generate(so);
  for (LeavePolicy policy : {LeavePolicy::kFix, LeavePolicy::kMarginalize}) {
    SCOPED_TRACE(ToString(policy));
    SmootherOptions options;
    options.leave_policy = policy;
    Smoother smoother(options, stream.rig);
    std::vector<SE3d> estimate;
    int removed = 0, inserted_outliers = 0, inserted = 0;
    std::vector<std::pair<KeyframeId, LandmarkId>> outliers;
    for (size_t k = 0; k < stream.keyframes.size(); ++k) {
      const auto& kf = stream.keyframes[k];
      SE3d init = kf.world_from_body_true;
      if (k == 1) {
        init = estimate[0] *
               (stream.keyframes[0].world_from_body_true.Inverse() * kf.world_from_body_true);
      } else if (k >= 2) {
        init = test::PredictConstantVelocity(estimate[k - 2], estimate[k - 1]);
      }
      Keyframe keyframe = test::ToBackendKeyframe(kf, init, so.pixel_sigma, &smoother.map());
      std::set<LandmarkId> bad;
      for (const auto& o : kf.observations) {
        if (o.is_outlier) bad.insert(o.landmark_id);
      }
      for (const Observation& o : keyframe.observations) {
        ++inserted;
        if (bad.count(o.landmark_id) > 0) {
          ++inserted_outliers;
          outliers.emplace_back(kf.id, o.landmark_id);
        }
      }
      removed +=
          smoother.InsertKeyframe(keyframe, test::ToBackendLandmarks(kf, init)).outliers_removed;
      estimate.push_back(smoother.map().keyframe(kf.id).WorldFromBody());
    }
    // Every injected outlier must be gone from the map.
    int survived = 0;
    for (const auto& [k, l] : outliers) {
      survived += smoother.map().HasLandmark(l) &&
                  smoother.map().keyframe(k).FindObservation(0, l) != nullptr;
    }
    ASSERT_GT(inserted_outliers, 80);
    EXPECT_LE(survived, inserted_outliers / 50);  // >= 98 % rejected
    EXPECT_GE(removed, inserted_outliers - survived);
    // Inliers rejected too: about 5 % (the test's false-alarm rate), bounded at 15 %.
    EXPECT_LE(removed - inserted_outliers, 0.15 * inserted);
    std::printf("[ %s ] %d outliers inserted, %d survived, %d observations removed of %d\n",
                ToString(policy), inserted_outliers, survived, removed, inserted);
    EXPECT_LT(PositionRmse(stream, estimate), 0.03);
  }
}

TEST(SmootherTest, BadInsertionThrowsAndLeavesTheMapUnchanged) {
  test::StereoStreamOptions so;
  so.num_keyframes = 3;
  so.target_observations = 30;
  const test::SyntheticStereoStream stream = test::SyntheticStereoStream::Generate(so);
  Smoother smoother(SmootherOptions(), stream.rig);
  const auto& kf0 = stream.keyframes[0];
  smoother.InsertKeyframe(test::ToBackendKeyframe(kf0, kf0.world_from_body_true, 0.7),
                          test::ToBackendLandmarks(kf0, kf0.world_from_body_true));
  const int landmarks = smoother.map().num_landmarks();
  const auto& kf1 = stream.keyframes[1];
  // Camera index outside the rig.
  Keyframe bad = test::ToBackendKeyframe(kf1, kf1.world_from_body_true, 0.7);
  bad.observations[0].camera_index = 5;
  try {
    smoother.InsertKeyframe(bad, test::ToBackendLandmarks(kf1, kf1.world_from_body_true));
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("camera_index not in the rig"));
  }
  // Unknown landmark (its new landmark list is missing): the map must be unchanged.
  bad = test::ToBackendKeyframe(kf1, kf1.world_from_body_true, 0.7);
  EXPECT_THROW(smoother.InsertKeyframe(bad, {}), std::invalid_argument);
  EXPECT_EQ(smoother.map().num_landmarks(), landmarks);
  EXPECT_EQ(smoother.map().num_keyframes(), 1);
  // Non-increasing id.
  Keyframe old = test::ToBackendKeyframe(kf0, kf0.world_from_body_true, 0.7);
  EXPECT_THROW(smoother.InsertKeyframe(old, {}), std::invalid_argument);
  EXPECT_NO_THROW(smoother.map().Check());
  // A valid insertion still works.
  const SmootherSummary s =
      smoother.InsertKeyframe(test::ToBackendKeyframe(kf1, kf1.world_from_body_true, 0.7),
                              test::ToBackendLandmarks(kf1, kf1.world_from_body_true));
  EXPECT_EQ(s.window_size, 2);
  EXPECT_EQ(smoother.Window(), (std::vector<KeyframeId>{0, 1}));
}

}  // namespace
}  // namespace cairn::backend
