// Internal: the state of backend::Smoother and the named steps of InsertKeyframe (smoother.h
// describes each step; smoother.cc builds and solves, smoother_leave.cc writes back and
// marginalises).
#pragma once

#include <array>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include <ceres/ceres.h>

#include "cairn/backend/marginalization.h"
#include "cairn/backend/smoother.h"
#include "cairn/factors/pose_manifold.h"

namespace cairn::backend {

// A marginalisation prior and the Smoother state blocks it constrains.
struct SmootherPrior {
  factors::MarginalizationPrior prior;
  std::vector<std::pair<KeyframeId, int>> blocks;  // (keyframe, 0 pose | 1 velocity | 2 bias)
};

// The per-update optimisation problem and its parameter storage.
struct WindowProblem {
  struct KeyframeBlocks {
    std::array<double, 7> pose;
    std::array<double, 3> velocity;
    std::array<double, 6> bias;
    bool optimized = false;  // in the window (else fixed)
  };
  struct VisualResidual {
    ceres::ResidualBlockId id;
    KeyframeId keyframe;
    int camera;
    LandmarkId landmark;
    int dof;
    bool removed = false;
  };

  WindowProblem(const ceres::Problem::Options& options, std::unique_ptr<ceres::LossFunction> l)
      : loss(std::move(l)), problem(options) {}

  double* Block(KeyframeId k, int kind) {
    KeyframeBlocks& b = keyframes.at(k);
    return kind == 0 ? b.pose.data() : kind == 1 ? b.velocity.data() : b.bias.data();
  }
  double* Point(LandmarkId l) { return landmarks.at(l).data(); }

  std::unique_ptr<ceres::LossFunction> loss;  // of the visual residuals (not owned by problem)
  ceres::Problem problem;
  std::map<KeyframeId, KeyframeBlocks> keyframes;
  std::map<LandmarkId, std::array<double, 3>> landmarks;
  std::vector<VisualResidual> visual;
  std::vector<std::pair<ceres::ResidualBlockId, std::pair<KeyframeId, KeyframeId>>> imu;
  std::vector<std::pair<ceres::ResidualBlockId, size_t>> priors;  // index into Impl::priors
  // SmootherOptions::estimate_gravity: the tilt of the gravity direction (in the problem when an
  // IMU factor is).
  std::array<double, 2> gravity_tilt = {0.0, 0.0};
  bool has_gravity_tilt = false;
};

class Smoother::Impl {
 public:
  Impl(SmootherOptions options, factors::CameraRig rig);

  SmootherSummary InsertKeyframe(Keyframe keyframe, std::vector<Landmark> new_landmarks);

  SmootherOptions options;
  factors::CameraRig rig;
  Map map;
  std::deque<KeyframeId> window;
  std::vector<SmootherPrior> priors;
  bool imu_factors = true;  // SetImuFactors

 private:
  bool Marginalizing() const { return options.leave_policy == LeavePolicy::kMarginalize; }
  // kMarginalize with kCondition: leaving keyframes keep their tracked observations.
  bool Conditioning() const {
    return Marginalizing() && options.tracked_landmarks == TrackedLandmarkPolicy::kCondition;
  }

  // Step 1 (smoother.cc): input checks, then the landmarks and the keyframe into the Map.
  void CheckInput(const Keyframe& keyframe) const;
  void AddToMap(Keyframe keyframe, std::vector<Landmark> new_landmarks);
  void RecordInsertion(KeyframeId id);
  // Build (under the Map's read lock): the keyframes to optimise, their active landmarks and
  // observations, the IMU factors.
  void BuildFromMap(KeyframeId new_id, WindowProblem* p);
  std::set<KeyframeId> SelectOptimizedKeyframes(KeyframeId new_id) const;
  void AddKeyframeBlocks(KeyframeId k, bool optimized, WindowProblem* p) const;
  bool IsActive(LandmarkId l, KeyframeId k) const;
  std::vector<const Observation*> SelectObservations(const std::set<KeyframeId>& optimized,
                                                     WindowProblem* p) const;
  std::optional<std::set<KeyframeId>> SelectFixedKeyframes(
      const std::set<KeyframeId>& optimized, const std::set<LandmarkId>& candidates) const;
  void AddVisualResiduals(const std::vector<const Observation*>& observations,
                          WindowProblem* p) const;
  void AddImuResiduals(const std::set<KeyframeId>& optimized, WindowProblem* p) const;
  void AddPriors(WindowProblem* p) const;
  // Manifolds, fixed keyframes and the gauge; fills the problem sizes of *summary.
  void FixGauge(WindowProblem* p, SmootherSummary* summary);

  // Steps 2-4 (smoother.cc).
  void Solve(int max_iterations, bool first, WindowProblem* p, SmootherSummary* summary) const;
  std::vector<WindowProblem::VisualResidual*> RejectOutliers(WindowProblem* p) const;

  // Steps 5-6 (smoother_leave.cc).
  void WriteBack(const std::vector<WindowProblem::VisualResidual*>& outliers, WindowProblem* p);
  // Re-integrates the preintegrations whose start keyframe's bias moved (write lock held).
  void ReintegrateMovedBiases(const WindowProblem& p);
  void LeaveWindow(WindowProblem* p, SmootherSummary* summary);
  void Marginalize(KeyframeId leaving, WindowProblem* p, SmootherSummary* summary);
  std::set<LandmarkId> LandmarksToMarginalize(KeyframeId leaving, const WindowProblem& p) const;
  std::set<size_t> PriorsTouching(KeyframeId leaving, const WindowProblem& p) const;
  void ReplacePriors(const std::set<size_t>& used, bool has_prior, MarginalizationResult result,
                     const WindowProblem& p);

  factors::SE3Manifold se3_manifold_;
  std::map<KeyframeId, KeyframeId> previous_keyframe_;  // insertion order, for IMU factors
  KeyframeId last_inserted_ = -1;
  // kMarginalize: observations of a landmark by keyframes with id <= this were marginalised.
  std::map<LandmarkId, KeyframeId> consumed_until_;
};

}  // namespace cairn::backend
