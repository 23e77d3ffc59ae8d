// Learned front-end timings (issue 6), ONNX Runtime on 2 intra-op threads, median of repetitions:
//   SuperPoint at 400x300 and 752x480, LightGlue at 512 and 1024 keypoints per image, ALIKE-t at
//   752x480 (EuRoC cam0 frame), ORB (plugin "orb") at 752x480 for comparison.
// SuperPoint and LightGlue are FULL-SIZE architectures with RANDOM weights
// (scripts/export_alike.py --benchmark-models; the published VGG-style SuperPoint encoder and
// heads, LightGlue with 9 layers, 256 dims, 4 heads): the timings are honest, the outputs
// meaningless. ALIKE-t uses its published weights.
//
// BM_LowLightThreshold: on rendered low-light frames (sim/, RenderOptions::low_light) of the
// default world, ALIKE-t keypoints and consecutive-frame mutual matches with a fixed score
// threshold versus SL-SLAM's adaptive threshold (AdaptiveThreshold of superpoint_postprocess.h
// applied to the ALIKE maxima's scores). Reported as counters (per frame, averaged).
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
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

cv::Mat EurocFrame() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("CAIRN_DATA_DIR")) dirs.push_back(env);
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

void BM_SuperPoint(benchmark::State& state) {
  if (!ModelsPresent(state, "superpoint_fullsize_random.onnx")) return;
  superpoint_lightglue::SuperPointOptions o;
  o.model = kModels + "/superpoint_fullsize_random.onnx";
  o.input_width = static_cast<int>(state.range(0));
  o.input_height = static_cast<int>(state.range(1));
  o.threads = 2;
  superpoint_lightglue::SuperPointExtractor extractor(o);
  const cv::Mat image = EurocFrame();
  extractor.Extract(image, cv::Mat());  // warm-up
  {
    CpuCounter cpu(&state);
    for (auto _ : state) benchmark::DoNotOptimize(extractor.Extract(image, cv::Mat()));
  }
}
BENCHMARK(BM_SuperPoint)
    ->Args({400, 300})
    ->Args({752, 480})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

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

void BM_LightGlue(benchmark::State& state) {
  if (!ModelsPresent(state, "lightglue_fullsize_random.onnx")) return;
  superpoint_lightglue::LightGlueOptions o;
  o.model = kModels + "/lightglue_fullsize_random.onnx";
  o.threads = 2;
  superpoint_lightglue::LightGlueMatcher matcher(o);
  std::mt19937 rng(1);
  const int n = static_cast<int>(state.range(0));
  const frontend::FeatureSet a = RandomSuperPointSet(n, &rng), b = RandomSuperPointSet(n, &rng);
  matcher.Match(a, b, frontend::MatchOptions());  // warm-up
  {
    CpuCounter cpu(&state);
    for (auto _ : state) benchmark::DoNotOptimize(matcher.Match(a, b, frontend::MatchOptions()));
  }
}
BENCHMARK(BM_LightGlue)
    ->Arg(512)
    ->Arg(1024)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

void BM_Alike(benchmark::State& state) {
  if (!ModelsPresent(state, "alike-t.onnx")) return;
  alike::AlikeOptions o;
  o.model = kModels + "/alike-t.onnx";
  o.input_width = static_cast<int>(state.range(0));
  o.input_height = static_cast<int>(state.range(1));
  o.threads = 2;
  alike::AlikeExtractor extractor(o);
  const cv::Mat image = EurocFrame();
  extractor.Extract(image);  // warm-up
  {
    CpuCounter cpu(&state);
    for (auto _ : state) benchmark::DoNotOptimize(extractor.Extract(image));
  }
}
BENCHMARK(BM_Alike)
    ->Args({752, 480})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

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
  extractor.RunNetwork(image01, &descriptor_map);  // warm-up
  {
    CpuCounter cpu(&state);
    for (auto _ : state) benchmark::DoNotOptimize(extractor.RunNetwork(image01, &descriptor_map));
  }
}
BENCHMARK(BM_AlikeNetworkOnly)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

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
BENCHMARK(BM_AlikeDkdOnly)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(5)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

void BM_Orb(benchmark::State& state) {
  const std::unique_ptr<frontend::FeatureExtractor> orb = frontend::CreateFeatureExtractor("orb");
  const cv::Mat image = EurocFrame();
  orb->Extract(image);
  {
    CpuCounter cpu(&state);
    for (auto _ : state) benchmark::DoNotOptimize(orb->Extract(image));
  }
}
BENCHMARK(BM_Orb)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(10)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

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
