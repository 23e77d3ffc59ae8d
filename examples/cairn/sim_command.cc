// `cairn sim`: render a simulated stereo + IMU sequence in the EuRoC/ASL layout (and TUM RGB-D with
// --depth). See docs/sim.md.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cairn/core/stopwatch.h"
#include "cairn/eval/revisits.h"
#include "cairn/io/calibration.h"
#include "cairn/io/trajectory_io.h"
#include "cairn/sim/blackout.h"
#include "cairn/sim/default_rig.h"
#include "cairn/sim/dynamic_objects.h"
#include "cairn/sim/imu_synthesis.h"
#include "cairn/sim/scenarios.h"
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
  int walkers = 0;  // walkers crossing the view (dynamic_objects.h); walking_static: 6 by default
  double low_light = 1.0;
  bool motion_blur = false;
  bool force = false;
  double camera_rate = cairn::sim::kEurocCameraRateHz;
  double imu_rate = cairn::sim::kEurocImuRateHz;
  double knot_spacing = 0.05;
  double image_scale = 1.0;
  bool imu_noise_free = false;
  int threads = 0;
  std::vector<std::string> blackouts;  // START:DURATION lists, one per --blackout
  std::string scenario = "default";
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

// The poses of --trajectory (empty without one), cut to --duration.
std::vector<cairn::sim::TimedPose> ReadTimedPoses(const SimArgs& a) {
  std::vector<cairn::sim::TimedPose> timed;
  if (a.trajectory.empty()) return timed;
  const cairn::io::TrajectoryFormat format =
      !a.trajectory_format.empty()
          ? cairn::io::TrajectoryFormatFromString(a.trajectory_format)
          : (fs::path(a.trajectory).extension() == ".csv" ? cairn::io::TrajectoryFormat::kEuroc
                                                          : cairn::io::TrajectoryFormat::kTum);
  cairn::io::ReadOptions read_options;
  const cairn::io::Trajectory poses =
      cairn::io::ReadTrajectory(a.trajectory, format, "", read_options);
  for (const cairn::io::StampedPose& p : poses) {
    if (a.duration > 0.0 && !timed.empty() && p.timestamp > timed.front().time + a.duration) break;
    timed.push_back({p.timestamp, p.world_from_body});
  }
  if (timed.size() < 2) {
    throw std::invalid_argument(a.trajectory + ": fewer than 2 poses (--trajectory)");
  }
  return timed;
}

// The world: --world, a scenario's, or the default room grown to hold a given trajectory.
cairn::sim::World MakeWorld(const SimArgs& a, cairn::sim::ScenarioType scenario,
                            const std::vector<cairn::sim::TimedPose>& timed) {
  if (!a.world.empty()) return cairn::sim::LoadWorldYaml(a.world);
  if (scenario == cairn::sim::ScenarioType::kLongLoop) {
    cairn::sim::LongLoopOptions options;
    options.seed = a.seed;
    return cairn::sim::LongLoopWorld(options);
  }
  if (scenario == cairn::sim::ScenarioType::kAliasing) {
    cairn::sim::AliasingOptions options;
    options.seed = a.seed;
    return cairn::sim::AliasingWorld(options);
  }
  if (timed.empty()) return cairn::sim::DefaultWorld(a.seed);
  Eigen::AlignedBox3d flight_volume;
  for (const cairn::sim::TimedPose& p : timed)
    flight_volume.extend(p.world_from_body.translation());
  return cairn::sim::DefaultWorldAround(flight_volume, a.seed);
}

