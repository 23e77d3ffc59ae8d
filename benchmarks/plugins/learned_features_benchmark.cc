// Learned front-end timings (issue 6), ONNX Runtime on 2 intra-op threads, median of repetitions:
//   SuperPoint at 400x300 and 752x480, LightGlue at 512 and 1024 keypoints per image, ALIKE-t at
//   752x480 (EuRoC cam0 frame), ORB (plugin "orb") at 752x480 for comparison.
// SuperPoint and LightGlue are FULL-SIZE architectures with RANDOM weights
// (scripts/export_alike.py --benchmark-models; the published VGG-style SuperPoint encoder and
// heads, LightGlue with 9 layers, 256 dims, 4 heads): the timings are honest, the outputs
// meaningless. ALIKE-t uses its published weights.
//
// int8 (scripts/quantize_onnx.py; benchmarks/plugins/CMakeLists.txt writes *_int8.onnx from the
// same random models, SuperPoint calibrated on EuRoC frames other than the one timed here):
//   BM_SuperPointInt8, BM_LightGlueInt8: the same cases as the fp32 ones, int8 model.
//   BM_SuperPointInt8VsFp32, BM_LightGlueInt8VsFp32: fp32 and int8 calls INTERLEAVED in one loop
//   (order alternating), so a load change hits both; counters fp32_ms / int8_ms (median wall),
//   *_cpu2_ms (process CPU / 2 = on 2 idle cores), ratio_ms, ratio_cpu2 (int8 / fp32), and the
//   fidelity of int8 against fp32 on the same input:
//     SuperPoint: kp_within_1px = fraction of int8 detections (network output, network pixels,
//       before threshold/selection) with an fp32 detection within 1 px; desc_cosine = mean
//       cosine between the descriptors of those pairs, desc_cosine_centred the same after
//       subtracting the fp32 mean descriptor (baseline: desc_cosine_centred_random_pairs, two
//       different fp32 keypoints); kp_fp32 / kp_int8 = detection counts.
//     LightGlue: matches_reproduced = fraction of fp32 matches (i, j) that int8 also returns;
//       matches_fp32 / matches_int8 = counts (inputs: 512/1024 random unit descriptors, image 1 a
//       permuted noisy copy of image 0 so that the matcher has something to agree on).
//   The weights are random, so the features are meaningless, but the agreement still measures the
//   quantisation error of these architectures (real weights give other activation statistics:
//   check a real export's fidelity on real frames before relying on it,
//   docs/superpoint_lightglue.md).
//
// BM_LowLightThreshold: on rendered low-light frames (sim/, RenderOptions::low_light) of the
// default world, ALIKE-t keypoints and consecutive-frame mutual matches with a fixed score
// threshold versus SL-SLAM's adaptive threshold (AdaptiveThreshold of superpoint_postprocess.h
// applied to the ALIKE maxima's scores). Reported as counters (per frame, averaged).
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cairn/factors/camera.h"
#include "cairn/frontend/registry.h"
#include "cairn/plugins/alike/alike_extractor.h"
#include "cairn/plugins/alike/alike_matcher.h"
#include "cairn/plugins/superpoint_lightglue/lightglue.h"
#include "cairn/plugins/superpoint_lightglue/superpoint.h"
#include "cairn/plugins/superpoint_lightglue/superpoint_postprocess.h"
#include "cairn/sim/renderer.h"
#include "cairn/sim/world.h"

namespace cairn::plugins {
namespace {

const std::string kModels = CAIRN_BENCH_MODELS_DIR;

// CPU seconds of the whole process (every thread, ONNX Runtime's pool included).
double ProcessCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
         1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// The wall time is inflated when other processes load the machine; cpu_ms_all_threads / 2 is what
// one call would take on two otherwise idle cores (when the work splits evenly over 2 threads).
class CpuCounter {
 public:
  explicit CpuCounter(benchmark::State* state) : state_(state), start_(ProcessCpuSeconds()) {}
  ~CpuCounter() {
    const double per_call = (ProcessCpuSeconds() - start_) /
                            static_cast<double>(std::max<int64_t>(1, state_->iterations()));
    state_->counters["cpu_ms_all_threads"] = 1e3 * per_call;
    state_->counters["ms_on_2_idle_cores"] = 1e3 * per_call / 2.0;
  }

