// Bundle Adjustment in the Large (BAL) problems: reading, writing, evaluating, normalising.
//
// File format (Agarwal, Snavely, Seitz, Szeliski, ECCV 2010; grail.cs.washington.edu/projects/bal):
//   <num_cameras> <num_points> <num_observations>
//   <camera_index> <point_index> <x> <y>          x num_observations (pixels, centred, y up)
//   <camera parameter>                             x 9 * num_cameras  [w (3), t (3), f, k1, k2]
//   <point coordinate>                             x 3 * num_points   [X, Y, Z]
// Values are whitespace-separated; line breaks are not significant (the reader only counts them
// for messages). The camera model is factors::SnavelyReprojectionError
// (snavely_reprojection_factor.h): P = R(w) X + t, p = -P.xy / P.z, pixel = f (1 + k1|p|^2 +
// k2|p|^4) p; cameras are cam_from_world, w angle-axis.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace cairn::backend {

// Thrown for unreadable files and malformed content; the message is "<file>:<line>: <what>".
class BalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kBalCameraSize = 9;  // [w (3), t (3), f, k1, k2]
inline constexpr int kBalPointSize = 3;

struct BalObservation {
  int camera = 0;                                // index into the cameras
  int point = 0;                                 // index into the points
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  // pixels
};

struct BalProblem {
  std::vector<double> cameras;  // kBalCameraSize per camera, contiguous (Ceres parameter blocks)
  std::vector<double> points;   // kBalPointSize per point, contiguous
  std::vector<BalObservation> observations;

  int num_cameras() const { return static_cast<int>(cameras.size()) / kBalCameraSize; }
  int num_points() const { return static_cast<int>(points.size()) / kBalPointSize; }
  int num_observations() const { return static_cast<int>(observations.size()); }
  double* camera(int i) { return cameras.data() + kBalCameraSize * i; }
  const double* camera(int i) const { return cameras.data() + kBalCameraSize * i; }
  double* point(int j) { return points.data() + kBalPointSize * j; }
  const double* point(int j) const { return points.data() + kBalPointSize * j; }

  // Throws std::invalid_argument naming the bad field: sizes not multiples of the block sizes,
  // observation indices out of range, non-finite values.
  void Check() const;
};

// Streams `path`. Throws BalError "<file>:<line>: <what>" on a bad header, non-integer or
// out-of-range counts and indices, malformed or non-finite numbers, a truncated file or extra
// values after the points.
BalProblem ReadBal(const std::string& path);

// Writes `problem` in the BAL format with round-trip precision (max_digits10). Throws BalError
// when the file cannot be written, std::invalid_argument when problem.Check() fails.
void WriteBal(const std::string& path, const BalProblem& problem);

// Ceres' cost 1/2 sum |r|^2 of the unwhitened Snavely residuals (pixels^2), no robust loss.
// Observations whose residual cannot be evaluated (|P.z| ~ 0) are skipped.
double BalCost(const BalProblem& problem);

// Normalisation as in Ceres' examples/bal_problem.cc: translates the points so that their
// per-axis median is at the origin and scales the scene so that the median absolute deviation
// of the points from it is 100; cameras follow (their centres are transformed alike), so the
// reprojection errors are unchanged. Returns the scale applied.
double NormalizeBal(BalProblem* problem);

}  // namespace cairn::backend
