#include "cairn/backend/smoother.h"

#include <algorithm>
#include <chrono>
#include <set>
#include <stdexcept>
#include <utility>

#include <ceres/ceres.h>

#include "cairn/backend/marginalization.h"
#include "cairn/factors/imu_factor.h"
#include "observation_factors.h"

namespace cairn::backend {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

[[noreturn]] void Bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("SmootherOptions." + field + " " + why);
}

}  // namespace

const char* ToString(LeavePolicy policy) {
  return policy == LeavePolicy::kFix ? "fix" : "marginalize";
}
LeavePolicy LeavePolicyFromString(const std::string& name) {
  if (name == "fix") return LeavePolicy::kFix;
  if (name == "marginalize") return LeavePolicy::kMarginalize;
  throw std::invalid_argument("unknown leave policy '" + name + "' (known: fix, marginalize)");
}
const char* ToString(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kNone:
      return "none";
    case RobustLoss::kHuber:
      return "huber";
    case RobustLoss::kCauchy:
      return "cauchy";
  }
  return "unknown";
}
RobustLoss RobustLossFromString(const std::string& name) {
  if (name == "none") return RobustLoss::kNone;
  if (name == "huber") return RobustLoss::kHuber;
  if (name == "cauchy") return RobustLoss::kCauchy;
  throw std::invalid_argument("unknown robust loss '" + name + "' (known: none, huber, cauchy)");
}

void SmootherOptions::Check() const {
  if (window_size < 2) Bad("window_size", "must be >= 2");
  if (num_covisible_keyframes < 0) Bad("num_covisible_keyframes", "must be >= 0");
  if (num_covisible_keyframes > 0 && leave_policy == LeavePolicy::kMarginalize) {
    Bad("num_covisible_keyframes", "must be 0 with leave_policy kMarginalize");
  }
  if (min_covisibility_weight < 1) Bad("min_covisibility_weight", "must be >= 1");
  if (leave_policy != LeavePolicy::kFix && leave_policy != LeavePolicy::kMarginalize) {
    Bad("leave_policy", "is not a LeavePolicy value");
  }
  if (linear_solver != ceres::DENSE_SCHUR && linear_solver != ceres::SPARSE_SCHUR) {
    Bad("linear_solver", "must be DENSE_SCHUR or SPARSE_SCHUR");
  }
  if (loss != RobustLoss::kNone && loss != RobustLoss::kHuber && loss != RobustLoss::kCauchy) {
    Bad("loss", "is not a RobustLoss value");
  }
  if (!(loss_scale > 0.0)) Bad("loss_scale", "must be > 0");
  if (!(chi2_mono > 0.0)) Bad("chi2_mono", "must be > 0");
  if (!(chi2_stereo > 0.0)) Bad("chi2_stereo", "must be > 0");
  if (!(chi2_depth > 0.0)) Bad("chi2_depth", "must be > 0");
  if (max_iterations < 1) Bad("max_iterations", "must be >= 1");
  if (max_resolve_iterations < 1) Bad("max_resolve_iterations", "must be >= 1");
  if (!(function_tolerance >= 0.0)) Bad("function_tolerance", "must be >= 0");
  if (!(gradient_tolerance >= 0.0)) Bad("gradient_tolerance", "must be >= 0");
  if (!(parameter_tolerance >= 0.0)) Bad("parameter_tolerance", "must be >= 0");
  if (num_threads < 1) Bad("num_threads", "must be >= 1");
  if (!gravity.allFinite()) Bad("gravity", "must be finite");
  marginalization.Check();
}

// The per-update optimisation problem and its parameter storage.
struct Smoother::Problem {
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

  explicit Problem(const ceres::Problem::Options& options) : problem(options) {}

  ceres::Problem problem;
  std::map<KeyframeId, KeyframeBlocks> keyframes;
  std::map<LandmarkId, std::array<double, 3>> landmarks;
  std::vector<VisualResidual> visual;
  std::vector<std::pair<ceres::ResidualBlockId, std::pair<KeyframeId, KeyframeId>>> imu;
  std::vector<std::pair<ceres::ResidualBlockId, size_t>> priors;  // index into priors_

