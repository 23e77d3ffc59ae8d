#include "cairn/backend/bal_problem.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <ceres/rotation.h>

#include "cairn/core/check.h"
#include "cairn/factors/snavely_reprojection_factor.h"

namespace cairn::backend {
namespace {

// Whitespace-separated tokens from a stream, counting lines for messages.
class TokenReader {
 public:
  TokenReader(const std::string& path, std::istream* in) : path_(path), buf_(in->rdbuf()) {}

  [[noreturn]] void Fail(const std::string& what) const { FailAt(line_, what); }
  [[noreturn]] void FailAt(int line, const std::string& what) const {
    std::ostringstream msg;
    msg << path_ << ":" << line << ": " << what;
    throw BalError(msg.str());
  }

  // Reads the next token; false at end of file.
  bool Next() {
    token_.clear();
    int c = buf_->sgetc();
    while (c != EOF && std::isspace(c)) {
      if (c == '\n') ++line_;
      c = buf_->snextc();
    }
    if (c == EOF) return false;
    token_line_ = line_;
    while (c != EOF && !std::isspace(c)) {
      token_.push_back(static_cast<char>(c));
      c = buf_->snextc();
    }
    return true;
  }

  double Number(const std::string& field) {
    if (!Next()) Fail("unexpected end of file: missing " + field + " (truncated file?)");
    const char* begin = token_.c_str();
    char* end = nullptr;
    errno = 0;
    const double value = std::strtod(begin, &end);
    if (end == begin || *end != '\0') {
      FailAt(token_line_, "'" + token_ + "' is not a number (" + field + ")");
    }
    if (!std::isfinite(value))
      FailAt(token_line_, "non-finite value '" + token_ + "' for " + field);
    return value;
  }

  // A non-negative integer below `limit` (exclusive).
  int Index(const std::string& field, long long limit, const std::string& limit_name) {
    if (!Next()) Fail("unexpected end of file: missing " + field + " (truncated file?)");
    const char* begin = token_.c_str();
    char* end = nullptr;
    errno = 0;
    const long long value = std::strtoll(begin, &end, 10);
    if (end == begin || *end != '\0') {
      FailAt(token_line_, "'" + token_ + "' is not an integer (" + field + ")");
    }
    if (errno == ERANGE || value < 0 || value >= limit) {
      std::ostringstream msg;
      msg << field << " is " << token_ << ", out of range [0, " << limit << ")";
      if (!limit_name.empty()) msg << " (" << limit_name << ")";
      FailAt(token_line_, msg.str());
    }
    return static_cast<int>(value);
  }

  const std::string& token() const { return token_; }
  int token_line() const { return token_line_; }

 private:
  const std::string& path_;
  std::streambuf* buf_;
  std::string token_;
  int line_ = 1;
  int token_line_ = 1;
};

using core::Require;

double Median(std::vector<double> v) {
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  return v[mid];
}

}  // namespace

void BalProblem::Check() const {
  Require(cameras.size() % kBalCameraSize == 0, "cameras: size is not a multiple of 9");
  Require(points.size() % kBalPointSize == 0, "points: size is not a multiple of 3");
  for (size_t i = 0; i < cameras.size(); ++i) {
    Require(std::isfinite(cameras[i]), "cameras[" + std::to_string(i) + "] is not finite");
  }
  for (size_t i = 0; i < points.size(); ++i) {
    Require(std::isfinite(points[i]), "points[" + std::to_string(i) + "] is not finite");
  }
  for (size_t k = 0; k < observations.size(); ++k) {
    const BalObservation& o = observations[k];
    const std::string name = "observations[" + std::to_string(k) + "]";
    Require(o.camera >= 0 && o.camera < num_cameras(), name + ".camera out of range");
    Require(o.point >= 0 && o.point < num_points(), name + ".point out of range");
    Require(o.uv.allFinite(), name + ".uv is not finite");
  }
}

BalProblem ReadBal(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw BalError(path + ":0: is a directory, not a BAL file");
  }
  std::ifstream file(path);
  if (!file) throw BalError(path + ":0: cannot open BAL file");
  TokenReader in(path, &file);
  constexpr long long kMaxCount = std::numeric_limits<int>::max() / kBalCameraSize;
  const int num_cameras = in.Index("header: number of cameras", kMaxCount, "");
  const int num_points = in.Index("header: number of points", kMaxCount, "");
  const int num_observations = in.Index("header: number of observations", kMaxCount, "");
  if (num_cameras == 0 || num_points == 0) {
    in.FailAt(in.token_line(), "header: the problem has no cameras or no points");
  }
  BalProblem problem;
  // Reserve modestly: a corrupt header must not allocate gigabytes before the data runs out.
  constexpr int kMaxReserve = 1 << 22;
  problem.observations.reserve(std::min(num_observations, kMaxReserve));
  problem.cameras.reserve(std::min(kBalCameraSize * num_cameras, kMaxReserve));
  problem.points.reserve(std::min(kBalPointSize * num_points, kMaxReserve));
  for (int k = 0; k < num_observations; ++k) {
    BalObservation o;
    o.camera = in.Index("camera index of observation " + std::to_string(k), num_cameras,
                        "the header has " + std::to_string(num_cameras) + " cameras");
    o.point = in.Index("point index of observation " + std::to_string(k), num_points,
                       "the header has " + std::to_string(num_points) + " points");
    const double x = in.Number("x of observation " + std::to_string(k));
    const double y = in.Number("y of observation " + std::to_string(k));
    o.uv = Eigen::Vector2d(x, y);
    problem.observations.push_back(o);
  }
  static const char* const kCameraFields[kBalCameraSize] = {"w0", "w1", "w2", "t0", "t1",
                                                            "t2", "f",  "k1", "k2"};
  for (int i = 0; i < num_cameras; ++i) {
    for (const char* field : kCameraFields) {
      problem.cameras.push_back(in.Number(std::string(field) + " of camera " + std::to_string(i)));
    }
  }
  static const char* const kPointFields[kBalPointSize] = {"x", "y", "z"};
  for (int j = 0; j < num_points; ++j) {
    for (const char* field : kPointFields) {
      problem.points.push_back(in.Number(std::string(field) + " of point " + std::to_string(j)));
    }
  }
  if (in.Next()) {
    in.FailAt(in.token_line(), "unexpected extra value '" + in.token() +
                                   "' after the last point (counts in the header too small?)");
  }
  return problem;
}

