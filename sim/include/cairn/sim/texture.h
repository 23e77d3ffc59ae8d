// Textures of the simulated world: a description (Texture, what the world YAML stores) and the
// rendered grey-level mip-map pyramid the renderer samples (MipMap).
//
// Texture coordinates. A texture covers one face (a plane, or one face of a box) exactly: the
// face-local fraction (s, t) in [0, 1]^2 maps to the continuous texel position (s * width_L,
// t * height_L) of level L, texel (i, j) covering [i, i + 1) x [j, j + 1) with its centre at
// (i + 0.5, j + 0.5). Row 0 is at t = 0. Addressing clamps at the face border.
//
// Procedural patterns (all seeded, so a seed gives the same texels on every machine):
//   rectangles  axis-aligned and rotated rectangles with random grey levels at several scales, from
//               `scale` metres down to scale / 16: corners, L- and T-junctions everywhere;
//   blobs       filled ellipses at several scales (few corners, non-repetitive);
//   noise       value noise (bilinear lattice noise, octaves from `scale` down to 4 texels);
//   mixed       rectangles + a few blobs + fine value noise (the default: corner-rich and
//               non-repetitive, so FAST/ORB find many corners at every distance);
//   checker     a checkerboard of squares of side `scale` metres, starting black at (s, t) = 0;
//   uniform     a constant grey level `value`.
// Image textures (`image` non-empty) are read with OpenCV as grey levels and stretched over the
// face (`scale`, `resolution` and `seed` are unused).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace cairn::sim {

enum class TexturePattern { kRectangles, kBlobs, kNoise, kMixed, kChecker, kUniform };

// "rectangles", "blobs", "noise", "mixed", "checker", "uniform".
std::string TexturePatternToString(TexturePattern pattern);
// Inverse of TexturePatternToString; throws std::invalid_argument listing the known names.
TexturePattern TexturePatternFromString(const std::string& name);

struct Texture {
  // Procedural generator (unused when `image` is set).
  TexturePattern pattern = TexturePattern::kMixed;
  // Seed of the procedural generator.
  std::uint64_t seed = 0;
  // Size of the largest features (rectangles, blobs, noise) or the checker square side, metres.
  double scale = 0.5;
  // Texel density of level 0, texels per metre (capped so that no side exceeds kMaxTextureSide).
  double resolution = 200.0;
  // Grey level in [0, 1] of the uniform pattern; the mean level of the others is about 0.5.
  double value = 0.5;
  // Contrast in [0, 1]: grey levels are 0.5 + contrast * (level - 0.5).
  double contrast = 1.0;
  // Image file (any format cv::imread reads); when non-empty the texture is this image.
  std::string image;

  // Throws std::invalid_argument naming the bad field (`what` prefixes the message).
  void Check(const std::string& what = "texture") const;
};

inline constexpr int kMaxTextureSide = 4096;

// Level 0 of the texture for a face of width_m x height_m metres (CV_8UC1; rows along t). Reads
// the image file for image textures (throws std::runtime_error naming the file when it cannot).
cv::Mat GenerateTexture(const Texture& texture, double width_m, double height_m);

// A grey-level mip-map pyramid (CV_8UC1 levels, each about half the previous one per side, down to
// 1 x 1; level L+1 is the area average of level L over the same face, cv::INTER_AREA), sampled
// trilinearly: bilinear in the two levels around the requested one, blended linearly.
class MipMap {
 public:
  MipMap() = default;
  explicit MipMap(const cv::Mat& level0);

  int num_levels() const { return static_cast<int>(levels_.size()); }
  const cv::Mat& level(int l) const { return levels_[l]; }

  // Grey level in [0, 1] at face fraction (s, t), with `footprint` the size of the sample's
  // footprint in level-0 texels (level log2(footprint), clamped to the pyramid).
  float Sample(float s, float t, float footprint) const;
  // Bilinear sample of level l at face fraction (s, t).
  float SampleLevel(int l, float s, float t) const;

 private:
  struct Level {
    const std::uint8_t* data;
    int width;
    int height;
    int stride;
  };
  std::vector<cv::Mat> levels_;
  std::vector<Level> views_;
};

namespace internal {
// log2(x) for x > 0 to within 0.005 (exponent bits plus a quadratic in the mantissa).
inline float FastLog2(float x) {
  std::uint32_t bits;
  std::memcpy(&bits, &x, sizeof(bits));
  const float e = static_cast<float>(static_cast<int>((bits >> 23) & 255u) - 127);
  bits = (bits & 0x007fffffu) | 0x3f800000u;
  float m;
  std::memcpy(&m, &bits, sizeof(m));
  m -= 1.0f;  // in [0, 1)
  return e + m * (1.0f + 0.346607f * (1.0f - m));
}
}  // namespace internal

inline float MipMap::SampleLevel(int l, float s, float t) const {
  const Level& lv = views_[l];
  const float x = s * static_cast<float>(lv.width) - 0.5f;
  const float y = t * static_cast<float>(lv.height) - 0.5f;
  const float xf = std::floor(x);
  const float yf = std::floor(y);
  const float fx = x - xf;
  const float fy = y - yf;
  int x0 = static_cast<int>(xf);
  int y0 = static_cast<int>(yf);
  int x1 = x0 + 1;
  int y1 = y0 + 1;
  x0 = std::clamp(x0, 0, lv.width - 1);
  x1 = std::clamp(x1, 0, lv.width - 1);
  y0 = std::clamp(y0, 0, lv.height - 1);
  y1 = std::clamp(y1, 0, lv.height - 1);
  const std::uint8_t* r0 = lv.data + static_cast<std::ptrdiff_t>(y0) * lv.stride;
  const std::uint8_t* r1 = lv.data + static_cast<std::ptrdiff_t>(y1) * lv.stride;
  const float a = static_cast<float>(r0[x0]) + fx * static_cast<float>(r0[x1] - r0[x0]);
  const float b = static_cast<float>(r1[x0]) + fx * static_cast<float>(r1[x1] - r1[x0]);
  return (a + fy * (b - a)) * (1.0f / 255.0f);
}

inline float MipMap::Sample(float s, float t, float footprint) const {
  if (!(footprint > 1.41421356f)) return SampleLevel(0, s, t);
  const int l = static_cast<int>(internal::FastLog2(footprint) + 0.5f);
  return SampleLevel(std::min(l, static_cast<int>(views_.size()) - 1), s, t);
}

}  // namespace cairn::sim
