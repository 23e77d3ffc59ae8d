// Marginalisation of parameter blocks out of a Ceres problem into a linear prior (Schur
// complement), the building block of backend::Smoother's kMarginalize policy.
//
// Given residual blocks {r_i} of a ceres::Problem (the factors that touch the variables to be
// marginalised), evaluated at the CURRENT parameter values x0 (the linearisation point):
//   cost ~= 1/2 |r + J dx|^2,   H = J^T J,  b = J^T r   (tangent space of each block's manifold),
// the blocks to marginalise, x_m, are removed with the Schur complement
//   H* = H_kk - H_km H_mm^+ H_mk,   b* = b_k - H_km H_mm^+ b_m,
// and factors::MarginalizationPrior::FromInformation turns (H*, b*) into the prior
// r = J* delta(x) + r0 on the kept blocks x_k (the other non-constant blocks of those residuals),
// with delta the tangent offset from x0 (first-estimate Jacobians: J* and r0 never change;
// marginalization_prior_factor.h). Constant blocks are neither marginalised nor kept (their
// columns are dropped: they are known).
//
// Structure: `eliminate_first` blocks (landmarks) must each appear in residuals with no other
// eliminate_first block; they are eliminated block by block (3x3 pseudo-inverses, in the order of
// eliminate_first, never by address: the prior is the same bits in every process) into a dense
// system over the remaining blocks, and the other marginalised blocks (poses, velocities, biases)
// are then removed with factors::SchurComplement. Cost: O(#residuals) plus a dense Schur complement
// over the remaining blocks, instead of a dense factorisation over every landmark.
//
// Robust losses: each residual is scaled by sqrt(rho'(|r|^2)) (the first-order part of Triggs'
// correction), so a down-weighted outlier contributes down-weighted information.
//
// Block kinds: a block with a manifold of ambient size 7 and tangent size 6 is an SE(3) pose
// (SE3Manifold), one of 8/7 a Sim(3) pose, one without a manifold is Euclidean; other manifolds
// throw std::invalid_argument.
#pragma once

#include <vector>

#include <ceres/problem.h>

#include "cairn/factors/marginalization_prior_factor.h"

namespace cairn::backend {

struct MarginalizationResult {
  // The prior over kept_blocks (same order as prior.blocks). Empty kept_blocks: nothing kept.
  factors::MarginalizationPrior prior;
  std::vector<double*> kept_blocks;
};

// Linearises `residual_blocks` of `problem` at the current values and marginalises
// `eliminate_first` and `marginalize` (disjoint; every block must be a parameter block of
// `problem`). Returns false when no kept block remains or the marginalised system carries no
// information on them (then *result is untouched). Throws std::invalid_argument for malformed
// input (unknown blocks, an eliminate_first block sharing a residual with another one) or when a
// residual cannot be evaluated.
bool LinearizeAndMarginalize(ceres::Problem* problem,
                             const std::vector<ceres::ResidualBlockId>& residual_blocks,
                             const std::vector<double*>& eliminate_first,
                             const std::vector<double*>& marginalize, MarginalizationResult* result,
                             const factors::MarginalizationOptions& options = {});

}  // namespace cairn::backend
