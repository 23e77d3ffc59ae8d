// Internal: the Dataset implementation shared by the readers (not installed). A reader parses its
// index files into FrameRecords and ImuSamples and hands them to RecordedDataset, which streams
// them in time order and decodes images on demand.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cairn/io/dataset.h"

namespace cairn::io::internal {

// Where a file was named: the index file and its line (line 0 and file empty: nowhere, the file
// itself is named in messages).
struct Source {
  std::string file;
  std::size_t line = 0;
};

struct FrameRecord {
  std::int64_t timestamp_ns = 0;
  std::vector<std::string> image_paths;  // One per camera of the rig.
  std::vector<Source> sources;           // One per camera.
  std::string depth_path;                // Empty: no depth.
  Source depth_source;
  std::int64_t depth_timestamp_ns = 0;
};

class RecordedDataset : public Dataset {
 public:
  RecordedDataset(DatasetKind kind, std::string name, factors::CameraRig rig,
                  std::optional<ImuCalibration> imu, Trajectory ground_truth,
                  std::vector<FrameRecord> frames, std::vector<ImuSample> imu_samples,
                  const DatasetOptions& options);

  DatasetKind kind() const override { return kind_; }
  const std::string& name() const override { return name_; }
  const factors::CameraRig& rig() const override { return rig_; }
  const std::optional<ImuCalibration>& imu() const override { return imu_; }
  const Trajectory& ground_truth() const override { return ground_truth_; }
  std::size_t num_frames() const override { return frames_.size(); }
  std::size_t num_imu_samples() const override { return imu_samples_.size(); }
  const std::vector<ImuSample>& imu_samples() const override { return imu_samples_; }
  std::vector<std::int64_t> frame_timestamps_ns() const override;
  std::optional<Measurement> Next() override;
  CameraFrame LoadFrame(std::size_t index) const override;
  void Rewind() override {
    next_frame_ = 0;
    next_imu_ = 0;
  }
  const std::vector<std::string>& warnings() const override { return warnings_; }
  const ImuLogCounts& imu_log_counts() const override { return imu_log_counts_; }

  // Where each camera's calibration came from (a file, or a phrase such as "the built-in fr1
  // intrinsics"), named by the image size error.
  void SetCalibrationSources(std::vector<std::string> sources) {
    calibration_sources_ = std::move(sources);
  }
  // The IMU log screen's findings (core/imu_log_screen.h), after the warnings added so far.
  void SetImuLogReport(const std::vector<std::string>& warnings, const ImuLogCounts& counts) {
    warnings_.insert(warnings_.end(), warnings.begin(), warnings.end());
    imu_log_counts_ = counts;
  }
  // A reader's warning (dropped rows), "<file>:<line>: <what>".
  void AddWarning(std::string warning) { warnings_.push_back(std::move(warning)); }

 private:
  // CameraFrame::masks of `record` (DatasetOptions::load_masks), checked against the images.
  void LoadMasks(const FrameRecord& record, CameraFrame* frame) const;

  DatasetKind kind_;
  std::string name_;
  factors::CameraRig rig_;
  std::optional<ImuCalibration> imu_;
  Trajectory ground_truth_;
  std::vector<FrameRecord> frames_;
  std::vector<ImuSample> imu_samples_;
  DatasetOptions options_;
  std::size_t next_frame_ = 0;
  std::size_t next_imu_ = 0;
  std::vector<std::string> calibration_sources_;
  std::vector<std::string> warnings_;
  ImuLogCounts imu_log_counts_;
};

// Rows of an index file that a reader may drop without a warning (unmatched stream ends: cameras
// start and stop a few frames apart); more are reported with their count in warnings().
inline constexpr std::size_t kFewDroppedRows = 5;

// Throws ParseError(source or path) when `path` is not an existing regular file.
void RequireFile(const std::string& path, const Source& source, const std::string& what);
// Throws ParseError(path, 0, ...) when `path` is not an existing folder.
void RequireFolder(const std::string& path, const std::string& what);

// Reads a ground-truth file with the format of options (or `default_format`, or by extension
// when `by_extension`).
Trajectory ReadGroundTruth(const std::string& path, const DatasetOptions& options,
                           TrajectoryFormat default_format, bool by_extension,
                           const std::string& times_path = "");

// The last path component of `path` (ignoring trailing separators).
std::string BaseName(const std::string& path);

}  // namespace cairn::io::internal
