// `cairn run`: visual SLAM on a dataset (system::RunDataset), writing trajectory.txt,
// keyframes.txt, timing.csv and summary.json into --out.
//
//   cairn run --dataset euroc|tum|tumvi|kitti --path P --mode mono|stereo|rgbd[-inertial]
//             [--config C]
//             [--features orb] [--out DIR] [--force] [--deterministic] [--first N] [--frames N]
//             [--realtime-rate R]
#include <unistd.h>

#include <array>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <string>

#include "cairn/frontend/frame.h"
#include "cairn/io/dataset.h"
#include "cairn/system/dataset_runner.h"
#include "cairn/system/system.h"
#include "commands.h"
#include "slam_output.h"

namespace {

// Interrupts (SIGINT, SIGTERM, SIGHUP): the first stops the input; the run drains the pipeline,
// writes every output (summary.json status "interrupted") and exits 128 + signal. A second
// signal exits at once. Only lock-free atomics are touched in the handler.
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};

extern "C" void OnInterrupt(int signal) {
  if (g_stop.exchange(true)) _exit(128 + signal);
  g_signal.store(signal);
}

// Installs OnInterrupt for the lifetime of the object, restoring the earlier handlers after.
class InterruptHandlers {
 public:
  InterruptHandlers() {
    struct sigaction action = {};
    action.sa_handler = OnInterrupt;
    sigemptyset(&action.sa_mask);
    for (std::size_t i = 0; i < kSignals.size(); ++i) {
      sigaction(kSignals[i], &action, &previous_[i]);
    }
  }
  ~InterruptHandlers() {
    for (std::size_t i = 0; i < kSignals.size(); ++i)
      sigaction(kSignals[i], &previous_[i], nullptr);
  }
  InterruptHandlers(const InterruptHandlers&) = delete;
  InterruptHandlers& operator=(const InterruptHandlers&) = delete;

 private:
  static constexpr std::array<int, 3> kSignals = {SIGINT, SIGTERM, SIGHUP};
  std::array<struct sigaction, 3> previous_{};
};

struct RunArgs {
  std::string dataset;
  std::string path;
  std::string mode;
  std::string config;
  std::string features;
  std::string out = "cairn_run";
  bool force = false;
  bool deterministic = false;
  std::size_t first = 0;
  long frames = -1;
  double realtime_rate = 0.0;
  bool quiet = false;
  std::string ground_truth;
  std::string calibration;
  std::string times;
};

cairn::io::DatasetKind KindFromArgument(const std::string& name) {
  if (name == "euroc") return cairn::io::DatasetKind::kEuroc;
  if (name == "tum") return cairn::io::DatasetKind::kTumRgbd;
  if (name == "tumvi") return cairn::io::DatasetKind::kTumVi;
  if (name == "kitti") return cairn::io::DatasetKind::kKitti;
  throw std::invalid_argument("unknown --dataset '" + name + "' (known: euroc, tum, tumvi, kitti)");
}

