#include "cairn/system/dataset_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace cairn::system {

namespace fs = std::filesystem;

double Quantile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double rank = std::ceil(p * static_cast<double>(values.size()));
  const std::size_t index =
      static_cast<std::size_t>(std::clamp(rank - 1.0, 0.0, static_cast<double>(values.size() - 1)));
  return values[index];
}

namespace {

// A finite number, or null (JSON has no NaN or infinity).
nlohmann::ordered_json Number(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

void PrepareOutput(const RunOptions& options) {
  if (options.output_dir.empty()) return;
  const fs::path dir(options.output_dir);
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) {
      throw std::invalid_argument(options.output_dir + ": exists and is not a folder");
    }
    if (!fs::is_empty(dir, ec) && !options.force) {
      throw std::invalid_argument(options.output_dir +
                                  ": output folder is not empty (use --force to overwrite)");
    }
  } else {
    fs::create_directories(dir, ec);
    if (ec) throw std::invalid_argument(options.output_dir + ": cannot create: " + ec.message());
  }
}

void WriteOutputs(const RunOptions& options, const System& slam, const RunSummary& summary) {
  if (options.output_dir.empty()) return;
  const fs::path dir(options.output_dir);
  io::WriteTumTrajectory((dir / "trajectory.txt").string(), summary.trajectory);
  io::WriteTumTrajectory((dir / "keyframes.txt").string(), slam.KeyframeTrajectory());
  {
    std::ofstream out(dir / "timing.csv");
    if (!out) throw std::runtime_error((dir / "timing.csv").string() + ": cannot write");
    out << "kind,index,timestamp,extraction_ms,matching_ms,pose_optimization_ms,mapping_ms,"
           "total_ms,smoother_ms\n";
    out << std::setprecision(17);
    for (std::size_t i = 0; i < slam.frames().size(); ++i) {
      const frontend::FrameResult& f = slam.frames()[i].result;
      out << "frame," << i << ',' << f.timestamp << ',' << f.timing.extraction << ','
          << f.timing.matching << ',' << f.timing.pose_optimization << ',' << f.timing.mapping
          << ',' << f.timing.total << ",\n";
    }
    for (const KeyframeRecord& k : slam.KeyframeRecords()) {
      out << "keyframe," << k.id << ',' << k.timestamp << ",,,,,," << k.summary.total_seconds * 1e3
          << '\n';
    }
  }
  std::ofstream out(dir / "summary.json");
  if (!out) throw std::runtime_error((dir / "summary.json").string() + ": cannot write");
  out << summary.ToJson();
}

}  // namespace

