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
  registry->RegisterFeatureExtractor(
      "alike",
      [](const frontend::PluginOptions& options) -> std::unique_ptr<frontend::FeatureExtractor> {
        return std::make_unique<AlikeExtractor>(AlikeOptions::FromPluginOptions(options));
      },
      "ALIKE keypoints and descriptors (published weights, scripts/export_alike.py) on ONNX "
      "Runtime" +
          suffix);
  // The matcher needs no model, so it works without ONNX Runtime too.
  registry->RegisterMatcher(
      "alike",
      [](const frontend::PluginOptions& options) -> std::unique_ptr<frontend::Matcher> {
        return std::make_unique<AlikeMatcher>(AlikeMatcherOptions::FromPluginOptions(options));
      },
      "mutual nearest neighbours of ALIKE descriptors (cosine similarity)");
}

}  // namespace cairn::plugins
