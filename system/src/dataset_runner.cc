#include "cairn/system/dataset_runner.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>

#include "cairn/eval/gravity.h"
#include "cairn/io/output_file.h"
#include "dynamic_run.h"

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

// loops.csv: one row per verified loop candidate, accepted or rejected: the keyframes and their
// times, the counts of each verification step, the measured match_S_query (body frames; tx..qw,
// scale) and, for an accepted loop, the correction it made to the query keyframe (m, degrees).
std::string LoopsCsv(const System& slam) {
  std::ostringstream out;
  out << "timestamp,match_timestamp,query_keyframe,match_keyframe,accepted,stage,matches,"
         "ransac_inliers,loop_matches,tx,ty,tz,qx,qy,qz,qw,scale,correction_m,correction_deg,"
         "verify_ms,reason\n";
  out << std::setprecision(17);
  const std::vector<LoopRecord> applied = slam.Loops();
  for (const frontend::LoopEvent& e : slam.LoopEvents()) {
    double moved_m = 0.0, moved_deg = 0.0;
    for (const LoopRecord& r : applied) {
      if (r.event.query == e.query && r.event.match == e.match) {
        moved_m = r.query_translation_correction;
        moved_deg = r.query_rotation_correction_deg;
      }
    }
    std::string reason = e.reason;
    std::replace(reason.begin(), reason.end(), ',', ';');
    const factors::Sim3d& S = e.match_S_query;  // match body from query body
    const Eigen::Quaterniond& q = S.rotation().quaternion();
    out << e.timestamp << ',' << e.match_timestamp << ',' << e.query << ',' << e.match << ','
        << (e.accepted ? 1 : 0) << ',' << e.stage << ',' << e.matches << ',' << e.ransac_inliers
        << ',' << e.loop_matches << ',' << S.translation().x() << ',' << S.translation().y() << ','
        << S.translation().z() << ',' << q.x() << ',' << q.y() << ',' << q.z() << ',' << q.w()
        << ',' << S.scale() << ',' << moved_m << ',' << moved_deg << ',' << 1e3 * e.seconds << ','
        << reason << '\n';
  }
  return out.str();
}

// timing.csv: one row per frame, one per smoother update.
std::string TimingCsv(const System& slam) {
  std::ostringstream out;
  out << "kind,index,timestamp,extraction_ms,matching_ms,pose_optimization_ms,mapping_ms,"
         "total_ms,smoother_ms,dynamic_ms,dynamic_rejected\n";
  out << std::setprecision(17);
  for (std::size_t i = 0; i < slam.frames().size(); ++i) {
    const frontend::FrameResult& f = slam.frames()[i].result;
    out << "frame," << i << ',' << f.timestamp << ',' << f.timing.extraction << ','
        << f.timing.matching << ',' << f.timing.pose_optimization << ',' << f.timing.mapping << ','
        << f.timing.total << ",," << f.timing.dynamic << ',' << f.dynamic_rejected << '\n';
  }
  for (const KeyframeRecord& k : slam.KeyframeRecords()) {
    out << "keyframe," << k.id << ',' << k.timestamp << ",,,,,," << k.summary.total_seconds * 1e3
        << ",,\n";
  }
  return out.str();
}

// smoother.csv: one row per smoother update: the problem's size and each phase's time.
std::string SmootherCsv(const System& slam) {
  std::ostringstream out;
  out << "keyframe,timestamp,window,fixed_keyframes,landmarks,residuals,iterations,outliers,"
         "left_window,build_ms,solve_ms,outlier_ms,resolve_ms,write_back_ms,marginalization_ms,"
         "total_ms,cpu_ms\n";
  out << std::setprecision(17);
  for (const KeyframeRecord& k : slam.KeyframeRecords()) {
    const backend::SmootherSummary& s = k.summary;
    out << k.id << ',' << k.timestamp << ',' << s.window_size << ',' << s.num_fixed_keyframes << ','
        << s.num_landmarks << ',' << s.num_residuals << ',' << s.iterations << ','
        << s.outliers_removed << ',' << s.left_window.size() << ',' << s.build_seconds * 1e3 << ','
        << s.solve_seconds * 1e3 << ',' << s.outlier_seconds * 1e3 << ',' << s.resolve_seconds * 1e3
        << ',' << s.write_back_seconds * 1e3 << ',' << s.marginalization_seconds * 1e3 << ','
        << s.total_seconds * 1e3 << ',' << s.cpu_seconds * 1e3 << '\n';
  }
  return out.str();
}

