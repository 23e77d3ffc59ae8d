// Mask provider "ground_truth_mask": the static-region mask is the complement of the dataset's
// dynamic mask of the frame (MaskRequest::dataset_mask), grown by `dilation` pixels. A frame
// without a dataset mask, or with one of another size than its image, is an error naming the
// frame: the provider never guesses.
#include <memory>
#include <string>

#include "cairn/frontend/mask_provider.h"
#include "cairn/frontend/registry.h"

namespace cairn::plugins {

namespace {

struct GroundTruthMaskOptions {
  int dilation = 2;  // pixels the dynamic region grows by

  static const frontend::OptionSchema<GroundTruthMaskOptions>& Schema() {
    using O = GroundTruthMaskOptions;
    static const frontend::OptionSchema<O> schema = [] {
      frontend::OptionSchema<O> s("GroundTruthMaskOptions");
      s.Add("dilation", &O::dilation, "pixels the dynamic region grows by (features on its edge)",
            frontend::InRange(0, 50));
      return s;
    }();
    return schema;
  }
};

class GroundTruthMaskProvider : public frontend::MaskProvider {
 public:
  explicit GroundTruthMaskProvider(const GroundTruthMaskOptions& options) : options_(options) {}

  cv::Mat StaticMask(const frontend::MaskRequest& request) override {
    if (request.dataset_mask.empty()) {
      throw std::invalid_argument(
          "ground_truth_mask: " + frontend::DescribeFrame(request) +
          ": the dataset has no mask for this frame (cairn sim writes mav0/camN/mask/<ns>.png "
          "and rgbd/mask/<s>.png; the dataset must be read with load_masks)");
    }
    frontend::CheckMaskSize(request.dataset_mask, request.image, request, "ground_truth_mask",
                            "the dataset mask");
    return frontend::StaticFromDynamic(request.dataset_mask, options_.dilation);
  }
  bool NeedsDatasetMasks() const override { return true; }
  std::string name() const override { return "ground_truth_mask"; }

 private:
  GroundTruthMaskOptions options_;
};

}  // namespace

void RegisterGroundTruthMaskPlugin(frontend::PluginRegistry* registry) {
  registry->Register<frontend::MaskProvider>(
      "ground_truth_mask", GroundTruthMaskOptions::Schema(),
      [](const GroundTruthMaskOptions& o) { return std::make_unique<GroundTruthMaskProvider>(o); },
      "the dataset's per-frame dynamic masks (cairn sim ground truth) as static-region masks");
}

}  // namespace cairn::plugins