 private:
  benchmark::State* state_;
  double start_;
};

bool ModelsPresent(benchmark::State& state, const std::string& file) {
  if (!onnx_runtime::OnnxRuntimeAvailable()) {
    state.SkipWithError(onnx_runtime::OnnxRuntimeUnavailableMessage().c_str());
    return false;
  }
  if (!std::ifstream(kModels + "/" + file).good()) {
    state.SkipWithError(("no " + kModels + "/" + file +
                         " (needs /usr/bin/python3 with torch: scripts/export_alike.py)")
                            .c_str());
    return false;
  }
  return true;
}

// ONNX Runtime's first two runs of a session are 2-4x slower (arena growth, kernel set-up); the
// timed loops start after this many untimed calls.
constexpr int kWarmUpCalls = 3;

// Registration shared by the cases below: milliseconds, wall time, aggregates only.
void Milliseconds(benchmark::internal::Benchmark* b) {
  b->Unit(benchmark::kMillisecond)->UseRealTime()->ReportAggregatesOnly(true);
}
void SuperPointSizes(benchmark::internal::Benchmark* b) { b->Args({400, 300})->Args({752, 480}); }
void LightGlueSizes(benchmark::internal::Benchmark* b) { b->Arg(512)->Arg(1024); }

cv::Mat EurocFrame() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("CAIRN_DATA_DIR")) dirs.emplace_back(env);
  dirs.push_back(std::string(CAIRN_CONFIGURED_SOURCE_DIR) + "/../shared/data");
  for (const std::string& dir : dirs) {
    const std::string file = dir + "/euroc_v1_01_easy_micro/mav0/cam0/data/1403715273262142976.png";
    cv::Mat image = cv::imread(file, cv::IMREAD_GRAYSCALE);
    if (!image.empty()) return image;
  }
  cv::Mat noise(480, 752, CV_8UC1);
  cv::RNG rng(1);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  return noise;
}

const char kSuperPointFp32[] = "superpoint_fullsize_random.onnx";
const char kSuperPointInt8[] = "superpoint_fullsize_random_int8.onnx";
const char kLightGlueFp32[] = "lightglue_fullsize_random.onnx";
const char kLightGlueInt8[] = "lightglue_fullsize_random_int8.onnx";

superpoint_lightglue::SuperPointOptions SuperPointBenchOptions(const std::string& file,
                                                               const benchmark::State& state) {
  superpoint_lightglue::SuperPointOptions o;
  o.model = kModels + "/" + file;
  o.input_width = static_cast<int>(state.range(0));
  o.input_height = static_cast<int>(state.range(1));
  o.threads = 2;
  return o;
}

void RunSuperPoint(benchmark::State& state, const char* file) {
  if (!ModelsPresent(state, file)) return;
  superpoint_lightglue::SuperPointExtractor extractor(SuperPointBenchOptions(file, state));
  const cv::Mat image = EurocFrame();
  for (int k = 0; k < kWarmUpCalls; ++k) extractor.Extract(image, cv::Mat());
  {
    CpuCounter cpu(&state);
    for (auto _ : state) benchmark::DoNotOptimize(extractor.Extract(image, cv::Mat()));
  }
}
void BM_SuperPoint(benchmark::State& state) { RunSuperPoint(state, kSuperPointFp32); }
void BM_SuperPointInt8(benchmark::State& state) { RunSuperPoint(state, kSuperPointInt8); }
BENCHMARK(BM_SuperPoint)
    ->Apply(SuperPointSizes)
    ->Apply(Milliseconds)
    ->Iterations(3)
    ->Repetitions(5);
