#include "cairn/backend/global_bundle_adjustment.h"

#include <chrono>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>

#include <ceres/ceres.h>

#include "cairn/factors/imu_factor.h"
#include "cairn/factors/pose_manifold.h"
#include "observation_factors.h"

namespace cairn::backend {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}
[[noreturn]] void Bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("GlobalBundleAdjustmentOptions." + field + " " + why);
}

struct State {
  std::array<double, 7> pose;
  std::array<double, 3> velocity;
  std::array<double, 6> bias;
};

}  // namespace

void GlobalBundleAdjustmentOptions::Check() const {
  solver.Check("GlobalBundleAdjustmentOptions.solver");
  solver.RequireLinearSolver("GlobalBundleAdjustmentOptions.solver",
                             {ceres::DENSE_SCHUR, ceres::SPARSE_SCHUR, ceres::ITERATIVE_SCHUR});
  if (!(chi2_mono > 0.0)) Bad("chi2_mono", "must be > 0");
  if (!(chi2_stereo > 0.0)) Bad("chi2_stereo", "must be > 0");
  if (!(chi2_depth > 0.0)) Bad("chi2_depth", "must be > 0");
  if (!gravity.allFinite()) Bad("gravity", "must be finite");
}

GlobalBundleAdjustmentSummary GlobalBundleAdjustment(const factors::CameraRig& rig, Map* map,
                                                     const GlobalBundleAdjustmentOptions& options) {
  options.Check();
  if (map == nullptr) throw std::invalid_argument("GlobalBundleAdjustment: map is null");
  const Clock::time_point start = Clock::now();
  GlobalBundleAdjustmentSummary summary;
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.enable_fast_removal = true;
  const std::unique_ptr<ceres::LossFunction> loss_owner =
      factors::MakeLossFunction(options.solver.loss, options.solver.loss_scale);
  ceres::LossFunction* loss = loss_owner.get();
  factors::SE3Manifold se3;
  ceres::Problem problem(problem_options);
  std::map<KeyframeId, State> states;
  std::map<LandmarkId, std::array<double, 3>> points;
  struct Visual {
    ceres::ResidualBlockId id;
    KeyframeId keyframe;
    int camera;
    LandmarkId landmark;
    int dof;
  };
  std::vector<Visual> visual;
  std::set<KeyframeId> fixed(options.fixed_keyframe_ids.begin(), options.fixed_keyframe_ids.end());
  {
    const auto lock = map->ReadLock();
    for (KeyframeId k : fixed) {
      if (!map->HasKeyframe(k)) {
        throw std::invalid_argument(
            "GlobalBundleAdjustmentOptions.fixed_keyframe_ids: unknown "
            "keyframe id " +
            std::to_string(k));
      }
    }
    const std::vector<KeyframeId> ids = map->KeyframeIds();
    if (ids.empty()) return summary;
    if (fixed.empty()) fixed.insert(ids.front());
    for (KeyframeId k : ids) {
      const Keyframe& kf = map->keyframe(k);
      for (const Observation& o : kf.observations) internal::CheckObservationCameras(rig, o);
      State& s = states[k];
      s.pose = kf.world_from_body;
      std::copy(kf.velocity.data(), kf.velocity.data() + 3, s.velocity.begin());
      std::copy(kf.bias.data(), kf.bias.data() + 6, s.bias.begin());
    }
    for (LandmarkId l : map->LandmarkIds()) {
      const Landmark& landmark = map->landmark(l);
      bool strong = false;
      for (const ObservationRef& r : landmark.observations) {
        const Observation* o = map->keyframe(r.keyframe_id).FindObservation(r.camera_index, l);
        strong = strong || o->IsStereo() || o->HasDepth();
      }
      if (landmark.observations.size() < 2 && !strong) continue;
      auto& x = points[l];
      std::copy(landmark.point_in_world.data(), landmark.point_in_world.data() + 3, x.begin());
      for (const ObservationRef& r : landmark.observations) {
        const Observation* o = map->keyframe(r.keyframe_id).FindObservation(r.camera_index, l);
        int dof = 0;
        auto cost = internal::MakeObservationCost(rig, *o, &dof);
        const auto id = problem.AddResidualBlock(cost.release(), loss,
                                                 states.at(r.keyframe_id).pose.data(), x.data());
        visual.push_back({id, r.keyframe_id, r.camera_index, l, dof});
      }
    }
    if (options.use_imu) {
      for (size_t i = 1; i < ids.size(); ++i) {
        const Keyframe& kf = map->keyframe(ids[i]);
        if (kf.preintegration == nullptr || kf.preintegration->num_samples() == 0) continue;
        State& a = states.at(ids[i - 1]);
        State& b = states.at(ids[i]);
        problem.AddResidualBlock(
            factors::MakeImuFactor(*kf.preintegration, options.gravity).release(), nullptr,
            a.pose.data(), a.velocity.data(), a.bias.data(), b.pose.data(), b.velocity.data(),
            b.bias.data());
      }
    }
  }
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (auto& [l, x] : points) ordering->AddElementToGroup(x.data(), 0);
  for (auto& [k, s] : states) {
    if (!problem.HasParameterBlock(s.pose.data())) continue;
    problem.SetManifold(s.pose.data(), &se3);
    ordering->AddElementToGroup(s.pose.data(), 1);
    for (double* x : {s.velocity.data(), s.bias.data()}) {
      if (problem.HasParameterBlock(x)) ordering->AddElementToGroup(x, 1);
    }
    if (fixed.count(k) > 0) {
      problem.SetParameterBlockConstant(s.pose.data());
    } else {
      ++summary.num_keyframes;
    }
  }
  summary.num_landmarks = static_cast<int>(points.size());
  summary.num_residuals = problem.NumResidualBlocks();
  summary.build_seconds = Seconds(start);
  if (problem.NumResidualBlocks() == 0) return summary;

  ceres::Solver::Options solver_options = factors::ToCeresSolverOptions(options.solver);
  solver_options.linear_solver_ordering = ordering;
  Clock::time_point t = Clock::now();
  ceres::Solver::Summary s;
  ceres::Solve(solver_options, &problem, &s);
  summary.iterations = static_cast<int>(s.iterations.size()) - 1;
  summary.initial_cost = s.initial_cost;
  summary.final_cost = s.final_cost;
  summary.converged = s.termination_type == ceres::CONVERGENCE;
  summary.ceres_report = s.BriefReport();
  summary.solve_seconds = Seconds(t);

  t = Clock::now();
  std::vector<const Visual*> outliers;
  if (options.reject_outliers) {
    std::map<LandmarkId, int> remaining;
    for (const Visual& v : visual) ++remaining[v.landmark];
    for (const Visual& v : visual) {
      const double* params[2] = {states.at(v.keyframe).pose.data(), points.at(v.landmark).data()};
      double r[4];
      const bool ok = problem.GetCostFunctionForResidualBlock(v.id)->Evaluate(params, r, nullptr);
      double chi2 = 0.0;
      for (int i = 0; i < v.dof; ++i) chi2 += r[i] * r[i];
      const double threshold = v.dof == 2   ? options.chi2_mono
                               : v.dof == 4 ? options.chi2_stereo
                                            : options.chi2_depth;
      if (!ok || !(chi2 <= threshold)) {
        problem.RemoveResidualBlock(v.id);
        outliers.push_back(&v);
        if (--remaining[v.landmark] == 0)
          problem.RemoveParameterBlock(points.at(v.landmark).data());
      }
    }
  }
  summary.outliers_removed = static_cast<int>(outliers.size());
  summary.outlier_seconds = Seconds(t);
  t = Clock::now();
  if (!outliers.empty() && problem.NumResidualBlocks() > 0) {
    auto resolve_ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (auto& [l, x] : points) {
      if (problem.HasParameterBlock(x.data())) resolve_ordering->AddElementToGroup(x.data(), 0);
    }
    for (auto& [k, st] : states) {
      for (double* x : {st.pose.data(), st.velocity.data(), st.bias.data()}) {
        if (problem.HasParameterBlock(x)) resolve_ordering->AddElementToGroup(x, 1);
      }
    }
    solver_options.linear_solver_ordering = resolve_ordering;
    ceres::Solver::Summary s2;
    ceres::Solve(solver_options, &problem, &s2);
    summary.iterations += static_cast<int>(s2.iterations.size()) - 1;
    summary.final_cost = s2.final_cost;
    summary.converged = s2.termination_type == ceres::CONVERGENCE;
    summary.ceres_report = s2.BriefReport();
  }
  summary.resolve_seconds = Seconds(t);

  const auto lock = map->WriteLock();
  for (const auto& [k, st] : states) {
    if (fixed.count(k) > 0 || !map->HasKeyframe(k) || !problem.HasParameterBlock(st.pose.data())) {
      continue;
    }
    map->SetKeyframePose(k, factors::SE3d::FromData(st.pose.data()));
    if (problem.HasParameterBlock(st.velocity.data())) {
      map->SetKeyframeVelocityAndBias(
          k, Eigen::Vector3d(st.velocity.data()),
          Eigen::Matrix<double, 6, 1>(
              Eigen::Map<const Eigen::Matrix<double, 6, 1>>(st.bias.data())));
    }
  }
  for (const auto& [l, x] : points) {
    if (map->HasLandmark(l) && problem.HasParameterBlock(x.data())) {
      map->SetLandmarkPoint(l, Eigen::Vector3d(x.data()));
    }
  }
  for (const Visual* v : outliers) {
    if (!map->HasKeyframe(v->keyframe) || !map->HasLandmark(v->landmark)) continue;
    if (map->keyframe(v->keyframe).FindObservation(v->camera, v->landmark) == nullptr) continue;
    map->RemoveObservation(v->keyframe, v->camera, v->landmark);
    if (map->landmark(v->landmark).observations.empty()) map->RemoveLandmark(v->landmark);
  }
  return summary;
}

}  // namespace cairn::backend
