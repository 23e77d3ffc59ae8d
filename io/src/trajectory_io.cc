#include "cairn/io/trajectory_io.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string_view>

#include <Eigen/SVD>

#include "cairn/core/enum_names.h"
#include "text_file.h"

namespace cairn::io {
namespace {

using internal::File;
using internal::FinishWriting;
using internal::ForEachDataLine;
using internal::Location;
using internal::OpenForWriting;
using internal::ParseLine;

Eigen::Quaterniond CheckedQuaternion(double w, double x, double y, double z,
                                     const ReadOptions& options, const std::string& path,
                                     std::size_t line_number) {
  const Eigen::Quaterniond q(w, x, y, z);
  const double norm = q.norm();
  if (!(std::abs(norm - 1.0) <= options.quaternion_norm_tolerance)) {
    std::ostringstream msg;
    msg << "quaternion is not unit (norm " << norm << ")";
    throw ParseError(path, line_number, msg.str());
  }
  return q.normalized();
}

void CheckTimeOrder(double previous, double current, bool has_previous, const ReadOptions& options,
                    const std::string& path, std::size_t line_number) {
  if (!has_previous) return;
  if (current == previous && !options.allow_duplicate_timestamps) {
    std::ostringstream msg;
    msg.precision(17);
    msg << "duplicate timestamp " << current
        << " (ReadOptions::allow_duplicate_timestamps accepts it)";
    throw ParseError(path, line_number, msg.str());
  }
  if (current < previous) {
    std::ostringstream msg;
    msg.precision(17);
    msg << "non-monotonic timestamp " << current << " after " << previous;
    throw ParseError(path, line_number, msg.str());
  }
}

}  // namespace

namespace {
constexpr core::EnumNames<TrajectoryFormat, 3> kFormatNames(
    "trajectory format", {{{TrajectoryFormat::kTum, "tum"},
                           {TrajectoryFormat::kKitti, "kitti"},
                           {TrajectoryFormat::kEuroc, "euroc"}}});
}  // namespace

std::string ToString(TrajectoryFormat format) { return kFormatNames.ToString(format); }

TrajectoryFormat TrajectoryFormatFromString(const std::string& name) {
  return kFormatNames.FromString(name);
}

void ReadOptions::Check() const {
  if (!(quaternion_norm_tolerance >= 0.0 && quaternion_norm_tolerance < 1.0)) {
    throw std::invalid_argument("ReadOptions::quaternion_norm_tolerance must be in [0, 1)");
  }
  if (!(rotation_tolerance >= 0.0 && rotation_tolerance < 1.0)) {
    throw std::invalid_argument("ReadOptions::rotation_tolerance must be in [0, 1)");
  }
}

Trajectory ReadTumTrajectory(const std::string& path, const ReadOptions& options) {
  options.Check();
  Trajectory trajectory;
  ForEachDataLine(path, [&](std::size_t line_number, std::string_view line) {
    const std::vector<double> v = ParseLine(line, false, {8}, path, line_number);
    CheckTimeOrder(trajectory.empty() ? 0.0 : trajectory.back().timestamp, v[0],
                   !trajectory.empty(), options, path, line_number);
    const Eigen::Quaterniond q =
        CheckedQuaternion(v[7], v[4], v[5], v[6], options, path, line_number);
    trajectory.push_back({v[0], factors::SE3d(q, Eigen::Vector3d(v[1], v[2], v[3]))});
  });
  return trajectory;
}

Trajectory ReadKittiTrajectory(const std::string& path, const std::string& times_path,
                               const ReadOptions& options) {
  options.Check();
  Trajectory trajectory;
  std::vector<std::size_t> line_numbers;
  ForEachDataLine(path, [&](std::size_t line_number, std::string_view line) {
    const std::vector<double> v = ParseLine(line, false, {12}, path, line_number);
    Eigen::Matrix3d R;
    R << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    const double orthogonality =
        (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (!(orthogonality <= options.rotation_tolerance) || !(R.determinant() > 0.0)) {
      std::ostringstream msg;
      msg << "the 3x3 block is not a rotation (max |R^T R - I| = " << orthogonality
          << ", det = " << R.determinant() << ")";
      throw ParseError(path, line_number, msg.str());
    }
    // Project onto SO(3) through the SVD (closest rotation in the Frobenius norm).
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix3d R_projected = svd.matrixU() * svd.matrixV().transpose();
    trajectory.push_back({static_cast<double>(trajectory.size()),
                          factors::SE3d(factors::SO3d::FromMatrix(R_projected),
                                        Eigen::Vector3d(v[3], v[7], v[11]))});
    line_numbers.push_back(line_number);
  });
  if (times_path.empty()) return trajectory;

  // Line i of the times file is the time of line i of the poses file.
  std::size_t count = 0;
  std::size_t last_line = 0;
  std::size_t first_extra_line = 0;
  ForEachDataLine(times_path, [&](std::size_t line_number, std::string_view line) {
    const std::vector<double> v = ParseLine(line, false, {1}, times_path, line_number);
    if (count < trajectory.size()) {
      CheckTimeOrder(count == 0 ? 0.0 : trajectory[count - 1].timestamp, v[0], count > 0, options,
                     times_path, line_number);
      trajectory[count].timestamp = v[0];
    } else if (first_extra_line == 0) {
      first_extra_line = line_number;
    }
    ++count;
    last_line = line_number;
  });
  if (count != trajectory.size()) {
    const std::string counts = std::to_string(count) + " times for the " +
                               std::to_string(trajectory.size()) + " poses of " + path +
                               " (KITTI pairs poses and times line by line)";
    if (count > trajectory.size()) {
      throw ParseError(times_path, first_extra_line, "more times than poses: " + counts);
    }
    throw ParseError(times_path, last_line, "only " + counts);
  }
  return trajectory;
}

Trajectory ReadEurocTrajectory(const std::string& path, const ReadOptions& options) {
  options.Check();
  Trajectory trajectory;
  ForEachDataLine(path, [&](std::size_t line_number, std::string_view line) {
    const std::vector<double> v = ParseLine(line, true, {8, 17}, path, line_number);
    const double t = v[0] / 1e9;  // As evo: double(ns) / 1e9.
    CheckTimeOrder(trajectory.empty() ? 0.0 : trajectory.back().timestamp, t, !trajectory.empty(),
                   options, path, line_number);
    const Eigen::Quaterniond q =
        CheckedQuaternion(v[4], v[5], v[6], v[7], options, path, line_number);
    trajectory.push_back({t, factors::SE3d(q, Eigen::Vector3d(v[1], v[2], v[3]))});
  });
  return trajectory;
}

Trajectory ReadTrajectory(const std::string& path, TrajectoryFormat format,
                          const std::string& times_path, const ReadOptions& options) {
  switch (format) {
    case TrajectoryFormat::kTum:
      return ReadTumTrajectory(path, options);
    case TrajectoryFormat::kKitti:
      return ReadKittiTrajectory(path, times_path, options);
    case TrajectoryFormat::kEuroc:
      return ReadEurocTrajectory(path, options);
  }
  throw std::invalid_argument("format: unknown trajectory format");
}

void WriteTumTrajectory(const std::string& path, const Trajectory& trajectory) {
  File f = OpenForWriting(path);
  std::fprintf(f.get(), "# timestamp tx ty tz qx qy qz qw\n");
  for (const StampedPose& p : trajectory) {
    const Eigen::Vector3d& t = p.world_from_body.translation();
    const Eigen::Quaterniond& q = p.world_from_body.rotation().quaternion();
    std::fprintf(f.get(), "%.9f %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", p.timestamp, t.x(),
                 t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
  }
  FinishWriting(std::move(f), path);
}

void WriteKittiTrajectory(const std::string& path, const Trajectory& trajectory) {
  File f = OpenForWriting(path);
  for (const StampedPose& p : trajectory) {
    const Eigen::Matrix4d m = p.world_from_body.Matrix();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) {
        std::fprintf(f.get(), (r == 2 && c == 3) ? "%.17g\n" : "%.17g ", m(r, c));
      }
    }
  }
  FinishWriting(std::move(f), path);
}

void WriteKittiTimes(const std::string& path, const Trajectory& trajectory) {
  File f = OpenForWriting(path);
  for (const StampedPose& p : trajectory) std::fprintf(f.get(), "%.9f\n", p.timestamp);
  FinishWriting(std::move(f), path);
}

void WriteEurocTrajectory(const std::string& path, const Trajectory& trajectory) {
  File f = OpenForWriting(path);
  std::fprintf(f.get(),
               "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],"
               "q_RS_y [],q_RS_z []\n");
  for (const StampedPose& p : trajectory) {
    const Eigen::Vector3d& t = p.world_from_body.translation();
    const Eigen::Quaterniond& q = p.world_from_body.rotation().quaternion();
    std::fprintf(f.get(), "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                 static_cast<long long>(std::llround(p.timestamp * 1e9)), t.x(), t.y(), t.z(),
                 q.w(), q.x(), q.y(), q.z());
  }
  FinishWriting(std::move(f), path);
}

void WriteTrajectory(const std::string& path, const Trajectory& trajectory,
                     TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kTum:
      return WriteTumTrajectory(path, trajectory);
    case TrajectoryFormat::kKitti:
      return WriteKittiTrajectory(path, trajectory);
    case TrajectoryFormat::kEuroc:
      return WriteEurocTrajectory(path, trajectory);
  }
  throw std::invalid_argument("format: unknown trajectory format");
}

}  // namespace cairn::io
