// The `cairn` command-line tool. The only place in Cairn that prints.
//
//   cairn eval ate --gt F --est F [--format tum|kitti|euroc] [--align se3|sim3|posyaw|none]
//   [--json] cairn eval rpe --gt F --est F --delta D --delta-unit frames|m [...] [--json]
//   (both: [--plot out.png] writes a top view of the aligned estimate and the error over time)
//   cairn eval drift --gt F --est F [--align se3|sim3] [--window S] [--json]   (eval/drift.h)
//
// Prints rmse, mean, median, std, min, max and matched_poses (with --json: one JSON object with
// exactly those keys).
//
//   cairn posegraph --input in.g2o --output out.g2o [--cost geodesic|chordal]
//                   [--init given|chordal|given-or-chordal] [--strategy lm|dogleg]
//                   [--repair-information none|drop-cross|isotropic|nearest-pd] [--force]
//
// Optimises an SE(3) or SE(2) pose graph (detected from the file's tags) and writes it; an existing
// output is kept unless --force. A non-finite cost (an overflowing measurement) is an error, and
// nothing is written. KITTI files without times (--gt-times, --est-times) are paired line by line:
// their pose counts must agree, and they cannot be paired with timed poses. Errors go to stderr
// with exit status 1.
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cairn/backend/g2o_io.h"
#include "cairn/backend/pose_graph_2d.h"
#include "cairn/backend/pose_graph_optimizer.h"
#include "cairn/eval/drift.h"
#include "cairn/eval/metrics.h"
#include "cairn/eval/plot.h"
#include "cairn/io/trajectory_io.h"
#include "commands.h"

