// Small rendered sequences for the pipeline tests: the default world, the procedural trajectory
// and the EuRoC stereo rig scaled down, rendered in memory.
//
// Rendering is the slow part of these tests and CTest runs every test case as its own process,
// so the images are cached for the other cases of the same executable: a binary file in
// $CAIRN_TEST_CACHE_DIR (set by tests/common/test_main.cc under the build tree) named by the
// render parameters and by the size and modification time of the running executable (a rebuild,
// a changed renderer included, renders anew). Without the variable, or with an unreadable file,
// the sequence is rendered.
#pragma once

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/factors/camera_rig.h"
#include "cairn/io/trajectory_io.h"
#include "cairn/sim/default_rig.h"
#include "cairn/sim/renderer.h"
#include "cairn/sim/se3_spline.h"
#include "cairn/sim/world.h"

namespace cairn::test {

struct RenderedSequence {
  factors::CameraRig rig;  // body = IMU, two cameras
  std::vector<double> times;
  std::vector<std::vector<cv::Mat>> images;  // per frame, per camera
  std::vector<cv::Mat> depths;               // camera 0, when rendered
  io::Trajectory ground_truth;               // world_from_body at the frame times
};

namespace rendered_sequence_internal {

// The cache file of these parameters for this executable, or "" when there is no cache folder.
inline std::string CachePath(double duration, double rate_hz, double scale, bool depth,
                             double phase) {
  const char* dir = std::getenv("CAIRN_TEST_CACHE_DIR");
  struct stat exe {};
  if (dir == nullptr || *dir == '\0' || ::stat("/proc/self/exe", &exe) != 0) return "";
  char name[256];
  std::snprintf(name, sizeof(name), "rendered_%lld_%lld_%a_%a_%a_%d_%a.bin",
                static_cast<long long>(exe.st_size), static_cast<long long>(exe.st_mtime), duration,
                rate_hz, scale, depth ? 1 : 0, phase);
  return (std::filesystem::path(dir) / name).string();
}

inline void WriteMat(std::ofstream& out, const cv::Mat& m) {
  const int header[3] = {m.rows, m.cols, m.type()};
  out.write(reinterpret_cast<const char*>(header), sizeof(header));
  const cv::Mat c = m.isContinuous() ? m : m.clone();
  out.write(reinterpret_cast<const char*>(c.data),
            static_cast<std::streamsize>(c.total() * c.elemSize()));
}

inline bool ReadMat(std::ifstream& in, cv::Mat* m) {
  int header[3] = {0, 0, 0};
  if (!in.read(reinterpret_cast<char*>(header), sizeof(header)) || header[0] <= 0 ||
      header[1] <= 0 || header[0] > 10000 || header[1] > 10000) {
    return false;
  }
  m->create(header[0], header[1], header[2]);
  return static_cast<bool>(in.read(reinterpret_cast<char*>(m->data),
                                   static_cast<std::streamsize>(m->total() * m->elemSize())));
}

// Fills seq->images (and depths) from the cache; false when it has no complete entry.
inline bool ReadCache(const std::string& path, std::size_t frames, int cameras, bool depth,
                      RenderedSequence* seq) {
  std::ifstream in(path, std::ios::binary);
  if (path.empty() || !in) return false;
  for (std::size_t k = 0; k < frames; ++k) {
    std::vector<cv::Mat> images(cameras);
    for (cv::Mat& image : images) {
      if (!ReadMat(in, &image)) return false;
    }
    seq->images.push_back(std::move(images));
    if (depth) {
      seq->depths.emplace_back();
      if (!ReadMat(in, &seq->depths.back())) return false;
    }
  }
  return in.peek() == std::char_traits<char>::eof();
}

// Writes the cache entry atomically (a temporary file renamed), so that parallel cases never
// read half a file; errors only lose the cache.
inline void WriteCache(const std::string& path, const RenderedSequence& seq) {
  if (path.empty()) return;
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary);
    for (std::size_t k = 0; k < seq.images.size(); ++k) {
      for (const cv::Mat& image : seq.images[k]) WriteMat(out, image);
      if (!seq.depths.empty()) WriteMat(out, seq.depths[k]);
    }
    if (!out) return;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
}

}  // namespace rendered_sequence_internal

// The trajectory RenderSequence(duration, ..., phase) renders along (e.g. to synthesise its IMU).
inline sim::SE3Spline SequenceSpline(double duration, double phase = 0.0) {
  sim::ProceduralTrajectoryOptions traj;
  traj.duration = duration + 0.5;
  traj.phase = phase;
  return sim::MakeProceduralTrajectory(traj);
}

inline RenderedSequence RenderSequence(double duration, double rate_hz, double scale, bool depth,
                                       double phase = 0.0) {
  RenderedSequence seq;
  seq.rig = sim::ScaleRigImages(sim::EurocStereoRig(), scale);
  const sim::SE3Spline spline = SequenceSpline(duration, phase);
  const int n = static_cast<int>(duration * rate_hz);
  for (int k = 0; k < n; ++k) {
    const double t = spline.start_time() + k / rate_hz;
    seq.times.push_back(t);
    seq.ground_truth.push_back({t, spline.Pose(t)});
  }
  const std::string cache =
      rendered_sequence_internal::CachePath(duration, rate_hz, scale, depth, phase);
  if (rendered_sequence_internal::ReadCache(cache, seq.times.size(), seq.rig.num_cameras(), depth,
                                            &seq)) {
    return seq;
  }
  seq.images.clear();
  seq.depths.clear();
  const sim::World world = sim::DefaultWorld(0);
  sim::RenderOptions render;
  render.depth = depth;
  render.num_threads = 2;
  const sim::Renderer renderer(world, render);
  for (std::size_t k = 0; k < seq.times.size(); ++k) {
    const double t = seq.times[k];
    const factors::SE3d& world_from_body = seq.ground_truth[k].world_from_body;
    std::vector<cv::Mat> images;
    for (int c = 0; c < seq.rig.num_cameras(); ++c) {
      sim::RenderedFrame f =
          renderer.Render(seq.rig.camera(c), world_from_body * seq.rig.body_from_cam(c), t);
      images.push_back(f.image);
      if (c == 0 && depth) seq.depths.push_back(f.depth);
    }
    seq.images.push_back(std::move(images));
  }
  rendered_sequence_internal::WriteCache(cache, seq);
  return seq;
}

}  // namespace cairn::test