BENCHMARK(BM_SuperPointInt8)
    ->Apply(SuperPointSizes)
    ->Apply(Milliseconds)
    ->Iterations(3)
    ->Repetitions(5);

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Wall and process-CPU milliseconds of the calls of one variant of an interleaved comparison.
struct CallTimes {
  std::vector<double> wall_ms;
  double cpu_s = 0.0;

  template <typename F>
  void Time(F&& call) {
    const double cpu0 = ProcessCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    call();
    wall_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    cpu_s += ProcessCpuSeconds() - cpu0;
  }
  double cpu2_ms() const {
    return wall_ms.empty() ? 0.0 : 1e3 * cpu_s / 2.0 / static_cast<double>(wall_ms.size());
  }
};

// Runs fp32 and int8 alternately (the order swapped every iteration) and reports both.
template <typename Fp32, typename Int8>
void Interleave(benchmark::State& state, Fp32&& fp32, Int8&& int8) {
  CallTimes t32, t8;
  int64_t k = 0;
  for (auto _ : state) {
    if (k++ % 2 == 0) {
      t32.Time(fp32);
      t8.Time(int8);
    } else {
      t8.Time(int8);
      t32.Time(fp32);
    }
  }
  const double m32 = Median(t32.wall_ms), m8 = Median(t8.wall_ms);
  state.counters["fp32_ms"] = m32;
  state.counters["int8_ms"] = m8;
  state.counters["ratio_ms"] = m32 > 0 ? m8 / m32 : 0.0;
  state.counters["fp32_cpu2_ms"] = t32.cpu2_ms();
  state.counters["int8_cpu2_ms"] = t8.cpu2_ms();
  state.counters["ratio_cpu2"] = t32.cpu2_ms() > 0 ? t8.cpu2_ms() / t32.cpu2_ms() : 0.0;
}

void BM_SuperPointInt8VsFp32(benchmark::State& state) {
  if (!ModelsPresent(state, kSuperPointFp32) || !ModelsPresent(state, kSuperPointInt8)) return;
  superpoint_lightglue::SuperPointExtractor fp32(SuperPointBenchOptions(kSuperPointFp32, state));
  superpoint_lightglue::SuperPointExtractor int8(SuperPointBenchOptions(kSuperPointInt8, state));
  const cv::Mat image = EurocFrame();
  for (int k = 0; k < kWarmUpCalls; ++k) {  // the last outputs are compared below
    fp32.Extract(image, cv::Mat());
    int8.Extract(image, cv::Mat());
  }
  const superpoint_lightglue::SuperPointDetections& a = fp32.last_network_output();
  const superpoint_lightglue::SuperPointDetections& b = int8.last_network_output();
  // Cosines also after subtracting the fp32 mean descriptor (random weights give descriptors
  // with a large common component), and the same for random fp32 pairs as a baseline.
  cv::Mat mean;
  cv::reduce(a.descriptors, mean, 0, cv::REDUCE_AVG);
  const auto centred_cosine = [&](const cv::Mat& x, const cv::Mat& y) {
    const cv::Mat cx = x - mean, cy = y - mean;
    return cx.dot(cy) / std::max(1e-12, cv::norm(cx) * cv::norm(cy));
  };
  int close = 0;
  double cosine = 0.0, centred = 0.0;
  for (int i = 0; i < b.size(); ++i) {
    int best = -1;
    double best_d2 = 1.0 + 1e-6;  // within 1 px
    for (int j = 0; j < a.size(); ++j) {
      const double dx = a.keypoints[j].x - b.keypoints[i].x;
      const double dy = a.keypoints[j].y - b.keypoints[i].y;
      const double d2 = dx * dx + dy * dy;
      if (d2 <= best_d2) best_d2 = d2, best = j;
    }
    if (best < 0) continue;
    ++close;
    cosine += b.descriptors.row(i).dot(a.descriptors.row(best));
    centred += centred_cosine(b.descriptors.row(i), a.descriptors.row(best));
  }
  double baseline = 0.0;
  for (int i = 0; i + 1 < a.size(); ++i) {
    baseline += centred_cosine(a.descriptors.row(i), a.descriptors.row((i * 7919 + 1) % a.size()));
  }
  state.counters["kp_fp32"] = a.size();
  state.counters["kp_int8"] = b.size();
  state.counters["kp_within_1px"] = b.size() > 0 ? static_cast<double>(close) / b.size() : 0.0;
  state.counters["desc_cosine"] = close > 0 ? cosine / close : 0.0;
  state.counters["desc_cosine_centred"] = close > 0 ? centred / close : 0.0;
  state.counters["desc_cosine_centred_random_pairs"] =
      a.size() > 1 ? baseline / (a.size() - 1) : 0.0;
  Interleave(
      state, [&] { benchmark::DoNotOptimize(fp32.Extract(image, cv::Mat())); },
      [&] { benchmark::DoNotOptimize(int8.Extract(image, cv::Mat())); });
}
BENCHMARK(BM_SuperPointInt8VsFp32)
    ->Apply(SuperPointSizes)
    ->Apply(Milliseconds)
    ->Iterations(6)
    ->Repetitions(3);

