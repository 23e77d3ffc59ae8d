// Plugin options in configuration files (system/src/config.cc): typed, located and checked when
// the file loads, through the plugin's own OptionSchema.
#include <cstdio>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cairn/core/parse_error.h"
#include "cairn/system/system.h"

namespace cairn::system {
namespace {

using ::testing::HasSubstr;

// Writes `yaml` to a temporary file and returns the error of loading it ("" when it loads).
class ConfigFile {
 public:
  explicit ConfigFile(const std::string& yaml)
      : path_(::testing::TempDir() + "/cairn_plugin_config_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".yaml") {
    std::ofstream(path_) << yaml;
  }
  ~ConfigFile() { std::remove(path_.c_str()); }
  const std::string& path() const { return path_; }

  // The ParseError of LoadSystemOptions; fails the test when it loads or throws something else.
  core::ParseError Error() const {
    try {
      LoadSystemOptions(path_);
    } catch (const core::ParseError& e) {
      return e;
    }
    ADD_FAILURE() << path_ << " loaded, expected a ParseError";
    return core::ParseError(path_, 0, "<none>");
  }

 private:
  std::string path_;
};

TEST(PluginConfigTest, UnknownPluginKeyFailsAtLoadWithFileAndLine) {
  const ConfigFile file(
      "tracker:\n"
      "  features: orb\n"
      "  extractor:\n"
      "    num_features: 800\n"
      "    num_featurs: 900\n");
  const core::ParseError e = file.Error();
  EXPECT_EQ(e.file(), file.path());
  EXPECT_EQ(e.line(), 5u);
  EXPECT_THAT(e.what(), HasSubstr(file.path() + ":5: unknown key 'tracker.extractor.num_featurs'"));
  EXPECT_THAT(e.what(), HasSubstr("num_features"));  // the known keys are listed
}

TEST(PluginConfigTest, UnknownMatcherKeyFailsAtLoad) {
  // alike's matcher has no "ratios" (its extractor needs its model, given here).
  const ConfigFile file(
      "tracker:\n  features: alike\n  extractor: {model: alike-t.onnx}\n"
      "  matcher: {min_similarity: 0.7, ratios: 1}\n");
  const core::ParseError e = file.Error();
  EXPECT_EQ(e.line(), 4u);
  EXPECT_THAT(e.what(), HasSubstr("unknown key 'tracker.matcher.ratios'"));
}

TEST(PluginConfigTest, WronglyTypedValueNamesFileLineAndKey) {
  const ConfigFile file(
      "tracker:\n"
      "  extractor:\n"
      "    num_features: many\n");
  const core::ParseError e = file.Error();
  EXPECT_EQ(e.line(), 3u);
  EXPECT_THAT(e.what(), HasSubstr(file.path() + ":3: tracker.extractor.num_features: expected an "
                                                "integer, found 'many'"));
  const ConfigFile flag("tracker:\n  matcher: {mutual: perhaps}\n");
  const core::ParseError f = flag.Error();
  EXPECT_EQ(f.line(), 2u);
  EXPECT_THAT(f.what(), HasSubstr("tracker.matcher.mutual: expected true or false"));
}

TEST(PluginConfigTest, PluginChecksRunAtLoadAtTheValuesLine) {
  const ConfigFile file(
      "tracker:\n"
      "  features: orb\n"
      "  matcher:\n"
      "    mutual: false\n"
      "    ratio: 1.5\n");
  const core::ParseError e = file.Error();
  EXPECT_EQ(e.line(), 5u);
  EXPECT_THAT(e.what(),
              HasSubstr("tracker.matcher.ratio: OrbMatcherOptions.ratio must be in (0, 1], "
                        "got 1.5"));
  // A check across fields points at the plugin's mapping.
  const ConfigFile cross(
      "tracker:\n  extractor:\n    initial_fast_threshold: 10\n"
      "    min_fast_threshold: 12\n");
  const core::ParseError c = cross.Error();
  EXPECT_EQ(c.line(), 3u);
  EXPECT_THAT(c.what(), HasSubstr("tracker.extractor: OrbExtractorOptions.min_fast_threshold"));
  // A required option missing (the SuperPoint model) is found at load time too, without ORT.
  const ConfigFile missing(
      "tracker:\n  features: superpoint_lightglue\n  extractor: {threads: 1}\n");
  EXPECT_THAT(missing.Error().what(), HasSubstr("SuperPointOptions.extractor_model is required"));
}

// Issue 14 item 9: a section's Check() failure is reported at the key's line with the key path,
// not at the file's first line with the C++ field name.
TEST(PluginConfigTest, SectionChecksNameTheKeyAndItsLine) {
  const ConfigFile file(
      "deterministic: true\n"
      "smoother:\n"
      "  window_size: -5\n");
  const core::ParseError e = file.Error();
  EXPECT_EQ(e.line(), 3u);
  EXPECT_THAT(e.what(), HasSubstr(file.path() + ":3: smoother.window_size: must be >= 2"));
  EXPECT_THAT(e.what(), ::testing::Not(HasSubstr("SmootherOptions")));
}

TEST(PluginConfigTest, UnknownPluginNameListsTheKnownOnes) {
  const ConfigFile file("deterministic: true\ntracker:\n  features: sift\n");
  const core::ParseError e = file.Error();
  EXPECT_EQ(e.line(), 3u);
  EXPECT_THAT(e.what(), HasSubstr("unknown feature extractor 'sift'"));
  EXPECT_THAT(e.what(), HasSubstr("orb"));
}

TEST(PluginConfigTest, ValuesKeepTheirTypesAndOrigin) {
  const ConfigFile file(
      "tracker:\n"
      "  features: orb\n"
      "  extractor: {num_features: 1200, scale_factor: 1.25}\n"
      "  matcher: {mutual: false}\n");
  const SystemOptions o = LoadSystemOptions(file.path());
  const frontend::PluginOptions& e = o.tracker.extractor_options;
  EXPECT_EQ(e.GetInt("num_features", 0), 1200);
  EXPECT_DOUBLE_EQ(e.GetDouble("scale_factor", 0.0), 1.25);
  EXPECT_EQ(e.OriginOf("num_features").file, file.path());
  EXPECT_EQ(e.OriginOf("num_features").line, 3u);
  EXPECT_EQ(e.OriginOf("num_features").path, "tracker.extractor.num_features");
  EXPECT_FALSE(o.tracker.matcher_options.GetBool("mutual", true));
  // A typed int is not silently a bool: reading it as one is an error at its line.
  try {
    e.GetBool("num_features", false);
    ADD_FAILURE() << "an int read as a bool";
  } catch (const core::ParseError& error) {
    EXPECT_EQ(error.line(), 3u);
    EXPECT_THAT(error.what(), HasSubstr("tracker.extractor.num_features"));
  }
}

// The `relocalization:` block (docs/relocalization.md): keys bound, unknown keys and bad values
// are errors at their line.
TEST(RelocalizationConfigTest, KeysAreBoundAndCheckedAtLoad) {
  const ConfigFile good(
      "relocalization:\n"
      "  enabled: false\n"
      "  min_inliers: 40\n"
      "  max_candidates: 4\n"
      "  search_radius: 8.5\n"
      "  ransac_seed: 7\n"
      "  reinitialize_after_seconds: 3\n");
  const SystemOptions o = LoadSystemOptions(good.path());
  EXPECT_FALSE(o.relocalization.enabled);
  EXPECT_EQ(o.relocalization.min_inliers, 40);
  EXPECT_EQ(o.relocalization.max_candidates, 4);
  EXPECT_FLOAT_EQ(o.relocalization.search_radius, 8.5f);
  EXPECT_EQ(o.relocalization.ransac_seed, 7u);
  EXPECT_DOUBLE_EQ(o.relocalization.reinitialize_after_seconds, 3.0);

  const ConfigFile unknown("relocalization:\n  min_inliers: 40\n  min_inlier: 30\n");
  const core::ParseError e = unknown.Error();
  EXPECT_EQ(e.line(), 3u);
  EXPECT_THAT(e.what(), HasSubstr("relocalization.min_inlier"));

  const ConfigFile bad("relocalization:\n  min_inliers: 5\n");
  EXPECT_THAT(bad.Error().what(), HasSubstr("relocalization.min_inliers"));
  const ConfigFile negative_seed("relocalization:\n  ransac_seed: -1\n");
  EXPECT_EQ(negative_seed.Error().line(), 2u);
}

// The `dynamic:` block (docs/dynamic.md): keys bound into the tracker's options, the mask
// provider's options checked against its schema, unknown keys and bad values at their line.
TEST(DynamicConfigTest, KeysAreBoundAndCheckedAtLoad) {
  const ConfigFile good(
      "dynamic:\n"
      "  enabled: true\n"
      "  mask_provider: ground_truth_mask\n"
      "  mask: {dilation: 5}\n"
      "  flow_factor: 3.5\n"
      "  epipolar_threshold: 1.5\n"
      "  depth_ratio_threshold: 12\n"
      "  lk_window: 21\n"
      "  debug_every: 10\n"
      "  ground_truth_counts: true\n");
  const SystemOptions o = LoadSystemOptions(good.path());
  const frontend::DynamicSceneOptions& d = o.tracker.dynamic;
  EXPECT_TRUE(d.enabled);
  EXPECT_TRUE(d.geometric);
  EXPECT_EQ(d.mask_provider, "ground_truth_mask");
  EXPECT_EQ(d.mask_options.GetInt("dilation", 0), 5);
  EXPECT_DOUBLE_EQ(d.filter.flow_factor, 3.5);
  EXPECT_DOUBLE_EQ(d.filter.epipolar_threshold, 1.5);
  EXPECT_DOUBLE_EQ(d.filter.depth_ratio_threshold, 12.0);
  EXPECT_EQ(d.filter.lk_window, 21);
  EXPECT_EQ(d.debug_every, 10);
  EXPECT_TRUE(d.NeedsDatasetMasks());
  EXPECT_FALSE(
      LoadSystemOptions(ConfigFile("deterministic: true\n").path()).tracker.dynamic.enabled);

  const ConfigFile unknown("dynamic:\n  enabled: true\n  flow_facter: 2\n");
  const core::ParseError e = unknown.Error();
  EXPECT_EQ(e.line(), 3u);
  EXPECT_THAT(e.what(), HasSubstr("dynamic.flow_facter"));
  const ConfigFile bad_window("dynamic:\n  lk_window: 8\n");
  EXPECT_THAT(bad_window.Error().what(), HasSubstr("dynamic.lk_window must be odd"));
  const ConfigFile bad_mask_key(
      "dynamic:\n  mask_provider: ground_truth_mask\n  mask: {dilate: 2}\n");
  EXPECT_EQ(bad_mask_key.Error().line(), 3u);
  const ConfigFile unknown_provider("dynamic:\n  mask_provider: sam\n");
  EXPECT_THAT(unknown_provider.Error().what(),
              HasSubstr("unknown mask provider 'sam' (known: ground_truth_mask"));
  const ConfigFile nothing("dynamic:\n  enabled: true\n  geometric: false\n");
  EXPECT_THAT(nothing.Error().what(), HasSubstr("dynamic.enabled needs"));
}

}  // namespace
}  // namespace cairn::system
