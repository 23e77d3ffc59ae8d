// Registration of the "orb" plugin (called by the generated cairn::plugins registry).
#include <memory>

#include "cairn/frontend/registry.h"
#include "cairn/plugins/orb/orb_extractor.h"
#include "cairn/plugins/orb/orb_matcher.h"

namespace cairn::plugins {

void RegisterOrbPlugin(frontend::PluginRegistry* registry) {
  registry->RegisterFeatureExtractor(
      "orb",
      [](const frontend::PluginOptions& options) -> std::unique_ptr<frontend::FeatureExtractor> {
        return std::make_unique<orb::OrbExtractor>(
            orb::OrbExtractorOptions::FromPluginOptions(options));
      },
      "ORB: FAST on a scale pyramid, quad-tree distribution, rotated BRIEF (256 bits)");
  registry->RegisterMatcher(
      "orb", [](const frontend::PluginOptions& options) -> std::unique_ptr<frontend::Matcher> {
        return std::make_unique<orb::OrbMatcher>(
            orb::OrbMatcherOptions::FromPluginOptions(options));
      });
}

}  // namespace cairn::plugins