namespace {

struct TrajectoryArgs {
  std::string gt, est;
  std::string format = "tum";
  std::string gt_format, est_format;  // Override --format per file.
  std::string gt_times, est_times;    // KITTI times files.
  bool allow_duplicates = false;
};

struct CommonArgs {
  TrajectoryArgs files;
  std::string align = "se3";
  bool align_origin = false;
  int n_to_align = -1;
  std::string pose_relation = "trans_part";
  double t_max_diff = 0.01;
  double t_offset = 0.0;
  bool json = false;
  std::string plot;  // PNG path, empty for none
};

void AddCommonOptions(CLI::App* app, CommonArgs* args, const std::string& default_align) {
  args->align = default_align;
  app->add_option("--gt,--ref", args->files.gt, "reference trajectory file")->required();
  app->add_option("--est", args->files.est, "estimated trajectory file")->required();
  app->add_option("--format", args->files.format, "file format of both files")
      ->check(CLI::IsMember({"tum", "kitti", "euroc"}))
      ->capture_default_str();
  app->add_option("--gt-format", args->files.gt_format, "format of --gt (overrides --format)")
      ->check(CLI::IsMember({"tum", "kitti", "euroc"}));
  app->add_option("--est-format", args->files.est_format, "format of --est (overrides --format)")
      ->check(CLI::IsMember({"tum", "kitti", "euroc"}));
  app->add_option("--gt-times", args->files.gt_times, "KITTI times file of --gt");
  app->add_option("--est-times", args->files.est_times, "KITTI times file of --est");
  app->add_flag("--allow-duplicate-timestamps", args->files.allow_duplicates,
                "accept equal consecutive timestamps (as evo does)");
  app->add_option("--align", args->align, "alignment of the estimate")
      ->check(CLI::IsMember({"none", "se3", "sim3", "posyaw"}))
      ->capture_default_str();
  app->add_flag("--align-origin", args->align_origin,
                "also move the estimate's first pose onto the reference's");
  app->add_option("--n-to-align", args->n_to_align,
                  "number of poses used for the alignment (-1: all)")
      ->capture_default_str();
  app->add_option("--pose-relation", args->pose_relation, "error measure")
      ->check(CLI::IsMember({"trans_part", "rot_part", "angle_rad", "angle_deg", "full"}))
      ->capture_default_str();
  app->add_option("--t-max-diff", args->t_max_diff, "max. timestamp difference [s]")
      ->capture_default_str();
  app->add_option("--t-offset", args->t_offset, "time offset added to --est [s]")
      ->capture_default_str();
  app->add_flag("--json", args->json, "print one JSON object");
  app->add_option("--plot", args->plot,
                  "also write a PNG: top view of the aligned estimate and the error over time");
}

// Writes the --plot PNG of `r` when asked; `metric` is "APE" or "RPE".
void Plot(const cairn::eval::MetricResult& r, const CommonArgs& args, const std::string& metric) {
  if (args.plot.empty()) return;
  const std::string& relation = args.pose_relation;
  const std::string unit = relation == "trans_part"  ? " [m]"
                           : relation == "angle_deg" ? " [deg]"
                           : relation == "angle_rad" ? " [rad]"
                                                     : "";
  cairn::eval::PlotOptions options;
  options.error_name = metric;
  options.error_label = metric + " " + relation + unit;
  options.title = metric + " (" + relation + "), align " + args.align + ": " +
                  std::filesystem::path(args.files.est).filename().string() + " vs " +
                  std::filesystem::path(args.files.gt).filename().string();
  cairn::eval::WriteTrajectoryPlot(args.plot, r, options);
}

cairn::io::Trajectory Read(const std::string& path, const std::string& format,
                           const std::string& times, bool allow_duplicates) {
  cairn::io::ReadOptions options;
  options.allow_duplicate_timestamps = allow_duplicates;
  return cairn::io::ReadTrajectory(path, cairn::io::TrajectoryFormatFromString(format), times,
                                   options);
}

// KITTI poses without a times file are timed by their line index (0, 1, 2, ...): two such files
// are paired line by line and must have as many poses; one cannot be paired with timed poses.
void CheckKittiPairing(const TrajectoryArgs& f, const cairn::io::Trajectory& ref,
                       const cairn::io::Trajectory& est) {
  const bool ref_indexed =
      (f.gt_format.empty() ? f.format : f.gt_format) == "kitti" && f.gt_times.empty();
  const bool est_indexed =
      (f.est_format.empty() ? f.format : f.est_format) == "kitti" && f.est_times.empty();
  if (ref_indexed && est_indexed && ref.size() != est.size()) {
    throw std::invalid_argument("KITTI poses without times are paired line by line, but " + f.gt +
                                " has " + std::to_string(ref.size()) + " poses and " + f.est +
                                " has " + std::to_string(est.size()) +
                                " (give --gt-times and --est-times to pair them by time)");
  }
  if (ref_indexed != est_indexed) {
    const std::string indexed = ref_indexed ? "--gt " + f.gt : "--est " + f.est;
    const std::string timed = ref_indexed ? "--est " + f.est : "--gt " + f.gt;
    throw std::invalid_argument(indexed + ": KITTI poses without times cannot be paired with the " +
                                "timed poses of " + timed + " (give " +
                                (ref_indexed ? "--gt-times" : "--est-times") + ")");
  }
}

void ReadBoth(const TrajectoryArgs& f, cairn::io::Trajectory* ref, cairn::io::Trajectory* est) {
  *ref = Read(f.gt, f.gt_format.empty() ? f.format : f.gt_format, f.gt_times, f.allow_duplicates);
  *est =
      Read(f.est, f.est_format.empty() ? f.format : f.est_format, f.est_times, f.allow_duplicates);
  CheckKittiPairing(f, *ref, *est);
}

void Configure(const CommonArgs& args, cairn::eval::AssociationOptions* association,
               cairn::eval::AlignmentOptions* alignment, cairn::eval::PoseRelation* relation) {
  association->max_diff = args.t_max_diff;
  association->offset = args.t_offset;
  alignment->type = cairn::eval::AlignmentTypeFromString(args.align);
  alignment->align_origin = args.align_origin;
  alignment->num_poses = args.n_to_align;
  *relation = cairn::eval::PoseRelationFromString(args.pose_relation);
}

void Print(const cairn::eval::MetricResult& r, bool json) {
  const cairn::eval::Statistics& s = r.statistics;
  if (json) {
    const nlohmann::ordered_json j = {{"rmse", s.rmse},
                                      {"mean", s.mean},
                                      {"median", s.median},
                                      {"std", s.std},
                                      {"min", s.min},
                                      {"max", s.max},
                                      {"matched_poses", r.matched_poses}};
    std::cout << j.dump(2) << std::endl;
    return;
  }
  std::printf("%14s %.9g\n%14s %.9g\n%14s %.9g\n%14s %.9g\n%14s %.9g\n%14s %.9g\n%14s %zu\n",
              "rmse", s.rmse, "mean", s.mean, "median", s.median, "std", s.std, "min", s.min, "max",
              s.max, "matched_poses", r.matched_poses);
}

struct DriftArgs {
  TrajectoryArgs files;
  std::string align = "se3";
  double window = 10.0;
  double t_max_diff = 0.01;
  bool json = false;
};

void AddDriftOptions(CLI::App* app, DriftArgs* args) {
  app->add_option("--gt,--ref", args->files.gt, "reference trajectory file")->required();
  app->add_option("--est", args->files.est, "estimated trajectory file")->required();
  app->add_option("--format", args->files.format, "file format of both files")
      ->check(CLI::IsMember({"tum", "kitti", "euroc"}))
      ->capture_default_str();
  app->add_flag("--allow-duplicate-timestamps", args->files.allow_duplicates,
                "accept equal consecutive timestamps (as evo does)");
  app->add_option("--align", args->align, "se3 (metric estimates) or sim3 (monocular)")
      ->check(CLI::IsMember({"se3", "sim3"}))
      ->capture_default_str();
  app->add_option("--window", args->window, "start and end windows of the scale estimates [s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app->add_option("--t-max-diff", args->t_max_diff, "max. timestamp difference [s]")
      ->capture_default_str();
  app->add_flag("--json", args->json, "print one JSON object");
}

void RunDrift(const DriftArgs& args) {
  cairn::io::Trajectory ref, est;
  ReadBoth(args.files, &ref, &est);
  cairn::eval::DriftOptions options;
  options.alignment = cairn::eval::AlignmentTypeFromString(args.align);
  options.window = args.window;
  options.association.max_diff = args.t_max_diff;
  const cairn::eval::DriftReport r = cairn::eval::ComputeDrift(ref, est, options);
  if (!args.json) {
    std::printf("%s\n", r.ToString().c_str());
    return;
  }
  const nlohmann::ordered_json j = {{"final_error", r.final_error},
                                    {"end_point_error", r.end_point_error},
                                    {"end_point_error_percent", r.end_point_error_percent},
                                    {"path_length", r.path_length},
                                    {"scale_start", r.scale_start},
                                    {"scale_end", r.scale_end},
                                    {"scale_drift_percent", r.scale_drift_percent},
                                    {"matched_poses", r.matched_poses}};
  std::cout << j.dump(2) << std::endl;
}

struct PoseGraphArgs {
  std::string input, output;
  std::string cost = "geodesic";
  std::string init = "given-or-chordal";
  std::string strategy = "lm";
  std::string repair = "none";
  int max_iterations = 200;
  bool force = false;
};

void AddPoseGraphOptions(CLI::App* app, PoseGraphArgs* a) {
  app->add_option("--input", a->input, "g2o file to optimise (2D or 3D, detected)")->required();
  app->add_option("--output", a->output, "g2o file to write")->required();
  app->add_option("--cost", a->cost, "geodesic (full information) or chordal (SE-Sync)")
      ->check(CLI::IsMember({"geodesic", "chordal"}))
      ->capture_default_str();
  app->add_option("--init", a->init, "initial poses")
      ->check(CLI::IsMember({"given", "chordal", "given-or-chordal"}))
      ->capture_default_str();
  app->add_option("--strategy", a->strategy, "trust region")
      ->check(CLI::IsMember({"lm", "dogleg"}))
      ->capture_default_str();
  app->add_option("--repair-information", a->repair,
                  "information matrices that are not positive definite: none (an error), "
                  "drop-cross, isotropic or nearest-pd (docs/backend.md)")
      ->check(CLI::IsMember({"none", "drop-cross", "isotropic", "nearest-pd"}))
      ->capture_default_str();
  app->add_option("--max-iterations", a->max_iterations, "trust-region iterations")
      ->capture_default_str();
  app->add_flag("--force", a->force, "overwrite an existing output file");
}

void CheckPoseGraphPaths(const PoseGraphArgs& a) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(a.output, ec) && fs::equivalent(a.input, a.output, ec)) {
    throw std::invalid_argument(a.output + ": the output is the input file; choose another path");
  }
  if (fs::exists(a.output, ec) && !a.force) {
    throw std::invalid_argument(a.output + ": exists; pass --force to overwrite it");
  }
}

