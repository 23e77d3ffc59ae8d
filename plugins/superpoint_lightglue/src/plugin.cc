// Registration of the "superpoint_lightglue" plugin (extractor and matcher; see registry.h).
#include <memory>
#include <stdexcept>
#include <string>

#include "cairn/frontend/registry.h"
#include "cairn/plugins/superpoint_lightglue/lightglue.h"
#include "cairn/plugins/superpoint_lightglue/onnx_model.h"
#include "cairn/plugins/superpoint_lightglue/superpoint.h"

namespace cairn::plugins {

void RegisterSuperpointLightgluePlugin(frontend::PluginRegistry* registry) {
  using superpoint_lightglue::LightGlueMatcher;
  using superpoint_lightglue::LightGlueOptions;
  using superpoint_lightglue::OnnxRuntimeAvailable;
  using superpoint_lightglue::OnnxRuntimeUnavailableMessage;
  using superpoint_lightglue::SuperPointExtractor;
  using superpoint_lightglue::SuperPointOptions;
  const std::string suffix =
      OnnxRuntimeAvailable() ? "" : " (unavailable: " + OnnxRuntimeUnavailableMessage() + ")";
  // Without ONNX Runtime the factories throw std::runtime_error with the install command (after
  // the options are checked, so typos are still reported first).
  registry->Register<frontend::FeatureExtractor>(
      "superpoint_lightglue", SuperPointOptions::Schema(),
      [](const SuperPointOptions& o) { return std::make_unique<SuperPointExtractor>(o); },
      "SuperPoint keypoints and descriptors on ONNX Runtime (SL-SLAM adaptive threshold)" + suffix);
  registry->Register<frontend::Matcher>(
      "superpoint_lightglue", LightGlueOptions::Schema(),
      [](const LightGlueOptions& o) { return std::make_unique<LightGlueMatcher>(o); },
      "LightGlue matching of SuperPoint features on ONNX Runtime" + suffix);
}

}  // namespace cairn::plugins
