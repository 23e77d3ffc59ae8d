// Textures of the simulated world: a description (Texture, what the world YAML stores) and the
// rendered grey-level mip-map pyramid the renderer samples (MipMap).
//
// Texture coordinates. A texture covers one face (a plane, or one face of a box) exactly: the
// face-local fraction (s, t) in [0, 1]^2 maps to the continuous texel position (s * width_L,
// t * height_L) of level L, texel (i, j) covering [i, i + 1) x [j, j + 1) with its centre at
// (i + 0.5, j + 0.5). Row 0 is at t = 0. Addressing clamps at the face border.
//
// Procedural patterns (seeded: the same seed gives the same texels run to run), over a value-noise
// background:
//   rectangles  rectangles with random grey levels in 4 octaves from `scale` metres down to
//               scale / 8 (a quarter of the two largest octaves rotated): corners, L- and
//               T-junctions everywhere;
//   blobs       filled ellipses in 3 octaves (few corners, non-repetitive);
//   noise       value noise (bilinear lattice noise, octaves from `scale` down to 4 texels);
//   mixed       rectangles + a few blobs + fine value noise (the default: corner-rich and
//               non-repetitive, so FAST/ORB find many corners at every distance);
//   checker     a checkerboard of squares of side `scale` metres, starting black at (s, t) = 0;
//   uniform     a constant grey level `value` (a single texel).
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
// trilinearly: level lambda = log2(footprint) (0 below a footprint of one texel), bilinear in
// levels floor(lambda) and floor(lambda) + 1, blended linearly (snapped to one level within 1/32 of
// it).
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
    const std::uint8_t* data;  // texel (0, 0); one replicated texel of border all around
    float width;
    float height;
    int stride;
  };
  std::vector<cv::Mat> levels_;  // views into padded_
  std::vector<cv::Mat> padded_;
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
  // Clamp to the face (NaN -> 0); the border texels make the clamp of the indices unnecessary.
  s = s > 0.0f ? std::min(s, 1.0f) : 0.0f;
  t = t > 0.0f ? std::min(t, 1.0f) : 0.0f;
  const float x = s * lv.width - 0.5f;  // in [-0.5, width - 0.5]
  const float y = t * lv.height - 0.5f;
  const int x0 = static_cast<int>(x + 1.0f) - 1;  // floor, in [-1, width - 1]
  const int y0 = static_cast<int>(y + 1.0f) - 1;
  const float fx = x - static_cast<float>(x0);
  const float fy = y - static_cast<float>(y0);
  const std::uint8_t* r0 = lv.data + static_cast<std::ptrdiff_t>(y0) * lv.stride + x0;
  const std::uint8_t* r1 = r0 + lv.stride;
  const float a = static_cast<float>(r0[0]) + fx * static_cast<float>(r0[1] - r0[0]);
  const float b = static_cast<float>(r1[0]) + fx * static_cast<float>(r1[1] - r1[0]);
  return (a + fy * (b - a)) * (1.0f / 255.0f);
}

inline float MipMap::Sample(float s, float t, float footprint) const {
  if (!(footprint > 1.0f)) return SampleLevel(0, s, t);
  const float lambda = internal::FastLog2(footprint);
  const int last = static_cast<int>(views_.size()) - 1;
  const int l0 = static_cast<int>(lambda);
  if (l0 >= last) return SampleLevel(last, s, t);
  const float f = lambda - static_cast<float>(l0);
  if (f < 1.0f / 32.0f) return SampleLevel(l0, s, t);
  if (f > 31.0f / 32.0f) return SampleLevel(l0 + 1, s, t);
  const float a = SampleLevel(l0, s, t);
  const float b = SampleLevel(l0 + 1, s, t);
  return a + f * (b - a);
}

}  // namespace cairn::sim
