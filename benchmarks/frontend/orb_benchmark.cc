// ORB plugin timings on EuRoC V1_01 cam0 frames (752x480; $CAIRN_DATA_DIR or ../shared/data
// beside the source tree), falling back to a synthetic textured image of the same size:
//  - BM_OrbExtract/<features>: OrbExtractor::Extract (pyramid, FAST, quad-tree, orientation,
//    rBRIEF) for 500/1000/2000 target features.
//  - BM_OrbMatchBruteForce: frame 0 vs frame 1, 1000 features each, ratio + mutual + rotation
//    histogram.
//  - BM_OrbMatchGuided/<radius>: projection-guided search (zero-motion prediction) with a
//    radius of 7/15/30 pixels.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cairn/frontend/registry.h"

namespace cairn::frontend {
namespace {

std::vector<cv::Mat> LoadFrames() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("CAIRN_DATA_DIR")) dirs.emplace_back(env);
  dirs.push_back(std::string(CAIRN_CONFIGURED_SOURCE_DIR) + "/../shared/data");
  for (const std::string& dir : dirs) {
    const std::filesystem::path folder =
        std::filesystem::path(dir) / "euroc_v1_01_easy_micro/mav0/cam0/data";
    if (!std::filesystem::is_directory(folder)) continue;
    std::vector<std::string> files;
    for (const auto& entry : std::filesystem::directory_iterator(folder)) {
      if (entry.path().extension() == ".png") files.push_back(entry.path().string());
    }
    std::sort(files.begin(), files.end());
    std::vector<cv::Mat> frames;
    for (size_t i = 0; i < files.size() && i < 2; ++i) {
      frames.push_back(cv::imread(files[i], cv::IMREAD_GRAYSCALE));
    }
    if (frames.size() == 2 && !frames[0].empty() && !frames[1].empty()) return frames;
  }
  // Synthetic: smoothed noise, the second frame shifted by 3 pixels.
  cv::Mat noise(480 + 8, 752 + 8, CV_8UC1);
  cv::RNG rng(1);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  return {noise(cv::Rect(0, 0, 752, 480)).clone(), noise(cv::Rect(3, 2, 752, 480)).clone()};
}

const std::vector<cv::Mat>& Frames() {
  static const std::vector<cv::Mat> frames = LoadFrames();
  return frames;
}

void BM_OrbExtract(benchmark::State& state) {
  auto extractor = CreateFeatureExtractor(
      "orb", PluginOptions().Set("num_features", static_cast<int>(state.range(0))));
  const cv::Mat& image = Frames()[0];
  int count = 0;
  for (auto _ : state) {
    const FeatureSet set = extractor->Extract(image);
    count = set.size();
    benchmark::DoNotOptimize(set.descriptors.data);
  }
  state.counters["keypoints"] = count;
  state.SetLabel(std::to_string(image.cols) + "x" + std::to_string(image.rows));
}
BENCHMARK(BM_OrbExtract)->Arg(500)->Arg(1000)->Arg(2000)->Unit(benchmark::kMillisecond);

struct FramePair {
  FeatureSet a, b;
};
const FramePair& Features() {
  static const FramePair pair = [] {
    auto extractor = CreateFeatureExtractor("orb", PluginOptions().Set("num_features", 1000));
    return FramePair{extractor->Extract(Frames()[0]), extractor->Extract(Frames()[1])};
  }();
  return pair;
}

void BM_OrbMatchBruteForce(benchmark::State& state) {
  auto matcher = CreateMatcher("orb");
  const FramePair& f = Features();
  size_t count = 0;
  for (auto _ : state) {
    const std::vector<FeatureMatch> matches = matcher->Match(f.a, f.b);
    count = matches.size();
    benchmark::DoNotOptimize(matches.data());
  }
  state.counters["matches"] = static_cast<double>(count);
  state.SetLabel(std::to_string(f.a.size()) + "x" + std::to_string(f.b.size()));
}
BENCHMARK(BM_OrbMatchBruteForce)->Unit(benchmark::kMillisecond);

void BM_OrbMatchGuided(benchmark::State& state) {
  auto matcher = CreateMatcher("orb");
  const FramePair& f = Features();
  MatchOptions options;
  options.search_radius = static_cast<float>(state.range(0));
  for (const Keypoint& kp : f.a.keypoints) options.predicted_in_b.push_back(kp.pt());
  size_t count = 0;
  for (auto _ : state) {
    const std::vector<FeatureMatch> matches = matcher->Match(f.a, f.b, options);
    count = matches.size();
    benchmark::DoNotOptimize(matches.data());
  }
  state.counters["matches"] = static_cast<double>(count);
}
BENCHMARK(BM_OrbMatchGuided)->Arg(7)->Arg(15)->Arg(30)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cairn::frontend
