#include "cairn/backend/smoother.h"

#include <algorithm>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>

#include <ceres/normal_prior.h>

#include "cairn/core/check.h"
#include "cairn/core/enum_names.h"
#include "cairn/core/stopwatch.h"
#include "cairn/factors/imu_factor.h"
#include "cairn/factors/imu_gravity_factor.h"
#include "observation_factors.h"
#include "smoother_impl.h"

namespace cairn::backend {
namespace {

using Clock = core::SteadyClock;

}  // namespace

constexpr core::EnumNames<LeavePolicy, 2> kLeavePolicyNames(
    "leave policy", {{{LeavePolicy::kFix, "fix"}, {LeavePolicy::kMarginalize, "marginalize"}}});

const char* ToString(LeavePolicy policy) { return kLeavePolicyNames.ToString(policy); }
LeavePolicy LeavePolicyFromString(const std::string& name) {
  return kLeavePolicyNames.FromString(name);
}

constexpr core::EnumNames<TrackedLandmarkPolicy, 3> kTrackedLandmarkPolicyNames(
    "tracked landmark policy", {{{TrackedLandmarkPolicy::kCondition, "condition"},
                                 {TrackedLandmarkPolicy::kMarginalize, "marginalize"},
                                 {TrackedLandmarkPolicy::kDrop, "drop"}}});

const char* ToString(TrackedLandmarkPolicy policy) {
  return kTrackedLandmarkPolicyNames.ToString(policy);
}
TrackedLandmarkPolicy TrackedLandmarkPolicyFromString(const std::string& name) {
  return kTrackedLandmarkPolicyNames.FromString(name);
}

void SmootherOptions::Check() const {
  const core::Checker check("SmootherOptions");
  if (window_size < 2) check.Fail("window_size must be >= 2");
  if (num_covisible_keyframes < 0) check.Fail("num_covisible_keyframes must be >= 0");
  if (max_fixed_keyframes < 0) check.Fail("max_fixed_keyframes must be >= 0");
  if (num_covisible_keyframes > 0 && leave_policy == LeavePolicy::kMarginalize) {
    check.Fail("num_covisible_keyframes must be 0 with leave_policy kMarginalize");
  }
  if (min_covisibility_weight < 1) check.Fail("min_covisibility_weight must be >= 1");
  if (leave_policy != LeavePolicy::kFix && leave_policy != LeavePolicy::kMarginalize) {
    check.Fail("leave_policy is not a LeavePolicy value");
  }
  if (tracked_landmarks != TrackedLandmarkPolicy::kCondition &&
      tracked_landmarks != TrackedLandmarkPolicy::kMarginalize &&
      tracked_landmarks != TrackedLandmarkPolicy::kDrop) {
    check.Fail("tracked_landmarks is not a TrackedLandmarkPolicy value");
  }
  solver.Check("SmootherOptions.solver");
  solver.RequireLinearSolver("SmootherOptions.solver", {ceres::DENSE_SCHUR, ceres::SPARSE_SCHUR});
  if (!(chi2_mono > 0.0)) check.Fail("chi2_mono must be > 0");
  if (!(chi2_stereo > 0.0)) check.Fail("chi2_stereo must be > 0");
  if (!(chi2_depth > 0.0)) check.Fail("chi2_depth must be > 0");
  if (max_resolve_iterations < 1) check.Fail("max_resolve_iterations must be >= 1");
  if (!gravity.allFinite()) check.Fail("gravity must be finite");
  if (!(gravity_tilt_prior_sigma > 0.0)) check.Fail("gravity_tilt_prior_sigma must be > 0");
  if (estimate_gravity && leave_policy != LeavePolicy::kFix) {
    check.Fail("estimate_gravity needs leave_policy fix (the tilt is in no marginalisation prior)");
  }
  marginalization.Check();
}

// ---- The facade ----

Smoother::Smoother(SmootherOptions options, factors::CameraRig rig)
    : impl_(std::make_unique<Impl>(std::move(options), std::move(rig))) {}
Smoother::~Smoother() = default;

SmootherSummary Smoother::InsertKeyframe(Keyframe keyframe, std::vector<Landmark> new_landmarks) {
  return impl_->InsertKeyframe(std::move(keyframe), std::move(new_landmarks));
}
const Map& Smoother::map() const { return impl_->map; }
Map* Smoother::mutable_map() { return &impl_->map; }
const SmootherOptions& Smoother::options() const { return impl_->options; }
const factors::CameraRig& Smoother::rig() const { return impl_->rig; }
std::vector<KeyframeId> Smoother::Window() const {
  return {impl_->window.begin(), impl_->window.end()};
}
int Smoother::num_priors() const { return static_cast<int>(impl_->priors.size()); }
void Smoother::ResetMarginalization() { impl_->priors.clear(); }
void Smoother::SetImuFactors(bool enabled, const Eigen::Vector3d& gravity) {
  if (!gravity.allFinite())
    throw std::invalid_argument("Smoother::SetImuFactors: gravity not finite");
  impl_->imu_factors = enabled;
  impl_->options.gravity = gravity;
}
bool Smoother::imu_factors_enabled() const { return impl_->imu_factors; }
const Eigen::Vector3d& Smoother::gravity() const { return impl_->options.gravity; }

// ---- InsertKeyframe, step by step ----

Smoother::Impl::Impl(SmootherOptions o, factors::CameraRig r)
    : options(std::move(o)), rig(std::move(r)) {
  options.Check();
  if (rig.num_cameras() == 0) throw std::invalid_argument("Smoother: the rig has no cameras");
}

SmootherSummary Smoother::Impl::InsertKeyframe(Keyframe keyframe,
                                               std::vector<Landmark> new_landmarks) {
  const Clock::time_point start = Clock::now();
  const double cpu_start = core::ThreadCpuSeconds();
  SmootherSummary summary;
  summary.keyframe_id = keyframe.id;
  const KeyframeId new_id = keyframe.id;
  CheckInput(keyframe);
  AddToMap(std::move(keyframe), std::move(new_landmarks));
  RecordInsertion(new_id);

  WindowProblem p(internal::NonOwningProblemOptions(),
                  factors::MakeLossFunction(options.solver.loss, options.solver.loss_scale));
  BuildFromMap(new_id, &p);
  AddPriors(&p);
  FixGauge(&p, &summary);
  summary.build_seconds = core::SecondsSince(start);

  Clock::time_point t = Clock::now();
  Solve(options.solver.max_iterations, /*first=*/true, &p, &summary);
  summary.solve_seconds = core::SecondsSince(t);

  t = Clock::now();
  const std::vector<WindowProblem::VisualResidual*> outliers = RejectOutliers(&p);
  summary.outliers_removed = static_cast<int>(outliers.size());
  summary.outlier_seconds = core::SecondsSince(t);
  t = Clock::now();
  if (!outliers.empty()) Solve(options.max_resolve_iterations, /*first=*/false, &p, &summary);
  summary.resolve_seconds = core::SecondsSince(t);

  t = Clock::now();
  WriteBack(outliers, &p);
  summary.write_back_seconds = core::SecondsSince(t);

  t = Clock::now();
  LeaveWindow(&p, &summary);
  summary.marginalization_seconds = core::SecondsSince(t);
  summary.total_seconds = core::SecondsSince(start);
  summary.cpu_seconds = core::ThreadCpuSeconds() - cpu_start;
  return summary;
}

void Smoother::Impl::CheckInput(const Keyframe& keyframe) const {
  if (keyframe.id <= last_inserted_) {
    throw std::invalid_argument(
        "Smoother::InsertKeyframe: keyframe id " + std::to_string(keyframe.id) +
        " not larger than the last inserted id " + std::to_string(last_inserted_));
  }
  for (const Observation& o : keyframe.observations) internal::CheckObservationCameras(rig, o);
}

// All-or-nothing: a failure removes the landmarks added so far and rethrows.
void Smoother::Impl::AddToMap(Keyframe keyframe, std::vector<Landmark> new_landmarks) {
  const auto lock = map.WriteLock();
  std::vector<LandmarkId> added;
  try {
    for (Landmark& l : new_landmarks) {
      if (l.parameterization == LandmarkParameterization::kInverseDepth &&
          l.host_keyframe_id == keyframe.id) {
        throw std::invalid_argument("Smoother: landmark " + std::to_string(l.id) +
                                    " hosted by the keyframe being inserted: give its "
                                    "world point instead");
      }
      const LandmarkId id = l.id;
      map.AddLandmark(std::move(l));
      added.push_back(id);
    }
    map.AddKeyframe(std::move(keyframe));
  } catch (...) {
    for (LandmarkId id : added) map.RemoveLandmark(id);
    throw;
  }
}

void Smoother::Impl::RecordInsertion(KeyframeId id) {
  previous_keyframe_[id] = last_inserted_;
  last_inserted_ = id;
  window.push_back(id);
}

void Smoother::Impl::BuildFromMap(KeyframeId new_id, WindowProblem* p) {
  const auto lock = map.ReadLock();
  // Drop window keyframes removed by someone else.
  window.erase(std::remove_if(window.begin(), window.end(),
                              [&](KeyframeId k) { return !map.HasKeyframe(k); }),
               window.end());
  const std::set<KeyframeId> optimized = SelectOptimizedKeyframes(new_id);
  for (KeyframeId k : optimized) AddKeyframeBlocks(k, true, p);
  const std::vector<const Observation*> observations = SelectObservations(optimized, p);
  AddVisualResiduals(observations, p);
  AddImuResiduals(optimized, p);
}

// The window, plus (kFix) up to num_covisible_keyframes covisible keyframes of the new one.
std::set<KeyframeId> Smoother::Impl::SelectOptimizedKeyframes(KeyframeId new_id) const {
  std::set<KeyframeId> optimized(window.begin(), window.end());
  if (!Marginalizing() && options.num_covisible_keyframes > 0) {
    int added = 0;
    for (const auto& [k, w] : map.Covisible(new_id, options.min_covisibility_weight)) {
      if (added >= options.num_covisible_keyframes) break;
      if (optimized.insert(k).second) ++added;
    }
  }
  return optimized;
}

// Copies keyframe k's state into the problem (once: the first call decides `optimized`).
void Smoother::Impl::AddKeyframeBlocks(KeyframeId k, bool optimized, WindowProblem* p) const {
  auto [it, inserted] = p->keyframes.try_emplace(k);
  if (!inserted) return;
  const Keyframe& kf = map.keyframe(k);
  it->second.pose = kf.world_from_body;
  std::copy(kf.velocity.data(), kf.velocity.data() + 3, it->second.velocity.begin());
  std::copy(kf.bias.data(), kf.bias.data() + 6, it->second.bias.begin());
  it->second.optimized = optimized;
}

// kMarginalize: an observation made before its landmark was marginalised is consumed (the others
// of keyframes that left the window are conditioned ones, kCondition).
bool Smoother::Impl::IsActive(LandmarkId l, KeyframeId k) const {
  if (!Marginalizing()) return true;
  const auto it = consumed_until_.find(l);
  return it == consumed_until_.end() || k > it->second;
}

// The landmarks seen by the optimised keyframes that are constrained enough, with their landmark
// blocks (and the fixed keyframes observing them) added to *p; returns their observations.
std::vector<const Observation*> Smoother::Impl::SelectObservations(
    const std::set<KeyframeId>& optimized, WindowProblem* p) const {
  const bool marginalize = Marginalizing();
  std::set<LandmarkId> candidates;
  for (KeyframeId k : optimized) {
    for (const Observation& o : map.keyframe(k).observations) {
      if (IsActive(o.landmark_id, k)) candidates.insert(o.landmark_id);
    }
  }
  const std::optional<std::set<KeyframeId>> fixed = SelectFixedKeyframes(optimized, candidates);
  std::vector<const Observation*> observations;
  for (LandmarkId l : candidates) {
    const Landmark& landmark = map.landmark(l);
    std::vector<const Observation*> obs;
    bool strong = false;
    for (const ObservationRef& r : landmark.observations) {
      if (marginalize && !Conditioning() && optimized.count(r.keyframe_id) == 0) continue;
      if (fixed && optimized.count(r.keyframe_id) == 0 && fixed->count(r.keyframe_id) == 0) {
        continue;
      }
      if (!IsActive(l, r.keyframe_id)) continue;
      const Observation* o = map.keyframe(r.keyframe_id).FindObservation(r.camera_index, l);
      obs.push_back(o);
      strong = strong || o->IsStereo() || o->HasDepth();
    }
    // A landmark re-entering after its marginalisation needs two new observations (a single
    // one, possibly an outlier, would move the point freely).
    const bool reentering = marginalize && consumed_until_.count(l) > 0;
    if (obs.size() < 2 && (!strong || reentering)) continue;
    auto& block = p->landmarks[l];
    std::copy(landmark.point_in_world.data(), landmark.point_in_world.data() + 3, block.begin());
    for (const Observation* o : obs) {
      AddKeyframeBlocks(o->keyframe_id, false, p);
      observations.push_back(o);
    }
  }
  return observations;
}

// max_fixed_keyframes > 0: the keyframes outside `optimized` observing the most `candidates`
// (ties: the newest); nullopt: no limit.
std::optional<std::set<KeyframeId>> Smoother::Impl::SelectFixedKeyframes(
    const std::set<KeyframeId>& optimized, const std::set<LandmarkId>& candidates) const {
  if (options.max_fixed_keyframes <= 0) return std::nullopt;
  std::map<KeyframeId, int> shared;
  for (LandmarkId l : candidates) {
    for (const ObservationRef& r : map.landmark(l).observations) {
      if (optimized.count(r.keyframe_id) == 0) ++shared[r.keyframe_id];
    }
  }
  std::vector<std::pair<int, KeyframeId>> ranked;
  ranked.reserve(shared.size());
  for (const auto& [k, n] : shared) ranked.emplace_back(n, k);
  std::sort(ranked.begin(), ranked.end(), std::greater<>());  // most shared, then newest
  std::set<KeyframeId> fixed;
  for (const auto& [n, k] : ranked) {
    if (static_cast<int>(fixed.size()) >= options.max_fixed_keyframes) break;
    fixed.insert(k);
  }
  return fixed;
}

void Smoother::Impl::AddVisualResiduals(const std::vector<const Observation*>& observations,
                                        WindowProblem* p) const {
  // Landmarks enter the problem first, in id order: Ceres' stable Schur ordering (no explicit
  // linear_solver_ordering) then eliminates all of them and keeps every block in insertion
  // order, so the elimination order never depends on memory addresses and two runs in one
  // process give bit-identical results.
  for (auto& [l, x] : p->landmarks) p->problem.AddParameterBlock(x.data(), 3);
  for (const Observation* o : observations) {
    int dof = 0;
    std::unique_ptr<ceres::CostFunction> cost = internal::MakeObservationCost(rig, *o, &dof);
    const ceres::ResidualBlockId id = p->problem.AddResidualBlock(
        cost.release(), p->loss.get(), p->Block(o->keyframe_id, 0), p->Point(o->landmark_id));
    p->visual.push_back({id, o->keyframe_id, o->camera_index, o->landmark_id, dof});
  }
}

// IMU factors into optimised keyframes, from the keyframe inserted before each.
void Smoother::Impl::AddImuResiduals(const std::set<KeyframeId>& optimized,
                                     WindowProblem* p) const {
  if (!imu_factors) return;
  for (KeyframeId k : optimized) {
    const Keyframe& kf = map.keyframe(k);
    if (kf.preintegration == nullptr || kf.preintegration->num_samples() == 0) continue;
    const KeyframeId prev = previous_keyframe_.count(k) ? previous_keyframe_.at(k) : -1;
    if (prev < 0 || !map.HasKeyframe(prev)) continue;
    if (Marginalizing() && optimized.count(prev) == 0) continue;  // consumed with prev
    AddKeyframeBlocks(prev, optimized.count(prev) > 0, p);
    std::vector<double*> blocks = {p->Block(prev, 0), p->Block(prev, 1), p->Block(prev, 2),
                                   p->Block(k, 0),    p->Block(k, 1),    p->Block(k, 2)};
    std::unique_ptr<ceres::CostFunction> cost;
    if (options.estimate_gravity) {
      cost = factors::MakeImuGravityFactor(*kf.preintegration, options.gravity);
      blocks.push_back(p->gravity_tilt.data());
    } else {
      cost = factors::MakeImuFactor(*kf.preintegration, options.gravity);
    }
    const ceres::ResidualBlockId id = p->problem.AddResidualBlock(cost.release(), nullptr, blocks);
    p->imu.push_back({id, {prev, k}});
  }
  if (options.estimate_gravity && !p->imu.empty()) {
    // The tilt's prior around the current gravity (tilt 0).
    p->has_gravity_tilt = true;
    p->problem.AddResidualBlock(
        new ceres::NormalPrior(
            ceres::Matrix(Eigen::Matrix2d::Identity() / options.gravity_tilt_prior_sigma),
            ceres::Vector(Eigen::Vector2d::Zero())),
        nullptr, p->gravity_tilt.data());
  }
}

// The marginalisation priors whose keyframes are all optimised in this problem.
void Smoother::Impl::AddPriors(WindowProblem* p) const {
  for (size_t i = 0; i < priors.size(); ++i) {
    bool ok = true;
    for (const auto& [k, kind] : priors[i].blocks) {
      ok = ok && p->keyframes.count(k) > 0 && p->keyframes.at(k).optimized;
    }
    if (!ok) continue;
    std::vector<double*> blocks;
    for (const auto& [k, kind] : priors[i].blocks) blocks.push_back(p->Block(k, kind));
    const ceres::ResidualBlockId id = p->problem.AddResidualBlock(
        new factors::MarginalizationPriorCostFunction(priors[i].prior), nullptr, blocks);
    p->priors.emplace_back(id, i);
  }
}

void Smoother::Impl::FixGauge(WindowProblem* p, SmootherSummary* summary) {
  bool any_fixed = false;
  for (auto& [k, b] : p->keyframes) {
    if (!p->problem.HasParameterBlock(b.pose.data())) continue;
    p->problem.SetManifold(b.pose.data(), &se3_manifold_);
    if (b.optimized) continue;
    any_fixed = true;
    ++summary->num_fixed_keyframes;
    p->problem.SetParameterBlockConstant(b.pose.data());
    // Its velocity and bias stay variables of the IMU factor reaching into the window: fixed
    // too, an early estimate of them pins the window's biases (kFix with IMU was 7-41x the
    // batch ATE of cairn_bench_smoother --imu, and worse than vision alone in the pipeline).
  }
  // At the start (nothing fixed, no prior) the oldest window keyframe holds the gauge.
  if (!any_fixed && p->priors.empty() && !window.empty()) {
    const KeyframeId oldest = window.front();
    if (p->keyframes.count(oldest) > 0 && p->problem.HasParameterBlock(p->Block(oldest, 0))) {
      p->problem.SetParameterBlockConstant(p->Block(oldest, 0));
    }
  }
  summary->window_size =
      static_cast<int>(std::count_if(p->keyframes.begin(), p->keyframes.end(),
                                     [](const auto& kv) { return kv.second.optimized; }));
  summary->num_landmarks = static_cast<int>(p->landmarks.size());
  summary->num_residuals = p->problem.NumResidualBlocks();
}

// One Ceres solve; the first sets the initial cost, every solve the final cost.
void Smoother::Impl::Solve(int max_iterations, bool first, WindowProblem* p,
                           SmootherSummary* summary) const {
  if (p->problem.NumResidualBlocks() == 0) return;
  ceres::Solver::Options solver_options = factors::ToCeresSolverOptions(options.solver);
  solver_options.max_num_iterations = max_iterations;
  ceres::Solver::Summary s;
  ceres::Solve(solver_options, &p->problem, &s);
  summary->iterations += static_cast<int>(s.iterations.size()) - 1;
  if (first) summary->initial_cost = s.initial_cost;
  summary->final_cost = s.final_cost;
}

// Removes every visual residual over its chi-square threshold (or that cannot be evaluated), and
// a landmark block left without residuals; returns the removed residuals.
std::vector<WindowProblem::VisualResidual*> Smoother::Impl::RejectOutliers(WindowProblem* p) const {
  std::vector<WindowProblem::VisualResidual*> outliers;
  if (!options.reject_outliers) return outliers;
  std::map<LandmarkId, int> remaining;
  for (const auto& r : p->visual) ++remaining[r.landmark];
  for (auto& r : p->visual) {
    const ceres::CostFunction* cost = p->problem.GetCostFunctionForResidualBlock(r.id);
    const double* params[2] = {p->Block(r.keyframe, 0), p->Point(r.landmark)};
    double residuals[4];
    const bool ok = cost->Evaluate(params, residuals, nullptr);
    double chi2 = 0.0;
    for (int i = 0; i < r.dof; ++i) chi2 += residuals[i] * residuals[i];
    const double threshold = r.dof == 2   ? options.chi2_mono
                             : r.dof == 4 ? options.chi2_stereo
                                          : options.chi2_depth;
    if (ok && chi2 <= threshold) continue;
    p->problem.RemoveResidualBlock(r.id);
    r.removed = true;
    outliers.push_back(&r);
    if (--remaining[r.landmark] == 0) p->problem.RemoveParameterBlock(p->Point(r.landmark));
  }
  return outliers;
}

}  // namespace cairn::backend
