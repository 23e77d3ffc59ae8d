// The entry points that need system/ and plugins/: the YAML configuration and the vocabularies.
#include <string>
#include <vector>

#include "cairn/plugins/bow/vocabulary.h"
#include "cairn/plugins/bow/vocabulary_io.h"
#include "cairn/system/system.h"
#include "fuzz_entry_points.h"

namespace cairn::fuzz {
namespace {

void ReadConfig(const std::string& f) { system::LoadSystemOptions(f + "/config.yaml"); }
void ReadVocab(const std::string& f) { plugins::bow::ReadVocabulary(f + "/vocabulary"); }

// A two-level binary vocabulary of 4 words (the bow tests' tiny tree).
plugins::bow::Vocabulary TinyVocabulary() {
  plugins::bow::VocabularyData d;
  d.descriptor = {frontend::DescriptorMetric::kHamming, 1, "tiny"};
  d.branching = 2;
  d.levels = 2;
  d.weighting = plugins::bow::WordWeighting::kTfIdf;
  d.parent = {0, 0, 0, 1, 1, 2, 2};
  d.word = {-1, -1, -1, 0, 1, 2, 3};
  d.word_weight = {1.0f, 2.0f, 0.5f, 0.0f};
  d.binary = {0x00, 0x00, 0xFF, 0x00, 0x0F, 0xF0, 0xFF};
  return plugins::bow::Vocabulary(d);
}

std::string SystemValidSeed(const std::string& name, const std::string& /*scratch*/) {
  if (name == "config") {
    return "deterministic: true\ntracker:\n  mode: stereo\n  features: orb\n"
           "smoother:\n  window_size: 10\nloop_closing:\n  enabled: false\n";
  }
  return plugins::bow::SerializeVocabulary(TinyVocabulary());
}

const std::vector<EntryPoint> kSystemEntryPoints = {
    {"config", "config.yaml", ReadConfig, SystemValidSeed},
    {"vocabulary", "vocabulary", ReadVocab, SystemValidSeed},
};

}  // namespace

const std::vector<EntryPoint>& SystemEntryPoints() { return kSystemEntryPoints; }

const std::vector<EntryPoint>& EntryPoints() {
  static const std::vector<EntryPoint> all = [] {
    std::vector<EntryPoint> v = ReaderEntryPoints();
    v.insert(v.end(), kSystemEntryPoints.begin(), kSystemEntryPoints.end());
    return v;
  }();
  return all;
}

}  // namespace cairn::fuzz
