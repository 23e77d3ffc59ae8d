// A descriptor set and a permuted, noisy copy of it, for LightGlue-style matcher tests: the
// matcher must recover the permutation (SuperPoint-like 256-d unit descriptors, 752x480 image).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/frontend/features.h"

namespace cairn::test {

// b = a permuted subset of a (noisy descriptors, moved keypoints) plus random distractors.
struct PermutedCopy {
  frontend::FeatureSet a, b;
  std::vector<int> source;  // per b-feature: its a-feature, or -1 for a distractor
};

inline PermutedCopy MakePermutedCopy(uint32_t seed, int n, int kept, int distractors) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  std::uniform_real_distribution<float> ux(0, 751), uy(0, 479);
  auto unit_row = [&](cv::Mat row, const float* base, float noise) {
    double norm = 0;
    for (int c = 0; c < 256; ++c) {
      row.at<float>(c) = (base ? base[c] : 0.0f) + noise * normal(rng);
      norm += row.at<float>(c) * row.at<float>(c);
    }
    row /= std::sqrt(norm);
  };
  PermutedCopy p;
  for (auto* s : {&p.a, &p.b}) {
    s->image_size = {752, 480};
    s->metric = frontend::DescriptorMetric::kL2;
    s->descriptor_type = "superpoint";
  }
  p.a.descriptors.create(n, 256, CV_32F);
  for (int i = 0; i < n; ++i) {
    unit_row(p.a.descriptors.row(i), nullptr, 1.0f);
    frontend::Keypoint k;
    k.x = ux(rng);
    k.y = uy(rng);
    p.a.keypoints.push_back(k);
  }
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  p.source.assign(kept + distractors, -1);
  std::copy(order.begin(), order.begin() + kept, p.source.begin());
  std::shuffle(p.source.begin(), p.source.end(), rng);
  p.b.descriptors.create(kept + distractors, 256, CV_32F);
  for (int j = 0; j < kept + distractors; ++j) {
    frontend::Keypoint k;
    if (p.source[j] >= 0) {
      // Per-dimension noise 0.02: |noise| ~ 0.32, cosine to the original ~ 0.95.
      unit_row(p.b.descriptors.row(j), p.a.descriptors.ptr<float>(p.source[j]), 0.02f);
      k.x = std::clamp(p.a.keypoints[p.source[j]].x + 3.0f, 0.0f, 751.0f);
      k.y = p.a.keypoints[p.source[j]].y;
    } else {
      unit_row(p.b.descriptors.row(j), nullptr, 1.0f);
      k.x = ux(rng);
      k.y = uy(rng);
    }
    p.b.keypoints.push_back(k);
  }
  return p;
}

}  // namespace cairn::test