frontend::FeatureSet RandomSuperPointSet(int n, std::mt19937* rng) {
  std::uniform_real_distribution<float> ux(0.0f, 751.0f), uy(0.0f, 479.0f);
  std::normal_distribution<float> g;
  frontend::FeatureSet set;
  set.image_size = {752, 480};
  set.metric = frontend::DescriptorMetric::kL2;
  set.descriptor_type = "superpoint";
  set.descriptors.create(n, 256, CV_32F);
  for (int i = 0; i < n; ++i) {
    frontend::Keypoint k;
    k.x = ux(*rng);
    k.y = uy(*rng);
    set.keypoints.push_back(k);
    for (int d = 0; d < 256; ++d) set.descriptors.at<float>(i, d) = g(*rng);
    cv::normalize(set.descriptors.row(i), set.descriptors.row(i));
  }
  return set;
}

// Image 1 of the fidelity comparison: a permuted copy of `set` with keypoint noise (1 px) and
// descriptor noise (sigma 0.15 per dimension, renormalised: about 60% of the pairs pass the
// 0.1 score of the benchmark model, many near it).
frontend::FeatureSet PermutedNoisyCopy(const frontend::FeatureSet& set, std::mt19937* rng) {
  std::vector<int> perm(set.size());
  for (int i = 0; i < set.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), *rng);
  std::normal_distribution<float> g;
  frontend::FeatureSet out = set;
  out.descriptors = set.descriptors.clone();  // cv::Mat copies share the data
  for (int i = 0; i < set.size(); ++i) {
    out.keypoints[i] = set.keypoints[perm[i]];
    out.keypoints[i].x = std::clamp(out.keypoints[i].x + g(*rng), 0.0f, 751.0f);
    out.keypoints[i].y = std::clamp(out.keypoints[i].y + g(*rng), 0.0f, 479.0f);
    for (int d = 0; d < set.descriptors.cols; ++d) {
      out.descriptors.at<float>(i, d) = set.descriptors.at<float>(perm[i], d) + 0.15f * g(*rng);
    }
    cv::normalize(out.descriptors.row(i), out.descriptors.row(i));
  }
  return out;
}

