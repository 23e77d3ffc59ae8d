// Trajectory alignment: the similarity that maps the estimate's frame onto the reference's.
//
// All aligners return S = (s, R, t) with  p_ref ~= s R p_est + t  and apply it to a pose
// world_from_body of the estimate as  (R, t) * (R_wb, s t_wb) = (R R_wb, s R t_wb + t), which is
// evo's PoseTrajectory3D.scale(s) followed by .transform(SE3(R, t)).
//
// Umeyama (kSE3, kSim3): S. Umeyama, "Least-squares estimation of transformation parameters
// between two point patterns", IEEE TPAMI 13(4), 1991. With means mu_x (est), mu_y (ref),
//   Sigma = 1/n sum (y_i - mu_y)(x_i - mu_x)^T = U D V^T,   W = diag(1, 1, det(U) det(V) < 0 ? -1 :
//   1), R = U W V^T,   s = trace(D W) / sigma_x^2 (kSim3; 1 for kSE3),   t = mu_y - s R mu_x,
// with sigma_x^2 = 1/n sum |x_i - mu_x|^2. Same as evo's geometry.umeyama_alignment.
//
// Position + yaw (kPosYaw, 4 DoF: yaw about world z and translation; for visual-inertial
// estimates whose roll and pitch are observable through gravity), as rpg_trajectory_evaluation
// (Zhang and Scaramuzza, "A Tutorial on Quantitative Trajectory Evaluation for Visual(-Inertial)
// Odometry", IROS 2018) align_umeyama(known_scale=True, yaw_only=True): with the centred points
// C = sum (x_i - mu_x)(y_i - mu_y)^T, the yaw maximising sum (y_i - mu_y)^T Rz (x_i - mu_x) is
//   theta = atan2(C01 - C10, C00 + C11)   (rpg writes pi/2 - atan2(C00 + C11, C01 - C10): equal),
// R = Rz(theta), s = 1, t = mu_y - R mu_x. With num_poses == 1 the yaw comes from the first
// orientations instead (rpg align_positions_yaw_single): C = R_est0 R_ref0^T, theta as above,
// t = p_ref0 - R p_est0.
//
// kNone: the identity. align_origin (evo --align_origin): after the above, the estimate is also
// left-multiplied by ref_0 * est_0^-1 (its first pose then equals the reference's first pose).
//
// Degenerate input (ComputeAlignment throws std::invalid_argument rather than return an
// alignment that fits anything, and an error of 0): kSE3 and kSim3 need at least
// kMinUmeyamaPoses = 3 matched poses (fewer leave a rotation free); every type but kNone needs,
// on each side, positions that are not all identical (RMS distance from their mean above
// kIdenticalPositionTolerance * max(1, |mean|) metres), except kPosYaw from a single pose.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/se3.h"

namespace cairn::eval {

enum class AlignmentType { kNone, kSE3, kSim3, kPosYaw };

// The fewest matched poses of an SE(3) or Sim(3) alignment (see the header comment).
constexpr int kMinUmeyamaPoses = 3;
// Positions closer than this (relative, see the header comment) to their mean are "identical".
constexpr double kIdenticalPositionTolerance = 1e-9;

// "none", "se3", "sim3", "posyaw".
std::string ToString(AlignmentType type);
// Inverse of ToString; throws std::invalid_argument listing the known names.
AlignmentType AlignmentTypeFromString(const std::string& name);

// p_ref = scale * rotation * p_est + translation.
struct Similarity {
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  // (R, t) * (R_wb, s t_wb): the aligned pose world_from_body of an estimate pose.
  factors::SE3d Apply(const factors::SE3d& est_world_from_body) const;
  Eigen::Vector3d Apply(const Eigen::Vector3d& point_in_est) const;
};

struct AlignmentOptions {
  AlignmentType type = AlignmentType::kSE3;
  // Use only the first num_poses matched poses to estimate the alignment (evo --n_to_align);
  // -1: all.
  int num_poses = -1;
  // Also move the estimate's first pose onto the reference's first pose (evo --align_origin).
  bool align_origin = false;
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// Umeyama's least-squares similarity target ~= s R source + t (scale fixed to 1 unless
// with_scale). source and target are 3xN with the same N >= 1; throws std::invalid_argument
// otherwise, and when with_scale and the source or the target points all coincide.
Similarity UmeyamaAlignment(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                            bool with_scale);

// The best yaw-and-translation fit target ~= Rz(theta) source + t (see above).
Similarity PositionYawAlignment(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target);

// The alignment of `est` onto `ref` (matched pose by pose: equal sizes >= 1, else
// std::invalid_argument), including the align_origin step. Throws std::invalid_argument for
// degenerate input (see the header comment), naming the side and the count.
Similarity ComputeAlignment(const std::vector<factors::SE3d>& ref,
                            const std::vector<factors::SE3d>& est, const AlignmentOptions& options);

// S applied to every pose.
std::vector<factors::SE3d> ApplyAlignment(const Similarity& S,
                                          const std::vector<factors::SE3d>& est);

}  // namespace cairn::eval
