// `cairn sim`: render a simulated stereo + IMU sequence in the EuRoC/ASL layout (and TUM RGB-D with
// --depth). See docs/sim.md.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cairn/io/calibration.h"
#include "cairn/io/trajectory_io.h"
#include "cairn/sim/default_rig.h"
#include "cairn/sim/imu_synthesis.h"
#include "cairn/sim/se3_spline.h"
#include "cairn/sim/sequence_writer.h"
#include "cairn/sim/world.h"
#include "commands.h"

namespace {

namespace fs = std::filesystem;

struct SimArgs {
  std::string out;
  std::string trajectory;
  std::string trajectory_format;  // "" = by extension
  std::string world;
  std::string rig;
  double duration = 0.0;  // 0: the whole trajectory file, or 40 s procedural
  std::string imu_from;
  std::uint64_t seed = 0;
  bool depth = false;
  int moving_objects = 0;
  double low_light = 1.0;
  bool motion_blur = false;
  bool force = false;
  double camera_rate = cairn::sim::kEurocCameraRateHz;
  double imu_rate = cairn::sim::kEurocImuRateHz;
  double knot_spacing = 0.05;
  double image_scale = 1.0;
  bool imu_noise_free = false;
  int threads = 0;
};

// The rig of --rig: a Cairn rig YAML (with a "cameras:" list) or a EuRoC camN/sensor.yaml; for the
// latter the other cameras beside it (../cam0, ../cam1, ...) and ../imu0/sensor.yaml are read too.
cairn::io::RigCalibration LoadRig(const std::string& path) {
  std::string text;
  {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) throw std::invalid_argument(path + ": cannot open the rig file (--rig)");
    char buffer[4096];
    std::size_t n;
    while ((n = std::fread(buffer, 1, sizeof(buffer), f)) > 0) text.append(buffer, n);
    std::fclose(f);
  }
  if (text.find("cameras:") != std::string::npos) return cairn::io::ReadRigYaml(path);
  cairn::io::RigCalibration calibration;
  const fs::path file(path);
  const fs::path cam_dir = file.parent_path();
  const std::string cam_name = cam_dir.filename().string();
  std::vector<std::pair<std::string, fs::path>> cameras;
  if (cam_name.rfind("cam", 0) == 0 && file.filename() == "sensor.yaml") {
    for (int i = 0; i < 8; ++i) {
      const fs::path sibling = cam_dir.parent_path() / ("cam" + std::to_string(i)) / "sensor.yaml";
      if (fs::exists(sibling)) cameras.emplace_back("cam" + std::to_string(i), sibling);
    }
    const fs::path imu = cam_dir.parent_path() / "imu0" / "sensor.yaml";
    if (fs::exists(imu)) calibration.imu = cairn::io::ReadImuYaml(imu.string());
  } else {
    cameras.emplace_back("cam0", file);
  }
  for (const auto& [name, yaml] : cameras) {
    const cairn::io::CameraCalibration c = cairn::io::ReadEurocCameraYaml(yaml.string(), name);
    calibration.rig.AddCamera(c.name, c.camera, c.body_from_cam);
    calibration.camera_rates_hz.push_back(c.rate_hz);
  }
  return calibration;
}

// A progress bar on stderr when it is a terminal; otherwise a line every 10 %.
class ProgressBar {
 public:
  ProgressBar() : tty_(isatty(fileno(stderr)) != 0), start_(std::chrono::steady_clock::now()) {}
  void operator()(const cairn::sim::SequenceProgress& p) {
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double fraction =
        p.num_frames > 0 ? static_cast<double>(p.frames_done) / p.num_frames : 1;
    if (tty_) {
      constexpr int kWidth = 40;
      const int filled = static_cast<int>(std::lround(fraction * kWidth));
      const double eta =
          p.frames_done > 0 ? seconds * (p.num_frames - p.frames_done) / p.frames_done : 0.0;
      std::fprintf(stderr, "\rrendering [%s%s] %d/%d frames, %.1f s, eta %.0f s ",
                   std::string(filled, '#').c_str(), std::string(kWidth - filled, '.').c_str(),
                   p.frames_done, p.num_frames, seconds, eta);
      if (p.frames_done == p.num_frames) std::fprintf(stderr, "\n");
      std::fflush(stderr);
    } else {
      const int decile = static_cast<int>(fraction * 10);
      if (decile > last_decile_) {
        last_decile_ = decile;
        std::fprintf(stderr, "rendering: %d/%d frames (%.1f s)\n", p.frames_done, p.num_frames,
                     seconds);
      }
    }
  }

