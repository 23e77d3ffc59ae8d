#include "cairn/sim/texture.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cairn/core/enum_names.h"
#include "random.h"

namespace cairn::sim {
namespace {

constexpr core::EnumNames<TexturePattern, 6> kPatternNames(
    "texture pattern", {{{TexturePattern::kRectangles, "rectangles"},
                         {TexturePattern::kBlobs, "blobs"},
                         {TexturePattern::kNoise, "noise"},
                         {TexturePattern::kMixed, "mixed"},
                         {TexturePattern::kChecker, "checker"},
                         {TexturePattern::kUniform, "uniform"}}});

// Value noise: octaves of bilinearly interpolated random lattices, from `largest` texels down to
// 4 texels, amplitude halving per octave; the sum has zero mean and peak amplitude `amplitude`.
void AddValueNoise(Rng* rng, double largest, double amplitude, cv::Mat* out) {
  const int w = out->cols;
  const int h = out->rows;
  int spacing = std::max(4, static_cast<int>(std::lround(largest)));
  double amp = amplitude * 0.5;
  cv::Mat lattice;
  cv::Mat up;
  while (spacing >= 4) {
    const int lw = (w + spacing - 1) / spacing + 2;
    const int lh = (h + spacing - 1) / spacing + 2;
    lattice.create(lh, lw, CV_32F);
    for (int r = 0; r < lh; ++r) {
      float* row = lattice.ptr<float>(r);
      for (int c = 0; c < lw; ++c) row[c] = static_cast<float>(amp * (2.0 * rng->Uniform() - 1.0));
    }
    cv::resize(lattice, up, cv::Size(lw * spacing, lh * spacing), 0, 0, cv::INTER_LINEAR);
    const int ox = static_cast<int>(rng->Uniform() * spacing);
    const int oy = static_cast<int>(rng->Uniform() * spacing);
    *out += up(cv::Rect(ox, oy, w, h));
    spacing /= 2;
    amp *= 0.5;
  }
}

void FillRect(int x0, int y0, int x1, int y1, float grey, cv::Mat* out) {
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, out->cols);
  y1 = std::min(y1, out->rows);
  for (int r = y0; r < y1; ++r) {
    float* row = out->ptr<float>(r);
    std::fill(row + x0, row + std::max(x0, x1), grey);
  }
}

// Random rectangles at octaves from `largest` texels down to largest / 8 (at least 3 texels),
// coverage[octave] times the area per octave; a quarter of the two largest octaves rotated.
void AddRectangles(Rng* rng, double largest, const double (&coverage)[4], cv::Mat* out) {
  const int w = out->cols;
  const int h = out->rows;
  for (int octave = 0; octave < 4; ++octave) {
    const double size = largest / std::pow(2.0, octave);
    if (size < 3.0) break;
    const double mean_area = size * size * 0.65 * 0.65;
    const int count = static_cast<int>(std::ceil(coverage[octave] * w * h / mean_area));
    for (int i = 0; i < count; ++i) {
      const double rw = size * (0.3 + 0.7 * rng->Uniform());
      const double rh = size * (0.3 + 0.7 * rng->Uniform());
      const double cx = rng->Uniform() * w;
      const double cy = rng->Uniform() * h;
      const float grey = static_cast<float>(0.05 + 0.9 * rng->Uniform());
      if (octave < 2 && rng->Uniform() < 0.25) {
        const double angle = rng->Uniform() * CV_PI;
        const double ca = std::cos(angle);
        const double sa = std::sin(angle);
        cv::Point corners[4];
        const double dx[4] = {-0.5, 0.5, 0.5, -0.5};
        const double dy[4] = {-0.5, -0.5, 0.5, 0.5};
        for (int k = 0; k < 4; ++k) {
          const double px = dx[k] * rw;
          const double py = dy[k] * rh;
          // 4 fractional bits.
          corners[k] = cv::Point(static_cast<int>(std::lround((cx + ca * px - sa * py) * 16.0)),
                                 static_cast<int>(std::lround((cy + sa * px + ca * py) * 16.0)));
        }
        cv::fillConvexPoly(*out, corners, 4, cv::Scalar(grey), cv::LINE_AA, 4);
      } else {
        FillRect(static_cast<int>(std::lround(cx - rw / 2)),
                 static_cast<int>(std::lround(cy - rh / 2)),
                 static_cast<int>(std::lround(cx + rw / 2)),
                 static_cast<int>(std::lround(cy + rh / 2)), grey, out);
      }
    }
  }
}

// Filled ellipses at octaves from `largest` texels down to largest / 4.
void AddBlobs(Rng* rng, double largest, const double (&coverage)[3], cv::Mat* out) {
  const int w = out->cols;
  const int h = out->rows;
  for (int octave = 0; octave < 3; ++octave) {
    const double size = largest / std::pow(2.0, octave);
    if (size < 3.0) break;
    const int count = static_cast<int>(std::ceil(coverage[octave] * w * h / (size * size * 0.4)));
    for (int i = 0; i < count; ++i) {
      const cv::Point centre(static_cast<int>(rng->Uniform() * w * 16),
                             static_cast<int>(rng->Uniform() * h * 16));
      const cv::Size axes(static_cast<int>(size * (0.2 + 0.3 * rng->Uniform()) * 16),
                          static_cast<int>(size * (0.2 + 0.3 * rng->Uniform()) * 16));
      const double angle = rng->Uniform() * 180.0;
      const float grey = static_cast<float>(0.05 + 0.9 * rng->Uniform());
      cv::ellipse(*out, centre, axes, angle, 0.0, 360.0, cv::Scalar(grey), cv::FILLED, cv::LINE_AA,
                  4);
    }
  }
}

}  // namespace

