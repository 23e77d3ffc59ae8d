#include "inertial_stage.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <utility>
#include <vector>

#include "cairn/core/check.h"
#include "cairn/core/strings.h"

namespace cairn::system {

void InertialOptions::Check() const {
  noise.Check();
  core::RequirePositive("InertialOptions", "gravity_magnitude", gravity_magnitude);
  core::RequirePositive("InertialOptions", "max_preintegration_seconds",
                        max_preintegration_seconds);
  core::RequirePositive("InertialOptions", "keyframe_interval", keyframe_interval);
  core::Require(keyframe_interval <= max_preintegration_seconds,
                "InertialOptions.keyframe_interval must be <= max_preintegration_seconds");
  core::RequirePositive("InertialOptions", "static_max_translation", static_max_translation);
  core::RequirePositive("InertialOptions", "static_max_rotation_deg", static_max_rotation_deg);
  buffer.Check();
  static_init.Check();
  dynamic_init.Check();
  for (std::size_t i = 0; i < refine_after.size(); ++i) {
    core::Require(std::isfinite(refine_after[i]) && refine_after[i] > 0 &&
                      (i == 0 || refine_after[i] > refine_after[i - 1]),
                  "InertialOptions.refine_after must be increasing and > 0");
  }
}

InertialStage::InertialStage(InertialOptions options)
    : options_(std::move(options)), buffer_(options_.buffer) {
  options_.Check();
  static_tried_ = !options_.static_initialization;
}

frontend::ImuSampleStatus InertialStage::Add(const frontend::ImuMeasurement& sample) {
  const frontend::ImuSampleStatus s = buffer_.Add(sample);
  if (s != frontend::ImuSampleStatus::kAccepted) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++status_.rejected_samples;
    std::ostringstream what;
    what.precision(15);
    what << frontend::ToString(s) << " at t=" << sample.timestamp;
    status_.last_rejection = what.str();
  }
  return s;
}

bool InertialStage::initialized() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_.initialized;
}

InertialStatus InertialStage::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_;
}

std::optional<factors::SE3d> InertialStage::Predict(double timestamp) const {
  if (!reference_ || timestamp <= reference_->timestamp) return std::nullopt;
  Eigen::Vector3d gravity;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!status_.initialized) return std::nullopt;
    gravity = status_.gravity;
  }
  const frontend::ImuIntegration integration =
      buffer_.Integrate(reference_->timestamp, timestamp, options_.noise, reference_->bias);
  if (!integration.ok()) return std::nullopt;
  return integration.preintegration->Predict(reference_->state, gravity).world_from_body;
}

void InertialStage::PrepareKeyframes(frontend::KeyframeUpdate* update) {
  bool initialized = false;
  Eigen::Vector3d gravity;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    initialized = status_.initialized;
    gravity = status_.gravity;
  }
  const factors::ImuBias bias = reference_ ? reference_->bias : factors::ImuBias();
  for (backend::Keyframe& kf : update->keyframes) {
    const double t = kf.timestamp;
    if (last_keyframe_time_ >= 0.0 && t > last_keyframe_time_) {
      const frontend::ImuIntegration integration =
          buffer_.Integrate(last_keyframe_time_, t, options_.noise, bias);
      if (integration.ok() && !integration.gap &&
          t - last_keyframe_time_ <= options_.max_preintegration_seconds) {
        kf.preintegration = integration.preintegration;
      } else {
        std::lock_guard<std::mutex> lock(mutex_);
        ++status_.unlinked_keyframes;
      }
    }
    factors::NavState state{kf.WorldFromBody(), Eigen::Vector3d::Zero()};
    if (initialized && reference_ && t > reference_->timestamp) {
      // The reference is the previous keyframe (the usual case): its preintegration is this one.
      std::shared_ptr<const factors::ImuPreintegration> from_reference =
          reference_->timestamp == last_keyframe_time_ ? kf.preintegration : nullptr;
      if (from_reference == nullptr) {
        from_reference =
            buffer_.Integrate(reference_->timestamp, t, options_.noise, bias).preintegration;
      }
      if (from_reference != nullptr) {
        state.velocity = from_reference->Predict(reference_->state, gravity).velocity;
      }
    }
    kf.velocity = state.velocity;
    kf.bias = bias.ToVector();
    if (initialized) reference_ = Reference{t, state, bias};
    if (last_keyframe_time_ < 0.0) {
      first_keyframe_time_ = t;
      first_keyframe_pose_ = kf.WorldFromBody();
    } else if (t <= first_keyframe_time_ + options_.static_init.window) {
      const factors::SE3d moved = first_keyframe_pose_.Inverse() * kf.WorldFromBody();
      rest_translation_ = std::max(rest_translation_, moved.translation().norm());
      rest_rotation_deg_ =
          std::max(rest_rotation_deg_, moved.rotation().Log().norm() * 180.0 / M_PI);
    }
    last_keyframe_time_ = t;
  }
  DecideRest();
  // Keep the samples the static initialiser still needs, else those from the last keyframe on.
  buffer_.DiscardBefore(static_tried_.load() ? last_keyframe_time_ : first_keyframe_time_);
}

