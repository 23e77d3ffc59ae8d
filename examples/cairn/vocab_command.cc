// `cairn vocab train` and `cairn vocab info`: train a bag-of-words vocabulary from images with a
// feature plugin, and describe a vocabulary file (docs/place_recognition.md).
//
// The bow plugin's training and file API (cairn/plugins/bow/) is used directly: vocabulary
// training is a tool, not part of the PlaceRecognizer interface.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "cairn/frontend/registry.h"
#include "cairn/io/output_file.h"
#include "cairn/plugins/bow/vocabulary_io.h"
#include "cairn/plugins/bow/vocabulary_training.h"
#include "commands.h"

namespace {

namespace fs = std::filesystem;
namespace bow = cairn::plugins::bow;

struct TrainArgs {
  std::vector<std::string> images;
  std::string features = "orb";
  std::vector<std::string> feature_options;  // KEY=VALUE
  std::string out;
  std::string format = "cairn";
  int k = 10;
  int levels = 6;
  int max_iterations = 10;
  std::size_t max_images = 0;       // 0: all
  std::size_t max_descriptors = 0;  // per image, strongest first; 0: all
  std::uint64_t seed = 0;
  bool force = false;
};

// The image files of `dirs` (sorted by name per folder), thinned evenly to `max_images`.
std::vector<std::string> ImageFiles(const std::vector<std::string>& dirs, std::size_t max_images) {
  static const std::vector<std::string> kExtensions = {".png", ".jpg", ".jpeg", ".pgm",
                                                       ".ppm", ".bmp", ".tif",  ".tiff"};
  std::vector<std::string> files;
  for (const std::string& dir : dirs) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw std::invalid_argument(dir + ": not a folder (--images)");
    std::vector<std::string> here;
    for (const auto& entry : fs::directory_iterator(dir)) {
      std::string ext = entry.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
      if (entry.is_regular_file() &&
          std::find(kExtensions.begin(), kExtensions.end(), ext) != kExtensions.end()) {
        here.push_back(entry.path().string());
      }
    }
    if (here.empty()) throw std::invalid_argument(dir + ": no images (--images)");
    std::sort(here.begin(), here.end());
    files.insert(files.end(), here.begin(), here.end());
  }
  if (max_images == 0 || files.size() <= max_images) return files;
  std::vector<std::string> kept;
  for (std::size_t i = 0; i < max_images; ++i) kept.push_back(files[i * files.size() / max_images]);
  return kept;
}

cairn::frontend::PluginOptions ParseFeatureOptions(const std::vector<std::string>& pairs) {
  cairn::frontend::PluginOptions options;
  for (const std::string& pair : pairs) {
    const std::size_t eq = pair.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw std::invalid_argument("--feature-option '" + pair + "': expected KEY=VALUE");
    }
    options.Set(pair.substr(0, eq), pair.substr(eq + 1));
  }
  return options;
}

// The descriptors of the `max` strongest features of `set` (all when max == 0).
cv::Mat StrongestDescriptors(const cairn::frontend::FeatureSet& set, std::size_t max) {
  if (max == 0 || static_cast<std::size_t>(set.size()) <= max) return set.descriptors;
  std::vector<int> order(set.size());
  for (int i = 0; i < set.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return set.keypoints[a].response > set.keypoints[b].response;
  });
  cv::Mat out(static_cast<int>(max), set.descriptors.cols, set.descriptors.type());
  for (std::size_t i = 0; i < max; ++i) set.descriptors.row(order[i]).copyTo(out.row(int(i)));
  return out;
}

void RunTrain(const TrainArgs& a) {
  std::error_code ec;
  if (fs::exists(a.out, ec) && !a.force) {
    throw std::invalid_argument(a.out + ": exists; pass --force to overwrite it");
  }
  bow::VocabularyTrainingOptions options;
  options.branching = a.k;
  options.levels = a.levels;
  options.max_iterations = a.max_iterations;
  options.seed = a.seed;
  options.Check();
  const std::vector<std::string> files = ImageFiles(a.images, a.max_images);
  auto extractor =
      cairn::frontend::CreateFeatureExtractor(a.features, ParseFeatureOptions(a.feature_options));
  std::vector<cv::Mat> descriptors;
  bow::DescriptorSpec spec;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const cv::Mat image = cv::imread(files[i], cv::IMREAD_GRAYSCALE);
    if (image.empty()) throw std::invalid_argument(files[i] + ": cannot read the image");
    const cairn::frontend::FeatureSet set = extractor->Extract(image);
    if (set.empty()) continue;
    const bow::DescriptorSpec here{set.metric, set.descriptors.cols, set.descriptor_type};
    if (descriptors.empty()) spec = here;
    if (!(here == spec)) {
      throw std::invalid_argument(files[i] + ": descriptors (" + here.ToString() +
                                  ") differ from the first image's (" + spec.ToString() + ")");
    }
    descriptors.push_back(StrongestDescriptors(set, a.max_descriptors));
    if ((i + 1) % std::max<std::size_t>(1, files.size() / 10) == 0) {
      std::fprintf(stderr, "features: %zu/%zu images\n", i + 1, files.size());
    }
  }
  if (descriptors.empty()) throw std::invalid_argument("no features in any of the images");
  bow::VocabularyTrainingSummary summary;
  const bow::Vocabulary vocabulary = bow::TrainVocabulary(descriptors, spec, options, &summary);
  const bow::VocabularyFormat format = bow::VocabularyFormatFromString(a.format);
  cairn::io::WriteFileAtomically(a.out, format == bow::VocabularyFormat::kOrbSlamText
                                            ? bow::FormatOrbSlamText(vocabulary)
                                            : bow::SerializeVocabulary(vocabulary));
  std::printf("trained %s\n", summary.BriefReport().c_str());
  std::printf("vocabulary %s\nwrote %s (%s)\n", vocabulary.BriefReport().c_str(), a.out.c_str(),
              a.format.c_str());
}