 private:
  bool tty_;
  std::chrono::steady_clock::time_point start_;
  int last_decile_ = 0;
};

void RunSim(const SimArgs& a) {
  using cairn::sim::SE3Spline;
  // The poses of --trajectory (empty for the procedural trajectory).
  std::vector<cairn::sim::TimedPose> timed;
  if (!a.trajectory.empty()) {
    const cairn::io::TrajectoryFormat format =
        !a.trajectory_format.empty()
            ? cairn::io::TrajectoryFormatFromString(a.trajectory_format)
            : (fs::path(a.trajectory).extension() == ".csv" ? cairn::io::TrajectoryFormat::kEuroc
                                                            : cairn::io::TrajectoryFormat::kTum);
    cairn::io::ReadOptions read_options;
    const cairn::io::Trajectory poses =
        cairn::io::ReadTrajectory(a.trajectory, format, "", read_options);
    for (const cairn::io::StampedPose& p : poses) {
      if (a.duration > 0.0 && !timed.empty() && p.timestamp > timed.front().time + a.duration)
        break;
      timed.push_back({p.timestamp, p.world_from_body});
    }
    if (timed.size() < 2) {
      throw std::invalid_argument(a.trajectory + ": fewer than 2 poses (--trajectory)");
    }
  }

  // World: the default room grows to hold a given trajectory.
  cairn::sim::World world = [&] {
    if (!a.world.empty()) return cairn::sim::LoadWorldYaml(a.world);
    if (timed.empty()) return cairn::sim::DefaultWorld(a.seed);
    Eigen::AlignedBox3d flight_volume;
    for (const cairn::sim::TimedPose& p : timed)
      flight_volume.extend(p.world_from_body.translation());
    return cairn::sim::DefaultWorldAround(flight_volume, a.seed);
  }();
  if (a.moving_objects > 0) cairn::sim::AddRandomMovingObjects(a.moving_objects, a.seed, &world);

  // Rig and IMU noise.
  cairn::factors::CameraRig rig = cairn::sim::EurocStereoRig();
  cairn::sim::SequenceWriterOptions options;
  if (!a.rig.empty()) {
    const cairn::io::RigCalibration calibration = LoadRig(a.rig);
    if (calibration.rig.num_cameras() == 0) {
      throw std::invalid_argument(a.rig + ": no camera in the rig (--rig)");
    }
    rig = calibration.rig;
    if (calibration.imu) options.imu.noise = calibration.imu->noise;
  }
  if (a.image_scale != 1.0) rig = cairn::sim::ScaleRigImages(rig, a.image_scale);

  // Trajectory: a fitted spline or the procedural one.
  SE3Spline trajectory = [&] {
    if (timed.empty()) {
      cairn::sim::ProceduralTrajectoryOptions procedural;
      procedural.duration = a.duration > 0.0 ? a.duration : 40.0;
      procedural.phase = 0.37 * static_cast<double>(a.seed % 17);
      // The room: the world's largest axis-aligned box (DefaultWorld's room by default).
      double largest = 0.0;
      for (const cairn::sim::Box& box : world.boxes) {
        const double volume = box.size.prod();
        const bool axis_aligned = box.world_from_object.rotation().Log().norm() < 1e-9;
        if (axis_aligned && volume > largest) {
          largest = volume;
          procedural.room_min = box.world_from_object.translation() - 0.5 * box.size;
          procedural.room_max = box.world_from_object.translation() + 0.5 * box.size;
        }
      }
      return cairn::sim::MakeProceduralTrajectory(procedural);
    }
    cairn::sim::SplineFitOptions fit;
    fit.knot_spacing = a.knot_spacing;
    cairn::sim::SplineFitSummary summary;
    SE3Spline spline = SE3Spline::Fit(timed, fit, &summary);
    std::printf("%s: %s\n", a.trajectory.c_str(), summary.ToString().c_str());
    return spline;
  }();

  // Sensors and noise.
  options.camera_rate_hz = a.camera_rate;
  options.imu.rate_hz = a.imu_rate;
  options.imu.add_noise = !a.imu_noise_free;
  options.seed = a.seed;
  options.write_depth = a.depth;
  options.force = a.force;
  options.render.low_light = a.low_light;
  options.render.motion_blur = a.motion_blur;
  options.render.num_threads = a.threads;

  std::vector<cairn::sim::ImuSample> imu_log;
  if (!a.imu_from.empty()) imu_log = cairn::sim::ReadAslImuCsv(a.imu_from);

  ProgressBar bar;
  const cairn::sim::SequenceSummary summary = cairn::sim::WriteSequence(
      a.out, world, rig, trajectory, options, a.imu_from.empty() ? nullptr : &imu_log,
      cairn::sim::ImuLogAlignment::kAuto,
      [&bar](const cairn::sim::SequenceProgress& p) { bar(p); });
  std::printf("wrote %s\n", summary.ToString().c_str());
  if (summary.imu_from_log) {
    std::printf("IMU log %s shifted by %.9f s onto the trajectory's clock\n", a.imu_from.c_str(),
                static_cast<double>(summary.imu_log_offset_ns) * 1e-9);
  }
}

}  // namespace

