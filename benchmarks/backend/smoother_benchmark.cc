// cairn_bench_smoother: runs backend::Smoother over a synthetic stereo stream (752 x 480 pinhole,
// f = 460 px, baseline 0.11 m, ~150 observations per keyframe, pixel noise sigma 0.7 px) with both
// leave policies and prints, per policy, the per-keyframe update latency (median, p95, max), the
// final ATE (RMSE of keyframe positions after SE(3) Umeyama alignment, eval::) and the ATE of a
// full batch bundle adjustment (GlobalBundleAdjustment) over the same data.
//
// --imu: IMU at EuRoC noise (200 Hz, ADIS16448 densities and random walks, a constant true bias
// plus its random walk) synthesised along the stream's true path (test::SynthesizeStreamImu,
// sim::SynthesizeImu); keyframe k carries the preintegration from keyframe k - 1, an initial
// velocity of truth + N(0, 0.05 m/s) per axis, and the previous keyframe's bias estimate (keyframe
// 0: truth + N(0, 1e-3 rad/s | 0.05 m/s^2)), which also linearises every preintegration. The
// smoother then has IMU factors in both policies, and the batch BA includes them too.
//
//   cairn_bench_smoother [--keyframes 300] [--window 10] [--observations 150] [--sigma 0.7]
//                        [--solver dense|sparse] [--iterations 10] [--resolve-iterations 5]
//                        [--threads 1] [--seed 1]
//                        [--tracked condition|marginalize|drop] [--okvis] [--imu]
//                        [--json]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <exception>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "backend/synthetic_stream_map.h"
#include "benchmark_main.h"
#include "cairn/backend/global_bundle_adjustment.h"
#include "cairn/backend/smoother.h"
#include "cairn/eval/alignment.h"
#include "cairn/eval/metrics.h"
#include "common/synthetic_stereo_stream.h"
#include "common/synthetic_stream_imu.h"

namespace {

using namespace cairn;  // NOLINT: a benchmark driver
using factors::SE3d;

struct Row {
  std::string policy;
  int keyframes = 0;
  double median_ms = 0, p95_ms = 0, max_ms = 0, mean_iterations = 0, mean_observations = 0;
  double ate = 0, batch_ate = 0, ratio = 0, batch_seconds = 0;
  int outliers = 0, batch_iterations = 0;
  std::string batch_report;
  double mean_residuals = 0, mean_landmarks = 0, mean_fixed = 0;
  double cpu_median_ms = 0, cpu_p95_ms = 0, build_ms = 0, solve_ms = 0, outlier_ms = 0,
         resolve_ms = 0, marg_ms = 0, cpu_ms = 0;
};

// CPU time of the calling thread (ms): the latency without the other processes of a shared
// machine (the smoother runs single-threaded unless --threads > 1).
double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? (1 - f) * v[i] + f * v[i + 1] : v[i];
}

double Ate(const std::vector<SE3d>& truth, const std::vector<SE3d>& estimate) {
  Eigen::Matrix3Xd est(3, estimate.size()), ref(3, truth.size());
  for (size_t i = 0; i < truth.size(); ++i) {
    est.col(static_cast<Eigen::Index>(i)) = estimate[i].translation();
    ref.col(static_cast<Eigen::Index>(i)) = truth[i].translation();
  }
  const eval::Similarity S = eval::UmeyamaAlignment(est, ref, /*with_scale=*/false);
  std::vector<SE3d> aligned;
  aligned.reserve(estimate.size());
  for (const SE3d& T : estimate) aligned.push_back(S.Apply(T));
  return eval::ComputeStatistics(
             eval::AbsolutePoseErrors(truth, aligned, eval::PoseRelation::kTranslationPart))
      .rmse;
}

struct Args {
  int num_keyframes = 300, window = 10, observations = 150, threads = 1;
  int iterations = backend::SmootherOptions().solver.max_iterations;
  int resolve_iterations = backend::SmootherOptions().max_resolve_iterations;
  unsigned seed = 1;
  double sigma = 0.7;
  std::string solver = "dense";
  std::string tracked = "condition";
  bool json = false, okvis = false, imu = false;
};

