// A plugin registry whose "recording_orb" extractor is ORB that records, per Extract call, the
// match count it was last given (FeatureExtractor::SetLastMatchCount); "recording_orb" matches
// with ORB's matcher. Only the first extractor created records (a stereo tracker's left image).
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "cairn/frontend/registry.h"

namespace cairn::frontend::test_support {

struct RecordingPlugins {
  std::shared_ptr<std::vector<int>> counts = std::make_shared<std::vector<int>>();
  PluginRegistry registry;

  class Extractor final : public FeatureExtractor {
   public:
    Extractor(std::unique_ptr<FeatureExtractor> inner, std::shared_ptr<std::vector<int>> counts)
        : inner_(std::move(inner)), counts_(std::move(counts)) {}
    FeatureSet Extract(const cv::Mat& gray, const cv::Mat& mask) override {
      if (counts_) counts_->push_back(last_);
      return inner_->Extract(gray, mask);
    }
    void SetLastMatchCount(int matches) override { last_ = matches; }
    std::string name() const override { return "recording_orb"; }

   private:
    std::unique_ptr<FeatureExtractor> inner_;
    std::shared_ptr<std::vector<int>> counts_;
    int last_ = -1;
  };

  RecordingPlugins() {
    auto c = counts;
    auto first = std::make_shared<bool>(true);
    registry.RegisterFeatureExtractor("recording_orb", [c, first](const PluginOptions& o) {
      auto recorder = *first ? c : nullptr;
      *first = false;
      return std::unique_ptr<FeatureExtractor>(
          new Extractor(BuiltinPlugins().CreateFeatureExtractor("orb", o), recorder));
    });
    registry.RegisterMatcher("recording_orb", [](const PluginOptions& o) {
      return BuiltinPlugins().CreateMatcher("orb", o);
    });
  }
};

}  // namespace cairn::frontend::test_support