void RegisterSimCommand(CLI::App* app) {
  auto args = std::make_shared<SimArgs>();
  CLI::App* sim = app->add_subcommand(
      "sim", "render a simulated stereo + IMU sequence (EuRoC/ASL layout; TUM RGB-D with --depth)");
  sim->add_option("--out", args->out, "output folder (must be empty or absent unless --force)")
      ->check(kNonEmptyPath)
      ->required();
  sim->add_option("--trajectory", args->trajectory,
                  "trajectory file (world_from_body, body = IMU) to fit a C2 spline to; default: "
                  "the built-in procedural trajectory");
  sim->add_option("--trajectory-format", args->trajectory_format,
                  "format of --trajectory (default: euroc for .csv, else tum)")
      ->check(CLI::IsMember({"tum", "euroc", "kitti"}));
  sim->add_option("--world", args->world, "world YAML (default: the built-in EuRoC-like room)");
  sim->add_option("--rig", args->rig,
                  "camera rig: a EuRoC camN/sensor.yaml (its sibling cameras and imu0 are read "
                  "too) or a Cairn rig YAML; default: the EuRoC stereo rig");
  sim->add_option("--duration", args->duration,
                  "seconds to simulate (default: the whole trajectory file, or 40 s procedural)")
      ->check(CLI::PositiveNumber);
  sim->add_option("--imu-from", args->imu_from,
                  "real IMU log (ASL imu0/data.csv) used instead of synthesis, time-aligned to the "
                  "trajectory (same clock when they overlap, else shifted to its start)");
  sim->add_option("--seed", args->seed, "seed of all noise (and of the moving objects)")
      ->capture_default_str();
  sim->add_flag("--depth", args->depth, "also write the TUM RGB-D layout with depth (rgbd/)");
  sim->add_option("--moving-objects", args->moving_objects, "number of moving boxes")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sim->add_option("--low-light", args->low_light, "signal factor in (0, 1] (darker, noisier)")
      ->check(CLI::Range(1e-6, 1.0))
      ->capture_default_str();
  sim->add_flag("--motion-blur", args->motion_blur, "sub-frame motion blur");
  sim->add_flag("--force", args->force, "write into a non-empty output folder");
  sim->add_option("--camera-rate", args->camera_rate, "camera rate [Hz]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sim->add_option("--imu-rate", args->imu_rate, "IMU rate [Hz]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sim->add_option("--knot-spacing", args->knot_spacing,
                  "spline knot spacing when fitting --trajectory [s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sim->add_option("--image-scale", args->image_scale, "scale the rig's images (e.g. 0.5)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sim->add_flag("--imu-noise-free", args->imu_noise_free,
                "exact IMU measurements (no white noise, no bias walk)");
  sim->add_option("--threads", args->threads, "render threads (0: all cores)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sim->callback([args] { RunSim(*args); });
}