void InertialStage::DecideRest() {
  if (static_tried_ || last_keyframe_time_ < first_keyframe_time_ + options_.static_init.window) {
    return;
  }
  // The window after the first keyframe, with a margin of a few samples on each side so that it
  // spans the whole window whatever the sample grid (InitializeStatic takes the newest window).
  constexpr double kMargin = 0.02;
  const std::vector<frontend::ImuMeasurement> samples = buffer_.Samples(
      first_keyframe_time_ - kMargin, first_keyframe_time_ + options_.static_init.window + kMargin);
  frontend::StaticInitialization rest = frontend::InitializeStatic(samples, options_.static_init);
  if (rest.at_rest && (rest_translation_ > options_.static_max_translation ||
                       rest_rotation_deg_ > options_.static_max_rotation_deg)) {
    rest.at_rest = false;
    rest.reason = core::StrCat("the keyframes moved ", rest_translation_, " m, ",
                               rest_rotation_deg_, " deg in the window");
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (rest.at_rest) {
    rest_ = std::move(rest);
  } else {
    status_.last_refusal = "static: " + rest.reason;
  }
  static_tried_ = true;  // after rest_: Update must not start a dynamic attempt before it
}

void InertialStage::SyncFromMap(const backend::Map& map) {
  if (!initialized()) return;
  const auto lock = map.ReadLock();
  const std::vector<backend::KeyframeId> ids = map.KeyframeIds();
  if (ids.empty()) return;
  const backend::Keyframe& kf = map.keyframe(ids.back());
  if (reference_ && kf.timestamp < reference_->timestamp - 1e-9) return;  // newer one queued
  reference_ = Reference{
      kf.timestamp, {kf.WorldFromBody(), kf.velocity}, factors::ImuBias::FromData(kf.bias.data())};
  std::lock_guard<std::mutex> status_lock(mutex_);
  status_.bias = reference_->bias;
}

bool InertialStage::Update(backend::Smoother* smoother) {
  std::optional<frontend::StaticInitialization> rest;
  InertialStatus status;
  bool rest_decided = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);  // DecideRest sets rest_ and static_tried_ under it
    rest.swap(rest_);
    status = status_;
    rest_decided = static_tried_;
  }
  if (!status.initialized) {
    if (rest) return InitializeStatic(smoother, *rest);
    if (!rest_decided) return false;  // still waiting for the standstill window
    return InitializeDynamic(smoother, options_.dynamic_init.prior_bias, "dynamic");
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    status_.gravity = smoother->gravity();  // refined by the window (estimate_gravity)
  }
  if (refinements_due_ >= options_.refine_after.size()) return false;
  double newest = 0.0;
  {
    const auto lock = smoother->map().ReadLock();
    const std::vector<backend::KeyframeId> ids = smoother->map().KeyframeIds();
    if (ids.empty()) return false;
    newest = smoother->map().keyframe(ids.back()).timestamp;
  }
  if (newest < status.initialized_at + options_.refine_after[refinements_due_]) return false;
  ++refinements_due_;
  const double initialized_at = status.initialized_at;
  const std::string method = status.method;
  if (!InitializeDynamic(smoother, status.bias, method.c_str())) return false;
  std::lock_guard<std::mutex> lock(mutex_);
  status_.initialized_at = initialized_at;  // the refinement keeps the initialisation's time
  ++status_.refinements;
  return true;
}