std::string RunSummary::ToJson() const {
  nlohmann::ordered_json j;
  j["dataset"] = dataset;
  j["mode"] = mode;
  j["frames"] = frames;
  j["tracked_frames"] = tracked_frames;
  j["tracked_ratio"] = Number(tracked_ratio);
  j["lost_frames"] = lost_frames;
  j["unreadable_frames"] = unreadable_frames;
  j["not_initialized_frames"] = not_initialized_frames;
  j["keyframes"] = keyframes;
  j["landmarks"] = landmarks;
  j["median_tracking_ms"] = Number(median_tracking_ms);
  j["p95_tracking_ms"] = Number(p95_tracking_ms);
  j["median_extraction_ms"] = Number(median_extraction_ms);
  j["median_smoother_ms"] = Number(median_smoother_ms);
  j["p95_smoother_ms"] = Number(p95_smoother_ms);
  j["wall_seconds"] = Number(wall_seconds);
  j["ate"] = nullptr;
  if (ate) {
    const eval::Statistics& st = ate->statistics;
    j["ate"] = {{"rmse", Number(st.rmse)},
                {"mean", Number(st.mean)},
                {"median", Number(st.median)},
                {"max", Number(st.max)},
                {"matched_poses", ate->matched_poses},
                {"alignment", ate_alignment}};
  }
  j["warnings"] = warnings;
  // Invalid UTF-8 (a file name, a message) is replaced rather than thrown on.
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

RunSummary RunDataset(io::Dataset* dataset, const SystemOptions& options,
                      const RunOptions& run_options) {
  options.Check();
  const frontend::SensorMode mode = options.tracker.mode;
  if (mode == frontend::SensorMode::kStereo && dataset->rig().num_cameras() < 2) {
    throw std::invalid_argument("stereo mode needs two cameras; " + dataset->name() + " has " +
                                std::to_string(dataset->rig().num_cameras()));
  }
  const std::size_t total = dataset->num_frames();
  if (run_options.first_frame > total) {
    throw std::invalid_argument("first frame " + std::to_string(run_options.first_frame) +
                                " is beyond the " + std::to_string(total) + " frames");
  }
  std::size_t end = total;
  if (run_options.max_frames >= 0) {
    end =
        std::min(total, run_options.first_frame + static_cast<std::size_t>(run_options.max_frames));
  }
  PrepareOutput(run_options);

  const auto start = std::chrono::steady_clock::now();
  System slam(options, dataset->rig());
  RunSummary summary;
  summary.dataset = dataset->name();
  summary.mode = frontend::ToString(mode);

  auto finish = [&]() {
    slam.Shutdown();
    summary.trajectory = slam.Trajectory();
    std::vector<double> tracking, extraction, smoother;
    summary.frames = static_cast<int>(slam.frames().size());
    for (const FrameRecord& f : slam.frames()) {
      if (f.result.frame_id >= 0) {
        tracking.push_back(f.result.timing.total);
        extraction.push_back(f.result.timing.extraction);
      }
      switch (f.result.state) {
        case frontend::TrackingState::kOk:
          ++summary.tracked_frames;
          break;
        case frontend::TrackingState::kLost:
          ++summary.lost_frames;
          break;
        case frontend::TrackingState::kNotInitialized:
          ++summary.not_initialized_frames;
          break;
      }
    }
    for (const KeyframeRecord& k : slam.KeyframeRecords()) {
      smoother.push_back(k.summary.total_seconds * 1e3);
    }
    summary.tracked_ratio =
        summary.frames > 0 ? static_cast<double>(summary.tracked_frames) / summary.frames : 0.0;
    summary.median_tracking_ms = Quantile(tracking, 0.5);
    summary.p95_tracking_ms = Quantile(tracking, 0.95);
    summary.median_extraction_ms = Quantile(extraction, 0.5);
    summary.median_smoother_ms = Quantile(smoother, 0.5);
    summary.p95_smoother_ms = Quantile(smoother, 0.95);
    {
      auto lock = slam.map().ReadLock();
      summary.keyframes = slam.map().num_keyframes();
      summary.landmarks = slam.map().num_landmarks();
    }
    if (!dataset->ground_truth().empty() && summary.trajectory.size() >= 3) {
      eval::ApeOptions ape;
      ape.alignment.type = mode == frontend::SensorMode::kMono ? eval::AlignmentType::kSim3
                                                               : eval::AlignmentType::kSE3;
      summary.ate_alignment = mode == frontend::SensorMode::kMono ? "sim3" : "se3";
      // The ground truth in the tracker's body frame (mono: at the camera centre).
      io::Trajectory ground_truth = dataset->ground_truth();
      const factors::SE3d offset = frontend::TrackedBodyOffset(mode, dataset->rig());
      for (io::StampedPose& p : ground_truth) p.world_from_body = p.world_from_body * offset;
      try {
        summary.ate = eval::ComputeApe(ground_truth, summary.trajectory, ape);
      } catch (const std::invalid_argument& e) {
        summary.warnings.push_back(std::string("ATE not computed: ") + e.what());
      }
    }
    summary.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    WriteOutputs(run_options, slam, summary);
  };

  try {
    for (std::size_t i = run_options.first_frame; i < end; ++i) {
      io::CameraFrame frame;
      const double t = static_cast<double>(dataset->frame_timestamps_ns()[i]) * 1e-9;
      try {
        frame = dataset->LoadFrame(i);
      } catch (const io::ParseError& e) {
        slam.RecordUnreadableFrame(t);
        ++summary.unreadable_frames;
        summary.warnings.push_back(e.what());
        if (run_options.progress)
          run_options.progress(i + 1 - run_options.first_frame, end - run_options.first_frame);
        continue;
      }
      switch (mode) {
        case frontend::SensorMode::kMono:
          slam.TrackMono(frame.timestamp(), frame.images.at(0));
          break;
        case frontend::SensorMode::kStereo:
          slam.TrackStereo(frame.timestamp(), frame.images.at(0), frame.images.at(1));
          break;
        case frontend::SensorMode::kRgbd:
          if (frame.depth.empty()) {
            throw std::invalid_argument("rgbd mode: frame " + std::to_string(i) + " of " +
                                        dataset->name() + " has no depth image");
          }
          slam.TrackRgbd(frame.timestamp(), frame.images.at(0), frame.depth);
          break;
      }
      if (run_options.progress) {
        run_options.progress(i + 1 - run_options.first_frame, end - run_options.first_frame);
      }
    }
  } catch (...) {
    try {
      finish();
    } catch (...) {
    }
    throw;
  }
  finish();
  return summary;
}

}  // namespace cairn::system
