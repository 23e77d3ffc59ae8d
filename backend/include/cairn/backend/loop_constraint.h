// LoopConstraint: a verified loop between two keyframes of the Map (cairn::map, header-only), the
// measurement the loop closer hands to the loop correction (loop_correction.h).
#pragma once

#include <Eigen/Core>

#include "cairn/backend/map.h"
#include "cairn/factors/sim3.h"

namespace cairn::backend {

struct LoopConstraint {
  KeyframeId query = -1;  // the newer keyframe
  KeyframeId match = -1;  // the older keyframe it was recognised in
  // The query body frame in the match body frame, p_match = s R p_query + t (body frames);
  // scale 1 for metric maps.
  factors::Sim3d match_S_query;
  // On the residual [t; Log(R); log s] of factors::RelativeSim3 (metric maps use the top-left
  // 6x6 block). Identity by default (ORB-SLAM weighs every essential-graph edge alike).
  Eigen::Matrix<double, 7, 7> information = Eigen::Matrix<double, 7, 7>::Identity();
};

}  // namespace cairn::backend
