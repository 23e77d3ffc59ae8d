// Every configuration in examples/config/ is loaded, turned into a System through the builtin
// plugin registry (so the plugins parse and check their own options and open their models) and
// tracks the first two frames of a small rendered sequence in the configured sensor mode.
// Model paths in a config (values of keys ending in "model" that name an .onnx file) are
// replaced by the models that the build generates for the plugin tests; the configs are copied,
// never edited in place.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/system/system.h"
#include "common/test_data.h"
#include "system/rendered_sequence.h"

namespace cairn::system {
namespace {

namespace fs = std::filesystem;

std::string SourceDir() {
  const char* source = std::getenv("CAIRN_SOURCE_DIR");
  return source != nullptr && *source != '\0' ? source : CAIRN_TEST_SOURCE_DIR;
}

fs::path ConfigDir() { return fs::path(SourceDir()) / "examples/config"; }

// The names (file stems) of examples/config/*.yaml.
std::vector<std::string> ExampleConfigs() {
  std::vector<std::string> configs;
  for (const auto& entry : fs::directory_iterator(ConfigDir())) {
    if (entry.path().extension() == ".yaml") configs.push_back(entry.path().stem().string());
  }
  std::sort(configs.begin(), configs.end());
  return configs;
}

// The generated test model standing in for the published file `name` (by what it is).
std::string TestModelFor(const std::string& name) {
  const std::string sl = CAIRN_SL_TEST_MODELS_DIR;
  if (name.find("lightglue") != std::string::npos) return sl + "/lightglue_random.onnx";
  if (name.find("superpoint") != std::string::npos) return sl + "/superpoint_end2end.onnx";
  if (name.find("alike") != std::string::npos)
    return std::string(CAIRN_ALIKE_MODELS_DIR) + "/" + name;
  return "";
}

// The config text with its model paths replaced; `models` gets the replacements.
std::string WithTestModels(const std::string& text, std::vector<std::string>* models) {
  const std::regex model_value(R"((\w*model\w*)\s*:\s*([^\s,{}#]+\.onnx))");
  std::string out;
  auto begin = std::sregex_iterator(text.begin(), text.end(), model_value);
  std::size_t last = 0;
  for (auto it = begin; it != std::sregex_iterator(); ++it) {
    const std::string replacement = TestModelFor(fs::path((*it)[2].str()).filename().string());
    EXPECT_FALSE(replacement.empty()) << "no test model for " << (*it)[2].str();
    models->push_back(replacement);
    out += text.substr(last, it->position() - last) + (*it)[1].str() + ": " + replacement;
    last = it->position() + it->length();
  }
  return out + text.substr(last);
}

factors::CameraRig RigFor(frontend::SensorMode mode, const factors::CameraRig& stereo) {
  if (mode == frontend::SensorMode::kStereo) return stereo;
  factors::CameraRig mono;
  mono.AddCamera(stereo.name(0), stereo.camera(0), stereo.body_from_cam(0));
  return mono;
}

class ExampleConfigTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ExampleConfigTest, BuildsASystemThatTracks) {
  const fs::path path = ConfigDir() / (GetParam() + ".yaml");
  std::ifstream in(path);
  ASSERT_TRUE(in.good()) << path;
  std::stringstream text;
  text << in.rdbuf();
  std::vector<std::string> models;
  const std::string config = WithTestModels(text.str(), &models);
  for (const std::string& model : models) {
    if (!fs::exists(model)) CAIRN_SKIP_OR_FAIL() << "test model " << model << " not generated";
  }
  const fs::path copy = fs::path(::testing::TempDir()) / ("cairn_" + GetParam() + ".yaml");
  std::ofstream(copy) << config;
  const SystemOptions options = LoadSystemOptions(copy.string());
  fs::remove(copy);

  static const test::RenderedSequence seq = test::RenderSequence(0.1, 20.0, 0.5, true);
  ASSERT_EQ(seq.times.size(), 2u);
  System slam(options, RigFor(options.tracker.mode, seq.rig), frontend::BuiltinPlugins());
  std::vector<frontend::FrameResult> results;
  for (std::size_t k = 0; k < seq.times.size(); ++k) {
    switch (options.tracker.mode) {
      case frontend::SensorMode::kStereo:
        results.push_back(slam.TrackStereo(seq.times[k], seq.images[k][0], seq.images[k][1]));
        break;
      case frontend::SensorMode::kRgbd:
        results.push_back(slam.TrackRgbd(seq.times[k], seq.images[k][0], seq.depths[k]));
        break;
      case frontend::SensorMode::kMono:
        results.push_back(slam.TrackMono(seq.times[k], seq.images[k][0]));
        break;
    }
  }
  slam.Shutdown();
  ASSERT_EQ(slam.frames().size(), seq.times.size());
  // The configured extractor found features on the textured frames (random-weight test models
  // included; tracking quality is the business of the plugin and system tests).
  for (const frontend::FrameResult& f : results) EXPECT_GT(f.num_features, 0) << f.frame_id;
}

std::string ConfigName(const ::testing::TestParamInfo<std::string>& info) { return info.param; }

INSTANTIATE_TEST_SUITE_P(Examples, ExampleConfigTest, ::testing::ValuesIn(ExampleConfigs()),
                         ConfigName);

TEST(ExampleConfigs, AllArePresent) {
  // The suite above is generated from the folder: make sure it found the known configs.
  const std::vector<std::string> names = ExampleConfigs();
  for (const char* name : {"euroc", "euroc_alike", "euroc_superpoint_lightglue", "kitti", "sim",
                           "tum_rgbd", "tumvi"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
  }
}

}  // namespace
}  // namespace cairn::system
