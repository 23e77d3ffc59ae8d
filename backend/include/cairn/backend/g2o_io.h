// Reading and writing g2o pose-graph files, 3D (SE(3)) and 2D (SE(2)).
//
// VERTEX_SE3:QUAT id x y z qx qy qz qw
// EDGE_SE3:QUAT from to x y z qx qy qz qw I11 I12 .. I16 I22 .. I66   (upper triangle, row-major)
// VERTEX_SE2 id x y theta
// EDGE_SE2 from to dx dy dtheta I11 I12 I13 I22 I23 I33              (upper triangle, row-major)
// FIX id [id ...]                                                     (vertices held fixed)
// g2o's EdgeSE3 error is [t; qvec] with qvec the vector part of the error quaternion (~ phi / 2).
// PoseGraph stores the information on [t; phi], so reading maps I -> D I D with
// D = diag(1, 1, 1, 1/2, 1/2, 1/2) and writing maps it back; a round trip is exact. EdgeSE2's
// error is [t; theta] itself (pose_graph_2d.h): its matrix is stored as read. FIX lines fill
// PoseGraph2d::fixed (2D) and are checked but not kept in 3D; PARAMS_* lines are ignored. One
// file holds one kind of graph: 2D and 3D tags together are an error.
//
// Information repair (G2oReadOptions::information_repair). Some real graphs (e.g. SE-Sync's
// cubicle.g2o) hold information matrices that are indefinite although their translation and
// rotation diagonal blocks are positive definite: the cross blocks make them so. By default
// (kNone) such a file is an error naming its first bad line and the count. A repair policy
// replaces each matrix that is not positive definite (as written in the file) and only those:
//  - kDropCrossBlocks ("drop-cross"): zero the translation-rotation cross blocks. SE-Sync's
//    isotropic weights (they read the diagonal blocks only) and so its objective are unchanged.
//  - kIsotropic ("isotropic"): SE-Sync's weights as the matrix: diag(tau I, w I) with
//    tau = d / tr(I_tt^-1) and, in 3D, w = 3 / tr(I_rr^-1) (on the file's rotation block); in 2D
//    w = I_33. Unchanged SE-Sync objective as well; the full-information (geodesic) cost becomes
//    SE-Sync's, edge by edge.
//  - kNearestPositiveDefinite ("nearest-pd"): the symmetric eigen-decomposition I = V L V^T with
//    eigenvalues clipped from below to min_eigenvalue_ratio * max(L): the nearest matrix (in
//    Frobenius norm) whose eigenvalues are at least that floor. It keeps the cross blocks' part
//    that is consistent; it changes the diagonal blocks and so SE-Sync's weights slightly.
// drop-cross and isotropic need positive definite diagonal blocks (an error naming the line
// otherwise); nearest-pd needs a positive largest eigenvalue.
#pragma once

#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "cairn/backend/pose_graph.h"
#include "cairn/backend/pose_graph_2d.h"

namespace cairn::backend {

// Thrown for unreadable files and malformed lines; the message is "<file>:<line>: <what>".
class G2oError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class InformationRepair { kNone, kDropCrossBlocks, kIsotropic, kNearestPositiveDefinite };
const char* ToString(InformationRepair repair);  // "none", "drop-cross", "isotropic", "nearest-pd"
// Throws std::invalid_argument listing the known names.
InformationRepair InformationRepairFromString(const std::string& name);

struct G2oReadOptions {
  // What to do with an information matrix that is not positive definite (see above).
  InformationRepair information_repair = InformationRepair::kNone;
  // kNearestPositiveDefinite: smallest eigenvalue kept, relative to the largest; in (0, 1).
  double min_eigenvalue_ratio = 1e-6;
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

struct G2oGraph {
  int dimension = 3;     // 2: VERTEX_SE2 / EDGE_SE2 file, 3: VERTEX_SE3:QUAT / EDGE_SE3:QUAT
  PoseGraph graph_3d;    // dimension 3
  PoseGraph2d graph_2d;  // dimension 2
  int not_positive_definite = 0;  // edges whose information as read is not positive definite
  int repaired = 0;               // edges whose information the repair policy replaced
  InformationRepair repair = InformationRepair::kNone;  // the policy applied
  int num_edges() const;
};

// Reads a 2D or 3D file (the first VERTEX/EDGE tag decides). Throws G2oError on malformed lines,
// mixed 2D/3D tags, edges or FIX lines naming vertices without a VERTEX line (when the file has
// vertices), and information matrices that are not positive definite unless the repair policy
// handles them.
G2oGraph ReadG2oGraph(const std::string& path, const G2oReadOptions& options = {});

// 3D only, without the positive-definiteness check (PoseGraph::Check makes it): 2D tags are an
// error naming the line.
PoseGraph ReadG2o(const std::string& path);

// Writes vertices (sorted by id) and edges with full precision (2D: also one FIX line per fixed
// vertex). Throws G2oError when the file cannot be written.
void WriteG2o(const std::string& path, const PoseGraph& graph);
void WriteG2o(const std::string& path, const PoseGraph2d& graph);

// The repairs on one matrix as written in a g2o file (6x6 on [t; qvec], 3x3 on [t; theta]); the
// matrix is returned unchanged when it is positive definite. Throws std::invalid_argument when
// the policy cannot repair it (see above) or is kNone and the matrix is not positive definite.
Eigen::Matrix<double, 6, 6> RepairInformation(const Eigen::Matrix<double, 6, 6>& information,
                                              const G2oReadOptions& options);
Eigen::Matrix3d RepairInformation(const Eigen::Matrix3d& information,
                                  const G2oReadOptions& options);
bool IsPositiveDefinite(const Eigen::MatrixXd& information);

}  // namespace cairn::backend