// frames.csv, one row per frame as tracked: written as it goes into frames.csv.partial (whole
// lines, flushed every `flush_every` frames, so a crash keeps what was done) and renamed to
// frames.csv when the run's outputs are written.
class FrameJournal {
 public:
  explicit FrameJournal(const RunOptions& options) : flush_every_(options.journal_every) {
    if (options.output_dir.empty()) return;
    path_ = (fs::path(options.output_dir) / "frames.csv").string();
    partial_ = path_ + ".partial";
    file_ = std::fopen(partial_.c_str(), "w");
    if (file_ == nullptr) {
      throw std::runtime_error(partial_ + ": cannot open for writing (" + std::strerror(errno) +
                               ")");
    }
    buffer_ = "index,timestamp,state,tx,ty,tz,qx,qy,qz,qw\n";
  }
  // Not committed (the run failed before its first frame): nothing to keep. A crash never gets
  // here, and leaves frames.csv.partial.
  ~FrameJournal() {
    if (file_ == nullptr) return;
    std::fclose(file_);
    std::remove(partial_.c_str());
  }
  FrameJournal(const FrameJournal&) = delete;
  FrameJournal& operator=(const FrameJournal&) = delete;

  void Append(const FrameRecord& record) {
    if (file_ == nullptr) return;
    const frontend::FrameResult& f = record.result;
    const bool unreadable = f.frame_id < 0 && f.state == frontend::TrackingState::kLost;
    char line[320];
    int n = std::snprintf(line, sizeof(line), "%zu,%.9f,%s", rows_++, f.timestamp,
                          unreadable ? "unreadable" : frontend::ToString(f.state));
    if (record.has_pose) {
      const Eigen::Vector3d& t = f.world_from_body.translation();
      const Eigen::Quaterniond& q = f.world_from_body.rotation().quaternion();
      n += std::snprintf(line + n, sizeof(line) - n, ",%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", t.x(),
                         t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
    } else {
      n += std::snprintf(line + n, sizeof(line) - n, ",,,,,,,");
    }
    buffer_.append(line, n);
    buffer_ += '\n';
    if (rows_ % static_cast<std::size_t>(flush_every_) == 0) Flush();
  }

  // Flushes what is left and renames frames.csv.partial to frames.csv.
  void Commit() {
    if (file_ == nullptr) return;
    Flush();
    const bool close_failed = std::fclose(std::exchange(file_, nullptr)) != 0;
    if (close_failed || std::rename(partial_.c_str(), path_.c_str()) != 0) {
      throw std::runtime_error(path_ + ": write error (" + std::strerror(errno) + ")");
    }
  }

 private:
  void Flush() {
    if (buffer_.empty()) return;
    const bool ok = std::fwrite(buffer_.data(), 1, buffer_.size(), file_) == buffer_.size() &&
                    std::fflush(file_) == 0;
    buffer_.clear();
    if (!ok) throw std::runtime_error(partial_ + ": write error (" + std::strerror(errno) + ")");
  }

  int flush_every_;
  std::string path_, partial_;
  std::FILE* file_ = nullptr;
  std::string buffer_;
  std::size_t rows_ = 0;
};

// Every output is written whole or not at all (io::OutputFile), summary.json last, so a run
// whose summary exists has all its outputs.
void WriteOutputs(const RunOptions& options, const System& slam, const RunSummary& summary,
                  FrameJournal* journal) {
  if (options.output_dir.empty()) return;
  journal->Commit();
  const fs::path dir(options.output_dir);
  io::WriteTumTrajectory((dir / "trajectory.txt").string(), summary.trajectory);
  io::WriteTumTrajectory((dir / "keyframes.txt").string(), slam.KeyframeTrajectory());
  io::WriteFileAtomically((dir / "timing.csv").string(), TimingCsv(slam));
  io::WriteFileAtomically((dir / "loops.csv").string(), LoopsCsv(slam));
  io::WriteFileAtomically((dir / "smoother.csv").string(), SmootherCsv(slam));
  io::WriteFileAtomically((dir / "summary.json").string(), summary.ToJson());
}

}  // namespace