// The procedural trajectory in the world's largest axis-aligned box (DefaultWorld's room).
cairn::sim::SE3Spline ProceduralTrajectory(const SimArgs& a, const cairn::sim::World& world) {
  cairn::sim::ProceduralTrajectoryOptions procedural;
  procedural.duration = a.duration > 0.0 ? a.duration : 40.0;
  procedural.phase = 0.37 * static_cast<double>(a.seed % 17);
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

// The trajectory: a scenario's walk, a spline fitted to --trajectory, or the procedural one.
cairn::sim::SE3Spline MakeTrajectory(const SimArgs& a, cairn::sim::ScenarioType scenario,
                                     const cairn::sim::World& world,
                                     const std::vector<cairn::sim::TimedPose>& timed) {
  if (scenario == cairn::sim::ScenarioType::kLongLoop) {
    cairn::sim::LongLoopOptions options;
    options.walk.duration = a.duration;
    return cairn::sim::LongLoopTrajectory(options);
  }
  if (scenario == cairn::sim::ScenarioType::kAliasing) {
    cairn::sim::AliasingOptions options;
    options.walk.duration = a.duration;
    return cairn::sim::AliasingTrajectory(options);
  }
  if (scenario == cairn::sim::ScenarioType::kWalkingStatic) {
    return cairn::sim::StaticTrajectory(cairn::sim::WalkingStaticPose(),
                                        a.duration > 0.0 ? a.duration : 30.0);
  }
  if (timed.empty()) return ProceduralTrajectory(a, world);
  cairn::sim::SplineFitOptions fit;
  fit.knot_spacing = a.knot_spacing;
  cairn::sim::SplineFitSummary summary;
  cairn::sim::SE3Spline spline = cairn::sim::SE3Spline::Fit(timed, fit, &summary);
  std::printf("%s: %s\n", a.trajectory.c_str(), summary.ToString().c_str());
  return spline;
}

// Walkers (--walkers, walking_static) and the escort box (escort) relative to camera 0's path.
void AddDynamicObjects(const SimArgs& a, cairn::sim::ScenarioType scenario,
                       const cairn::sim::SE3Spline& trajectory,
                       const cairn::factors::CameraRig& rig, cairn::sim::World* world) {
  const int walkers =
      a.walkers > 0 ? a.walkers : (scenario == cairn::sim::ScenarioType::kWalkingStatic ? 6 : 0);
  if (walkers > 0) {
    cairn::sim::WalkersOptions options;
    options.count = walkers;
    options.seed = a.seed;
    cairn::sim::AddWalkers(trajectory, rig.body_from_cam(0), rig.camera(0), options, world);
  }
  if (scenario == cairn::sim::ScenarioType::kEscort) {
    cairn::sim::AddEscort(trajectory, rig.body_from_cam(0), cairn::sim::EscortCamFromBox(),
                          cairn::sim::EscortBoxSize(), a.seed, world);
  }
}

// The writer's options from the arguments (rig noise from --rig, blackouts, sensors).
cairn::sim::SequenceWriterOptions WriterOptions(const SimArgs& a,
                                                const cairn::io::RigCalibration* calibration) {
  cairn::sim::SequenceWriterOptions options;
  if (calibration != nullptr && calibration->imu) options.imu.noise = calibration->imu->noise;
  options.camera_rate_hz = a.camera_rate;
  options.imu.rate_hz = a.imu_rate;
  options.imu.add_noise = !a.imu_noise_free;
  options.seed = a.seed;
  options.write_depth = a.depth;
  options.force = a.force;
  options.render.low_light = a.low_light;
  options.render.motion_blur = a.motion_blur;
  options.render.num_threads = a.threads;
  for (const std::string& list : a.blackouts) {
    for (const cairn::sim::BlackoutInterval& b : cairn::sim::ParseBlackoutIntervals(list)) {
      options.blackouts.push_back(b);
    }
  }
  cairn::sim::CheckBlackoutIntervals(options.blackouts);
  return options;
}

// revisits.csv: the true revisits (eval/revisits.h) of camera 0 at the frame times.
std::vector<cairn::eval::Revisit> WriteRevisits(const std::string& out,
                                                const cairn::sim::SE3Spline& trajectory,
                                                const cairn::factors::CameraRig& rig,
                                                const cairn::sim::SequenceWriterOptions& options) {
  cairn::factors::Trajectory world_from_cam;
  const double period_ns = 1e9 / options.camera_rate_hz;
  for (std::int64_t k = 0;; ++k) {
    const std::int64_t ns = trajectory.start_ns() + std::llround(k * period_ns);
    if (ns > trajectory.end_ns()) break;
    world_from_cam.push_back({static_cast<double>(ns) * 1e-9,
                              trajectory.Pose(trajectory.TimeFromNs(ns)) * rig.body_from_cam(0)});
  }
  std::vector<cairn::eval::Revisit> revisits = cairn::eval::FindRevisits(world_from_cam);
  const std::string path = (fs::path(out) / "revisits.csv").string();
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file << cairn::eval::RevisitsToCsv(revisits);
  file.close();
  if (!file) throw std::runtime_error(path + ": cannot write");
  return revisits;
}

void RunSim(const SimArgs& a) {
  const cairn::sim::ScenarioType scenario = cairn::sim::ScenarioTypeFromString(a.scenario);
  if (scenario != cairn::sim::ScenarioType::kDefault && !a.trajectory.empty()) {
    throw std::invalid_argument("--scenario " + a.scenario +
                                " brings its own trajectory: leave out --trajectory");
  }
  std::optional<cairn::io::RigCalibration> calibration;
  if (!a.rig.empty()) {
    calibration = LoadRig(a.rig);
    if (calibration->rig.num_cameras() == 0) {
      throw std::invalid_argument(a.rig + ": no camera in the rig (--rig)");
    }
  }
  cairn::sim::SequenceWriterOptions options =
      WriterOptions(a, calibration ? &*calibration : nullptr);
  cairn::factors::CameraRig rig = calibration ? calibration->rig : cairn::sim::EurocStereoRig();
  if (a.image_scale != 1.0) rig = cairn::sim::ScaleRigImages(rig, a.image_scale);

  const std::vector<cairn::sim::TimedPose> timed = ReadTimedPoses(a);
  cairn::sim::World world = MakeWorld(a, scenario, timed);
  if (a.moving_objects > 0) cairn::sim::AddRandomMovingObjects(a.moving_objects, a.seed, &world);
  const cairn::sim::SE3Spline trajectory = MakeTrajectory(a, scenario, world, timed);
  AddDynamicObjects(a, scenario, trajectory, rig, &world);

  std::vector<cairn::sim::ImuSample> imu_log;
  if (!a.imu_from.empty()) {
    std::vector<std::string> warnings;
    imu_log = cairn::sim::ReadAslImuCsv(a.imu_from, &warnings);
    for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  }

  ProgressBar bar;
  const auto start = cairn::core::SteadyClock::now();
  const cairn::sim::SequenceSummary summary = cairn::sim::WriteSequence(
      a.out, world, rig, trajectory, options, a.imu_from.empty() ? nullptr : &imu_log,
      cairn::sim::ImuLogAlignment::kAuto,
      [&bar](const cairn::sim::SequenceProgress& p) { bar(p); });
  std::printf("wrote %s\n", summary.ToString().c_str());
  const double seconds = cairn::core::SecondsSince(start);
  const std::vector<cairn::eval::Revisit> revisits = WriteRevisits(a.out, trajectory, rig, options);
  std::printf("%zu true revisits (revisits.csv)\n", revisits.size());
  std::printf("render and write: %.1f s (%.1f ms per frame)\n", seconds,
              1e3 * seconds / std::max(1, summary.num_frames));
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
  sim->add_option("--scenario", args->scenario,
                  "built-in world and trajectory (" + cairn::sim::ScenarioHelp() +
                      "); --duration cuts a scenario's walk short")
      ->check(CLI::IsMember({"default", "long_loop", "aliasing", "walking_static", "escort"}))
      ->capture_default_str();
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
  sim->add_option("--walkers", args->walkers,
                  "boxes walking to and fro across camera 0's view, 2-4 m ahead (dynamic scenes)")
      ->check(CLI::NonNegativeNumber);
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
  sim->add_option("--blackout", args->blackouts,
                  "all-black frames (depth 0) over START:DURATION seconds from the sequence "
                  "start; repeatable or a comma-separated list (e.g. 10:2,30:1.5)")
      ->take_all();
  sim->callback([args] { RunSim(*args); });
}