std::string TexturePatternToString(TexturePattern pattern) {
  return kPatternNames.ToString(pattern);
}

TexturePattern TexturePatternFromString(const std::string& name) {
  return kPatternNames.FromString(name);
}

void Texture::Check(const std::string& what) const {
  if (!image.empty()) return;
  if (!(scale > 0.0) || !std::isfinite(scale)) {
    throw std::invalid_argument(what + ".scale must be positive and finite");
  }
  if (!(resolution > 0.0) || !std::isfinite(resolution)) {
    throw std::invalid_argument(what + ".resolution must be positive and finite");
  }
  if (!(value >= 0.0 && value <= 1.0))
    throw std::invalid_argument(what + ".value must be in [0, 1]");
  if (!(contrast >= 0.0 && contrast <= 1.0)) {
    throw std::invalid_argument(what + ".contrast must be in [0, 1]");
  }
}

cv::Mat GenerateTexture(const Texture& texture, double width_m, double height_m) {
  if (!texture.image.empty()) {
    cv::Mat image = cv::imread(texture.image, cv::IMREAD_GRAYSCALE);
    if (image.empty()) {
      throw std::runtime_error("cannot read texture image '" + texture.image + "'");
    }
    if (image.cols > kMaxTextureSide || image.rows > kMaxTextureSide) {
      const double f = static_cast<double>(kMaxTextureSide) / std::max(image.cols, image.rows);
      cv::resize(image, image,
                 cv::Size(std::max(1, static_cast<int>(image.cols * f)),
                          std::max(1, static_cast<int>(image.rows * f))),
                 0, 0, cv::INTER_AREA);
    }
    return image;
  }
  texture.Check();
  if (texture.pattern == TexturePattern::kUniform) {  // one texel is enough
    const double v = 0.5 + texture.contrast * (texture.value - 0.5);
    return cv::Mat(1, 1, CV_8UC1, cv::Scalar(std::clamp(std::round(255.0 * v), 0.0, 255.0)));
  }
  const int w =
      std::clamp(static_cast<int>(std::lround(width_m * texture.resolution)), 1, kMaxTextureSide);
  const int h =
      std::clamp(static_cast<int>(std::lround(height_m * texture.resolution)), 1, kMaxTextureSide);
  const double texels_per_metre = std::max(w / width_m, h / height_m);
  const double largest = texture.scale * texels_per_metre;
  Rng rng(texture.seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull);
  cv::Mat level(h, w, CV_32F, cv::Scalar(0.5));
  switch (texture.pattern) {
    case TexturePattern::kRectangles:
      AddValueNoise(&rng, largest, 0.3, &level);
      AddRectangles(&rng, largest, {0.8, 0.6, 0.45, 0.3}, &level);
      break;
    case TexturePattern::kBlobs:
      AddValueNoise(&rng, largest, 0.3, &level);
      AddBlobs(&rng, largest, {0.8, 0.6, 0.4}, &level);
      break;
    case TexturePattern::kNoise:
      AddValueNoise(&rng, largest, 0.9, &level);
      break;
    case TexturePattern::kMixed:
      AddValueNoise(&rng, largest, 0.3, &level);
      AddRectangles(&rng, largest, {0.6, 0.45, 0.35, 0.2}, &level);
      AddBlobs(&rng, largest, {0.08, 0.06, 0.0}, &level);
      AddValueNoise(&rng, std::min(largest, 16.0), 0.06, &level);
      break;
    case TexturePattern::kChecker:
      for (int r = 0; r < h; ++r) {
        float* row = level.ptr<float>(r);
        const double y = (r + 0.5) / h * height_m;
        const long iy = static_cast<long>(std::floor(y / texture.scale));
        for (int c = 0; c < w; ++c) {
          const double x = (c + 0.5) / w * width_m;
          const long ix = static_cast<long>(std::floor(x / texture.scale));
          row[c] = ((ix + iy) & 1) ? 1.0f : 0.0f;
        }
      }
      break;
    case TexturePattern::kUniform:
      level.setTo(cv::Scalar(texture.value));
      break;
  }
  if (texture.contrast != 1.0) {
    level.convertTo(level, CV_32F, texture.contrast, 0.5 * (1.0 - texture.contrast));
  }
  cv::Mat out;
  level.convertTo(out, CV_8U, 255.0);  // rounds and saturates
  return out;
}

MipMap::MipMap(const cv::Mat& level0) {
  if (level0.empty() || level0.type() != CV_8UC1) {
    throw std::invalid_argument("MipMap: level 0 must be a non-empty CV_8UC1 image");
  }
  levels_.push_back(level0.isContinuous() ? level0 : level0.clone());
  while (levels_.back().cols > 1 || levels_.back().rows > 1) {
    const cv::Mat& prev = levels_.back();
    cv::Mat next;
    cv::resize(prev, next,
               cv::Size(std::max(1, (prev.cols + 1) / 2), std::max(1, (prev.rows + 1) / 2)), 0, 0,
               cv::INTER_AREA);
    levels_.push_back(next);
  }
  for (cv::Mat& m : levels_) {
    cv::Mat padded;
    cv::copyMakeBorder(m, padded, 1, 1, 1, 1, cv::BORDER_REPLICATE);
    m = padded(cv::Rect(1, 1, m.cols, m.rows));
    padded_.push_back(padded);
    views_.push_back(Level{padded.ptr<std::uint8_t>(1) + 1, static_cast<float>(m.cols),
                           static_cast<float>(m.rows), static_cast<int>(padded.step[0])});
  }
}

}  // namespace cairn::sim
