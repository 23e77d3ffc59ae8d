// Registration of the "bow" plugin (called by the generated cairn::plugins registry).
#include <memory>

#include "cairn/frontend/registry.h"
#include "cairn/plugins/bow/bow_place_recognizer.h"

namespace cairn::plugins {

void RegisterBowPlugin(frontend::PluginRegistry* registry) {
  using bow::BowOptions;
  registry->Register<frontend::PlaceRecognizer>(
      "bow", BowOptions::Schema(),
      [](const BowOptions& o) { return std::make_unique<bow::BowPlaceRecognizer>(o); },
      "bag of words: vocabulary tree (hierarchical k-means), TF-IDF, L1 score, inverted index");
}

}  // namespace cairn::plugins