void RunInfo(const std::string& path, const std::string& format_name,
             const std::string& descriptor_type) {
  bow::VocabularyFormat format = bow::VocabularyFormatFromString(format_name);
  if (format == bow::VocabularyFormat::kAuto) format = bow::DetectVocabularyFormat(path);
  const bow::Vocabulary v = bow::ReadVocabulary(path, format, descriptor_type);
  std::vector<std::size_t> nodes_at_depth(v.levels() + 1, 0);
  std::vector<std::size_t> words_at_depth(v.levels() + 1, 0);
  for (cairn::frontend::VocabularyNodeId n = 0; n < v.num_nodes(); ++n) {
    ++nodes_at_depth[v.depth(n)];
    if (v.is_word(n)) ++words_at_depth[v.depth(n)];
  }
  std::size_t zero_weight = 0;
  float max_weight = 0.0f;
  for (cairn::frontend::WordId w = 0; w < v.num_words(); ++w) {
    if (v.word_weight(w) == 0.0f) ++zero_weight;
    max_weight = std::max(max_weight, v.word_weight(w));
  }
  std::printf("%s: %s vocabulary\n%s\n", path.c_str(), bow::ToString(format),
              v.BriefReport().c_str());
  for (int d = 1; d <= v.levels(); ++d) {
    std::printf("depth %d: %zu nodes, %zu words\n", d, nodes_at_depth[d], words_at_depth[d]);
  }
  std::printf("word weights: max %.6g, %zu of %zu words weigh 0 (ignored)\n", max_weight,
              zero_weight, v.num_words());
}

}  // namespace

void RegisterVocabCommand(CLI::App* app) {
  CLI::App* vocab = app->add_subcommand("vocab", "bag-of-words vocabularies (place recognition)");
  vocab->require_subcommand(1);

  auto t = std::make_shared<TrainArgs>();
  CLI::App* train =
      vocab->add_subcommand("train", "train a vocabulary tree (hierarchical k-means) from images");
  train->add_option("--images", t->images, "image folders (all their images, sorted by name)")
      ->required()
      ->expected(1, -1);
  train->add_option("--features", t->features, "feature extractor plugin")->capture_default_str();
  train->add_option("--feature-option", t->feature_options,
                    "an option of the extractor, KEY=VALUE (repeatable)");
  train->add_option("--out", t->out, "vocabulary file to write")->check(kNonEmptyPath)->required();
  train->add_option("--format", t->format, "output format")
      ->check(CLI::IsMember({"cairn", "orbslam_text"}))
      ->capture_default_str();
  train->add_option("--k", t->k, "branching factor")
      ->check(CLI::Range(2, 1000))
      ->capture_default_str();
  train->add_option("--levels", t->levels, "depth L")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  train->add_option("--max-iterations", t->max_iterations, "Lloyd iterations per k-means")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  train->add_option("--max-images", t->max_images, "use at most this many images, evenly spaced")
      ->check(kNonNegativeInteger);
  train
      ->add_option("--max-descriptors", t->max_descriptors,
                   "keep the strongest descriptors per image (0: all)")
      ->check(kNonNegativeInteger);
  train->add_option("--seed", t->seed, "seed of the k-means++ draws")->capture_default_str();
  train->add_flag("--force", t->force, "overwrite an existing --out");
  train->callback([t] { RunTrain(*t); });

  auto path = std::make_shared<std::string>();
  auto format = std::make_shared<std::string>("auto");
  auto type = std::make_shared<std::string>("orb");
  CLI::App* info = vocab->add_subcommand("info", "describe a vocabulary file");
  info->add_option("file", *path, "vocabulary file")->required();
  info->add_option("--format", *format, "its format")
      ->check(CLI::IsMember({"auto", "cairn", "dbow_yaml", "orbslam_text"}))
      ->capture_default_str();
  info->add_option("--descriptor-type", *type, "descriptor of DBoW/ORB-SLAM files")
      ->capture_default_str();
  info->callback([path, format, type] { RunInfo(*path, *format, *type); });
}
