#include "cairn/frontend/keyframe_decision.h"

#include "cairn/core/enum_names.h"

namespace cairn::frontend {

namespace {

constexpr core::EnumNames<KeyframeRule, 2> kKeyframeRuleNames(
    "keyframe_rule", {{{KeyframeRule::kEager, "eager"}, {KeyframeRule::kOrbSlam, "orbslam"}}});

bool NeedKeyframeEager(const KeyframeRules& rules, const KeyframeEvidence& e) {
  if (e.frames_since_keyframe >= rules.max_frames) return true;
  if (e.seconds_since_keyframe >= rules.max_interval) return true;
  if (e.tracked < rules.tracked_ratio * e.reference_tracked) return true;
  return e.need_close_points && e.need_close_points();
}

}  // namespace

const char* ToString(KeyframeRule rule) { return kKeyframeRuleNames.ToString(rule); }
KeyframeRule KeyframeRuleFromString(const std::string& name) {
  return kKeyframeRuleNames.FromString(name);
}

bool NeedKeyframe(const KeyframeRules& rules, const KeyframeEvidence& e) {
  if (e.frames_since_keyframe < rules.min_frames) return false;
  if (rules.forced_interval > 0 && e.seconds_since_keyframe >= rules.forced_interval) return true;
  if (rules.rule == KeyframeRule::kEager) return NeedKeyframeEager(rules, e);
  // The close-point rule at most once, and only where it decides.
  int close = -1;
  auto need_close = [&]() {
    if (close < 0) close = e.need_close_points && e.need_close_points() ? 1 : 0;
    return close == 1;
  };
  const bool dropped = e.tracked < rules.tracked_ratio * e.reference_tracked;
  const bool c2 = e.tracked > rules.min_tracked && (dropped || need_close());
  if (!c2) return false;
  const bool c1a =
      e.frames_since_keyframe >= rules.max_frames || e.seconds_since_keyframe >= rules.max_interval;
  if (c1a || e.mapper_idle) return true;
  const bool weak = e.tracked < rules.weak_ratio * e.reference_tracked;
  return e.need_close_points && (weak || need_close());
}

}  // namespace cairn::frontend
