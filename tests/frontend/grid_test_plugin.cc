// A tiny feature plugin for the registry test, registered through the same mechanism as the real
// plugins (cairn_add_plugin in tests/frontend/CMakeLists.txt, a generated registry source).
//  - extractor "grid_test": one keypoint at every grid corner (spacing `spacing` pixels) at least
//    `border` pixels inside the image; descriptor = the (2 border + 1)^2 patch around it, as
//    floats, mean removed and L2-normalised (kL2).
//  - matcher "grid_test": brute-force nearest neighbour in L2 (no ratio test).
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "cairn/frontend/registry.h"

namespace cairn::plugins {
namespace {

class GridCornerExtractor final : public frontend::FeatureExtractor {
 public:
  GridCornerExtractor(int spacing, int border) : spacing_(spacing), border_(border) {}

  frontend::FeatureSet Extract(const cv::Mat& gray, const cv::Mat& mask = cv::Mat()) override {
    frontend::CheckExtractorInput(gray, mask, "grid_test extractor");
    frontend::FeatureSet set;
    set.metric = frontend::DescriptorMetric::kL2;
    set.descriptor_type = "grid_test";
    set.image_size = gray.size();
    const int side = 2 * border_ + 1;
    std::vector<cv::Mat> rows;
    for (int y = border_; y < gray.rows - border_; y += spacing_) {
      for (int x = border_; x < gray.cols - border_; x += spacing_) {
        if (!mask.empty() && mask.at<uint8_t>(y, x) == 0) continue;
        frontend::Keypoint kp;
        kp.x = static_cast<float>(x);
        kp.y = static_cast<float>(y);
        kp.size = static_cast<float>(side);
        set.keypoints.push_back(kp);
        cv::Mat patch;
        gray(cv::Rect(x - border_, y - border_, side, side)).convertTo(patch, CV_32F);
        patch = patch.reshape(1, 1) - cv::mean(patch)[0];
        const double norm = cv::norm(patch);
        if (norm > 0.0) patch /= norm;
        rows.push_back(patch);
      }
    }
    if (rows.empty()) {
      set.descriptors = cv::Mat(0, side * side, CV_32F);
    } else {
      cv::vconcat(rows, set.descriptors);
    }
    return set;
  }
  std::string name() const override { return "grid_test"; }

 private:
  int spacing_;
  int border_;
};

class NearestNeighbourMatcher final : public frontend::Matcher {
 public:
  std::vector<frontend::FeatureMatch> Match(
      const frontend::FeatureSet& a, const frontend::FeatureSet& b,
      const frontend::MatchOptions& options = frontend::MatchOptions()) override {
    frontend::CheckMatchable(a, b, "grid_test matcher");
    options.Check(a.size());
    std::vector<frontend::FeatureMatch> matches;
    std::vector<int> taken(b.size(), 0);
    for (int i = 0; i < a.size(); ++i) {
      int best = -1;
      double best_distance = std::numeric_limits<double>::infinity();
      for (int j = 0; j < b.size(); ++j) {
        const double d = cv::norm(a.descriptors.row(i), b.descriptors.row(j), cv::NORM_L2);
        if (d < best_distance) {
          best_distance = d;
          best = j;
        }
      }
      if (best < 0 || taken[best]) continue;
      taken[best] = 1;
      matches.push_back({i, best, static_cast<float>(best_distance),
                         static_cast<float>(std::max(0.0, 1.0 - best_distance / 2.0))});
    }
    return frontend::RestrictToSearchRegion(matches, a, b, options);
  }
  std::string name() const override { return "grid_test"; }
};

}  // namespace

namespace {
struct GridTestOptions {
  int spacing = 16;  // pixels between grid corners
  int border = 2;    // patch half-size (pixels)
};
struct NoOptions {};
}  // namespace

void RegisterGridTestPlugin(frontend::PluginRegistry* registry) {
  frontend::OptionSchema<GridTestOptions> schema("grid_test extractor");
  schema.Add("spacing", &GridTestOptions::spacing, "pixels between grid corners",
             frontend::AtLeast(1));
  schema.Add("border", &GridTestOptions::border, "patch half-size", frontend::AtLeast(0));
  registry->Register<frontend::FeatureExtractor>(
      "grid_test", schema,
      [](const GridTestOptions& o) {
        return std::make_unique<GridCornerExtractor>(o.spacing, o.border);
      },
      "test plugin: grid corners with patch descriptors");
  registry->Register<frontend::Matcher>(
      "grid_test", frontend::OptionSchema<NoOptions>("grid_test matcher"),
      [](const NoOptions&) { return std::make_unique<NearestNeighbourMatcher>(); });
}

}  // namespace cairn::plugins