void RunLightGlue(benchmark::State& state, const char* file) {
  if (!ModelsPresent(state, file)) return;
  superpoint_lightglue::LightGlueOptions o;
  o.model = kModels + "/" + file;
  o.threads = 2;
  superpoint_lightglue::LightGlueMatcher matcher(o);
  std::mt19937 rng(1);
  const int n = static_cast<int>(state.range(0));
  const frontend::FeatureSet a = RandomSuperPointSet(n, &rng), b = RandomSuperPointSet(n, &rng);
  for (int k = 0; k < kWarmUpCalls; ++k) matcher.Match(a, b, frontend::MatchOptions());
  {
    CpuCounter cpu(&state);
    for (auto _ : state) benchmark::DoNotOptimize(matcher.Match(a, b, frontend::MatchOptions()));
  }
}
void BM_LightGlue(benchmark::State& state) { RunLightGlue(state, kLightGlueFp32); }
void BM_LightGlueInt8(benchmark::State& state) { RunLightGlue(state, kLightGlueInt8); }
BENCHMARK(BM_LightGlue)->Apply(LightGlueSizes)->Apply(Milliseconds)->Iterations(2)->Repetitions(5);
BENCHMARK(BM_LightGlueInt8)
    ->Apply(LightGlueSizes)
    ->Apply(Milliseconds)
    ->Iterations(2)
    ->Repetitions(5);

void BM_LightGlueInt8VsFp32(benchmark::State& state) {
  if (!ModelsPresent(state, kLightGlueFp32) || !ModelsPresent(state, kLightGlueInt8)) return;
  superpoint_lightglue::LightGlueOptions o;
  o.threads = 2;
  o.model = kModels + "/" + kLightGlueFp32;
  superpoint_lightglue::LightGlueMatcher fp32(o);
  o.model = kModels + "/" + kLightGlueInt8;
  superpoint_lightglue::LightGlueMatcher int8(o);
  std::mt19937 rng(1);
  const int n = static_cast<int>(state.range(0));
  const frontend::FeatureSet a = RandomSuperPointSet(n, &rng), b = PermutedNoisyCopy(a, &rng);
  for (int k = 1; k < kWarmUpCalls; ++k) {
    fp32.Match(a, b, frontend::MatchOptions());
    int8.Match(a, b, frontend::MatchOptions());
  }
  const std::vector<frontend::FeatureMatch> m32 = fp32.Match(a, b, frontend::MatchOptions());
  const std::vector<frontend::FeatureMatch> m8 = int8.Match(a, b, frontend::MatchOptions());
  std::vector<std::pair<int, int>> pairs8;
  pairs8.reserve(m8.size());
  for (const frontend::FeatureMatch& m : m8) pairs8.emplace_back(m.index_a, m.index_b);
  std::sort(pairs8.begin(), pairs8.end());
  int reproduced = 0;
  for (const frontend::FeatureMatch& m : m32) {
    reproduced +=
        std::binary_search(pairs8.begin(), pairs8.end(), std::make_pair(m.index_a, m.index_b));
  }
  state.counters["matches_fp32"] = m32.size();
  state.counters["matches_int8"] = m8.size();
  state.counters["matches_reproduced"] =
      m32.empty() ? 0.0 : static_cast<double>(reproduced) / m32.size();
  Interleave(
      state, [&] { benchmark::DoNotOptimize(fp32.Match(a, b, frontend::MatchOptions())); },
      [&] { benchmark::DoNotOptimize(int8.Match(a, b, frontend::MatchOptions())); });
}
BENCHMARK(BM_LightGlueInt8VsFp32)
    ->Apply(LightGlueSizes)
    ->Apply(Milliseconds)
    ->Iterations(4)
    ->Repetitions(3);

void BM_Alike(benchmark::State& state) {
  if (!ModelsPresent(state, "alike-t.onnx")) return;
  alike::AlikeOptions o;
  o.model = kModels + "/alike-t.onnx";
  o.input_width = static_cast<int>(state.range(0));
  o.input_height = static_cast<int>(state.range(1));
  o.threads = 2;
  alike::AlikeExtractor extractor(o);
  const cv::Mat image = EurocFrame();
  for (int k = 0; k < kWarmUpCalls; ++k) extractor.Extract(image);
  {
    CpuCounter cpu(&state);
    for (auto _ : state) benchmark::DoNotOptimize(extractor.Extract(image));
  }
}
BENCHMARK(BM_Alike)->Apply(Milliseconds)->Args({752, 480})->Iterations(3)->Repetitions(5);

