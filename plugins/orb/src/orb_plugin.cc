// Registration of the "orb" plugin (called by the generated cairn::plugins registry).
#include <memory>

#include "cairn/frontend/registry.h"
#include "cairn/plugins/orb/orb_extractor.h"
#include "cairn/plugins/orb/orb_matcher.h"

namespace cairn::plugins {

void RegisterOrbPlugin(frontend::PluginRegistry* registry) {
  using orb::OrbExtractorOptions;
  using orb::OrbMatcherOptions;
  registry->Register<frontend::FeatureExtractor>(
      "orb", OrbExtractorOptions::Schema(),
      [](const OrbExtractorOptions& o) { return std::make_unique<orb::OrbExtractor>(o); },
      "ORB: FAST on a scale pyramid, quad-tree distribution, rotated BRIEF (256 bits)");
  registry->Register<frontend::Matcher>(
      "orb", OrbMatcherOptions::Schema(),
      [](const OrbMatcherOptions& o) { return std::make_unique<orb::OrbMatcher>(o); });
}

}  // namespace cairn::plugins
