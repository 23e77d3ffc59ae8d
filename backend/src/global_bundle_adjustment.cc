#include "cairn/backend/global_bundle_adjustment.h"

#include <chrono>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <ceres/ceres.h>

#include "cairn/core/check.h"
#include "cairn/core/stopwatch.h"
#include "cairn/factors/imu_factor.h"
#include "cairn/factors/pose_manifold.h"
#include "observation_factors.h"

namespace cairn::backend {
namespace {

using Clock = core::SteadyClock;

struct State {
  std::array<double, 7> pose;
  std::array<double, 3> velocity;
  std::array<double, 6> bias;
};

}  // namespace

void GlobalBundleAdjustmentOptions::Check() const {
  const core::Checker check("GlobalBundleAdjustmentOptions");
  solver.Check("GlobalBundleAdjustmentOptions.solver");
  solver.RequireLinearSolver("GlobalBundleAdjustmentOptions.solver",
                             {ceres::DENSE_SCHUR, ceres::SPARSE_SCHUR, ceres::ITERATIVE_SCHUR});
  if (!(chi2_mono > 0.0)) check.Fail("chi2_mono must be > 0");
  if (!(chi2_stereo > 0.0)) check.Fail("chi2_stereo must be > 0");
  if (!(chi2_depth > 0.0)) check.Fail("chi2_depth must be > 0");
  if (!gravity.allFinite()) check.Fail("gravity must be finite");
}

namespace {

// Aborts the solve once should_stop() says so (GlobalBundleAdjustmentOptions::should_stop).
class StopCallback final : public ceres::IterationCallback {
 public:
  explicit StopCallback(const std::function<bool()>& should_stop) : should_stop_(should_stop) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return should_stop_ && should_stop_() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::function<bool()>& should_stop_;
};

// The whole-map problem and the steps of GlobalBundleAdjustment (header: build from a read-locked
// copy, solve, reject outliers, re-solve, write back).
class GlobalProblem {
 public:
  struct Visual {
    ceres::ResidualBlockId id;
    KeyframeId keyframe;
    int camera;
    LandmarkId landmark;
    int dof;
  };

  GlobalProblem(const factors::CameraRig& rig, const GlobalBundleAdjustmentOptions& options)
      : rig_(rig),
        options_(options),
        loss_owner_(factors::MakeLossFunction(options.solver.loss, options.solver.loss_scale)),
        problem_(internal::NonOwningProblemOptions()),
        fixed_(options.fixed_keyframe_ids.begin(), options.fixed_keyframe_ids.end()) {}

  // Copies the map's state and adds the residuals; false for an empty map.
  bool Build(const Map& map) {
    for (KeyframeId k : fixed_) {
      if (!map.HasKeyframe(k)) {
        throw std::invalid_argument(
            "GlobalBundleAdjustmentOptions.fixed_keyframe_ids: unknown "
            "keyframe id " +
            std::to_string(k));
      }
    }
    const std::vector<KeyframeId> ids = map.KeyframeIds();
    if (ids.empty()) return false;
    if (fixed_.empty()) fixed_.insert(ids.front());
    for (KeyframeId k : ids) {
      const Keyframe& kf = map.keyframe(k);
      for (const Observation& o : kf.observations) internal::CheckObservationCameras(rig_, o);
      State& s = states_[k];
      s.pose = kf.world_from_body;
      std::copy(kf.velocity.data(), kf.velocity.data() + 3, s.velocity.begin());
      std::copy(kf.bias.data(), kf.bias.data() + 6, s.bias.begin());
    }
    for (LandmarkId l : map.LandmarkIds()) AddLandmark(map, l);
    if (options_.use_imu) AddImuFactors(map, ids);
    return true;
  }

  // Manifolds, the Schur ordering (landmarks first) and the fixed keyframes.
  void SetBlocks(GlobalBundleAdjustmentSummary* summary) {
    ordering_ = std::make_shared<ceres::ParameterBlockOrdering>();
    for (auto& [l, x] : points_) ordering_->AddElementToGroup(x.data(), 0);
    for (auto& [k, s] : states_) {
      if (!problem_.HasParameterBlock(s.pose.data())) continue;
      problem_.SetManifold(s.pose.data(), &se3_);
      ordering_->AddElementToGroup(s.pose.data(), 1);
      for (double* x : {s.velocity.data(), s.bias.data()}) {
        if (problem_.HasParameterBlock(x)) ordering_->AddElementToGroup(x, 1);
      }
      if (fixed_.count(k) > 0) {
        problem_.SetParameterBlockConstant(s.pose.data());
      } else {
        ++summary->num_keyframes;
      }
    }
    summary->num_landmarks = static_cast<int>(points_.size());
    summary->num_residuals = problem_.NumResidualBlocks();
  }