void RunPoseGraph(const PoseGraphArgs& a) {
  namespace backend = cairn::backend;
  CheckPoseGraphPaths(a);
  backend::G2oReadOptions read;
  read.information_repair = backend::InformationRepairFromString(a.repair);
  backend::G2oGraph file = backend::ReadG2oGraph(a.input, read);
  backend::PoseGraphOptimizerOptions options;
  options.cost = backend::PoseGraphCostFromString(a.cost);
  options.initialization = backend::PoseGraphInitializationFromString(a.init);
  options.strategy = a.strategy == "lm" ? ceres::LEVENBERG_MARQUARDT : ceres::DOGLEG;
  options.max_iterations = a.max_iterations;
  const bool planar = file.dimension == 2;
  const backend::PoseGraphSummary s = planar ? OptimizePoseGraph(options, &file.graph_2d)
                                             : OptimizePoseGraph(options, &file.graph_3d);
  if (!s.usable) {
    throw std::runtime_error(
        a.input + ": the optimisation failed (cost " + std::to_string(s.initial_cost) + " -> " +
        std::to_string(s.final_cost) + ": a measurement or an information value too large?); " +
        a.output + " not written");
  }
  if (planar) {
    backend::WriteG2o(a.output, file.graph_2d);
  } else {
    backend::WriteG2o(a.output, file.graph_3d);
  }
  const size_t vertices = planar ? file.graph_2d.poses.size() : file.graph_3d.poses.size();
  std::printf("%zu vertices, %d edges (%s), initialisation %s\n", vertices, file.num_edges(),
              planar ? "SE(2)" : "SE(3)", s.initialization.c_str());
  if (file.repair != backend::InformationRepair::kNone) {
    std::printf("information: %d of %d matrices not positive definite, %d repaired (%s)\n",
                file.not_positive_definite, file.num_edges(), file.repaired,
                backend::ToString(file.repair));
  }
  const double objective = planar ? SeSyncObjective(file.graph_2d, file.graph_2d.poses)
                                  : SeSyncObjective(file.graph_3d, file.graph_3d.poses);
  std::printf("cost %.9g -> %.9g in %d iterations (%s), SE-Sync objective %.9g\n", s.initial_cost,
              s.final_cost, s.iterations, s.converged ? "converged" : "not converged", objective);
  std::printf("time: initialisation %.3f s, solve %.3f s; wrote %s\n", s.initialization_seconds,
              s.solve_seconds, a.output.c_str());
}