void AddOptions(CLI::App* app, Args* args) {
  app->add_option("--keyframes", args->num_keyframes, "keyframes in the stream")
      ->check(CLI::Range(3, 100000));
  app->add_option("--window", args->window, "window size")->check(CLI::Range(2, 1000));
  app->add_option("--observations", args->observations, "observations per keyframe")
      ->check(CLI::Range(10, 100000));
  app->add_option("--sigma", args->sigma, "pixel noise sigma")->check(CLI::Range(0.0, 10.0));
  app->add_option("--solver", args->solver, "dense (DENSE_SCHUR) or sparse (SPARSE_SCHUR)")
      ->check(CLI::IsMember({"dense", "sparse"}));
  app->add_option("--iterations", args->iterations, "max iterations of the first solve")
      ->check(CLI::Range(1, 1000));
  app->add_option("--resolve-iterations", args->resolve_iterations,
                  "max iterations of the solve after outlier rejection")
      ->check(CLI::Range(1, 1000));
  app->add_option("--threads", args->threads, "Ceres threads")->check(CLI::Range(1, 64));
  app->add_option("--seed", args->seed, "stream seed");
  app->add_option("--tracked", args->tracked,
                  "kMarginalize: the leaving keyframe's observations of tracked landmarks "
                  "(SmootherOptions::tracked_landmarks)")
      ->check(CLI::IsMember({"condition", "marginalize", "drop"}));
  app->add_flag("--okvis", args->okvis, "the same as --tracked drop (OKVIS)");
  app->add_flag("--imu", args->imu, "IMU factors along the stream (EuRoC noise)");
  app->add_flag("--json", args->json, "print JSON instead of a table");
}

// --imu: the stream's IMU and the initial estimates of velocity and bias.
struct ImuInputs {
  test::StreamImu imu;
  std::vector<Eigen::Vector3d> initial_velocities;
  Eigen::Matrix<double, 6, 1> initial_bias;
};

ImuInputs MakeImuInputs(const Args& args, const test::SyntheticStereoStream& stream) {
  std::mt19937 rng(args.seed + 1000);
  std::normal_distribution<double> n(0.0, 1.0);
  auto noise3 = [&](double sigma) {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v(i) = sigma * n(rng);  // in order: the same bits everywhere
    return v;
  };
  test::StreamImuOptions options;
  options.true_initial_bias.gyro = Eigen::Vector3d(2e-3, -1.5e-3, 1e-3);
  options.true_initial_bias.accel = Eigen::Vector3d(0.05, -0.04, 0.03);
  options.linearization_bias.gyro = options.true_initial_bias.gyro + noise3(1e-3);
  options.linearization_bias.accel = options.true_initial_bias.accel + noise3(0.05);
  options.seed = args.seed;
  ImuInputs out;
  out.imu = test::SynthesizeStreamImu(stream, options);
  out.initial_bias = options.linearization_bias.ToVector();
  for (const Eigen::Vector3d& v : out.imu.true_velocities) {
    out.initial_velocities.emplace_back(v + noise3(0.05));
  }
  return out;
}

// The IMU part of keyframe k: its preintegration, initial velocity and bias (the previous
// keyframe's estimate in `map`).
void AttachImu(const ImuInputs& inputs, size_t k, const backend::Map& map,
               backend::Keyframe* keyframe) {
  keyframe->preintegration = inputs.imu.preintegrations[k];
  keyframe->velocity = inputs.initial_velocities[k];
  keyframe->bias = inputs.initial_bias;
  if (k > 0) {
    const auto lock = map.ReadLock();
    keyframe->bias = map.keyframe(static_cast<backend::KeyframeId>(k - 1)).bias;
  }
}

// The stream through the smoother under `policy`: per-keyframe latency and problem sizes, the
// final keyframe poses in *estimate.
Row RunSmoother(const Args& args, const test::SyntheticStereoStream& stream,
                const std::vector<SE3d>& truth, const ImuInputs* imu, backend::LeavePolicy policy,
                backend::Smoother* smoother_ptr, std::vector<SE3d>* estimate) {
  backend::Smoother& smoother = *smoother_ptr;
  const double sigma_model = std::max(args.sigma, 0.1);
  std::vector<double> latency_ms, cpu_ms;
  Row row;
  row.policy = backend::ToString(policy);
  double sum_iterations = 0, sum_obs = 0;
  for (size_t k = 0; k < stream.keyframes.size(); ++k) {
    const auto& kf = stream.keyframes[k];
    SE3d init = kf.world_from_body_true;
    if (k == 1) {
      init = (*estimate)[0] * (truth[0].Inverse() * truth[1]);
    } else if (k >= 2) {
      init = test::PredictConstantVelocity((*estimate)[k - 2], (*estimate)[k - 1]);
    }
    backend::Keyframe keyframe = test::ToBackendKeyframe(kf, init, sigma_model, &smoother.map());
    if (imu != nullptr) AttachImu(*imu, k, smoother.map(), &keyframe);
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = ThreadCpuMs();
    const backend::SmootherSummary s =
        smoother.InsertKeyframe(std::move(keyframe), test::ToBackendLandmarks(kf, init));
    cpu_ms.push_back(ThreadCpuMs() - c0);
    latency_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    sum_iterations += s.iterations;
    sum_obs += static_cast<double>(kf.observations.size());
    row.outliers += s.outliers_removed;
    row.mean_residuals += s.num_residuals;
    row.mean_landmarks += s.num_landmarks;
    row.mean_fixed += s.num_fixed_keyframes;
    row.build_ms += 1e3 * s.build_seconds;
    row.solve_ms += 1e3 * s.solve_seconds;
    row.outlier_ms += 1e3 * s.outlier_seconds;
    row.resolve_ms += 1e3 * s.resolve_seconds;
    row.marg_ms += 1e3 * s.marginalization_seconds;
    estimate->clear();
    const auto lock = smoother.map().ReadLock();
    for (size_t j = 0; j <= k; ++j) {
      estimate->push_back(
          smoother.map().keyframe(static_cast<backend::KeyframeId>(j)).WorldFromBody());
    }
  }
  row.keyframes = static_cast<int>(latency_ms.size());
  for (double* x : {&row.mean_residuals, &row.mean_landmarks, &row.mean_fixed, &row.build_ms,
                    &row.solve_ms, &row.outlier_ms, &row.resolve_ms, &row.marg_ms}) {
    *x /= row.keyframes;
  }
  row.median_ms = Percentile(latency_ms, 0.5);
  row.p95_ms = Percentile(latency_ms, 0.95);
  row.cpu_median_ms = Percentile(cpu_ms, 0.5);
  row.cpu_p95_ms = Percentile(cpu_ms, 0.95);
  row.max_ms = *std::max_element(latency_ms.begin(), latency_ms.end());
  row.mean_iterations = sum_iterations / row.keyframes;
  row.mean_observations = sum_obs / row.keyframes;
  row.ate = Ate(truth, *estimate);
  return row;
}

