// Ray-casting renderer of a World (world.h) through any factors::Camera.
//
// Camera model. Every pixel (and anti-aliasing sub-sample) gets its ray by unprojecting its pixel
// position once per camera (Camera::Unproject, exact distortion); the tables are cached per camera
// (model, size and parameters) inside the Renderer. Pixels that do not unproject (outside the
// model's domain) get the background. Pixel convention of camera.h: the centre of pixel (c, r) is
// uv = (c, r).
//
// Per sample: the nearest hit over the planes and boxes (ray/plane and ray/box slab tests in float,
// in camera-centred coordinates; per 16 x 16 tile of the image only the primitives whose bounding
// spheres (each box cut into near-cubes) meet the tile's cone of rays are tested, nearest first,
// with an early-out once a hit is closer than the next primitive can be), the texture value by
// trilinear mip-mapping (texture.h; the footprint in texels is distance * ray spacing /
// sqrt(spp) / sqrt(|cos incidence|) * texels per metre, the ray spacing being the angle between
// neighbouring pixel rays) and the shading of world.h. The image is
//   I = clamp(round(255 * gain * (exposure * low_light * L + noise)), 0, 255)
// with L the shaded radiance (averaged over the anti-aliasing samples and motion-blur sub-frames)
// and noise zero-mean, standard deviation sqrt(noise_sigma^2 + shot_noise^2 * 255 * exposure *
// low_light * L) / 255 (grey levels), an Irwin-Hall sum of four uniforms (nearly Gaussian, bounded
// at 3.5 sigma), drawn from a hash of (seed, time, camera pose at `time`, pixel): the same seed
// gives identical bytes whatever the number of threads, and the two cameras of a rig get
// independent noise.
//
// Anti-aliasing: samples_per_pixel 1 (the pixel centre), 4 or 16, on a k x k sheared grid (k = 2,
// 4): offsets x = (i + (j + 0.5) / k) / k - 0.5, y = (j + 0.5) / k - 0.5 px (stratified, all x and
// y distinct; k = 2 is the rotated grid (+-1/8, +-3/8)), averaged with equal weights. Textures are
// already filtered by the mip-map, so with `adaptive` only the pixels whose centre sample sees
// another face than one of its 4 neighbours (silhouettes, box edges) are supersampled; the others
// keep the centre sample.
//
// Motion blur: the radiance is averaged over `motion_blur_subframes` sub-frames at times
// time + exposure_time * ((k + 0.5) / n - 0.5), k = 0..n-1 (the camera and the moving objects
// move; each sub-frame is anti-aliased as above, so the cost is n frames).
//
// Depth (CV_32FC1, metres along the camera z axis, 0 where nothing is hit, the pixel does not
// unproject, or the point is not in front of the camera: fisheye rays beyond 90 degrees) and the
// dynamic mask (255 where the pixel centre sees a moving object) are the pixel centre's values at
// `time` (mid-exposure).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/factors/camera.h"
#include "cairn/factors/se3.h"
#include "cairn/sim/world.h"

namespace cairn::sim {

struct RenderOptions {
  // Anti-aliasing samples per pixel: 1, 4 or 16.
  int samples_per_pixel = 4;
  // Supersample only at face changes (see the header comment); false: every pixel.
  bool adaptive = true;
  // Read noise, grey levels (0..255), >= 0.
  double noise_sigma = 1.0;
  // Shot-noise coefficient: variance shot_noise^2 * signal (grey levels), >= 0.
  double shot_noise = 0.3;
  // Exposure (multiplies the radiance), > 0.
  double exposure = 1.0;
  // Gain (multiplies signal and noise), > 0.
  double gain = 1.0;
  // Low light factor in (0, 1]: scales the signal before the noise (dark, noisier images).
  double low_light = 1.0;
  // Motion blur by sub-frame integration over the exposure time.
  bool motion_blur = false;
  double exposure_time = 0.01;    // seconds, > 0
  int motion_blur_subframes = 8;  // >= 1
  // Fill RenderedFrame::depth.
  bool depth = false;
  // Seed of the sensor noise.
  std::uint64_t seed = 0;
  // Worker threads over image rows (0: std::thread::hardware_concurrency()).
  int num_threads = 0;

  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

struct RenderedFrame {
  cv::Mat image;  // CV_8UC1
  cv::Mat depth;  // CV_32FC1, metres along the camera z axis, 0 = nothing (empty unless depth)
  cv::Mat dynamic_mask;  // CV_8UC1, 255 where a moving object is seen
};

class Renderer {
 public:
  // Builds the textures (mip-maps) of every face; throws std::invalid_argument (World::Check,
  // RenderOptions::Check) or std::runtime_error (unreadable texture image).
  Renderer(const World& world, RenderOptions options);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders `camera` with pose world_from_cam_at(t) at mid-exposure `time` (the function is called
  // at `time` and, with motion blur, at the sub-frame times). Thread-safe (the per-camera ray
  // tables are built on the first call for a camera and cached; later calls only read them).
  RenderedFrame Render(const factors::Camera& camera,
                       const std::function<factors::SE3d(double)>& world_from_cam_at,
                       double time) const;
  // Same, for a static pose.
  RenderedFrame Render(const factors::Camera& camera, const factors::SE3d& world_from_cam,
                       double time) const;

  const RenderOptions& options() const { return options_; }
  const World& world() const { return world_; }

  struct Impl;

 private:
  World world_;
  RenderOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cairn::sim