  bool empty() const { return problem_.NumResidualBlocks() == 0; }

  // The first solve (with the build-time ordering) or the re-solve after outlier rejection (with
  // the remaining blocks).
  void Solve(bool first, GlobalBundleAdjustmentSummary* summary) {
    ceres::Solver::Options solver_options = factors::ToCeresSolverOptions(options_.solver);
    solver_options.linear_solver_ordering = first ? ordering_ : RemainingOrdering();
    StopCallback stop(options_.should_stop);
    if (options_.should_stop) solver_options.callbacks.push_back(&stop);
    ceres::Solver::Summary s;
    ceres::Solve(solver_options, &problem_, &s);
    if (s.termination_type == ceres::USER_FAILURE) summary->interrupted = true;
    if (first) {
      summary->iterations = static_cast<int>(s.iterations.size()) - 1;
      summary->initial_cost = s.initial_cost;
    } else {
      summary->iterations += static_cast<int>(s.iterations.size()) - 1;
    }
    summary->final_cost = s.final_cost;
    summary->converged = s.termination_type == ceres::CONVERGENCE;
    summary->ceres_report = s.BriefReport();
  }

  // Removes every visual residual over its chi-square threshold (or that cannot be evaluated),
  // and a landmark left without residuals.
  std::vector<const Visual*> RejectOutliers() {
    std::vector<const Visual*> outliers;
    std::map<LandmarkId, int> remaining;
    for (const Visual& v : visual_) ++remaining[v.landmark];
    for (const Visual& v : visual_) {
      const double* params[2] = {states_.at(v.keyframe).pose.data(), points_.at(v.landmark).data()};
      double r[4];
      const bool ok = problem_.GetCostFunctionForResidualBlock(v.id)->Evaluate(params, r, nullptr);
      double chi2 = 0.0;
      for (int i = 0; i < v.dof; ++i) chi2 += r[i] * r[i];
      const double threshold = v.dof == 2   ? options_.chi2_mono
                               : v.dof == 4 ? options_.chi2_stereo
                                            : options_.chi2_depth;
      if (ok && chi2 <= threshold) continue;
      problem_.RemoveResidualBlock(v.id);
      outliers.push_back(&v);
      if (--remaining[v.landmark] == 0)
        problem_.RemoveParameterBlock(points_.at(v.landmark).data());
    }
    return outliers;
  }

  // Under the map's write lock; skips what another writer removed meanwhile.
  void WriteBack(const std::vector<const Visual*>& outliers, Map* map) const {
    for (const auto& [k, st] : states_) {
      if (fixed_.count(k) > 0 || !map->HasKeyframe(k) ||
          !problem_.HasParameterBlock(st.pose.data())) {
        continue;
      }
      map->SetKeyframePose(k, factors::SE3d::FromData(st.pose.data()));
      if (problem_.HasParameterBlock(st.velocity.data())) {
        map->SetKeyframeVelocityAndBias(
            k, Eigen::Vector3d(st.velocity.data()),
            Eigen::Matrix<double, 6, 1>(
                Eigen::Map<const Eigen::Matrix<double, 6, 1>>(st.bias.data())));
      }
    }
    for (const auto& [l, x] : points_) {
      if (map->HasLandmark(l) && problem_.HasParameterBlock(x.data())) {
        map->SetLandmarkPoint(l, Eigen::Vector3d(x.data()));
      }
    }
    for (const Visual* v : outliers) {
      if (!map->HasKeyframe(v->keyframe) || !map->HasLandmark(v->landmark)) continue;
      if (map->keyframe(v->keyframe).FindObservation(v->camera, v->landmark) == nullptr) continue;
      map->RemoveObservation(v->keyframe, v->camera, v->landmark);
      if (map->landmark(v->landmark).observations.empty()) map->RemoveLandmark(v->landmark);
    }
  }

