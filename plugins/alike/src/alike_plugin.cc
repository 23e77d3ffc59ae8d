// Registration of the "alike" plugin (extractor and mutual-nearest-neighbour matcher).
#include <memory>
#include <string>

#include "cairn/frontend/registry.h"
#include "cairn/plugins/alike/alike_extractor.h"
#include "cairn/plugins/alike/alike_matcher.h"
#include "cairn/plugins/onnx_runtime/onnx_model.h"

namespace cairn::plugins {

void RegisterAlikePlugin(frontend::PluginRegistry* registry) {
  using alike::AlikeExtractor;
  using alike::AlikeMatcher;
  using alike::AlikeMatcherOptions;
  using alike::AlikeOptions;
  const std::string suffix =
      onnx_runtime::OnnxRuntimeAvailable()
          ? ""
          : " (unavailable: " + onnx_runtime::OnnxRuntimeUnavailableMessage() + ")";
  registry->Register<frontend::FeatureExtractor>(
      "alike", AlikeOptions::Schema(),
      [](const AlikeOptions& o) { return std::make_unique<AlikeExtractor>(o); },
      "ALIKE keypoints and descriptors (published weights, scripts/export_alike.py) on ONNX "
      "Runtime" +
          suffix);
  // The matcher needs no model, so it works without ONNX Runtime too.
  registry->Register<frontend::Matcher>(
      "alike", AlikeMatcherOptions::Schema(),
      [](const AlikeMatcherOptions& o) { return std::make_unique<AlikeMatcher>(o); },
      "mutual nearest neighbours of ALIKE descriptors (cosine similarity)");
}

}  // namespace cairn::plugins