// The ALIKE network alone (padding, inference, output copies), without DKD and sampling.
void BM_AlikeNetworkOnly(benchmark::State& state) {
  if (!ModelsPresent(state, "alike-t.onnx")) return;
  alike::AlikeOptions o;
  o.model = kModels + "/alike-t.onnx";
  o.threads = 2;
  alike::AlikeExtractor extractor(o);
  cv::Mat image01;
  EurocFrame().convertTo(image01, CV_32F, 1.0 / 255.0);
  std::vector<float> descriptor_map;
  for (int k = 0; k < kWarmUpCalls; ++k) extractor.RunNetwork(image01, &descriptor_map);
  {
    CpuCounter cpu(&state);
    for (auto _ : state) benchmark::DoNotOptimize(extractor.RunNetwork(image01, &descriptor_map));
  }
}
BENCHMARK(BM_AlikeNetworkOnly)->Apply(Milliseconds)->Iterations(3)->Repetitions(5);

// ALIKE's C++ post-processing alone (DKD: NMS, top-k, soft-argmax; descriptor sampling).
void BM_AlikeDkdOnly(benchmark::State& state) {
  if (!ModelsPresent(state, "alike-t.onnx")) return;
  alike::AlikeOptions o;
  o.model = kModels + "/alike-t.onnx";
  alike::AlikeExtractor extractor(o);
  cv::Mat image01;
  EurocFrame().convertTo(image01, CV_32F, 1.0 / 255.0);
  std::vector<float> descriptor_map;
  const cv::Mat scores = extractor.RunNetwork(image01, &descriptor_map);
  {
    CpuCounter cpu(&state);
    for (auto _ : state) {
      benchmark::DoNotOptimize(
          alike::DetectAndDescribe(scores, descriptor_map.data(), extractor.descriptor_dim(), o));
    }
  }
}
BENCHMARK(BM_AlikeDkdOnly)->Apply(Milliseconds)->Iterations(5)->Repetitions(5);

void BM_Orb(benchmark::State& state) {
  const std::unique_ptr<frontend::FeatureExtractor> orb = frontend::CreateFeatureExtractor("orb");
  const cv::Mat image = EurocFrame();
  orb->Extract(image);
  {
    CpuCounter cpu(&state);
    for (auto _ : state) benchmark::DoNotOptimize(orb->Extract(image));
  }
}
BENCHMARK(BM_Orb)->Apply(Milliseconds)->Iterations(10)->Repetitions(5);

// ---- low light
// ------------------------------------------------------------------------------------

// Poses on a loop through the default world's room, optical axis horizontal (as the sim benchmark).
std::vector<factors::SE3d> LoopPoses(int count, int steps) {
  std::vector<factors::SE3d> poses;
  for (int i = 0; i < steps; ++i) {
    const double a = 2.0 * M_PI * i / count;
    const Eigen::Vector3d position(-0.5 + 1.8 * std::cos(a), 0.5 + 1.5 * std::sin(a), 1.4);
    const double yaw = a + 0.6 * std::sin(2 * a);
    const Eigen::Vector3d bz = Eigen::Vector3d(std::cos(yaw), std::sin(yaw), -0.15).normalized();
    Eigen::Matrix3d R;  // world_from_cam: camera z forward, y down (world z up), x right
    R.col(2) = bz;
    R.col(1) = (-Eigen::Vector3d::UnitZ() + bz.z() * bz).normalized();
    R.col(0) = R.col(1).cross(R.col(2));
    poses.emplace_back(Eigen::Quaterniond(R), position);
  }
  return poses;
}

