#include "cairn/plugins/bow/bow_place_recognizer.h"

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "cairn/core/check.h"
#include "cairn/core/parse_error.h"
#include "cairn/core/strings.h"

namespace cairn::plugins::bow {

const frontend::OptionSchema<BowOptions>& BowOptions::Schema() {
  using O = BowOptions;
  static const frontend::OptionSchema<O> schema = [] {
    frontend::OptionSchema<O> s("BowOptions");
    s.Add("vocabulary", &O::vocabulary,
          "vocabulary file (Cairn .cvoc, DBoW2/DBoW3 .yml[.gz], ORBvoc.txt), or \"default\" "
          "(Cairn's ORB vocabulary, built with the project)",
          frontend::NotEmpty("is required (train one with `cairn vocab train`)"));
    s.AddEnum("format", &O::format, VocabularyFormatNames(), "format of the vocabulary file");
    s.Add("descriptor_type", &O::descriptor_type,
          "descriptor of DBoW/ORB-SLAM vocabularies (their files do not name it)",
          frontend::NotEmpty());
    s.Add("direct_index_level", &O::direct_index_level,
          "depth of the direct index's nodes below the root (<= the vocabulary's L)",
          frontend::AtLeast(0));
    return s;
  }();
  return schema;
}

void BowOptions::Check() const { Schema().Check(*this); }

std::string DefaultVocabularyPath() {
  if (const char* env = std::getenv("CAIRN_VOCABULARY"); env != nullptr && *env != '\0') {
    return env;
  }
  for (const char* path : {CAIRN_BUILD_VOCABULARY, CAIRN_INSTALL_VOCABULARY}) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(path, ec)) return path;
  }
  throw std::invalid_argument(core::StrCat(
      "the default ORB vocabulary is not built (", CAIRN_BUILD_VOCABULARY,
      "): build the target cairn_default_vocabulary, set CAIRN_VOCABULARY, or name a vocabulary "
      "file in place_recognition.options.vocabulary"));
}

BowPlaceRecognizer::BowPlaceRecognizer(const BowOptions& options)
    : BowPlaceRecognizer(
          [&options] {
            options.Check();
            return std::make_shared<const Vocabulary>(ReadVocabulary(
                options.vocabulary == "default" ? DefaultVocabularyPath() : options.vocabulary,
                options.format, options.descriptor_type));
          }(),
          options.direct_index_level,
          options.vocabulary == "default" ? DefaultVocabularyPath() : options.vocabulary) {}

BowPlaceRecognizer::BowPlaceRecognizer(std::shared_ptr<const Vocabulary> vocabulary,
                                       int direct_index_level, std::string source)
    : vocabulary_(std::move(vocabulary)),
      direct_index_level_(direct_index_level),
      source_(std::move(source)),
      database_(vocabulary_ ? vocabulary_->num_words() : 0) {
  core::Require(vocabulary_ != nullptr, "bow place recognizer: null vocabulary");
  if (direct_index_level_ < 0 || direct_index_level_ > vocabulary_->levels()) {
    throw core::ParseError(source_, 0,
                           core::StrCat("BowOptions.direct_index_level must be in [0, ",
                                        vocabulary_->levels(), "] for this vocabulary (L = ",
                                        vocabulary_->levels(), "), got ", direct_index_level_));
  }
}

void BowPlaceRecognizer::CheckDescriptor(const std::string& type, frontend::DescriptorMetric metric,
                                         int width) const {
  const DescriptorSpec& spec = vocabulary_->descriptor();
  const bool type_ok = spec.type.empty() || type.empty() || spec.type == type;
  core::Require(metric == spec.metric && width == spec.width && type_ok,
                "bow place recognizer: features of ", type.empty() ? "untyped" : type, " (",
                frontend::ToString(metric), ", ", width,
                metric == frontend::DescriptorMetric::kHamming ? " bytes" : " floats",
                ") do not fit the vocabulary ", source_, " (", spec.ToString(), ")");
}

frontend::PlaceDescription BowPlaceRecognizer::Describe(
    const frontend::FeatureSet& features) const {
  features.Check();
  if (features.empty()) return {};
  CheckDescriptor(features.descriptor_type, features.metric, features.descriptors.cols);
  return vocabulary_->Describe(features.descriptors, direct_index_level_);
}

double BowPlaceRecognizer::Score(const frontend::PlaceDescription& a,
                                 const frontend::PlaceDescription& b) const {
  return frontend::L1Score(a, b);
}

void BowPlaceRecognizer::Add(backend::KeyframeId id, frontend::PlaceDescription description) {
  database_.Add(id, std::move(description));
}

bool BowPlaceRecognizer::Erase(backend::KeyframeId id) { return database_.Erase(id); }

std::vector<frontend::PlaceCandidate> BowPlaceRecognizer::Query(
    const frontend::PlaceDescription& query, const frontend::PlaceQueryOptions& options) const {
  return database_.Query(query, options);
}

std::shared_ptr<const frontend::PlaceDescription> BowPlaceRecognizer::Find(
    backend::KeyframeId id) const {
  return database_.Find(id);
}

}  // namespace cairn::plugins::bow
