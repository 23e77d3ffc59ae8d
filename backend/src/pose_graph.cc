#include "cairn/backend/pose_graph.h"

#include <algorithm>
#include <set>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace cairn::backend {

std::vector<int> PoseGraph::VertexIds() const {
  std::set<int> ids;
  for (const auto& [id, pose] : poses) ids.insert(id);
  for (const PoseGraphEdge& e : edges) {
    ids.insert(e.from);
    ids.insert(e.to);
  }
  return {ids.begin(), ids.end()};
}

void PoseGraph::Check() const {
  for (size_t k = 0; k < edges.size(); ++k) {
    const PoseGraphEdge& e = edges[k];
    std::ostringstream where;
    where << "pose graph edge " << k << " (" << e.from << " -> " << e.to << "): ";
    if (e.from == e.to) throw std::invalid_argument(where.str() + "self-loop");
    if (!e.information.allFinite()) {
      throw std::invalid_argument(where.str() + "information matrix is not finite");
    }
    if ((e.information - e.information.transpose()).cwiseAbs().maxCoeff() >
        1e-9 * std::max(1.0, e.information.cwiseAbs().maxCoeff())) {
      throw std::invalid_argument(where.str() + "information matrix is not symmetric");
    }
    if (Eigen::LLT<Matrix6d>(e.information).info() != Eigen::Success) {
      throw std::invalid_argument(where.str() + "information matrix is not positive definite");
    }
    if (!poses.empty() && (poses.count(e.from) == 0 || poses.count(e.to) == 0)) {
      throw std::invalid_argument(where.str() + "refers to a vertex without a pose");
    }
  }
}

}  // namespace cairn::backend
