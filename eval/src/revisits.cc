#include "cairn/eval/revisits.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "cairn/core/check.h"

namespace cairn::eval {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// The match of pose j: the nearest earlier pose that it revisits, or -1.
struct Match {
  int index = -1;
  double distance = 0.0;
  double angle_deg = 0.0;
};

Match FindMatch(const factors::Trajectory& poses, const std::vector<double>& path, int j,
                const RevisitOptions& options) {
  Match best;
  const factors::SE3d& pj = poses[j].world_from_body;
  const double max_squared = options.max_distance * options.max_distance;
  double best_squared = std::numeric_limits<double>::infinity();
  for (int i = 0; i < j; ++i) {
    if (poses[j].timestamp - poses[i].timestamp < options.min_time_gap) break;
    if (path[j] - path[i] < options.min_path_gap) break;
    const double squared =
        (poses[i].world_from_body.translation() - pj.translation()).squaredNorm();
    if (squared > max_squared || squared >= best_squared) continue;
    const double angle_deg =
        (poses[i].world_from_body.rotation().Inverse() * pj.rotation()).Log().norm() * kRadToDeg;
    if (angle_deg > options.max_angle_deg) continue;
    best_squared = squared;
    best = {i, std::sqrt(squared), angle_deg};
  }
  return best;
}

}  // namespace

void RevisitOptions::Check() const {
  const core::Checker check("RevisitOptions");
  core::RequirePositive("RevisitOptions", "max_distance", max_distance);
  check(max_angle_deg > 0.0 && max_angle_deg <= 180.0, "max_angle_deg must be in (0, 180], got ",
        max_angle_deg);
  check(std::isfinite(min_time_gap) && min_time_gap >= 0.0,
        "min_time_gap must be finite and >= 0, got ", min_time_gap);
  check(std::isfinite(min_path_gap) && min_path_gap >= 0.0,
        "min_path_gap must be finite and >= 0, got ", min_path_gap);
  check(std::isfinite(min_duration) && min_duration >= 0.0,
        "min_duration must be finite and >= 0, got ", min_duration);
}

std::vector<Revisit> FindRevisits(const factors::Trajectory& world_from_cam,
                                  const RevisitOptions& options) {
  options.Check();
  const int n = static_cast<int>(world_from_cam.size());
  std::vector<double> path(n, 0.0);
  for (int j = 1; j < n; ++j) {
    core::Require(world_from_cam[j].timestamp > world_from_cam[j - 1].timestamp,
                  "FindRevisits: pose ", j, " (t = ", world_from_cam[j].timestamp,
                  " s) is not later than the pose before it");
    path[j] = path[j - 1] + (world_from_cam[j].world_from_body.translation() -
                             world_from_cam[j - 1].world_from_body.translation())
                                .norm();
  }
  std::vector<Revisit> revisits;
  Revisit run;
  bool in_run = false;
  const auto close_run = [&] {
    if (in_run && run.duration() >= options.min_duration - 1e-9) revisits.push_back(run);
    in_run = false;
  };
  for (int j = 0; j < n; ++j) {
    const Match m = FindMatch(world_from_cam, path, j, options);
    if (m.index < 0) {
      close_run();
      continue;
    }
    const double t = world_from_cam[j].timestamp;
    const double earlier = world_from_cam[m.index].timestamp;
    if (!in_run) {
      run = Revisit{t, t, earlier, earlier, m.distance, m.angle_deg, 0};
      in_run = true;
    }
    run.end = t;
    run.earlier_start = std::min(run.earlier_start, earlier);
    run.earlier_end = std::max(run.earlier_end, earlier);
    run.min_distance = std::min(run.min_distance, m.distance);
    run.max_angle_deg = std::max(run.max_angle_deg, m.angle_deg);
    ++run.num_poses;
  }
  close_run();
  return revisits;
}

std::string RevisitsToCsv(const std::vector<Revisit>& revisits) {
  std::string csv =
      "#start [s],end [s],earlier start [s],earlier end [s],min distance [m],max angle [deg],"
      "poses\n";
  char line[256];
  for (const Revisit& r : revisits) {
    std::snprintf(line, sizeof(line), "%.9f,%.9f,%.9f,%.9f,%.4f,%.4f,%d\n", r.start, r.end,
                  r.earlier_start, r.earlier_end, r.min_distance, r.max_angle_deg, r.num_poses);
    csv += line;
  }
  return csv;
}

}  // namespace cairn::eval
