// True revisits of a ground-truth trajectory: the intervals in which the camera is back at a
// place it was at before, with about the same viewing direction. What a loop detector should
// find ("every true revisit is detected") and cannot find where there is none.
//
// Definition. Camera poses P_j = world_from_cam at increasing times t_j (positions p_j, rotations
// R_j), and the path length s_j travelled from the first pose. Pose j revisits an earlier pose i
// when
//   |p_j - p_i| <= max_distance,            angle(R_i^T R_j) <= max_angle_deg,
//   t_j - t_i >= min_time_gap,              s_j - s_i >= min_path_gap;
// the two gaps keep the camera's own recent past out (a camera that stands still or turns on the
// spot is not back anywhere). A pose is revisiting when it revisits some earlier pose; its match
// is the earlier pose nearest to it (the earliest of equals). A revisit is a maximal run of
// consecutive revisiting poses whose times span >= min_duration seconds.
//
// Cost: O(n^2) distance tests for n poses (pass camera-rate poses, not IMU-rate ones: 3000 poses
// take a few milliseconds).
#pragma once

#include <string>
#include <vector>

#include "cairn/factors/trajectory.h"

namespace cairn::eval {

struct RevisitOptions {
  double max_distance = 1.0;    // [m], > 0.
  double max_angle_deg = 30.0;  // [deg], in (0, 180].
  double min_time_gap = 10.0;   // [s], >= 0.
  double min_path_gap = 5.0;    // [m], >= 0.
  double min_duration = 1.0;    // [s], >= 0.
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

struct Revisit {
  double start = 0.0;          // Time of the run's first pose [s].
  double end = 0.0;            // Time of its last pose [s].
  double earlier_start = 0.0;  // Earliest time of the matches of the run's poses [s].
  double earlier_end = 0.0;    // Latest time of those matches [s].
  double min_distance = 0.0;   // Smallest |p_j - p_match| over the run [m].
  double max_angle_deg = 0.0;  // Largest angle between a pose and its match over the run [deg].
  int num_poses = 0;           // Poses in the run.
  double duration() const { return end - start; }
};

// The revisits of `world_from_cam` (times strictly increasing, else std::invalid_argument naming
// the pose), in time order.
std::vector<Revisit> FindRevisits(const factors::Trajectory& world_from_cam,
                                  const RevisitOptions& options = RevisitOptions());

// CSV text: the header line
//   "#start [s],end [s],earlier start [s],earlier end [s],min distance [m],max angle [deg],poses"
// then one line per revisit (times with 9 decimals, distances and angles with 4).
std::string RevisitsToCsv(const std::vector<Revisit>& revisits);

}  // namespace cairn::eval
