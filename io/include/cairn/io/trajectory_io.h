// Trajectory files: reading and writing the TUM, KITTI and EuRoC/ASL formats.
//
// The trajectory type (StampedPose, Trajectory) is factors::Trajectory
// (cairn/factors/trajectory.h).
//
// Formats (one pose per line; blank lines are ignored everywhere):
//  - TUM RGB-D (kTum): "timestamp tx ty tz qx qy qz qw", whitespace separated, timestamp in
//    seconds, quaternion in Hamilton convention with the scalar LAST; lines starting with '#' are
//    comments. https://cvg.cit.tum.de/data/datasets/rgbd-dataset/file_formats
//  - KITTI odometry (kKitti): 12 whitespace-separated numbers, the top 3x4 block [R | t] of the
//    4x4 matrix world_from_body in row-major order. The file holds no times: they come from a
//    separate times file (one time in seconds per line, KITTI's times.txt) or are the line index
//    0, 1, 2, ... when no times file is given.
//  - EuRoC/ASL csv (kEuroc): comma separated, "timestamp [ns], p_RS_R_x, p_RS_R_y, p_RS_R_z,
//    q_RS_w, q_RS_x, q_RS_y, q_RS_z" (8 columns, quaternion with the scalar FIRST), or the 17
//    columns of state_groundtruth_estimate0/data.csv whose velocity and bias columns (v_RS_R,
//    b_w_RS_S, b_a_RS_S) are ignored. Lines starting with '#' (the header) are comments. The
//    timestamp in nanoseconds is converted to seconds as double(ns) / 1e9 (exactly as evo does),
//    so times keep about 0.2 us resolution at epoch-sized values.
//
// Validation (readers): every line must have the right number of columns and only finite
// numbers; quaternions must have a norm within ReadOptions::quaternion_norm_tolerance of 1 (they
// are then normalised); KITTI rotation blocks must satisfy |R^T R - I|_max <=
// rotation_tolerance and det(R) > 0 (they are then projected onto SO(3)); timestamps must be
// strictly increasing (non-decreasing with ReadOptions::allow_duplicate_timestamps). Any violation
// throws ParseError with the message "<file>:<line>: <what>" (line numbers start at 1). A file that
// cannot be opened throws ParseError with line 0 and the message "<file>: cannot open for reading
// (<reason>)".
//
// Writers create or truncate the file at the path given (an existing file there is overwritten,
// on purpose: the caller chooses the path) and throw std::runtime_error naming the file if it
// cannot be written. Numbers are written with 17 significant digits (doubles round-trip exactly);
// TUM timestamps and KITTI times with "%.9f" (1 ns resolution); EuRoC timestamps as integer
// nanoseconds, round(t * 1e9).
#pragma once

#include <string>
#include <vector>

#include "cairn/factors/se3.h"
#include "cairn/factors/trajectory.h"
#include "cairn/io/parse_error.h"

namespace cairn::io {

using factors::StampedPose;
using factors::Trajectory;

enum class TrajectoryFormat { kTum, kKitti, kEuroc };

// "tum", "kitti", "euroc".
std::string ToString(TrajectoryFormat format);
// Inverse of ToString; throws std::invalid_argument listing the known names.
TrajectoryFormat TrajectoryFormatFromString(const std::string& name);

struct ReadOptions {
  // Largest accepted | |q| - 1 | of a stored quaternion (TUM, EuRoC).
  double quaternion_norm_tolerance = 1e-2;
  // Largest accepted entry of |R^T R - I| of a stored rotation block (KITTI), and det(R) > 0.
  double rotation_tolerance = 1e-2;
  // Accept equal consecutive timestamps (kept in file order), as evo does. Real files have them
  // (TUM fr2/desk groundtruth.txt line 10863; the evo V1_02 estimate). Decreasing timestamps are
  // always rejected.
  bool allow_duplicate_timestamps = false;
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

Trajectory ReadTumTrajectory(const std::string& path, const ReadOptions& options = {});
// times_path empty: timestamps are the pose index (0, 1, 2, ...). Otherwise the times file must
// hold exactly one strictly increasing time per pose (line i is the time of pose i; a count that
// differs is a ParseError naming both files and both counts).
Trajectory ReadKittiTrajectory(const std::string& path, const std::string& times_path = "",
                               const ReadOptions& options = {});
Trajectory ReadEurocTrajectory(const std::string& path, const ReadOptions& options = {});
// Dispatches on format; times_path is used for kKitti only.
Trajectory ReadTrajectory(const std::string& path, TrajectoryFormat format,
                          const std::string& times_path = "", const ReadOptions& options = {});

void WriteTumTrajectory(const std::string& path, const Trajectory& trajectory);
// Poses only; the times go to a separate file through WriteKittiTimes.
void WriteKittiTrajectory(const std::string& path, const Trajectory& trajectory);
void WriteKittiTimes(const std::string& path, const Trajectory& trajectory);
// The 8-column variant, with a '#' header line.
void WriteEurocTrajectory(const std::string& path, const Trajectory& trajectory);
void WriteTrajectory(const std::string& path, const Trajectory& trajectory,
                     TrajectoryFormat format);

}  // namespace cairn::io
