// backend::Smoother, steps 5 and 6: write-back into the Map and leaving the window
// (smoother.h: kFix keeps the leaving keyframe as a fixed one, kMarginalize turns it and its
// landmarks into a prior on the rest of the window).
#include <memory>
#include <utility>

#include "cairn/factors/imu_gravity_factor.h"
#include "smoother_impl.h"

namespace cairn::backend {

void Smoother::Impl::WriteBack(const std::vector<WindowProblem::VisualResidual*>& outliers,
                               WindowProblem* p) {
  const auto lock = map.WriteLock();
  for (const auto& [k, b] : p->keyframes) {
    if (!b.optimized || !map.HasKeyframe(k)) continue;
    map.SetKeyframePose(k, factors::SE3d::FromData(b.pose.data()));
    if (p->problem.HasParameterBlock(b.velocity.data())) {
      map.SetKeyframeVelocityAndBias(
          k, Eigen::Vector3d(b.velocity.data()),
          Eigen::Matrix<double, 6, 1>(
              Eigen::Map<const Eigen::Matrix<double, 6, 1>>(b.bias.data())));
    }
  }
  ReintegrateMovedBiases(*p);
  if (p->has_gravity_tilt) {
    options.gravity = factors::TiltedGravity(options.gravity, p->gravity_tilt.data());
  }
  for (const auto& [l, x] : p->landmarks) {
    if (!map.HasLandmark(l) || !p->problem.HasParameterBlock(x.data())) continue;
    map.SetLandmarkPoint(l, Eigen::Vector3d(x.data()));
  }
  // The rejected observations leave the Map (a landmark left without observations too); all
  // may have been removed meanwhile by another writer.
  for (const WindowProblem::VisualResidual* r : outliers) {
    if (!map.HasKeyframe(r->keyframe) || !map.HasLandmark(r->landmark)) continue;
    if (map.keyframe(r->keyframe).FindObservation(r->camera, r->landmark) == nullptr) continue;
    map.RemoveObservation(r->keyframe, r->camera, r->landmark);
    if (map.landmark(r->landmark).observations.empty()) map.RemoveLandmark(r->landmark);
  }
}

void Smoother::Impl::ReintegrateMovedBiases(const WindowProblem& p) {
  for (const auto& [id, keyframes] : p.imu) {
    const auto [prev, k] = keyframes;
    if (!map.HasKeyframe(prev) || !map.HasKeyframe(k)) continue;
    const std::shared_ptr<const factors::ImuPreintegration>& old = map.keyframe(k).preintegration;
    if (old == nullptr) continue;
    const factors::ImuBias bias = factors::ImuBias::FromData(map.keyframe(prev).bias.data());
    const factors::ImuBias& at = old->linearization_bias();
    if ((bias.gyro - at.gyro).norm() <= old->options().reintegration_gyro_bias_threshold &&
        (bias.accel - at.accel).norm() <= old->options().reintegration_accel_bias_threshold) {
      continue;
    }
    auto moved = std::make_shared<factors::ImuPreintegration>(*old);
    moved->Reintegrate(bias);
    map.SetKeyframePreintegration(k, std::move(moved));
  }
}

void Smoother::Impl::LeaveWindow(WindowProblem* p, SmootherSummary* summary) {
  if (static_cast<int>(window.size()) < options.window_size) return;
  const KeyframeId leaving = window.front();
  window.pop_front();
  summary->left_window.push_back(leaving);
  // kFix: nothing more to do, the keyframe stays in the Map and is fixed in later solves.
  if (Marginalizing() && p->keyframes.count(leaving) > 0) {
    Marginalize(leaving, p, summary);
  }
}

// The landmarks `leaving` observes in the problem, less the tracked ones, whose observations by
// `leaving` are conditioned on its pose (kCondition: those another optimised keyframe observes)
// or dropped (kDrop: those the newest keyframe observes, OKVIS); kMarginalize: all of them.
std::set<LandmarkId> Smoother::Impl::LandmarksToMarginalize(KeyframeId leaving,
                                                            const WindowProblem& p) const {
  const TrackedLandmarkPolicy policy = options.tracked_landmarks;
  const KeyframeId newest = window.empty() ? leaving : window.back();
  std::set<LandmarkId> tracked;
  for (const auto& r : p.visual) {
    if (r.removed || r.keyframe == leaving) continue;
    if ((policy == TrackedLandmarkPolicy::kCondition && p.keyframes.at(r.keyframe).optimized) ||
        (policy == TrackedLandmarkPolicy::kDrop && r.keyframe == newest)) {
      tracked.insert(r.landmark);
    }
  }
  std::set<LandmarkId> landmarks;
  for (const auto& r : p.visual) {
    if (!r.removed && r.keyframe == leaving && tracked.count(r.landmark) == 0 &&
        p.problem.HasParameterBlock(p.landmarks.at(r.landmark).data())) {
      landmarks.insert(r.landmark);
    }
  }
  return landmarks;
}

// Indices (into priors) of the priors in the problem that constrain `leaving`.
std::set<size_t> Smoother::Impl::PriorsTouching(KeyframeId leaving, const WindowProblem& p) const {
  std::set<size_t> used;
  for (const auto& [id, index] : p.priors) {
    for (const auto& [k, kind] : priors[index].blocks) {
      if (k == leaving) used.insert(index);
    }
  }
  return used;
}

// The factors touching the marginalised variables: the landmarks' visual residuals, the leaving
// keyframe's IMU factors and priors, linearised at the current estimate and reduced to one prior.
void Smoother::Impl::Marginalize(KeyframeId leaving, WindowProblem* p, SmootherSummary* summary) {
  const std::set<LandmarkId> landmarks = LandmarksToMarginalize(leaving, *p);
  std::vector<ceres::ResidualBlockId> residuals;
  for (const auto& r : p->visual) {
    if (!r.removed && landmarks.count(r.landmark) > 0) residuals.push_back(r.id);
  }
  for (const auto& [id, kfs] : p->imu) {
    if (kfs.first == leaving || kfs.second == leaving) residuals.push_back(id);
  }
  const std::set<size_t> used_priors = PriorsTouching(leaving, *p);
  for (const auto& [id, index] : p->priors) {
    if (used_priors.count(index) > 0) residuals.push_back(id);
  }
  std::vector<double*> eliminate_first, marginalized;
  for (LandmarkId l : landmarks) eliminate_first.push_back(p->Point(l));
  for (int kind = 0; kind < 3; ++kind) {
    double* x = p->Block(leaving, kind);
    if (p->problem.HasParameterBlock(x) && !p->problem.IsParameterBlockConstant(x)) {
      marginalized.push_back(x);
    }
  }
  MarginalizationResult result;
  const bool has_prior =
      !residuals.empty() && LinearizeAndMarginalize(&p->problem, residuals, eliminate_first,
                                                    marginalized, &result, options.marginalization);
  ReplacePriors(used_priors, has_prior, std::move(result), *p);
  const KeyframeId newest = window.empty() ? leaving : window.back();
  for (LandmarkId l : landmarks) consumed_until_[l] = newest;
  ++summary->marginalized_keyframes;
  summary->marginalized_landmarks = static_cast<int>(landmarks.size());
}

// Drops the priors consumed by the marginalisation and appends the new one (when there is one),
// its blocks named by (keyframe, kind) for later problems.
void Smoother::Impl::ReplacePriors(const std::set<size_t>& used, bool has_prior,
                                   MarginalizationResult result, const WindowProblem& p) {
  std::vector<SmootherPrior> kept_priors;
  for (size_t i = 0; i < priors.size(); ++i) {
    if (used.count(i) == 0) kept_priors.push_back(std::move(priors[i]));
  }
  priors = std::move(kept_priors);
  if (!has_prior) return;
  SmootherPrior prior;
  prior.prior = std::move(result.prior);
  for (double* x : result.kept_blocks) {
    for (const auto& [k, b] : p.keyframes) {
      if (x == b.pose.data()) prior.blocks.emplace_back(k, 0);
      if (x == b.velocity.data()) prior.blocks.emplace_back(k, 1);
      if (x == b.bias.data()) prior.blocks.emplace_back(k, 2);
    }
  }
  priors.push_back(std::move(prior));
}

}  // namespace cairn::backend