// Full batch BA over the same data, started from the smoother's estimate.
void RunBatch(const Args& args, const test::SyntheticStereoStream& stream,
              const std::vector<SE3d>& truth, const ImuInputs* imu,
              const backend::Smoother& smoother, const std::vector<SE3d>& estimate, Row* row) {
  const double sigma_model = std::max(args.sigma, 0.1);
  backend::Map batch;
  for (const auto& kf : stream.keyframes) {
    for (backend::Landmark l : test::ToBackendLandmarks(kf, estimate[kf.id])) {
      const auto lock = smoother.map().ReadLock();
      if (smoother.map().HasLandmark(l.id)) {
        l.point_in_world = smoother.map().landmark(l.id).point_in_world;
      }
      batch.AddLandmark(l);
    }
    backend::Keyframe keyframe = test::ToBackendKeyframe(kf, estimate[kf.id], sigma_model);
    if (imu != nullptr) {
      const auto lock = smoother.map().ReadLock();
      const backend::Keyframe& estimated = smoother.map().keyframe(kf.id);
      keyframe.preintegration = imu->imu.preintegrations[kf.id];
      keyframe.velocity = estimated.velocity;
      keyframe.bias = estimated.bias;
    }
    batch.AddKeyframe(std::move(keyframe));
  }
  backend::GlobalBundleAdjustmentOptions ba_options;
  ba_options.use_imu = imu != nullptr;
  ba_options.reject_outliers = true;
  ba_options.solver.num_threads = args.threads;
  const auto t0 = std::chrono::steady_clock::now();
  const backend::GlobalBundleAdjustmentSummary batch_summary =
      backend::GlobalBundleAdjustment(stream.rig, &batch, ba_options);
  row->batch_iterations = batch_summary.iterations;
  row->batch_report = batch_summary.ceres_report;
  row->batch_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<SE3d> batch_estimate;
  for (const auto& kf : stream.keyframes) {
    batch_estimate.push_back(batch.keyframe(kf.id).WorldFromBody());
  }
  row->batch_ate = Ate(truth, batch_estimate);
  row->ratio = row->ate / row->batch_ate;
}

void PrintJson(const std::vector<Row>& rows, const Args& args) {
  nlohmann::json out = nlohmann::json::array();
  for (const Row& r : rows) {
    out.push_back({{"policy", r.policy},
                   {"keyframes", r.keyframes},
                   {"window", args.window},
                   {"solver", args.solver},
                   {"observations_per_keyframe", r.mean_observations},
                   {"latency_median_ms", r.median_ms},
                   {"latency_p95_ms", r.p95_ms},
                   {"latency_max_ms", r.max_ms},
                   {"mean_iterations", r.mean_iterations},
                   {"outliers_removed", r.outliers},
                   {"ate_rmse_m", r.ate},
                   {"batch_ate_rmse_m", r.batch_ate},
                   {"ate_ratio", r.ratio},
                   {"batch_seconds", r.batch_seconds}});
    nlohmann::json stages;
    stages["build"] = r.build_ms;
    stages["solve"] = r.solve_ms;
    stages["outlier_rejection"] = r.outlier_ms;
    stages["resolve"] = r.resolve_ms;
    stages["marginalization"] = r.marg_ms;
    out.back()["mean_stage_ms"] = stages;
    out.back()["cpu_latency_median_ms"] = r.cpu_median_ms;
    out.back()["cpu_latency_p95_ms"] = r.cpu_p95_ms;
    out.back()["mean_residual_blocks"] = r.mean_residuals;
    out.back()["mean_landmarks"] = r.mean_landmarks;
    out.back()["mean_fixed_keyframes"] = r.mean_fixed;
    out.back()["batch_iterations"] = r.batch_iterations;
  }
  std::printf("%s\n", out.dump(2).c_str());
}

