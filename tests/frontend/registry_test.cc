// The plugin registry: creation by name, errors listing the known names, and the build-level
// registration mechanism (a test plugin in its own generated registry; ORB in cairn::plugins).
#include "cairn/frontend/registry.h"

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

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
  EXPECT_THAT(registry.Plugins()[0].kinds, ElementsAre("feature extractor", "matcher"));
  EXPECT_EQ(registry.Plugins()[0].description, "test plugin: grid corners with patch descriptors");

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

// A third plugin kind, defined here only: the registry serves it with no edit of its code.
class PlaceRecognizer {
 public:
  static constexpr const char* kPluginKind = "place recognizer";
  virtual ~PlaceRecognizer() = default;
  // Index of the database descriptor nearest to `query` (L1 distance), -1 when empty.
  virtual int Query(const std::vector<double>& query) const = 0;
  virtual void Add(std::vector<double> descriptor) = 0;
};

struct NearestOptions {
  int max_database = 100;  // descriptors kept
  double max_distance = 1.0;
};

class NearestPlace final : public PlaceRecognizer {
 public:
  explicit NearestPlace(const NearestOptions& o) : options_(o) {}
  int Query(const std::vector<double>& query) const override {
    int best = -1;
    double best_distance = options_.max_distance;
    for (int i = 0; i < static_cast<int>(database_.size()); ++i) {
      double d = 0.0;
      for (std::size_t k = 0; k < query.size(); ++k) d += std::abs(query[k] - database_[i][k]);
      if (d <= best_distance) {
        best_distance = d;
        best = i;
      }
    }
    return best;
  }
  void Add(std::vector<double> descriptor) override {
    if (static_cast<int>(database_.size()) < options_.max_database) {
      database_.push_back(std::move(descriptor));
    }
  }

 private:
  NearestOptions options_;
  std::vector<std::vector<double>> database_;
};

OptionSchema<NearestOptions> NearestSchema() {
  OptionSchema<NearestOptions> s("NearestOptions");
  s.Add("max_database", &NearestOptions::max_database, "descriptors kept", AtLeast(1));
  s.Add("max_distance", &NearestOptions::max_distance, "largest L1 distance of a match",
        GreaterThan(0.0));
  return s;
}

TEST(PluginRegistryTest, ServesAKindDefinedOutsideTheRegistry) {
  PluginRegistry registry;
  test::RegisterTestPlugins(&registry);
  registry.Register<PlaceRecognizer>("nearest", NearestSchema(), [](const NearestOptions& o) {
    return std::make_unique<NearestPlace>(o);
  });
  EXPECT_THAT(registry.Names<PlaceRecognizer>(), ElementsAre("nearest"));
  EXPECT_THAT(registry.FeatureExtractorNames(), ElementsAre("grid_test"));  // kinds kept apart

  std::unique_ptr<PlaceRecognizer> places =
      registry.Create<PlaceRecognizer>("nearest", {{"max_distance", "0.5"}});
  places->Add({0.0, 0.0});
  places->Add({1.0, 1.0});
  EXPECT_EQ(places->Query({0.9, 1.2}), 1);   // distance 0.3
  EXPECT_EQ(places->Query({0.5, 0.5}), -1);  // 1.0 from both, above 0.5

  const std::string unknown = ErrorOf([&] { registry.Create<PlaceRecognizer>("dbow"); });
  EXPECT_THAT(unknown, HasSubstr("unknown place recognizer 'dbow' (known: nearest)"));
  // grid_test is an extractor and a matcher, not a place recognizer.
  EXPECT_THAT(ErrorOf([&] { registry.Create<PlaceRecognizer>("grid_test"); }),
              HasSubstr("unknown place recognizer 'grid_test'"));
  EXPECT_THAT(ErrorOf([&] {
                registry.Create<PlaceRecognizer>("nearest", {{"max_database", "0"}});
              }),
              HasSubstr("NearestOptions.max_database must be >= 1, got 0"));

  const std::vector<PluginInfo> plugins = registry.Plugins();
  ASSERT_EQ(plugins.size(), 2u);
  EXPECT_EQ(plugins[1].name, "nearest");
  EXPECT_THAT(plugins[1].kinds, ElementsAre("place recognizer"));
  // Its options are documented and checked without building it.
  const PluginOptionsInfo& info = registry.OptionsOf<PlaceRecognizer>("nearest");
  ASSERT_EQ(info.options.size(), 2u);
  EXPECT_EQ(info.options[0].key, "max_database");
  EXPECT_EQ(info.options[0].default_value, "100");
  EXPECT_EQ(info.options[0].type, OptionType::kInt);
  EXPECT_THAT(ErrorOf([&] {
                registry.CheckOptions<PlaceRecognizer>("nearest", {{"max_distanse", "1"}});
              }),
              HasSubstr("unknown option 'max_distanse' (known: max_database, max_distance)"));
  EXPECT_NO_THROW(registry.CheckOptions<PlaceRecognizer>("nearest", {{"max_distance", "2"}}));
}

TEST(BuiltinPluginsTest, ListsOrbAndCreatesIt) {
  const std::vector<PluginInfo> plugins = RegisteredPlugins();
  bool has_orb = false;
  for (const PluginInfo& p : plugins) {
    if (p.name == "orb") {
      has_orb = p.Provides("feature extractor") && p.Provides("matcher");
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