void Run(const RunArgs& args) {
  const InterruptHandlers interrupt_handlers;
  const cairn::io::DatasetKind kind = KindFromArgument(args.dataset);
  cairn::system::SystemOptions options;
  // Per-dataset defaults before the config file.
  if (kind == cairn::io::DatasetKind::kTumRgbd)
    options.tracker.mode = cairn::frontend::SensorMode::kRgbd;
  if (!args.config.empty()) options = cairn::system::LoadSystemOptions(args.config, options);
  if (!args.mode.empty()) cairn::system::SetSensorMode(args.mode, &options);
  if (!args.features.empty()) options.tracker.features = args.features;
  if (args.deterministic) options.deterministic = true;
  options.Check();

  cairn::io::DatasetOptions dataset_options;
  dataset_options.use_imu = options.inertial.enabled;
  dataset_options.ground_truth_path = args.ground_truth;
  dataset_options.calibration_path = args.calibration;
  dataset_options.times_path = args.times;
  dataset_options.load_masks = cairn::system::NeedsDatasetMasks(options);
  if (options.tracker.mode != cairn::frontend::SensorMode::kStereo &&
      kind != cairn::io::DatasetKind::kTumRgbd) {
    // Only the first camera is needed.
    dataset_options.cameras = {kind == cairn::io::DatasetKind::kKitti ? "image_0" : "cam0"};
  }
  std::unique_ptr<cairn::io::Dataset> dataset =
      cairn::io::OpenDataset(kind, args.path, dataset_options);
  // The IMU's noise from the dataset's calibration (imu0/sensor.yaml, Kalibr imu.yaml).
  if (options.inertial.enabled && dataset->imu()) options.inertial.noise = dataset->imu()->noise;
  std::printf("cairn run: %s (%s), %zu frames, mode %s, features %s%s\n", dataset->name().c_str(),
              cairn::io::ToString(kind).c_str(), dataset->num_frames(),
              cairn::system::SensorModeName(options).c_str(), options.tracker.features.c_str(),
              options.deterministic ? ", deterministic" : "");
  std::fflush(stdout);

  cairn::system::RunOptions run;
  run.output_dir = args.out;
  run.force = args.force;
  run.first_frame = args.first;
  run.max_frames = args.frames;
  run.realtime_rate = args.realtime_rate;
  ProgressBar bar(!args.quiet && isatty(STDERR_FILENO));
  run.progress = [&](std::size_t done, std::size_t total) { bar.Update(done, total); };
  run.stop = &g_stop;
  const cairn::system::RunSummary summary = cairn::system::RunDataset(dataset.get(), options, run);
  bar.Finish();
  PrintRunSummary(summary);
  std::printf("outputs in %s\n", args.out.c_str());
  std::fflush(stdout);
  CheckRunStatus(summary, args.out, g_signal.load());
}

}  // namespace

void RegisterRunCommand(CLI::App* app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* run = app->add_subcommand("run", "run visual SLAM on a dataset");
  run->add_option("--dataset", args->dataset, "euroc, tum (RGB-D), tumvi or kitti")
      ->required()
      ->check(CLI::IsMember({"euroc", "tum", "tumvi", "kitti"}));
  run->add_option("--path", args->path, "the sequence folder")->required();
  run->add_option("--mode", args->mode,
                  "mono, stereo, rgbd, or stereo-inertial, rgbd-inertial (default: the "
                  "config's, stereo; rgbd for tum)")
      ->check(CLI::IsMember(
          {"mono", "stereo", "rgbd", "mono-inertial", "stereo-inertial", "rgbd-inertial"}));
  run->add_option("--config", args->config, "YAML configuration (examples/config/*.yaml)");
  run->add_option("--features", args->features, "feature plugin (default orb)");
  run->add_option("--out", args->out, "output folder (must be empty unless --force)")
      ->check(kNonEmptyPath)
      ->capture_default_str();
  run->add_flag("--force", args->force, "write into a non-empty output folder");
  run->add_flag("--deterministic", args->deterministic,
                "all stages inline: bit-identical results run to run");
  run->add_option("--first", args->first, "first frame index")
      ->check(kNonNegativeInteger)
      ->capture_default_str();
  run->add_option("--frames", args->frames, "number of frames (default: all)")
      ->check(kNonNegativeInteger);
  run->add_option("--realtime-rate", args->realtime_rate,
                  "feed frames at this multiple of the camera rate (1 = camera rate), dropping "
                  "those that arrive while tracking is behind; 0 = every frame, at once")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  run->add_flag("--quiet", args->quiet, "no progress bar");
  run->add_option("--ground-truth", args->ground_truth,
                  "ground-truth file overriding the dataset's (.csv: EuRoC, else TUM)");
  run->add_option("--calibration", args->calibration, "calibration file overriding the dataset's");
  run->add_option("--times", args->times, "KITTI times file (default <path>/times.txt)");
  run->callback([args] { Run(*args); });
}
