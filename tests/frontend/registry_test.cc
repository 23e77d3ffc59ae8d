// The plugin registry: creation by name, errors listing the known names, and the build-level
// registration mechanism (a test plugin in its own generated registry; ORB in cairn::plugins).
#include "cairn/frontend/registry.h"

#include <random>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

namespace cairn::test {
// Defined by the registry generated in tests/frontend/CMakeLists.txt.
void RegisterTestPlugins(frontend::PluginRegistry* registry);
}  // namespace cairn::test

namespace cairn::frontend {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no std::invalid_argument>";
}

cv::Mat RandomImage(int rows, int cols, unsigned seed) {
  cv::Mat image(rows, cols, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  return image;
}

TEST(PluginRegistryTest, TestPluginIsCreatedByName) {
  PluginRegistry registry;
  test::RegisterTestPlugins(&registry);
  EXPECT_THAT(registry.FeatureExtractorNames(), ElementsAre("grid_test"));
  EXPECT_THAT(registry.MatcherNames(), ElementsAre("grid_test"));
  ASSERT_EQ(registry.Plugins().size(), 1u);
  EXPECT_TRUE(registry.Plugins()[0].has_extractor);
  EXPECT_TRUE(registry.Plugins()[0].has_matcher);

  auto extractor = registry.CreateFeatureExtractor("grid_test", {{"spacing", "10"}});
  ASSERT_NE(extractor, nullptr);
  EXPECT_EQ(extractor->name(), "grid_test");
  const cv::Mat image = RandomImage(60, 80, 7);
  const FeatureSet features = extractor->Extract(image);
  features.Check();
  // Corners at 2, 12, ..., 72 (8 columns) and 2, 12, ..., 52 (6 rows).
  ASSERT_EQ(features.size(), 8 * 6);
  EXPECT_EQ(features.metric, DescriptorMetric::kL2);
  EXPECT_EQ(features.descriptors.cols, 25);
  EXPECT_EQ(features.image_size, image.size());

  // Matching a set against itself through the registry gives the identity.
  auto matcher = registry.CreateMatcher("grid_test");
  const std::vector<FeatureMatch> matches = matcher->Match(features, features);
  ASSERT_EQ(matches.size(), features.keypoints.size());
  for (const FeatureMatch& m : matches) {
    EXPECT_EQ(m.index_a, m.index_b);
    EXPECT_NEAR(m.distance, 0.0f, 1e-5f);
  }
}

TEST(PluginRegistryTest, UnknownNamesListTheKnownOnes) {
  PluginRegistry registry;
  test::RegisterTestPlugins(&registry);
  const std::string extractor_error =
      ErrorOf([&] { registry.CreateFeatureExtractor("sift", PluginOptions()); });
  EXPECT_THAT(extractor_error, HasSubstr("unknown feature extractor 'sift'"));
  EXPECT_THAT(extractor_error, HasSubstr("known: grid_test"));
  const std::string matcher_error = ErrorOf([&] { registry.CreateMatcher("flann"); });
  EXPECT_THAT(matcher_error, HasSubstr("unknown matcher 'flann'"));
  EXPECT_THAT(matcher_error, HasSubstr("known: grid_test"));

  PluginRegistry empty;
  EXPECT_THAT(ErrorOf([&] { empty.CreateMatcher("orb"); }), HasSubstr("known: none"));
}

TEST(PluginRegistryTest, PluginOptionErrorsReachTheCaller) {
  PluginRegistry registry;
  test::RegisterTestPlugins(&registry);
  EXPECT_THAT(ErrorOf([&] {
                registry.CreateFeatureExtractor("grid_test", {{"spcing", "3"}});
              }),
              HasSubstr("unknown option 'spcing' (known: border, spacing)"));
  EXPECT_THAT(ErrorOf([&] {
                registry.CreateFeatureExtractor("grid_test", {{"spacing", "x"}});
              }),
              HasSubstr("'spacing'"));
  EXPECT_THAT(ErrorOf([&] {
                registry.CreateFeatureExtractor("grid_test", {{"spacing", "0"}});
              }),
              HasSubstr("spacing must be >= 1"));
}

TEST(PluginRegistryTest, RejectsDuplicatesAndEmptyNames) {
  PluginRegistry registry;
  test::RegisterTestPlugins(&registry);
  EXPECT_THAT(ErrorOf([&] { test::RegisterTestPlugins(&registry); }),
              HasSubstr("'grid_test' registered twice"));
  EXPECT_THAT(ErrorOf([&] {
                registry.RegisterMatcher(
                    "", [](const PluginOptions&) -> std::unique_ptr<Matcher> { return nullptr; });
              }),
              HasSubstr("empty plugin name"));
  // A factory that returns nothing is an error, not a null plugin.
  registry.RegisterMatcher(
      "null", [](const PluginOptions&) -> std::unique_ptr<Matcher> { return nullptr; });
  EXPECT_THAT(ErrorOf([&] { registry.CreateMatcher("null"); }), HasSubstr("returned nothing"));
  // A matcher-only name is not an extractor.
  EXPECT_THAT(ErrorOf([&] { registry.CreateFeatureExtractor("null"); }),
              HasSubstr("known: grid_test)"));
}

TEST(BuiltinPluginsTest, ListsOrbAndCreatesIt) {
  const std::vector<PluginInfo> plugins = RegisteredPlugins();
  bool has_orb = false;
  for (const PluginInfo& p : plugins) {
    if (p.name == "orb") {
      has_orb = p.has_extractor && p.has_matcher;
    }
    EXPECT_NE(p.name, "grid_test") << "test plugins must not be in cairn::plugins";
  }
  EXPECT_TRUE(has_orb);
  auto extractor = CreateFeatureExtractor("orb", {{"num_features", "200"}});
  EXPECT_EQ(extractor->name(), "orb");
  auto matcher = CreateMatcher("orb");
  EXPECT_EQ(matcher->name(), "orb");
  const std::string error = ErrorOf([] { CreateFeatureExtractor("no_such_plugin"); });
  EXPECT_THAT(error, HasSubstr("unknown feature extractor 'no_such_plugin'"));
  EXPECT_THAT(error, HasSubstr("orb"));
  EXPECT_THAT(ErrorOf([] {
                CreateMatcher("orb", {{"ratio", "1.5"}});
              }),
              HasSubstr("OrbMatcherOptions.ratio"));
}

}  // namespace
}  // namespace cairn::frontend