  double* Block(KeyframeId k, int kind) {
    KeyframeBlocks& b = keyframes.at(k);
    return kind == 0 ? b.pose.data() : kind == 1 ? b.velocity.data() : b.bias.data();
  }
};

Smoother::Smoother(SmootherOptions options, factors::CameraRig rig)
    : options_(std::move(options)), rig_(std::move(rig)) {
  options_.Check();
  if (rig_.num_cameras() == 0) throw std::invalid_argument("Smoother: the rig has no cameras");
}

Smoother::~Smoother() = default;

SmootherSummary Smoother::InsertKeyframe(Keyframe keyframe, std::vector<Landmark> new_landmarks) {
  const Clock::time_point start = Clock::now();
  SmootherSummary summary;
  summary.keyframe_id = keyframe.id;
  const KeyframeId new_id = keyframe.id;
  if (new_id <= last_inserted_) {
    throw std::invalid_argument("Smoother::InsertKeyframe: keyframe id " + std::to_string(new_id) +
                                " not larger than the last inserted id " +
                                std::to_string(last_inserted_));
  }
  for (const Observation& o : keyframe.observations) internal::CheckObservationCameras(rig_, o);

  // ---- 1. Insert into the map (all-or-nothing) ----
  {
    const auto lock = map_.WriteLock();
    std::vector<LandmarkId> added;
    try {
      for (Landmark& l : new_landmarks) {
        if (l.parameterization == LandmarkParameterization::kInverseDepth &&
            l.host_keyframe_id == new_id) {
          throw std::invalid_argument("Smoother: landmark " + std::to_string(l.id) +
                                      " hosted by the keyframe being inserted: give its "
                                      "world point instead");
        }
        map_.AddLandmark(l);
        added.push_back(l.id);
      }
      map_.AddKeyframe(keyframe);
    } catch (...) {
      for (LandmarkId id : added) map_.RemoveLandmark(id);
      throw;
    }
  }
  previous_keyframe_[new_id] = last_inserted_;
  last_inserted_ = new_id;
  window_.push_back(new_id);
  const bool marginalize = options_.leave_policy == LeavePolicy::kMarginalize;

  // ---- Build the problem from a read-locked copy ----
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.enable_fast_removal = true;
  ceres::LossFunction* loss = internal::MakeLoss(options_.loss, options_.loss_scale);
  const std::unique_ptr<ceres::LossFunction> loss_owner(loss);
  Problem p(problem_options);
  {
    const auto lock = map_.ReadLock();
    // Drop window keyframes removed by someone else.
    window_.erase(std::remove_if(window_.begin(), window_.end(),
                                 [&](KeyframeId k) { return !map_.HasKeyframe(k); }),
                  window_.end());
    std::set<KeyframeId> optimized(window_.begin(), window_.end());
    if (!marginalize && options_.num_covisible_keyframes > 0) {
      int added = 0;
      for (const auto& [k, w] : map_.Covisible(new_id, options_.min_covisibility_weight)) {
        if (added >= options_.num_covisible_keyframes) break;
        if (optimized.insert(k).second) ++added;
      }
    }
    auto add_keyframe = [&](KeyframeId k, bool is_optimized) {
      auto [it, inserted] = p.keyframes.try_emplace(k);
      if (inserted) {
        const Keyframe& kf = map_.keyframe(k);
        it->second.pose = kf.world_from_body;
        std::copy(kf.velocity.data(), kf.velocity.data() + 3, it->second.velocity.begin());
        std::copy(kf.bias.data(), kf.bias.data() + 6, it->second.bias.begin());
        it->second.optimized = is_optimized;
      }
    };
    for (KeyframeId k : optimized) add_keyframe(k, true);

    // Active observations and landmarks.
    auto is_active = [&](LandmarkId l, KeyframeId k) {
      if (!marginalize) return true;
      const auto it = consumed_until_.find(l);
      return it == consumed_until_.end() || k > it->second;
    };
    std::set<LandmarkId> candidates;
    for (KeyframeId k : optimized) {
      for (const Observation& o : map_.keyframe(k).observations) {
        if (is_active(o.landmark_id, k)) candidates.insert(o.landmark_id);
      }
    }
    std::vector<const Observation*> observations;
    for (LandmarkId l : candidates) {
      const Landmark& landmark = map_.landmark(l);
      std::vector<const Observation*> obs;
      bool strong = false;
      for (const ObservationRef& r : landmark.observations) {
        if (marginalize && optimized.count(r.keyframe_id) == 0) continue;
        if (!is_active(l, r.keyframe_id)) continue;
        const Observation* o = map_.keyframe(r.keyframe_id).FindObservation(r.camera_index, l);
        obs.push_back(o);
        strong = strong || o->IsStereo() || o->HasDepth();
      }
      // A landmark re-entering after its marginalisation needs two new observations (a single
      // one, possibly an outlier, would move the point freely).
      const bool reentering = marginalize && consumed_until_.count(l) > 0;
      if (obs.size() < 2 && (!strong || reentering)) continue;
      auto& block = p.landmarks[l];
      std::copy(landmark.point_in_world.data(), landmark.point_in_world.data() + 3, block.begin());
      for (const Observation* o : obs) {
        add_keyframe(o->keyframe_id, false);
        observations.push_back(o);
      }
    }
    // Landmarks enter the problem first, in id order: Ceres' stable Schur ordering (no explicit
    // linear_solver_ordering below) then eliminates all of them and keeps every block in
    // insertion order, so the elimination order never depends on memory addresses and two runs
    // in one process give bit-identical results.
    for (auto& [l, x] : p.landmarks) p.problem.AddParameterBlock(x.data(), 3);
    for (const Observation* o : observations) {
      int dof = 0;
      std::unique_ptr<ceres::CostFunction> cost = internal::MakeObservationCost(rig_, *o, &dof);
      const ceres::ResidualBlockId id = p.problem.AddResidualBlock(
          cost.release(), loss, p.Block(o->keyframe_id, 0), p.landmarks.at(o->landmark_id).data());
      p.visual.push_back({id, o->keyframe_id, o->camera_index, o->landmark_id, dof});
    }
    // IMU factors into optimised keyframes.
    for (KeyframeId k : optimized) {
      const Keyframe& kf = map_.keyframe(k);
      if (kf.preintegration == nullptr || kf.preintegration->num_samples() == 0) continue;
      const KeyframeId prev = previous_keyframe_.count(k) ? previous_keyframe_.at(k) : -1;
      if (prev < 0 || !map_.HasKeyframe(prev)) continue;
      if (marginalize && optimized.count(prev) == 0) continue;  // consumed with prev
      add_keyframe(prev, optimized.count(prev) > 0);
      const ceres::ResidualBlockId id = p.problem.AddResidualBlock(
          factors::MakeImuFactor(*kf.preintegration, options_.gravity).release(), nullptr,
          p.Block(prev, 0), p.Block(prev, 1), p.Block(prev, 2), p.Block(k, 0), p.Block(k, 1),
          p.Block(k, 2));
      p.imu.push_back({id, {prev, k}});
    }
  }
  // Priors (their keyframes must all be in the window).
  for (size_t i = 0; i < priors_.size(); ++i) {
    bool ok = true;
    for (const auto& [k, kind] : priors_[i].blocks) {
      ok = ok && p.keyframes.count(k) > 0 && p.keyframes.at(k).optimized;
    }
    if (!ok) continue;
    std::vector<double*> blocks;
    for (const auto& [k, kind] : priors_[i].blocks) blocks.push_back(p.Block(k, kind));
    const ceres::ResidualBlockId id = p.problem.AddResidualBlock(
        new factors::MarginalizationPriorCostFunction(priors_[i].prior), nullptr, blocks);
    p.priors.push_back({id, i});
  }
  // Manifolds, constants, gauge.
  bool any_fixed = false;
  for (auto& [k, b] : p.keyframes) {
    if (!p.problem.HasParameterBlock(b.pose.data())) continue;
    p.problem.SetManifold(b.pose.data(), &se3_manifold_);
    if (!b.optimized) {
      any_fixed = true;
      ++summary.num_fixed_keyframes;
      p.problem.SetParameterBlockConstant(b.pose.data());
      for (double* x : {b.velocity.data(), b.bias.data()}) {
        if (p.problem.HasParameterBlock(x)) p.problem.SetParameterBlockConstant(x);
      }
    }
  }
  if (!any_fixed && p.priors.empty() && !window_.empty()) {
    const KeyframeId oldest = window_.front();
    if (p.keyframes.count(oldest) > 0 && p.problem.HasParameterBlock(p.Block(oldest, 0))) {
      p.problem.SetParameterBlockConstant(p.Block(oldest, 0));
    }
  }
  summary.window_size = static_cast<int>(std::count_if(
      p.keyframes.begin(), p.keyframes.end(), [](const auto& kv) { return kv.second.optimized; }));
  summary.num_landmarks = static_cast<int>(p.landmarks.size());
  summary.num_residuals = p.problem.NumResidualBlocks();

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = options_.linear_solver;
  solver_options.max_num_iterations = options_.max_iterations;
  solver_options.function_tolerance = options_.function_tolerance;
  solver_options.gradient_tolerance = options_.gradient_tolerance;
  solver_options.parameter_tolerance = options_.parameter_tolerance;
  solver_options.num_threads = options_.num_threads;
  solver_options.logging_type = ceres::SILENT;
  summary.build_seconds = Seconds(start);

  // ---- 2. Solve ----
  Clock::time_point t = Clock::now();
  if (p.problem.NumResidualBlocks() > 0) {
    ceres::Solver::Summary s;
    ceres::Solve(solver_options, &p.problem, &s);
    summary.iterations += static_cast<int>(s.iterations.size()) - 1;
    summary.initial_cost = s.initial_cost;
    summary.final_cost = s.final_cost;
  }
  summary.solve_seconds = Seconds(t);

  // ---- 3. Outlier rejection, 4. re-solve ----
  t = Clock::now();
  std::vector<Problem::VisualResidual*> outliers;
  if (options_.reject_outliers) {
    std::map<LandmarkId, int> remaining;
    for (const auto& r : p.visual) ++remaining[r.landmark];
    for (auto& r : p.visual) {
      const ceres::CostFunction* cost = p.problem.GetCostFunctionForResidualBlock(r.id);
      const double* params[2] = {p.Block(r.keyframe, 0), p.landmarks.at(r.landmark).data()};
      double residuals[4];
      const bool ok = cost->Evaluate(params, residuals, nullptr);
      double chi2 = 0.0;
      for (int i = 0; i < r.dof; ++i) chi2 += residuals[i] * residuals[i];
      const double threshold = r.dof == 2   ? options_.chi2_mono
                               : r.dof == 4 ? options_.chi2_stereo
                                            : options_.chi2_depth;
      if (!ok || !(chi2 <= threshold)) {
        p.problem.RemoveResidualBlock(r.id);
        r.removed = true;
        outliers.push_back(&r);
        if (--remaining[r.landmark] == 0) {
          p.problem.RemoveParameterBlock(p.landmarks.at(r.landmark).data());
        }
      }
    }
  }
  summary.outliers_removed = static_cast<int>(outliers.size());
  summary.outlier_seconds = Seconds(t);
  t = Clock::now();
  if (!outliers.empty() && p.problem.NumResidualBlocks() > 0) {
    solver_options.max_num_iterations = options_.max_resolve_iterations;
    ceres::Solver::Summary s;
    ceres::Solve(solver_options, &p.problem, &s);
    summary.iterations += static_cast<int>(s.iterations.size()) - 1;
    summary.final_cost = s.final_cost;
  }
  summary.resolve_seconds = Seconds(t);

  // ---- 5. Write back ----
  t = Clock::now();
  {
    const auto lock = map_.WriteLock();
    for (const auto& [k, b] : p.keyframes) {
      if (!b.optimized || !map_.HasKeyframe(k)) continue;
      map_.SetKeyframePose(k, factors::SE3d::FromData(b.pose.data()));
      if (p.problem.HasParameterBlock(b.velocity.data())) {
        map_.SetKeyframeVelocityAndBias(
            k, Eigen::Vector3d(b.velocity.data()),
            Eigen::Matrix<double, 6, 1>(
                Eigen::Map<const Eigen::Matrix<double, 6, 1>>(b.bias.data())));
      }
    }
    for (const auto& [l, x] : p.landmarks) {
      if (!map_.HasLandmark(l) || !p.problem.HasParameterBlock(x.data())) continue;
      map_.SetLandmarkPoint(l, Eigen::Vector3d(x.data()));
    }
    for (const Problem::VisualResidual* r : outliers) {
      if (!map_.HasKeyframe(r->keyframe) || !map_.HasLandmark(r->landmark)) continue;
      if (map_.keyframe(r->keyframe).FindObservation(r->camera, r->landmark) == nullptr) continue;
      map_.RemoveObservation(r->keyframe, r->camera, r->landmark);
      if (map_.landmark(r->landmark).observations.empty()) map_.RemoveLandmark(r->landmark);
    }
  }
  summary.write_back_seconds = Seconds(t);

  // ---- 6. Leave the window ----
  t = Clock::now();
  if (static_cast<int>(window_.size()) >= options_.window_size) {
    const KeyframeId leaving = window_.front();
    window_.pop_front();
    summary.left_window.push_back(leaving);
    if (marginalize && p.keyframes.count(leaving) > 0) {
      // Landmarks still tracked (observed by the newest keyframe) stay in the window unless
      // marginalize_tracked_landmarks; the leaving keyframe's observations of them are dropped.
      std::set<LandmarkId> tracked;
      if (!options_.marginalize_tracked_landmarks) {
        for (const auto& r : p.visual) {
          if (!r.removed && r.keyframe == new_id) tracked.insert(r.landmark);
        }
      }
      std::set<LandmarkId> landmarks;
      for (const auto& r : p.visual) {
        if (!r.removed && r.keyframe == leaving && tracked.count(r.landmark) == 0 &&
            p.problem.HasParameterBlock(p.landmarks.at(r.landmark).data())) {
          landmarks.insert(r.landmark);
        }
      }
      std::vector<ceres::ResidualBlockId> residuals;
      for (const auto& r : p.visual) {
        if (!r.removed && landmarks.count(r.landmark) > 0) residuals.push_back(r.id);
      }
      for (const auto& [id, kfs] : p.imu) {
        if (kfs.first == leaving || kfs.second == leaving) residuals.push_back(id);
      }
      std::set<size_t> used_priors;
      for (const auto& [id, index] : p.priors) {
        for (const auto& [k, kind] : priors_[index].blocks) {
          if (k == leaving) used_priors.insert(index);
        }
      }
      for (const auto& [id, index] : p.priors) {
        if (used_priors.count(index) > 0) residuals.push_back(id);
      }
      std::vector<double*> eliminate_first, marginalized;
      for (LandmarkId l : landmarks) eliminate_first.push_back(p.landmarks.at(l).data());
      for (int kind = 0; kind < 3; ++kind) {
        double* x = p.Block(leaving, kind);
        if (p.problem.HasParameterBlock(x) && !p.problem.IsParameterBlockConstant(x)) {
          marginalized.push_back(x);
        }
      }
      MarginalizationResult result;
      const bool has_prior =
          !residuals.empty() &&
          LinearizeAndMarginalize(&p.problem, residuals, eliminate_first, marginalized, &result,
                                  options_.marginalization);
      // Replace the used priors by the new one.
      std::vector<Prior> kept_priors;
      for (size_t i = 0; i < priors_.size(); ++i) {
        if (used_priors.count(i) == 0) kept_priors.push_back(std::move(priors_[i]));
      }
      priors_ = std::move(kept_priors);
      if (has_prior) {
        Prior prior;
        prior.prior = std::move(result.prior);
        for (double* x : result.kept_blocks) {
          for (auto& [k, b] : p.keyframes) {
            if (x == b.pose.data()) prior.blocks.emplace_back(k, 0);
            if (x == b.velocity.data()) prior.blocks.emplace_back(k, 1);
            if (x == b.bias.data()) prior.blocks.emplace_back(k, 2);
          }
        }
        priors_.push_back(std::move(prior));
      }
      const KeyframeId newest = window_.empty() ? leaving : window_.back();
      for (LandmarkId l : landmarks) consumed_until_[l] = newest;
      ++summary.marginalized_keyframes;
      summary.marginalized_landmarks = static_cast<int>(landmarks.size());
    }
  }
  summary.marginalization_seconds = Seconds(t);
  summary.total_seconds = Seconds(start);
  return summary;
}

}  // namespace cairn::backend
