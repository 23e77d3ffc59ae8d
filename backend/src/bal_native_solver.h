// Internal: Cairn's own Levenberg-Marquardt with a dense Schur complement for BAL problems
// (see bundle_adjuster.h, BundleAdjusterEngine::kNative).
#pragma once

#include "cairn/backend/bundle_adjuster.h"

namespace cairn::backend::internal {

// Whether SolveBalNative supports `options` (DENSE_SCHUR, Levenberg-Marquardt, trivial loss,
// analytic Jacobians).
bool NativeSolverSupports(const BundleAdjusterOptions& options);

BundleAdjusterSummary SolveBalNative(BalProblem* problem, const BundleAdjusterOptions& options);

}  // namespace cairn::backend::internal
