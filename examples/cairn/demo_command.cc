// `cairn demo`: renders the built-in stereo sequence (sim/: the default world, the procedural
// trajectory, the EuRoC rig) into a temporary folder in the EuRoC layout, runs stereo SLAM on it
// (deterministic mode) and prints the ATE and the timing; writes the outputs of `cairn run` and
// the trajectory plot into --out.
//
//   cairn demo [--duration 30] [--scale 0.5] [--out cairn_demo] [--force] [--keep]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cairn/eval/plot.h"
#include "cairn/io/dataset.h"
#include "cairn/sim/default_rig.h"
#include "cairn/sim/se3_spline.h"
#include "cairn/sim/sequence_writer.h"
#include "cairn/sim/world.h"
#include "cairn/system/dataset_runner.h"
#include "commands.h"
#include "slam_output.h"

namespace {

using namespace cairn;  // NOLINT(build/namespaces): a command file

struct DemoArgs {
  double duration = 30.0;
  double scale = 0.5;
  std::string out = "cairn_demo";
  bool force = false;
  bool keep = false;
  int features = 600;
};

void Demo(const DemoArgs& args) {
  namespace fs = std::filesystem;
  if (!(args.duration > 1.0)) throw std::invalid_argument("--duration must be > 1 s");
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path sequence = fs::temp_directory_path() / ("cairn_demo_" + std::to_string(getpid()));
  sim::SequenceWriterOptions writer;
  writer.force = true;
  writer.write_masks = false;
  writer.render.num_threads = 0;
  sim::ProceduralTrajectoryOptions trajectory;
  trajectory.duration = args.duration;
  const factors::CameraRig rig = sim::ScaleRigImages(sim::EurocStereoRig(), args.scale);
  std::printf("cairn demo: rendering %.0f s of stereo at %dx%d into %s\n", args.duration,
              rig.camera(0).width(), rig.camera(0).height(), sequence.c_str());
  std::fflush(stdout);
  ProgressBar render_bar(isatty(STDERR_FILENO));
  sim::WriteSequence(
      sequence.string(), sim::DefaultWorld(0), rig, sim::MakeProceduralTrajectory(trajectory),
      writer, nullptr, sim::ImuLogAlignment::kAuto,
      [&](const sim::SequenceProgress& p) { render_bar.Update(p.frames_done, p.num_frames); });
  render_bar.Finish();
  const double render_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  system::SystemOptions options;
  options.deterministic = true;
  options.tracker.mode = frontend::SensorMode::kStereo;
  options.tracker.extractor_options.Set("num_features", args.features);
  options.place_recognition.plugin = "bow";  // loop closing and relocalisation, default vocabulary
  io::DatasetOptions dataset_options;
  dataset_options.use_imu = false;
  std::unique_ptr<io::Dataset> dataset =
      io::OpenDataset(io::DatasetKind::kEuroc, sequence.string(), dataset_options);
  system::RunOptions run;
  run.output_dir = args.out;
  run.force = args.force;
  ProgressBar bar(isatty(STDERR_FILENO));
  run.progress = [&](std::size_t done, std::size_t total) { bar.Update(done, total); };
  std::printf("running stereo SLAM on %zu frames\n", dataset->num_frames());
  std::fflush(stdout);
  system::RunSummary summary;
  try {
    summary = system::RunDataset(dataset.get(), options, run);
  } catch (...) {
    if (!args.keep) fs::remove_all(sequence);
    throw;
  }
  bar.Finish();
  PrintRunSummary(summary);
  if (summary.ate) {
    const std::string plot = (fs::path(args.out) / "trajectory.png").string();
    eval::PlotOptions plot_options;
    plot_options.title = "cairn demo: stereo SLAM on the built-in sequence";
    eval::WriteTrajectoryPlot(plot, *summary.ate, plot_options);
    std::printf("trajectory plot: %s\n", plot.c_str());
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("demo took %.1f s (rendering %.1f s, SLAM %.1f s); outputs in %s\n", total,
              render_seconds, summary.wall_seconds, args.out.c_str());
  if (args.keep) {
    std::printf("sequence kept in %s\n", sequence.c_str());
  } else {
    fs::remove_all(sequence);
  }
  CheckRunStatus(summary, args.out);
}

}  // namespace

void RegisterDemoCommand(CLI::App* app) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* demo = app->add_subcommand(
      "demo", "render a built-in stereo sequence, run stereo SLAM on it, print ATE and timing");
  demo->add_option("--duration", args->duration, "sequence length in seconds")
      ->capture_default_str();
  demo->add_option("--scale", args->scale, "image scale of the 752x480 EuRoC rig")
      ->capture_default_str();
  demo->add_option("--features", args->features, "ORB features per image")->capture_default_str();
  demo->add_option("--out", args->out, "output folder")
      ->check(kNonEmptyPath)
      ->capture_default_str();
  demo->add_flag("--force", args->force, "write into a non-empty output folder");
  demo->add_flag("--keep", args->keep, "keep the rendered sequence");
  demo->callback([args] { Demo(*args); });
}