 private:
  // A landmark with >= 2 observations or a stereo/depth one, with all its visual residuals.
  void AddLandmark(const Map& map, LandmarkId l) {
    const Landmark& landmark = map.landmark(l);
    bool strong = false;
    for (const ObservationRef& r : landmark.observations) {
      const Observation* o = map.keyframe(r.keyframe_id).FindObservation(r.camera_index, l);
      strong = strong || o->IsStereo() || o->HasDepth();
    }
    if (landmark.observations.size() < 2 && !strong) return;
    auto& x = points_[l];
    std::copy(landmark.point_in_world.data(), landmark.point_in_world.data() + 3, x.begin());
    for (const ObservationRef& r : landmark.observations) {
      const Observation* o = map.keyframe(r.keyframe_id).FindObservation(r.camera_index, l);
      int dof = 0;
      auto cost = internal::MakeObservationCost(rig_, *o, &dof);
      const auto id = problem_.AddResidualBlock(cost.release(), loss_owner_.get(),
                                                states_.at(r.keyframe_id).pose.data(), x.data());
      visual_.push_back({id, r.keyframe_id, r.camera_index, l, dof});
    }
  }

  // IMU factors between consecutive keyframe ids.
  void AddImuFactors(const Map& map, const std::vector<KeyframeId>& ids) {
    for (size_t i = 1; i < ids.size(); ++i) {
      const Keyframe& kf = map.keyframe(ids[i]);
      if (kf.preintegration == nullptr || kf.preintegration->num_samples() == 0) continue;
      State& a = states_.at(ids[i - 1]);
      State& b = states_.at(ids[i]);
      problem_.AddResidualBlock(
          factors::MakeImuFactor(*kf.preintegration, options_.gravity).release(), nullptr,
          a.pose.data(), a.velocity.data(), a.bias.data(), b.pose.data(), b.velocity.data(),
          b.bias.data());
    }
  }

  // Landmarks first, then the keyframe blocks still in the problem.
  std::shared_ptr<ceres::ParameterBlockOrdering> RemainingOrdering() {
    auto resolve_ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (auto& [l, x] : points_) {
      if (problem_.HasParameterBlock(x.data())) resolve_ordering->AddElementToGroup(x.data(), 0);
    }
    for (auto& [k, st] : states_) {
      for (double* x : {st.pose.data(), st.velocity.data(), st.bias.data()}) {
        if (problem_.HasParameterBlock(x)) resolve_ordering->AddElementToGroup(x, 1);
      }
    }
    return resolve_ordering;
  }

  const factors::CameraRig& rig_;
  const GlobalBundleAdjustmentOptions& options_;
  const std::unique_ptr<ceres::LossFunction> loss_owner_;
  factors::SE3Manifold se3_;
  ceres::Problem problem_;
  std::map<KeyframeId, State> states_;
  std::map<LandmarkId, std::array<double, 3>> points_;
  std::vector<Visual> visual_;
  std::set<KeyframeId> fixed_;
  std::shared_ptr<ceres::ParameterBlockOrdering> ordering_;
};

}  // namespace

GlobalBundleAdjustmentSummary GlobalBundleAdjustment(const factors::CameraRig& rig, Map* map,
                                                     const GlobalBundleAdjustmentOptions& options) {
  options.Check();
  if (map == nullptr) throw std::invalid_argument("GlobalBundleAdjustment: map is null");
  const Clock::time_point start = Clock::now();
  GlobalBundleAdjustmentSummary summary;
  GlobalProblem problem(rig, options);
  {
    const auto lock = map->ReadLock();
    if (!problem.Build(*map)) return summary;
  }
  problem.SetBlocks(&summary);
  summary.build_seconds = core::SecondsSince(start);
  if (problem.empty()) return summary;

  Clock::time_point t = Clock::now();
  problem.Solve(/*first=*/true, &summary);
  summary.solve_seconds = core::SecondsSince(t);
  if (summary.interrupted) return summary;

  t = Clock::now();
  std::vector<const GlobalProblem::Visual*> outliers;
  if (options.reject_outliers) outliers = problem.RejectOutliers();
  summary.outliers_removed = static_cast<int>(outliers.size());
  summary.outlier_seconds = core::SecondsSince(t);
  t = Clock::now();
  if (!outliers.empty() && !problem.empty()) problem.Solve(/*first=*/false, &summary);
  summary.resolve_seconds = core::SecondsSince(t);
  if (summary.interrupted) return summary;

  const auto lock = map->WriteLock();
  problem.WriteBack(outliers, map);
  return summary;
}

}  // namespace cairn::backend
