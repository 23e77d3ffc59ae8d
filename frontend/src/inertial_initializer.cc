#include "cairn/frontend/inertial_initializer.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Cholesky>

#include "cairn/core/check.h"
#include "cairn/core/strings.h"
#include "cairn/factors/sqrt_information.h"
#include "cairn/frontend/inertial_only_factor.h"
#include "inertial_alignment.h"

namespace cairn::frontend {
namespace {

using Vector3 = Eigen::Vector3d;

// Refinements of the MAP estimate (the first, then after each re-integration at a new bias).
constexpr int kMaxRefinements = 3;
// Slack on the static window's boundary [s] (sample times are rounded).
constexpr double kWindowSlack = 1e-9;

bool Finite(const factors::SE3d& pose) {
  return pose.rotation().quaternion().coeffs().allFinite() && pose.translation().allFinite();
}

// "" when keyframe k's preintegration (k >= 1) is usable, else why not.
std::string CheckPreintegration(const std::vector<InertialInitKeyframe>& keyframes, std::size_t k) {
  const factors::ImuPreintegration* p = keyframes[k].preintegration.get();
  const std::string where = core::StrCat("keyframe ", k, ": ");
  if (p == nullptr) return where + "no preintegration from the previous keyframe";
  if (p->num_samples() == 0) return where + "the preintegration holds no samples";
  const double t_i = keyframes[k - 1].timestamp, t_j = keyframes[k].timestamp;
  if (std::abs(p->start_time() - t_i) > kInertialInitTimeTolerance ||
      std::abs(p->end_time() - t_j) > kInertialInitTimeTolerance) {
    return core::StrCat(where, "the preintegration covers [", p->start_time(), ", ", p->end_time(),
                        "] s, the keyframes are at ", t_i, " and ", t_j, " s");
  }
  if (p->Covariance().llt().info() != Eigen::Success) {
    return where + "the preintegration's covariance is not positive definite (too few samples)";
  }
  return "";
}

// "" when the keyframes can be initialised from, else why not.
std::string CheckKeyframes(const std::vector<InertialInitKeyframe>& keyframes,
                           const InertialInitializerOptions& options) {
  if (static_cast<int>(keyframes.size()) < options.min_keyframes) {
    return core::StrCat("too few keyframes: ", keyframes.size(), " < min_keyframes ",
                        options.min_keyframes);
  }
  for (std::size_t k = 0; k < keyframes.size(); ++k) {
    if (!std::isfinite(keyframes[k].timestamp)) {
      return core::StrCat("keyframe ", k, ": timestamp is not finite");
    }
    if (k > 0 && !(keyframes[k].timestamp > keyframes[k - 1].timestamp)) {
      return core::StrCat("keyframe ", k, ": timestamp ", keyframes[k].timestamp,
                          " does not follow ", keyframes[k - 1].timestamp);
    }
    if (!Finite(keyframes[k].world_from_body)) {
      return core::StrCat("keyframe ", k, ": world_from_body is not finite");
    }
  }
  const double duration = keyframes.back().timestamp - keyframes.front().timestamp;
  if (duration < options.min_duration) {
    return core::StrCat("too short: the keyframes span ", duration, " s < min_duration ",
                        options.min_duration, " s");
  }
  for (std::size_t k = 1; k < keyframes.size(); ++k) {
    std::string reason = CheckPreintegration(keyframes, k);
    if (!reason.empty()) return reason;
  }
  return "";
}

internal::InertialWindow MakeWindow(const std::vector<InertialInitKeyframe>& keyframes,
                                    const InertialInitializerOptions& options) {
  internal::InertialWindow window;
  window.pose_position_sigma = options.pose_position_sigma;
  window.pose_rotation_sigma = options.pose_rotation_sigma;
  for (std::size_t k = 0; k < keyframes.size(); ++k) {
    window.poses.push_back(keyframes[k].world_from_body);
    if (k > 0) window.preintegrations.push_back(*keyframes[k].preintegration);
  }
  return window;
}

// Index of the first sample of the newest `window` seconds.
std::size_t WindowStart(const std::vector<ImuMeasurement>& samples, double window) {
  const double t_begin = samples.back().timestamp - window - kWindowSlack;
  std::size_t first = samples.size() - 1;
  while (first > 0 && samples[first - 1].timestamp >= t_begin) --first;
  return first;
}

// "" when samples[first..] are finite and in increasing time order, else why not.
std::string CheckSamples(const std::vector<ImuMeasurement>& samples, std::size_t first) {
  for (std::size_t k = first; k < samples.size(); ++k) {
    const ImuMeasurement& s = samples[k];
    if (!std::isfinite(s.timestamp) || !s.gyro.allFinite() || !s.accel.allFinite()) {
      return core::StrCat("sample ", k, " is not finite");
    }
    if (k > first && !(s.timestamp > samples[k - 1].timestamp)) {
      return core::StrCat("sample ", k, ": timestamp ", s.timestamp, " does not follow ",
                          samples[k - 1].timestamp);
    }
  }
  return "";
}

// Mean and largest per-axis (population) standard deviation of one measurement over
// samples[first..].
struct AxisStatistics {
  Vector3 mean = Vector3::Zero();
  double max_std = 0.0;
};
AxisStatistics Statistics(const std::vector<ImuMeasurement>& samples, std::size_t first,
                          Vector3 ImuMeasurement::*member) {
  const double n = static_cast<double>(samples.size() - first);
  AxisStatistics out;
  for (std::size_t k = first; k < samples.size(); ++k) out.mean += samples[k].*member;
  out.mean /= n;
  Vector3 variance = Vector3::Zero();
  for (std::size_t k = first; k < samples.size(); ++k) {
    variance += (samples[k].*member - out.mean).cwiseAbs2();
  }
  out.max_std = std::sqrt(variance.maxCoeff() / n);
  return out;
}

InertialInitialization Refused(std::string reason) {
  InertialInitialization result;
  result.reason = std::move(reason);
  return result;
}

std::string Format(const Vector3& v) {
  return core::StrCat("(", v.x(), ", ", v.y(), ", ", v.z(), ")");
}

}  // namespace

// ---- static initialisation ----

void StaticInitializerOptions::Check() const {
  const char* owner = "StaticInitializerOptions";
  core::RequirePositive(owner, "window", window);
  core::RequirePositive(owner, "max_accel_std", max_accel_std);
  core::RequirePositive(owner, "max_gyro_std", max_gyro_std);
  core::RequirePositive(owner, "gravity_magnitude", gravity_magnitude);
  core::RequirePositive(owner, "gravity_magnitude_tolerance", gravity_magnitude_tolerance);
  core::Require(min_samples >= 2, owner, ".min_samples must be >= 2, got ", min_samples);
}

StaticInitialization InitializeStatic(const std::vector<ImuMeasurement>& samples,
                                      const StaticInitializerOptions& options) {
  options.Check();
  StaticInitialization result;
  if (samples.empty()) {
    result.reason = "no samples";
    return result;
  }
  const std::size_t first = WindowStart(samples, options.window);
  result.reason = CheckSamples(samples, first);
  if (!result.reason.empty()) return result;
  result.num_samples = static_cast<int>(samples.size() - first);
  const double span = samples.back().timestamp - samples.front().timestamp;
  if (span < options.window - kWindowSlack || result.num_samples < options.min_samples) {
    result.reason =
        core::StrCat("too few samples: ", result.num_samples, " over ", span, " s, the window is ",
                     options.window, " s of at least ", options.min_samples, " samples");
    return result;
  }
  const AxisStatistics accel = Statistics(samples, first, &ImuMeasurement::accel);
  const AxisStatistics gyro = Statistics(samples, first, &ImuMeasurement::gyro);
  result.accel_std = accel.max_std;
  result.gyro_std = gyro.max_std;
  std::vector<std::string> moving;
  if (accel.max_std > options.max_accel_std) {
    moving.push_back(core::StrCat("accel std ", accel.max_std, " m/s^2 > max_accel_std ",
                                  options.max_accel_std));
  }
  if (gyro.max_std > options.max_gyro_std) {
    moving.push_back(
        core::StrCat("gyro std ", gyro.max_std, " rad/s > max_gyro_std ", options.max_gyro_std));
  }
  if (!moving.empty()) {
    result.reason = "moving: " + core::Join(moving);
    return result;
  }
  const double magnitude = accel.mean.norm();
  if (std::abs(magnitude - options.gravity_magnitude) > options.gravity_magnitude_tolerance) {
    result.reason =
        core::StrCat("mean accel magnitude ", magnitude, " m/s^2 is not gravity_magnitude ",
                     options.gravity_magnitude, " +- ", options.gravity_magnitude_tolerance);
    return result;
  }
  // The smallest rotation levelling the body: its up direction accel.mean maps to world +z.
  result.world_from_body =
      factors::SO3d(Eigen::Quaterniond::FromTwoVectors(accel.mean, Vector3::UnitZ()));
  result.bias.gyro = gyro.mean;
  result.at_rest = true;
  return result;
}

// ---- dynamic initialisation ----

void InertialInitializerOptions::Check() const {
  const char* owner = "InertialInitializerOptions";
  core::RequirePositive(owner, "gravity_magnitude", gravity_magnitude);
  core::RequirePositive(owner, "gyro_bias_prior_sigma", gyro_bias_prior_sigma);
  core::RequirePositive(owner, "accel_bias_prior_sigma", accel_bias_prior_sigma);
  core::Require(prior_bias.ToVector().allFinite(), owner, ".prior_bias must be finite");
  core::Require(min_keyframes >= 4, owner, ".min_keyframes must be >= 4, got ", min_keyframes);
  core::Require(std::isfinite(min_duration) && min_duration >= 0.0, owner,
                ".min_duration must be finite and >= 0, got ", min_duration);
  core::RequirePositive(owner, "max_scale_relative_std", max_scale_relative_std);
  core::RequirePositive(owner, "max_gravity_std_deg", max_gravity_std_deg);
  core::Require(max_iterations >= 1, owner, ".max_iterations must be >= 1, got ", max_iterations);
  core::Require(std::isfinite(pose_position_sigma) && pose_position_sigma >= 0.0, owner,
                ".pose_position_sigma must be finite and >= 0, got ", pose_position_sigma);
  core::Require(std::isfinite(pose_rotation_sigma) && pose_rotation_sigma >= 0.0, owner,
                ".pose_rotation_sigma must be finite and >= 0, got ", pose_rotation_sigma);
}

std::string InertialInitialization::ToString() const {
  const std::string status = success ? "ok" : "refused: " + reason;
  return core::StrCat("inertial init ", status, "; scale ", scale, " (rel. std ",
                      scale_relative_std, "), gravity std ", gravity_std_deg, " deg, b_g ",
                      Format(bias.gyro), " rad/s, b_a ", Format(bias.accel), " m/s^2, ", iterations,
                      " iterations, ", reintegrations, " reintegrations, cost ", final_cost);
}

InertialInitialization InitializeInertial(const std::vector<InertialInitKeyframe>& keyframes,
                                          const InertialInitializerOptions& options) {
  options.Check();
  if (std::string reason = CheckKeyframes(keyframes, options); !reason.empty()) {
    return Refused(std::move(reason));
  }
  internal::InertialWindow window = MakeWindow(keyframes, options);

  // 1. Gyro bias from the rotations.
  factors::ImuBias bias = options.prior_bias;
  bias.gyro =
      internal::EstimateGyroBias(window, options.prior_bias.gyro, options.gyro_bias_prior_sigma);
  for (factors::ImuPreintegration& p : window.preintegrations) p.ReintegrateIfNeeded(bias);

  // 2. Gravity, scale and velocities in closed form.
  const internal::LinearAlignment linear =
      internal::AlignLinear(window, bias, options.estimate_scale, options.gravity_magnitude);
  if (!linear.ok) return Refused(linear.reason);

  // 3. MAP refinement, re-integrating when the bias moves far.
  internal::InertialState state{internal::WorldFromGravity(linear.gravity),
                                options.estimate_scale ? std::log(linear.scale) : 0.0,
                                linear.velocities, bias};
  InertialInitialization result;
  for (int refinement = 0; refinement < kMaxRefinements; ++refinement) {
    const internal::RefinementSummary summary = internal::RefineInertial(window, options, &state);
    result.iterations += summary.iterations;
    result.final_cost = summary.final_cost;
    if (!summary.usable) return Refused("the MAP refinement failed (non-finite estimate)");
    bool reintegrated = false;
    for (factors::ImuPreintegration& p : window.preintegrations) {
      reintegrated = p.ReintegrateIfNeeded(state.bias) || reintegrated;
    }
    if (!reintegrated || refinement + 1 == kMaxRefinements) break;
    ++result.reintegrations;
  }
  result.world_from_gravity = state.world_from_gravity;
  result.scale = std::exp(state.log_scale);
  result.velocities = state.velocities;
  result.bias = state.bias;

  // 4. Observability.
  const internal::InertialUncertainty uncertainty =
      internal::EstimateUncertainty(window, options, state);
  if (!uncertainty.ok) {
    result.reason = uncertainty.reason;
    return result;
  }
  result.scale_relative_std = uncertainty.scale_relative_std;
  result.gravity_std_deg = uncertainty.gravity_std_deg;
  if (options.estimate_scale && result.scale_relative_std > options.max_scale_relative_std) {
    result.reason =
        core::StrCat("scale not observable enough: relative std ", result.scale_relative_std,
                     " > max_scale_relative_std ", options.max_scale_relative_std);
  } else if (result.gravity_std_deg > options.max_gravity_std_deg) {
    result.reason = core::StrCat("gravity not observable enough: std ", result.gravity_std_deg,
                                 " deg > max_gravity_std_deg ", options.max_gravity_std_deg);
  } else {
    result.success = true;
  }
  return result;
}

// ---- the residual ----

InertialOnlyFactor::InertialOnlyFactor(const factors::ImuPreintegration& preintegration,
                                       const factors::SE3d& world_from_body_i,
                                       const factors::SE3d& world_from_body_j,
                                       const factors::SO3d& world_from_gravity_origin,
                                       double gravity_magnitude)
    : measurement_(preintegration),
      rotation_i_inverse_(world_from_body_i.rotation().Inverse()),
      relative_rotation_(world_from_body_i.rotation().Inverse() * world_from_body_j.rotation()),
      visual_displacement_(world_from_body_j.translation() - world_from_body_i.translation()),
      world_from_gravity_origin_(world_from_gravity_origin),
      gravity_magnitude_(gravity_magnitude) {
  core::Require(Finite(world_from_body_i) && Finite(world_from_body_j),
                "InertialOnlyFactor: the poses must be finite");
  core::Require(world_from_gravity_origin.quaternion().coeffs().allFinite(),
                "InertialOnlyFactor: world_from_gravity_origin must be finite");
  core::RequirePositive("InertialOnlyFactor", "gravity_magnitude", gravity_magnitude);
}

std::unique_ptr<ceres::CostFunction> MakeInertialOnlyFactor(
    const factors::ImuPreintegration& preintegration, const factors::SE3d& world_from_body_i,
    const factors::SE3d& world_from_body_j, const factors::SO3d& world_from_gravity_origin,
    double gravity_magnitude, const std::optional<Eigen::Matrix<double, 9, 9>>& covariance) {
  return std::make_unique<factors::SqrtInformationWeighted>(
      InertialOnlyFactor::Create(preintegration, world_from_body_i, world_from_body_j,
                                 world_from_gravity_origin, gravity_magnitude),
      factors::SqrtInformationFromCovariance(covariance ? *covariance
                                                        : preintegration.Covariance()));
}

}  // namespace cairn::frontend
