// cairn_bow_benchmark: the bag-of-words place recognizer (plugin "bow", issue 12 goals).
//  - BM_Describe1000Orb: Describe of 1,000 ORB descriptors (EuRoC V1_01 frame) with a full
//    k = 10, L = 6 vocabulary (10^6 words, centroids random: the descent costs the same for any
//    centroids). Goal <= 2 ms.
//  - BM_Query1000Keyframes: Query over 1,000 keyframes; vocabulary k = 10, L = 6 trained on 40
//    EuRoC frames (1,000 ORB features each), keyframe i = frame i % 40 with 4 random bit flips
//    per descriptor. Goal <= 5 ms.
//  - BM_LoadVocabulary1M: ReadCairnVocabulary of the 10^6-word vocabulary (~49 MB file in the
//    temporary folder, checksum included). Goal <= 3 s.
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include <opencv2/imgcodecs.hpp>

#include "cairn/frontend/registry.h"
#include "cairn/plugins/bow/bow_place_recognizer.h"
#include "cairn/plugins/bow/vocabulary_io.h"
#include "cairn/plugins/bow/vocabulary_training.h"

namespace cairn::plugins::bow {
namespace {

constexpr int kFrames = 40;

// ORB features (1,000 per frame) of the first kFrames EuRoC V1_01 micro frames; empty when absent.
std::vector<frontend::FeatureSet> LoadFeatures() {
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
    auto extractor = frontend::CreateFeatureExtractor(
        "orb", frontend::PluginOptions().Set("num_features", 1000));
    std::vector<frontend::FeatureSet> features;
    for (std::size_t i = 0; i < files.size() && features.size() < kFrames; ++i) {
      const cv::Mat image = cv::imread(files[i], cv::IMREAD_GRAYSCALE);
      if (!image.empty()) features.push_back(extractor->Extract(image));
    }
    if (features.size() == kFrames) return features;
  }
  return {};
}

const std::vector<frontend::FeatureSet>& Features() {
  static const std::vector<frontend::FeatureSet> features = LoadFeatures();
  return features;
}

// The complete k = 10, L = 6 tree: 1,111,111 nodes, 10^6 words, seeded random centroids.
std::shared_ptr<const Vocabulary> FullVocabulary() {
  static const std::shared_ptr<const Vocabulary> vocabulary = [] {
    VocabularyData d;
    d.descriptor = {frontend::DescriptorMetric::kHamming, 32, "orb"};
    d.branching = 10;
    d.levels = 6;
    const std::size_t inner = 111111;
    const std::size_t nodes = inner + 1000000;
    d.parent.resize(nodes);
    d.word.assign(nodes, -1);
    d.parent[0] = 0;
    for (std::size_t i = 1; i < nodes; ++i) d.parent[i] = static_cast<std::uint32_t>((i - 1) / 10);
    for (std::size_t i = inner; i < nodes; ++i) d.word[i] = static_cast<std::int32_t>(i - inner);
    std::mt19937_64 rng(42);
    d.binary.resize(nodes * 32);
    for (std::uint8_t& b : d.binary) b = static_cast<std::uint8_t>(rng() >> 56);
    d.word_weight.resize(1000000);
    for (float& w : d.word_weight) w = 0.1f + static_cast<float>(rng() % 1000) / 200.0f;
    return std::make_shared<const Vocabulary>(std::move(d));
  }();
  return vocabulary;
}

frontend::FeatureSet Flipped(const frontend::FeatureSet& set, int flips, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  frontend::FeatureSet out = set;
  out.descriptors = set.descriptors.clone();
  for (int r = 0; r < out.descriptors.rows; ++r) {
    for (int f = 0; f < flips; ++f) {
      const int bit = static_cast<int>(rng() % 256);
      out.descriptors.at<std::uint8_t>(r, bit / 8) ^= static_cast<std::uint8_t>(1u << (bit % 8));
    }
  }
  return out;
}

void BM_Describe1000Orb(benchmark::State& state) {
  if (Features().empty()) return state.SkipWithError("EuRoC V1_01 micro frames not found");
  const BowPlaceRecognizer recognizer(FullVocabulary(), 2);
  const frontend::FeatureSet& features = Features()[0];
  for (auto _ : state) {
    frontend::PlaceDescription d = recognizer.Describe(features);
    benchmark::DoNotOptimize(d);
  }
  state.counters["features"] = features.size();
}
BENCHMARK(BM_Describe1000Orb)->Unit(benchmark::kMillisecond);

void BM_Query1000Keyframes(benchmark::State& state) {
  if (Features().empty()) return state.SkipWithError("EuRoC V1_01 micro frames not found");
  std::vector<cv::Mat> training;
  for (const frontend::FeatureSet& f : Features()) training.push_back(f.descriptors);
  VocabularyTrainingOptions options;  // k = 10, L = 6
  auto vocabulary = std::make_shared<const Vocabulary>(
      TrainVocabulary(training, {frontend::DescriptorMetric::kHamming, 32, "orb"}, options));
  BowPlaceRecognizer recognizer(vocabulary, 2);
  std::size_t words = 0;
  for (int k = 0; k < 1000; ++k) {
    frontend::PlaceDescription d = recognizer.Describe(Flipped(Features()[k % kFrames], 4, k));
    words += d.words.size();
    recognizer.Add(k, std::move(d));
  }
  const frontend::PlaceDescription query =
      recognizer.Describe(Flipped(Features()[kFrames / 2], 8, 123456));
  std::size_t candidates = 0;
  for (auto _ : state) {
    const std::vector<frontend::PlaceCandidate> c = recognizer.Query(query);
    candidates = c.size();
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["vocabulary_words"] = static_cast<double>(vocabulary->num_words());
  state.counters["words_per_keyframe"] = static_cast<double>(words) / 1000.0;
  state.counters["query_words"] = static_cast<double>(query.words.size());
  state.counters["results"] = static_cast<double>(candidates);
}
BENCHMARK(BM_Query1000Keyframes)->Unit(benchmark::kMillisecond);

void BM_LoadVocabulary1M(benchmark::State& state) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("cairn_bow_benchmark_" + std::to_string(::getpid()) + ".cvoc"))
                               .string();
  {
    const std::string bytes = SerializeVocabulary(*FullVocabulary());
    std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
    state.counters["file_MB"] = static_cast<double>(bytes.size()) / 1e6;
  }
  for (auto _ : state) {
    const Vocabulary v = ReadCairnVocabulary(path);
    benchmark::DoNotOptimize(v.num_words());
  }
  std::filesystem::remove(path);
}
BENCHMARK(BM_LoadVocabulary1M)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace cairn::plugins::bow

BENCHMARK_MAIN();