void WriteBal(const std::string& path, const BalProblem& problem) {
  problem.Check();
  std::ofstream file(path);
  if (!file) throw BalError(path + ":0: cannot open BAL file for writing");
  file.precision(std::numeric_limits<double>::max_digits10);
  file << problem.num_cameras() << " " << problem.num_points() << " " << problem.num_observations()
       << "\n";
  for (const BalObservation& o : problem.observations) {
    file << o.camera << " " << o.point << " " << o.uv.x() << " " << o.uv.y() << "\n";
  }
  for (double v : problem.cameras) file << v << "\n";
  for (double v : problem.points) file << v << "\n";
  file.flush();
  if (!file) throw BalError(path + ":0: write failed");
}

double BalCost(const BalProblem& problem) {
  double cost = 0.0;
  for (const BalObservation& o : problem.observations) {
    const factors::SnavelyReprojectionCostFunction f(o.uv);
    const double* params[2] = {problem.camera(o.camera), problem.point(o.point)};
    double r[2];
    if (f.Evaluate(params, r, nullptr)) cost += 0.5 * (r[0] * r[0] + r[1] * r[1]);
  }
  return cost;
}

double NormalizeBal(BalProblem* problem) {
  const int num_points = problem->num_points();
  if (num_points == 0) return 1.0;
  Eigen::Vector3d median;
  std::vector<double> values(num_points);
  for (int axis = 0; axis < 3; ++axis) {
    for (int j = 0; j < num_points; ++j) values[j] = problem->point(j)[axis];
    median[axis] = Median(values);
  }
  for (int j = 0; j < num_points; ++j) {
    values[j] = (Eigen::Map<const Eigen::Vector3d>(problem->point(j)) - median).lpNorm<1>();
  }
  const double mad = Median(values);
  const double scale = mad > 0.0 ? 100.0 / mad : 1.0;
  for (int j = 0; j < num_points; ++j) {
    Eigen::Map<Eigen::Vector3d> X(problem->point(j));
    X = scale * (X - median);
  }
  // Camera centre c = -R^T t; new centre scale (c - median); new t = -R c'.
  for (int i = 0; i < problem->num_cameras(); ++i) {
    double* cam = problem->camera(i);
    const double minus_w[3] = {-cam[0], -cam[1], -cam[2]};
    double center[3];
    ceres::AngleAxisRotatePoint(minus_w, cam + 3, center);
    Eigen::Map<Eigen::Vector3d> c(center);
    c = scale * (-c - median);
    double rotated[3];
    ceres::AngleAxisRotatePoint(cam, center, rotated);
    for (int k = 0; k < 3; ++k) cam[3 + k] = -rotated[k];
  }
  return scale;
}

}  // namespace cairn::backend