frontend::FeatureSet KeepAbove(const frontend::FeatureSet& set, double threshold) {
  frontend::FeatureSet out = set;
  out.keypoints.clear();
  out.descriptors = cv::Mat(0, set.descriptors.cols, CV_32F);
  for (int i = 0; i < set.size(); ++i) {
    if (set.keypoints[i].response < threshold) continue;
    out.keypoints.push_back(set.keypoints[i]);
    out.descriptors.push_back(set.descriptors.row(i));
  }
  return out;
}

void BM_LowLightThreshold(benchmark::State& state) {
  if (!ModelsPresent(state, "alike-t.onnx")) return;
  const double low_light = static_cast<double>(state.range(0)) / 100.0;
  const double fixed_threshold = 0.2;  // ALIKE's demo threshold
  sim::RenderOptions ro;
  ro.low_light = low_light;
  ro.num_threads = 2;
  const sim::Renderer renderer(sim::DefaultWorld(), ro);
  const factors::Camera camera = factors::Camera::Create(factors::CameraModelType::kPinhole, 752,
                                                         480, {458.654, 457.296, 367.215, 248.375});
  alike::AlikeOptions o;
  o.model = kModels + "/alike-t.onnx";
  o.top_k = 0;
  o.score_threshold = 0.001f;  // every maximum: the thresholds are applied below
  o.max_keypoints = 5000;
  o.threads = 2;
  alike::AlikeExtractor extractor(o);
  alike::AlikeMatcher matcher;
  superpoint_lightglue::AdaptiveThresholdOptions adaptive;
  adaptive.min_threshold = 0.001;
  const int frames = 6;
  const std::vector<factors::SE3d> poses = LoopPoses(120, frames);
  double kp_fixed = 0, kp_adaptive = 0, m_fixed = 0, m_adaptive = 0, th_sum = 0;
  for (auto _ : state) {
    kp_fixed = kp_adaptive = m_fixed = m_adaptive = th_sum = 0;
    frontend::FeatureSet prev_fixed, prev_adaptive;
    int last_matches = 0;
    for (int k = 0; k < frames; ++k) {
      const cv::Mat image = renderer.Render(camera, poses[k], 0.05 * k).image;
      const frontend::FeatureSet all = extractor.Extract(image);
      std::vector<float> scores;
      for (const frontend::Keypoint& kp : all.keypoints) scores.push_back(kp.response);
      const double th = superpoint_lightglue::AdaptiveThreshold(scores, last_matches, adaptive);
      th_sum += th;
      const frontend::FeatureSet f = KeepAbove(all, fixed_threshold);
      const frontend::FeatureSet a = KeepAbove(all, th);
      kp_fixed += f.size();
      kp_adaptive += a.size();
      if (k > 0) {
        m_fixed += prev_fixed.empty() || f.empty() ? 0 : matcher.Match(prev_fixed, f).size();
        const int ma =
            prev_adaptive.empty() || a.empty() ? 0 : matcher.Match(prev_adaptive, a).size();
        m_adaptive += ma;
        last_matches = ma;
      }
      prev_fixed = f;
      prev_adaptive = a;
    }
  }
  state.counters["kp_fixed"] = kp_fixed / frames;
  state.counters["kp_adaptive"] = kp_adaptive / frames;
  state.counters["matches_fixed"] = m_fixed / (frames - 1);
  state.counters["matches_adaptive"] = m_adaptive / (frames - 1);
  state.counters["adaptive_th"] = th_sum / frames;
  state.counters["kp_ratio"] = kp_fixed > 0 ? kp_adaptive / kp_fixed : 0.0;
  state.counters["match_ratio"] = m_fixed > 0 ? m_adaptive / m_fixed : 0.0;
}
// low_light in percent: 100 (normal), 20, 10.
BENCHMARK(BM_LowLightThreshold)
    ->Arg(100)
    ->Arg(20)
    ->Arg(10)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
}  // namespace cairn::plugins

BENCHMARK_MAIN();
