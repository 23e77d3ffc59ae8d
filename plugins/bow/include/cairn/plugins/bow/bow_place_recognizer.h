// The "bow" place recognizer: bag of words over a vocabulary tree (vocabulary.h), TF-IDF, L1
// score, an inverted-index keyframe database (bow_database.h) and a direct index for guided
// matching (docs/place_recognition.md).
#pragma once

#include <memory>
#include <string>

#include "cairn/frontend/place_recognizer.h"
#include "cairn/frontend/plugin_options.h"
#include "cairn/plugins/bow/bow_database.h"
#include "cairn/plugins/bow/vocabulary.h"
#include "cairn/plugins/bow/vocabulary_io.h"

namespace cairn::plugins::bow {

struct BowOptions {
  // Vocabulary file, or "default": Cairn's own ORB vocabulary (DefaultVocabularyPath()).
  std::string vocabulary = "default";
  VocabularyFormat format = VocabularyFormat::kAuto;  // its format
  // Descriptor type of vocabularies whose files do not name one (DBoW2/DBoW3, ORBvoc.txt).
  std::string descriptor_type = "orb";
  // Depth below the root of the direct index's nodes, in [0, L] (ORB-SLAM: L - 4, so 2 for its
  // k = 10, L = 6 vocabulary); 0 puts every feature under the root.
  int direct_index_level = 2;

  // The plugin options (keys = field names), their docs and checks (plugin_options.h).
  static const frontend::OptionSchema<BowOptions>& Schema();
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// Where the default ORB vocabulary is: $CAIRN_VOCABULARY when set, else the build tree's
// share/cairn/orb_vocabulary.cvoc (target cairn_default_vocabulary, part of the default build),
// else the installed share/cairn/orb_vocabulary.cvoc. Throws std::invalid_argument saying how
// to build it when none exists.
std::string DefaultVocabularyPath();

class BowPlaceRecognizer final : public frontend::PlaceRecognizer {
 public:
  // Loads options.vocabulary (core::ParseError naming the file when it is missing, truncated,
  // corrupt or malformed, or when direct_index_level > its L).
  explicit BowPlaceRecognizer(const BowOptions& options);
  // Over a vocabulary in memory (`source` names it in messages).
  BowPlaceRecognizer(std::shared_ptr<const Vocabulary> vocabulary, int direct_index_level,
                     std::string source = "vocabulary in memory");

  frontend::PlaceDescription Describe(const frontend::FeatureSet& features) const override;
  void CheckDescriptor(const std::string& type, frontend::DescriptorMetric metric,
                       int width) const override;
  double Score(const frontend::PlaceDescription& a,
               const frontend::PlaceDescription& b) const override;
  void Add(backend::KeyframeId id, frontend::PlaceDescription description) override;
  bool Erase(backend::KeyframeId id) override;
  std::vector<frontend::PlaceCandidate> Query(
      const frontend::PlaceDescription& query,
      const frontend::PlaceQueryOptions& options = frontend::PlaceQueryOptions()) const override;
  std::shared_ptr<const frontend::PlaceDescription> Find(backend::KeyframeId id) const override;
  std::size_t size() const override { return database_.size(); }
  std::string name() const override { return "bow"; }

  const Vocabulary& vocabulary() const { return *vocabulary_; }
  int direct_index_level() const { return direct_index_level_; }

 private:
  std::shared_ptr<const Vocabulary> vocabulary_;
  int direct_index_level_;
  std::string source_;
  BowDatabase database_;
};

}  // namespace cairn::plugins::bow
