// LightGlue matcher on ONNX Runtime (plugin "superpoint_lightglue"), for the standard decoupled
// export of LightGlue-ONNX (fabio-sim; docs/superpoint_lightglue.md):
//   inputs  kpts0 [1,N,2], kpts1 [1,M,2] float32 (normalised keypoints, below),
//           desc0 [1,N,256], desc1 [1,M,256] float32
//   outputs matches0 [K,2] int64 (index in 0, index in 1), mscores0 [K] float32 in (0, 1]
// Keypoint normalisation (LightGlue-ONNX normalize_keypoints(kpts, h, w)): with the image of
// width w and height h that the keypoints live in,
//   kpts_n = (kpts - [w/2, h/2]) / (max(w, h) / 2)
// computed in float32. The plugin passes full-resolution keypoints with FeatureSet::image_size
// (for keypoints mapped back from the network resolution the result differs from normalising at
// the network resolution by less than 1 / max(w, h)).
//
// Match(a, b): both sets must be "superpoint" float descriptors (kL2, 256 columns). The
// model's mutual-check/threshold output is then filtered by the score threshold (min_score, or
// MatchOptions::min_score), de-duplicated (each feature at most once; LightGlue's mutual check
// guarantees it already), given the L2 descriptor distance, sorted by index_a and, for guided
// matching, restricted to the search regions (RestrictToSearchRegion).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/frontend/matcher.h"
#include "cairn/frontend/registry.h"
#include "cairn/plugins/superpoint_lightglue/onnx_model.h"

namespace cairn::plugins::superpoint_lightglue {

struct LightGlueOptions {
  std::string model;       // path of the ONNX file (plugin option "matcher_model"), required
  float min_score = 0.1f;  // keep matches with mscore >= min_score, in [0, 1]
  int threads = 2;         // ONNX Runtime intra-op threads (plugin option matcher_threads)

  // The matcher's plugin options: matcher_model (-> model), min_score, matcher_threads
  // (-> threads).
  static const frontend::OptionSchema<LightGlueOptions>& Schema();
  void Check() const;  // throws std::invalid_argument naming the field
  static LightGlueOptions FromPluginOptions(const frontend::PluginOptions& options);  // Schema()
};

// kpts (pixels of an image of `image_size`) -> LightGlue-normalised, N x 2 floats row-major.
std::vector<float> NormalizeKeypoints(const std::vector<cv::Point2f>& kpts, cv::Size image_size);

class LightGlueMatcher final : public frontend::Matcher {
 public:
  // Loads and validates the model (4 inputs, 2 outputs with the names above). Throws
  // std::invalid_argument naming the model file and tensor; std::runtime_error without ORT.
  explicit LightGlueMatcher(const LightGlueOptions& options);

  std::vector<frontend::FeatureMatch> Match(const frontend::FeatureSet& a,
                                            const frontend::FeatureSet& b,
                                            const frontend::MatchOptions& options) override;
  std::string name() const override { return "superpoint_lightglue"; }

  // The raw model call: normalised keypoints (N x 2, M x 2 floats) and descriptors (CV_32F
  // N x D, M x D). Returns (index0, index1, score) triples as the model gives them; validates
  // the output shapes and index ranges (std::runtime_error naming model and tensor).
  struct RawMatch {
    int index0;
    int index1;
    float score;
  };
  std::vector<RawMatch> RunModel(const std::vector<float>& kpts0, const std::vector<float>& kpts1,
                                 const cv::Mat& desc0, const cv::Mat& desc1);

  const LightGlueOptions& options() const { return options_; }
  int descriptor_dim() const { return descriptor_dim_; }

 private:
  LightGlueOptions options_;
  std::unique_ptr<OnnxModel> model_;
  int descriptor_dim_ = 256;
};

}  // namespace cairn::plugins::superpoint_lightglue
