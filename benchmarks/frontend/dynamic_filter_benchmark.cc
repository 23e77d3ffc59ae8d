// cairn_dynamic_filter_benchmark: one DynamicFeatureFilter::Filter call (pyramid, LK from every
// keypoint back into the previous image, flow / epipolar / depth tests) at 640 x 480, the size of
// the goal (<= 3 ms per frame). The frames are a blurred-noise texture seen by a camera
// that moves between them (a homography of the image: 2 px shift and 0.5 deg rotation) with a
// 160 x 120 patch moving 6 px on its own; the RGB-D case adds a depth image (a plane 2.5 m away).
// Keypoints: cv::goodFeaturesToTrack, `state.range(0)` of them. CPU time is the figure to read
// on a loaded machine (OpenCV's LK runs on its thread pool: CPU time sums its threads).
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include "cairn/frontend/dynamic_filter.h"

namespace cairn::frontend {
namespace {

constexpr int kWidth = 640, kHeight = 480;

struct Frames {
  cv::Mat previous, current, depth;
  std::vector<Keypoint> keypoints;
};

Frames MakeFrames(int num_keypoints) {
  cv::Mat noise(kHeight + 40, kWidth + 40, CV_8UC1);
  cv::RNG rng(5);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::Mat texture;
  cv::GaussianBlur(noise, texture, cv::Size(0, 0), 2.0);
  cv::normalize(texture, texture, 0, 255, cv::NORM_MINMAX);
  Frames f;
  f.previous = texture(cv::Rect(20, 20, kWidth, kHeight)).clone();
  cv::Mat motion = cv::getRotationMatrix2D(cv::Point2f(320, 240), 0.5, 1.0);
  motion.at<double>(0, 2) += 2.0;
  cv::warpAffine(f.previous, f.current, motion, f.previous.size(), cv::INTER_LINEAR,
                 cv::BORDER_REFLECT);
  f.previous(cv::Rect(200, 150, 160, 120)).copyTo(f.current(cv::Rect(206, 150, 160, 120)));
  f.depth = cv::Mat(kHeight, kWidth, CV_32FC1, cv::Scalar(2.5f));
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(f.current, corners, num_keypoints, 0.001, 6);
  for (const cv::Point2f& c : corners) {
    Keypoint kp;
    kp.x = c.x;
    kp.y = c.y;
    f.keypoints.push_back(kp);
  }
  return f;
}

factors::Camera Pinhole() {
  return factors::Camera::Create(factors::CameraModelType::kPinhole, kWidth, kHeight,
                                 {458.0, 457.0, 319.5, 239.5});
}

// state.range(1): LK window side (the default 9, or larger); state.range(2): 1 to
// time LK alone (the tests skipped: min_tracks too high to run them).
void BM_DynamicFilter(benchmark::State& state, bool rgbd) {
  const Frames f = MakeFrames(static_cast<int>(state.range(0)));
  DynamicFilterOptions options;
  options.lk_window = static_cast<int>(state.range(1));
  if (state.range(2) != 0) {
    options.min_tracks = 1000000;
    options.flow_factor = 1e9;
  }
  DynamicFeatureFilter filter(options, Pinhole());
  const cv::Mat depth = rgbd ? f.depth : cv::Mat();
  int rejected = 0;
  for (auto _ : state) {
    state.PauseTiming();
    filter.Reset();
    filter.Filter(f.previous, {}, depth);  // the previous frame's pyramid (not timed)
    state.ResumeTiming();
    const DynamicFilterResult r = filter.Filter(f.current, f.keypoints, depth);
    rejected = r.num_rejected();
    benchmark::DoNotOptimize(r.reason.data());
  }
  state.counters["keypoints"] = static_cast<double>(f.keypoints.size());
  state.counters["rejected"] = rejected;
}

BENCHMARK_CAPTURE(BM_DynamicFilter, mono_stereo, false)
    ->ArgsProduct({{500, 1000, 2000}, {9}, {0}})
    ->Args({1000, 11, 0})
    ->Args({1000, 15, 0})
    ->Args({1000, 9, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DynamicFilter, rgbd, true)
    ->ArgsProduct({{500, 1000, 2000}, {9}, {0}})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cairn::frontend