int Run(int argc, char** argv) {
  CLI::App app{"Cairn: smoother-centric SLAM tools"};
  app.require_subcommand(1);
  CLI::App* eval = app.add_subcommand("eval", "trajectory evaluation with evo's definitions");
  eval->require_subcommand(1);

  CommonArgs ate_args;
  CLI::App* ate = eval->add_subcommand("ate", "absolute trajectory (pose) error, evo_ape");
  AddCommonOptions(ate, &ate_args, "se3");

  CommonArgs rpe_args;
  double delta = 1.0;
  std::string delta_unit = "frames";
  bool all_pairs = false;
  bool pairs_from_reference = false;
  CLI::App* rpe = eval->add_subcommand("rpe", "relative pose error, evo_rpe");
  AddCommonOptions(rpe, &rpe_args, "none");
  rpe->add_option("--delta", delta, "pair distance, in --delta-unit")->capture_default_str();
  rpe->add_option("--delta-unit", delta_unit, "unit of --delta")
      ->check(CLI::IsMember({"frames", "m"}))
      ->capture_default_str();
  rpe->add_flag("--all-pairs", all_pairs, "all pairs (i, i + delta) instead of consecutive ones");
  rpe->add_flag("--pairs-from-reference", pairs_from_reference,
                "choose the pairs on the reference's path instead of the estimate's");

  DriftArgs drift_args;
  CLI::App* drift = eval->add_subcommand(
      "drift", "final-position, end-point and scale drift of an odometry estimate");
  AddDriftOptions(drift, &drift_args);

  PoseGraphArgs pose_graph_args;
  CLI::App* posegraph =
      app.add_subcommand("posegraph", "optimise an SE(3) or SE(2) g2o pose graph");
  AddPoseGraphOptions(posegraph, &pose_graph_args);

  // Subcommands defined in their own files (commands.h) run from their CLI11 callbacks.
  RegisterExtraCommands(&app);

  // An unknown command word is an error (CLI11 would answer `cairn vocab --help` with the
  // top-level help and exit 0).
  std::string known;
  bool is_command = false;
  for (const CLI::App* sub : app.get_subcommands({})) {
    known += (known.empty() ? "" : ", ") + sub->get_name();
    if (argc > 1 && sub->get_name() == argv[1]) is_command = true;
  }
  if (argc > 1 && argv[1][0] != '-' && !is_command) {
    std::cerr << "cairn: unknown command '" << argv[1] << "' (known: " << known << ")" << std::endl;
    return 2;
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const CommandExit& e) {
    std::cerr << "cairn: " << e.what() << std::endl;
    return e.status();
  } catch (const std::exception& e) {
    std::cerr << "cairn: " << e.what() << std::endl;
    return 1;
  }

  try {
    cairn::io::Trajectory ref, est;
    if (!eval->parsed() && !posegraph->parsed()) {
      return 0;  // A command from commands.h already ran in its callback.
    } else if (posegraph->parsed()) {
      RunPoseGraph(pose_graph_args);
    } else if (drift->parsed()) {
      RunDrift(drift_args);
    } else if (ate->parsed()) {
      cairn::eval::ApeOptions options;
      Configure(ate_args, &options.association, &options.alignment, &options.relation);
      options.Check();
      ReadBoth(ate_args.files, &ref, &est);
      const cairn::eval::MetricResult result = cairn::eval::ComputeApe(ref, est, options);
      Print(result, ate_args.json);
      Plot(result, ate_args, "APE");
    } else {
      cairn::eval::RpeOptions options;
      Configure(rpe_args, &options.association, &options.alignment, &options.relation);
      options.delta = delta;
      options.delta_unit = cairn::eval::DeltaUnitFromString(delta_unit);
      options.all_pairs = all_pairs;
      options.pairs_from_reference = pairs_from_reference;
      options.Check();
      ReadBoth(rpe_args.files, &ref, &est);
      const cairn::eval::MetricResult result = cairn::eval::ComputeRpe(ref, est, options);
      Print(result, rpe_args.json);
      Plot(result, rpe_args, "RPE");
    }
  } catch (const std::exception& e) {
    std::cerr << "cairn: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}

}  // namespace

// An exception that escapes the run (a bad option, unreadable input) ends it with its message.
int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "cairn: " << e.what() << std::endl;
    return 1;
  }
}