void PrintTable(const std::vector<Row>& rows) {
  std::printf("%-12s %5s %6s %9s %9s %9s %6s %8s %11s %11s %7s %8s\n", "policy", "kfs", "obs/kf",
              "median ms", "p95 ms", "max ms", "iters", "outliers", "ATE m", "batch ATE m", "ratio",
              "batch s");
  for (const Row& r : rows) {
    std::printf("%-12s %5d %6.0f %9.2f %9.2f %9.2f %6.1f %8d %11.4f %11.4f %7.3f %8.2f\n",
                r.policy.c_str(), r.keyframes, r.mean_observations, r.median_ms, r.p95_ms, r.max_ms,
                r.mean_iterations, r.outliers, r.ate, r.batch_ate, r.ratio, r.batch_seconds);
  }
  std::printf(
      "\nlatency in thread CPU time (ms; the wall times above include waiting for the CPU)\n");
  for (const Row& r : rows) {
    std::printf("%-12s median %7.2f  p95 %7.2f\n", r.policy.c_str(), r.cpu_median_ms, r.cpu_p95_ms);
  }
  std::printf("\nbatch: iterations and Ceres report\n");
  for (const Row& r : rows) {
    std::printf("%-12s %4d %s\n", r.policy.c_str(), r.batch_iterations, r.batch_report.c_str());
  }
  std::printf("\nmean problem size: residual blocks, landmarks, fixed keyframes\n");
  for (const Row& r : rows) {
    std::printf("%-12s %8.0f %8.0f %6.1f\n", r.policy.c_str(), r.mean_residuals, r.mean_landmarks,
                r.mean_fixed);
  }
  std::printf(
      "\nmean wall time per stage (ms): build, solve, outlier rejection, re-solve, "
      "marginalisation\n");
  for (const Row& r : rows) {
    std::printf("%-12s %7.2f %7.2f %7.2f %7.2f %7.2f\n", r.policy.c_str(), r.build_ms, r.solve_ms,
                r.outlier_ms, r.resolve_ms, r.marg_ms);
  }
}

int Run(int argc, char** argv) {
  CLI::App app{"Incremental smoother on a synthetic stereo stream"};
  Args args;
  AddOptions(&app, &args);
  CLI11_PARSE(app, argc, argv);

  test::StereoStreamOptions stream_options;
  stream_options.num_keyframes = args.num_keyframes;
  stream_options.target_observations = args.observations;
  stream_options.pixel_sigma = args.sigma;
  stream_options.seed = args.seed;
  const test::SyntheticStereoStream stream = test::SyntheticStereoStream::Generate(stream_options);
  std::vector<SE3d> truth;
  for (const auto& kf : stream.keyframes) truth.push_back(kf.world_from_body_true);
  std::optional<ImuInputs> imu;
  if (args.imu) {
    imu = MakeImuInputs(args, stream);
    if (!args.json) std::printf("IMU: %s\n\n", imu->imu.fit.ToString().c_str());
  }
  const ImuInputs* imu_ptr = imu.has_value() ? &*imu : nullptr;

  std::vector<Row> rows;
  for (const backend::LeavePolicy policy :
       {backend::LeavePolicy::kFix, backend::LeavePolicy::kMarginalize}) {
    backend::SmootherOptions options;
    options.window_size = args.window;
    options.leave_policy = policy;
    options.solver.linear_solver =
        args.solver == "dense" ? ceres::DENSE_SCHUR : ceres::SPARSE_SCHUR;
    options.solver.max_iterations = args.iterations;
    options.max_resolve_iterations = args.resolve_iterations;
    options.tracked_landmarks =
        backend::TrackedLandmarkPolicyFromString(args.okvis ? "drop" : args.tracked);
    options.solver.num_threads = args.threads;
    backend::Smoother smoother(options, stream.rig);
    std::vector<SE3d> estimate;
    Row row = RunSmoother(args, stream, truth, imu_ptr, policy, &smoother, &estimate);
    RunBatch(args, stream, truth, imu_ptr, smoother, estimate, &row);
    rows.push_back(row);
  }
  if (args.json) {
    PrintJson(rows, args);
  } else {
    PrintTable(rows);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return cairn::benchmarks::RunOrReport(Run, argc, argv); }