bool InertialStage::InitializeStatic(backend::Smoother* smoother,
                                     const frontend::StaticInitialization& rest) {
  std::vector<backend::KeyframeId> ids;
  Eigen::Vector3d gravity;
  {
    const auto lock = smoother->map().ReadLock();
    ids = smoother->map().KeyframeIds();
    if (ids.empty()) return false;
    // At rest the body does not rotate: gravity in the first keyframe's body frame, into W.
    const factors::SO3d world_from_body0 =
        smoother->map().keyframe(ids.front()).WorldFromBody().rotation();
    const Eigen::Vector3d gravity_in_body =
        rest.world_from_body.Inverse() * Eigen::Vector3d(0, 0, -options_.gravity_magnitude);
    gravity = world_from_body0 * gravity_in_body;
  }
  Apply(smoother, gravity, rest.bias, ids,
        std::vector<Eigen::Vector3d>(ids.size(), Eigen::Vector3d::Zero()), "static", 1.0);
  return true;
}

namespace {

// The keyframes of the Map since the last one without a preintegration (the linked chain).
std::vector<std::pair<backend::KeyframeId, frontend::InertialInitKeyframe>> LinkedKeyframes(
    const backend::Map& map) {
  std::vector<std::pair<backend::KeyframeId, frontend::InertialInitKeyframe>> chain;
  for (backend::KeyframeId id : map.KeyframeIds()) {
    const backend::Keyframe& kf = map.keyframe(id);
    if (kf.preintegration == nullptr) chain.clear();
    frontend::InertialInitKeyframe k;
    k.timestamp = kf.timestamp;
    k.world_from_body = kf.WorldFromBody();
    if (!chain.empty()) k.preintegration = kf.preintegration;
    chain.emplace_back(id, std::move(k));
  }
  return chain;
}

}  // namespace

bool InertialStage::InitializeDynamic(backend::Smoother* smoother,
                                      const factors::ImuBias& prior_bias, const char* method) {
  std::vector<std::pair<backend::KeyframeId, frontend::InertialInitKeyframe>> chain;
  {
    const auto lock = smoother->map().ReadLock();
    chain = LinkedKeyframes(smoother->map());
  }
  frontend::InertialInitializerOptions o = options_.dynamic_init;
  o.prior_bias = prior_bias;
  if (static_cast<int>(chain.size()) < o.min_keyframes ||
      chain.back().second.timestamp - chain.front().second.timestamp < o.min_duration) {
    return false;
  }
  std::vector<frontend::InertialInitKeyframe> keyframes;
  std::vector<backend::KeyframeId> ids;
  for (auto& [id, k] : chain) {
    ids.push_back(id);
    keyframes.push_back(std::move(k));
  }
  const frontend::InertialInitialization init = frontend::InitializeInertial(keyframes, o);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++status_.attempts;
    if (!init.success) {
      status_.last_refusal = "dynamic: " + init.reason;
      return false;
    }
  }
  const Eigen::Vector3d gravity =
      init.world_from_gravity * Eigen::Vector3d(0, 0, -options_.gravity_magnitude);
  Apply(smoother, gravity, init.bias, ids, init.velocities, method, init.scale);
  return true;
}

void InertialStage::Apply(backend::Smoother* smoother, const Eigen::Vector3d& gravity,
                          const factors::ImuBias& bias, const std::vector<backend::KeyframeId>& ids,
                          const std::vector<Eigen::Vector3d>& velocities, const char* method,
                          double scale) {
  double timestamp = 0.0;
  {
    const auto lock = smoother->mutable_map()->WriteLock();
    backend::Map& map = *smoother->mutable_map();
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (!map.HasKeyframe(ids[i])) continue;
      map.SetKeyframeVelocityAndBias(ids[i], velocities[i], bias.ToVector());
      const std::shared_ptr<const factors::ImuPreintegration>& p =
          map.keyframe(ids[i]).preintegration;
      if (p != nullptr) {
        auto at_bias = std::make_shared<factors::ImuPreintegration>(*p);
        at_bias->Reintegrate(bias);
        map.SetKeyframePreintegration(ids[i], std::move(at_bias));
      }
      timestamp = map.keyframe(ids[i]).timestamp;
    }
  }
  smoother->SetImuFactors(true, gravity);
  std::lock_guard<std::mutex> lock(mutex_);
  status_.initialized = true;
  status_.method = method;
  status_.initialized_at = timestamp;
  status_.gravity = gravity;
  status_.scale = scale;
  status_.bias = bias;
}

}  // namespace cairn::system