std::string RunSummary::ToJson() const {
  // Key order kept as written (benchmarks and users read the file by eye); NaN/inf become null.
  nlohmann::ordered_json j;
  j["status"] = status;
  if (!error.empty()) j["error"] = error;
  j["dataset"] = dataset;
  j["mode"] = mode;
  j["frames"] = frames;
  j["tracked_frames"] = tracked_frames;
  j["tracked_ratio"] = tracked_ratio;
  j["lost_frames"] = lost_frames;
  j["unreadable_frames"] = unreadable_frames;
  j["not_initialized_frames"] = not_initialized_frames;
  j["inertial_only_frames"] = inertial_only_frames;
  if (inertial_only_frames > 0) {
    j["inertial_only_max_error"] = inertial_only_max_error;
    j["inertial_only_end_error"] = inertial_only_end_error;
  }
  j["relocalizations"] = relocalizations;
  j["dropped_frames"] = dropped_frames;
  j["realtime_rate"] = realtime_rate;
  j["keyframes"] = keyframes;
  j["landmarks"] = landmarks;
  j["loops"] = {
      {"detected", loops_detected}, {"accepted", loops_accepted}, {"rejected", loops_rejected}};
  j["median_tracking_ms"] = median_tracking_ms;
  j["p95_tracking_ms"] = p95_tracking_ms;
  j["median_extraction_ms"] = median_extraction_ms;
  j["median_smoother_ms"] = median_smoother_ms;
  j["p95_smoother_ms"] = p95_smoother_ms;
  j["median_smoother_cpu_ms"] = median_smoother_cpu_ms;
  j["p95_smoother_cpu_ms"] = p95_smoother_cpu_ms;
  j["smoother_seconds"] = smoother_seconds;
  j["smoother_cpu_seconds"] = smoother_cpu_seconds;
  j["sequence_seconds"] = sequence_seconds;
  j["keyframes_per_minute"] = keyframes_per_minute;
  j["smoother_seconds_per_minute"] = smoother_seconds_per_minute;
  j["smoother_cpu_seconds_per_minute"] = smoother_cpu_seconds_per_minute;
  j["wall_seconds"] = wall_seconds;
  if (dynamic) j["dynamic"] = DynamicJson(*dynamic);
  if (ate) {
    const eval::Statistics& st = ate->statistics;
    j["ate"] = {{"rmse", st.rmse},
                {"mean", st.mean},
                {"median", st.median},
                {"max", st.max},
                {"matched_poses", ate->matched_poses},
                {"alignment", ate_alignment}};
  } else {
    j["ate"] = nullptr;
  }
  if (inertial) {
    const InertialStatus& s = *inertial;
    nlohmann::ordered_json g = nlohmann::ordered_json::array();
    for (int i = 0; i < 3; ++i) g.push_back(s.gravity[i]);
    nlohmann::ordered_json bg = nlohmann::ordered_json::array(),
                           ba = nlohmann::ordered_json::array();
    for (int i = 0; i < 3; ++i) {
      bg.push_back(s.bias.gyro[i]);
      ba.push_back(s.bias.accel[i]);
    }
    j["inertial"] = {{"initialized", s.initialized},
                     {"method", s.method},
                     {"initialized_at", s.initialized_at},
                     {"initialized_after",
                      s.initialized ? nlohmann::ordered_json(s.initialized_at - first_timestamp)
                                    : nlohmann::ordered_json(nullptr)},
                     {"refinements", s.refinements},
                     {"attempts", s.attempts},
                     {"last_refusal", s.last_refusal},
                     {"gravity", g},
                     {"scale", s.scale},
                     {"gyro_bias", bg},
                     {"accel_bias", ba},
                     {"rejected_samples", s.rejected_samples},
                     {"last_rejection", s.last_rejection},
                     {"unlinked_keyframes", s.unlinked_keyframes}};
    if (gravity_error_deg) j["inertial"]["gravity_error_deg"] = *gravity_error_deg;
  }
  j["warnings"] = warnings;
  // Invalid UTF-8 (a file name, a message) is replaced rather than thrown on.
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

namespace {

// [first, end) of the run; throws for a mode the dataset cannot feed or a bad range.
std::pair<std::size_t, std::size_t> CheckRun(const io::Dataset& dataset,
                                             const SystemOptions& options,
                                             const RunOptions& run_options) {
  options.Check();
  if (!(run_options.realtime_rate >= 0.0)) {
    throw std::invalid_argument("realtime_rate must be >= 0");
  }
  if (run_options.journal_every < 1) throw std::invalid_argument("journal_every must be >= 1");
  if (options.inertial.enabled && dataset.imu_samples().empty()) {
    throw std::invalid_argument(SensorModeName(options) + " mode needs an IMU; " + dataset.name() +
                                " has none (mav0/imu0/data.csv)");
  }
  if (options.tracker.mode == frontend::SensorMode::kStereo && dataset.rig().num_cameras() < 2) {
    throw std::invalid_argument("stereo mode needs two cameras; " + dataset.name() + " has " +
                                std::to_string(dataset.rig().num_cameras()));
  }
  const std::size_t total = dataset.num_frames();
  if (run_options.first_frame > total) {
    throw std::invalid_argument("first frame " + std::to_string(run_options.first_frame) +
                                " is beyond the " + std::to_string(total) + " frames");
  }
  std::size_t end = total;
  if (run_options.max_frames >= 0) {
    end =
        std::min(total, run_options.first_frame + static_cast<std::size_t>(run_options.max_frames));
  }
  return {run_options.first_frame, end};
}

// Real-time feeding (see the header): frame i arrives at start + (t_i - t_first) / rate.
class FramePacer {
 public:
  FramePacer(std::vector<std::int64_t> timestamps_ns, std::size_t first, std::size_t end,
             double rate)
      : timestamps_ns_(std::move(timestamps_ns)), first_(first), end_(end), rate_(rate) {}

  // The frame to track next, given that `next` is the first not yet taken: sleeps until `next`
  // arrives, or skips (drops) the frames that arrived before it and were superseded.
  std::size_t Take(std::size_t next) {
    if (rate_ <= 0.0 || next >= end_) return next;
    if (next == first_ && !started_) {
      start_ = Clock::now();
      started_ = true;
      return next;
    }
    const Clock::time_point now = Clock::now();
    if (Arrival(next) > now) {
      std::this_thread::sleep_until(Arrival(next));
      return next;
    }
    std::size_t newest = next;
    while (newest + 1 < end_ && Arrival(newest + 1) <= now) ++newest;
    dropped_ += static_cast<int>(newest - next);
    return newest;
  }
  int dropped() const { return dropped_; }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point Arrival(std::size_t i) const {
    const double seconds =
        static_cast<double>(timestamps_ns_[i] - timestamps_ns_[first_]) * 1e-9 / rate_;
    return start_ +
           std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  }

  std::vector<std::int64_t> timestamps_ns_;
  std::size_t first_, end_;
  double rate_;
  bool started_ = false;
  Clock::time_point start_;
  int dropped_ = 0;
};

// Inertial modes: gives the System the IMU samples up to and including the first one at or after
// `timestamp_ns` (System::AddImu), so that the frame's interval is covered.
class ImuFeeder {
 public:
  explicit ImuFeeder(const std::vector<io::ImuSample>* samples) : samples_(samples) {}
  void FeedUntil(std::int64_t timestamp_ns, System* slam) {
    while (next_ < samples_->size()) {
      const io::ImuSample& s = (*samples_)[next_++];
      slam->AddImu(s.timestamp(), s.gyro, s.accel);
      if (s.timestamp_ns >= timestamp_ns) break;
    }
  }

 private:
  const std::vector<io::ImuSample>* samples_;
  std::size_t next_ = 0;
};

// Tracks frame i of the dataset; an unreadable frame is recorded as lost with a warning. An
// image whose size is not the calibration's ends the run (io::ImageSizeError: the calibration is
// not that of these images).
void FeedFrame(io::Dataset* dataset, std::size_t i, double timestamp, frontend::SensorMode mode,
               System* slam, RunSummary* summary, DynamicCollector* dynamic) {
  io::CameraFrame frame;
  try {
    frame = dataset->LoadFrame(i);
  } catch (const io::ImageSizeError&) {
    throw;
  } catch (const io::ParseError& e) {
    slam->RecordUnreadableFrame(timestamp);
    ++summary->unreadable_frames;
    summary->warnings.emplace_back(e.what());
    return;
  }
  if (!frame.masks.empty()) slam->SetDatasetMasks(frame.masks);
  switch (mode) {
    case frontend::SensorMode::kMono:
      slam->TrackMono(frame.timestamp(), frame.images.at(0));
      break;
    case frontend::SensorMode::kStereo:
      slam->TrackStereo(frame.timestamp(), frame.images.at(0), frame.images.at(1));
      break;
    case frontend::SensorMode::kRgbd:
      if (frame.depth.empty()) {
        throw std::invalid_argument("rgbd mode: frame " + std::to_string(i) + " of " +
                                    dataset->name() + " has no depth image");
      }
      slam->TrackRgbd(frame.timestamp(), frame.images.at(0), frame.depth);
      break;
  }
  if (dynamic != nullptr) {
    dynamic->Add(i, slam->tracker().last_dynamic_report(), slam->frames().back().result);
  }
}

// Frame counts and timing quantiles of the finished run.
void SummariseFrames(const System& slam, RunSummary* summary) {
  std::vector<double> tracking, extraction, smoother, smoother_cpu;
  summary->frames = static_cast<int>(slam.frames().size());
  for (const FrameRecord& f : slam.frames()) {
    if (f.result.frame_id >= 0) {
      tracking.push_back(f.result.timing.total);
      extraction.push_back(f.result.timing.extraction);
    }
    if (f.result.relocalized) ++summary->relocalizations;
    switch (f.result.state) {
      case frontend::TrackingState::kOk:
        ++summary->tracked_frames;
        break;
      case frontend::TrackingState::kLost:
        ++summary->lost_frames;
        break;
      case frontend::TrackingState::kNotInitialized:
        ++summary->not_initialized_frames;
        break;
      case frontend::TrackingState::kInertialOnly:
        ++summary->inertial_only_frames;
        break;
    }
  }
  for (const KeyframeRecord& k : slam.KeyframeRecords()) {
    smoother.push_back(k.summary.total_seconds * 1e3);
    smoother_cpu.push_back(k.summary.cpu_seconds * 1e3);
  }
  summary->tracked_ratio =
      summary->frames > 0 ? static_cast<double>(summary->tracked_frames) / summary->frames : 0.0;
  summary->median_tracking_ms = Quantile(tracking, 0.5);
  summary->p95_tracking_ms = Quantile(tracking, 0.95);
  summary->median_extraction_ms = Quantile(extraction, 0.5);
  summary->median_smoother_ms = Quantile(smoother, 0.5);
  summary->p95_smoother_ms = Quantile(smoother, 0.95);
  summary->median_smoother_cpu_ms = Quantile(smoother_cpu, 0.5);
  summary->p95_smoother_cpu_ms = Quantile(smoother_cpu, 0.95);
  for (double ms : smoother) summary->smoother_seconds += ms * 1e-3;
  for (double ms : smoother_cpu) summary->smoother_cpu_seconds += ms * 1e-3;
  if (!slam.frames().empty()) {
    summary->sequence_seconds =
        slam.frames().back().result.timestamp - slam.frames().front().result.timestamp;
  }
  if (summary->sequence_seconds > 0) {
    const double minutes = summary->sequence_seconds / 60.0;
    summary->keyframes_per_minute = static_cast<double>(smoother.size()) / minutes;
    summary->smoother_seconds_per_minute = summary->smoother_seconds / minutes;
    summary->smoother_cpu_seconds_per_minute = summary->smoother_cpu_seconds / minutes;
  }
  const frontend::LoopCloserSummary loops = slam.LoopSummary();
  summary->loops_detected = loops.detected;
  summary->loops_accepted = loops.accepted;
  summary->loops_rejected = loops.rejected;
  auto lock = slam.map().ReadLock();
  summary->keyframes = slam.map().num_keyframes();
  summary->landmarks = slam.map().num_landmarks();
}

// The ATE against the dataset's ground truth, moved into the tracker's body frame (mono: at the
// camera centre); SE(3) alignment, Sim(3) for mono.
void ComputeAte(const io::Dataset& dataset, frontend::SensorMode mode, RunSummary* summary) {
  if (dataset.ground_truth().empty() || summary->trajectory.size() < 3) return;
  const bool mono = mode == frontend::SensorMode::kMono;
  eval::ApeOptions ape;
  ape.alignment.type = mono ? eval::AlignmentType::kSim3 : eval::AlignmentType::kSE3;
  summary->ate_alignment = mono ? "sim3" : "se3";
  io::Trajectory ground_truth = dataset.ground_truth();
  const factors::SE3d offset = frontend::TrackedBodyOffset(mode, dataset.rig());
  for (io::StampedPose& p : ground_truth) p.world_from_body = p.world_from_body * offset;
  try {
    summary->ate = eval::ComputeApe(ground_truth, summary->trajectory, ape);
    if (summary->inertial && summary->inertial->initialized) {
      summary->gravity_error_deg =
          eval::GravityErrorDegrees(ground_truth, summary->trajectory, summary->inertial->gravity);
    }
  } catch (const std::invalid_argument& e) {
    summary->warnings.push_back(std::string("ATE not computed: ") + e.what());
  }
}

// Position errors of the inertial-only frames (ATE-aligned): the largest, and the largest at the
// last frame of a stretch of them (the end of a blackout).
void SummariseInertialOnly(const System& slam, RunSummary* summary) {
  if (!summary->ate || summary->inertial_only_frames == 0) return;
  const eval::MetricResult& ate = *summary->ate;
  const std::vector<FrameRecord>& frames = slam.frames();
  std::size_t k = 0;  // matched poses and frames are both in time order
  for (std::size_t f = 0; f < frames.size(); ++f) {
    if (frames[f].result.state != frontend::TrackingState::kInertialOnly) continue;
    const double t = frames[f].result.timestamp;
    while (k < ate.timestamps.size() && ate.timestamps[k] < t - 0.005) ++k;
    if (k >= ate.timestamps.size() || std::abs(ate.timestamps[k] - t) > 0.005) continue;
    const double error = (ate.est_positions[k] - ate.ref_positions[k]).norm();
    summary->inertial_only_max_error = std::max(summary->inertial_only_max_error, error);
    const bool last = f + 1 == frames.size() ||
                      frames[f + 1].result.state != frontend::TrackingState::kInertialOnly;
    if (last) {
      summary->inertial_only_end_error = std::max(summary->inertial_only_end_error, error);
    }
  }
}

// Why a run may have tracked nothing: frames read but with (almost) no features, as a dark,
// blank or textureless sequence gives ("" when there are none).
std::string FeaturelessReason(const System& slam) {
  constexpr int kFewFeatures = 20;
  int read = 0, featureless = 0;
  for (const FrameRecord& f : slam.frames()) {
    if (f.result.frame_id < 0) continue;  // unreadable
    ++read;
    if (f.result.num_features < kFewFeatures) ++featureless;
  }
  if (featureless == 0) return {};
  return ": " + std::to_string(featureless) + " of " + std::to_string(read) +
         " frames read had fewer than " + std::to_string(kFewFeatures) +
         " features (dark, blank or textureless images?)";
}

}  // namespace

RunSummary RunDataset(io::Dataset* dataset, const SystemOptions& options,
                      const RunOptions& run_options) {
  const auto [first, end] = CheckRun(*dataset, options, run_options);
  PrepareOutput(run_options);

  const auto start = std::chrono::steady_clock::now();
  System slam(options, dataset->rig());
  RunSummary summary;
  summary.dataset = dataset->name();
  summary.mode = SensorModeName(options);
  summary.realtime_rate = run_options.realtime_rate;
  summary.has_ground_truth = !dataset->ground_truth().empty();
  summary.warnings = dataset->warnings();
  const std::vector<std::int64_t> timestamps_ns = dataset->frame_timestamps_ns();
  if (first < end) summary.first_timestamp = static_cast<double>(timestamps_ns[first]) * 1e-9;
  FramePacer pacer(timestamps_ns, first, end, run_options.realtime_rate);
  FrameJournal journal(run_options);
  ImuFeeder imu(&dataset->imu_samples());
  std::optional<DynamicCollector> dynamic;
  if (options.tracker.dynamic.enabled) {
    dynamic.emplace(options.tracker.dynamic, run_options.output_dir);
  }

  auto finish = [&]() {
    slam.Shutdown();
    summary.trajectory = slam.Trajectory();
    summary.dropped_frames = pacer.dropped();
    if (options.inertial.enabled) summary.inertial = slam.Inertial();
    SummariseFrames(slam, &summary);
    ComputeAte(*dataset, options.tracker.mode, &summary);
    SummariseInertialOnly(slam, &summary);
    if (dynamic) summary.dynamic = dynamic->Summary();
    summary.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    WriteOutputs(run_options, slam, summary, &journal);
  };
  auto stop_requested = [&]() {
    return run_options.stop != nullptr && run_options.stop->load(std::memory_order_relaxed);
  };

  std::size_t fed = 0;
  try {
    for (std::size_t i = pacer.Take(first); i < end && !stop_requested(); i = pacer.Take(i + 1)) {
      if (options.inertial.enabled) imu.FeedUntil(timestamps_ns[i], &slam);
      FeedFrame(dataset, i, static_cast<double>(timestamps_ns[i]) * 1e-9, options.tracker.mode,
                &slam, &summary, dynamic ? &*dynamic : nullptr);
      journal.Append(slam.frames().back());
      ++fed;
      if (run_options.progress) run_options.progress(i + 1 - first, end - first);
    }
  } catch (const std::exception& e) {
    // The outputs of what was tracked, marked as failed; a run that failed before its first
    // frame leaves an earlier run's outputs as they were.
    summary.status = "error";
    summary.error = e.what();
    if (fed > 0) {
      try {
        finish();
      } catch (...) {
      }
    }
    throw;
  }
  if (stop_requested()) summary.status = "interrupted";
  finish();
  if (summary.status == "complete" && summary.tracked_frames == 0) {
    summary.status = "error";
    summary.error = "no frame was tracked (" + std::to_string(summary.frames) +
                    " frames: " + std::to_string(summary.unreadable_frames) + " unreadable, " +
                    std::to_string(summary.lost_frames - summary.unreadable_frames) + " lost, " +
                    std::to_string(summary.not_initialized_frames) + " not initialised)" +
                    FeaturelessReason(slam);
    WriteOutputs(run_options, slam, summary, &journal);
  }
  return summary;
}

}  // namespace cairn::system
