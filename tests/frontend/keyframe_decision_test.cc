// The keyframe decision's rules one at a time (keyframe_decision.h). ORB-SLAM's: the tracking
// drop c2 is necessary for c1a/c1b/c1c, c3 forces a keyframe, c0 forbids one, the close-point
// rule is evaluated at most once and only where it decides. The eager rule (the default): any
// condition alone. The rule names round-trip.
#include "cairn/frontend/keyframe_decision.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace cairn::frontend {
namespace {

KeyframeRules OrbSlam() {
  KeyframeRules rules;
  rules.rule = KeyframeRule::kOrbSlam;
  return rules;
}

KeyframeEvidence Evidence(int tracked, int reference, bool idle = true) {
  KeyframeEvidence e;
  e.frames_since_keyframe = 5;
  e.seconds_since_keyframe = 0.25;
  e.tracked = tracked;
  e.reference_tracked = reference;
  e.mapper_idle = idle;
  return e;
}

TEST(KeyframeDecisionTest, NeedsATrackingDropWhenTheMapperIsIdle) {
  const KeyframeRules rules = OrbSlam();  // ratio 0.75
  EXPECT_FALSE(NeedKeyframe(rules, Evidence(80, 100)));
  EXPECT_FALSE(NeedKeyframe(rules, Evidence(75, 100)));  // strictly below the ratio
  EXPECT_TRUE(NeedKeyframe(rules, Evidence(74, 100)));
}

TEST(KeyframeDecisionTest, TimeAloneDoesNotMakeAKeyframe) {
  const KeyframeRules rules = OrbSlam();
  KeyframeEvidence e = Evidence(90, 100);
  e.frames_since_keyframe = 1000;
  e.seconds_since_keyframe = 50.0;
  EXPECT_FALSE(NeedKeyframe(rules, e));
}

TEST(KeyframeDecisionTest, ABusyMapperWaitsForTheIntervalOrWeakTracking) {
  const KeyframeRules rules = OrbSlam();  // max_frames 20, max_interval 1 s, weak ratio 0.25
  KeyframeEvidence e = Evidence(60, 100, /*idle=*/false);
  EXPECT_FALSE(NeedKeyframe(rules, e));  // dropped, but the mapper is busy
  e.frames_since_keyframe = 20;
  EXPECT_TRUE(NeedKeyframe(rules, e));  // c1a (frames)
  e.frames_since_keyframe = 5;
  e.seconds_since_keyframe = 1.0;
  EXPECT_TRUE(NeedKeyframe(rules, e));  // c1a (seconds)
  // c1c: weak tracking in stereo / RGB-D only.
  KeyframeEvidence weak = Evidence(20, 100, /*idle=*/false);
  EXPECT_FALSE(NeedKeyframe(rules, weak));  // mono: no close-point rule given
  weak.need_close_points = [] { return false; };
  EXPECT_TRUE(NeedKeyframe(rules, weak));
}

TEST(KeyframeDecisionTest, TooFewTrackedPointsMakeNoKeyframe) {
  KeyframeRules rules = OrbSlam();
  rules.min_tracked = 15;
  EXPECT_FALSE(NeedKeyframe(rules, Evidence(15, 100)));
  EXPECT_TRUE(NeedKeyframe(rules, Evidence(16, 100)));
}

TEST(KeyframeDecisionTest, TheClosePointRuleReplacesTheDropAndRunsOnlyWhereItDecides) {
  const KeyframeRules rules = OrbSlam();
  int calls = 0;
  KeyframeEvidence e = Evidence(90, 100);
  e.need_close_points = [&calls] {
    ++calls;
    return true;
  };
  EXPECT_TRUE(NeedKeyframe(rules, e));  // no drop, but close points are needed
  EXPECT_EQ(calls, 1);
  calls = 0;
  KeyframeEvidence dropped = Evidence(50, 100, /*idle=*/false);
  dropped.need_close_points = e.need_close_points;
  dropped.need_close_points = [&calls] {
    ++calls;
    return true;
  };
  EXPECT_TRUE(NeedKeyframe(rules, dropped));  // c2 by the drop; c1c asks the rule once
  EXPECT_EQ(calls, 1);
  calls = 0;
  KeyframeEvidence idle_drop = Evidence(50, 100);
  idle_drop.need_close_points = dropped.need_close_points;
  EXPECT_TRUE(NeedKeyframe(rules, idle_drop));  // decided without the rule
  EXPECT_EQ(calls, 0);
}

TEST(KeyframeDecisionTest, MinFramesForbidsAndTheForcedIntervalForces) {
  KeyframeRules rules = OrbSlam();
  rules.min_frames = 6;
  rules.forced_interval = 0.5;
  KeyframeEvidence e = Evidence(10, 100);  // dropped
  EXPECT_FALSE(NeedKeyframe(rules, e));    // 5 frames < min_frames
  e.frames_since_keyframe = 6;
  e.tracked = 100;  // no drop
  EXPECT_FALSE(NeedKeyframe(rules, e));
  e.seconds_since_keyframe = 0.5;
  EXPECT_TRUE(NeedKeyframe(rules, e));  // c3
  rules.forced_interval = 0.0;          // off
  EXPECT_FALSE(NeedKeyframe(rules, e));
}

TEST(KeyframeDecisionTest, TheEagerRuleMakesAKeyframeOnAnyCondition) {
  const KeyframeRules rules;  // the default
  ASSERT_EQ(rules.rule, KeyframeRule::kEager);
  KeyframeEvidence e = Evidence(90, 100, /*idle=*/false);
  EXPECT_FALSE(NeedKeyframe(rules, e));
  e.frames_since_keyframe = 20;
  EXPECT_TRUE(NeedKeyframe(rules, e));  // the interval alone
  e.frames_since_keyframe = 5;
  e.seconds_since_keyframe = 1.0;
  EXPECT_TRUE(NeedKeyframe(rules, e));
  e.seconds_since_keyframe = 0.1;
  e.tracked = 74;
  EXPECT_TRUE(NeedKeyframe(rules, e));  // the drop alone, mapper busy
  e.tracked = 90;
  e.need_close_points = [] { return true; };
  EXPECT_TRUE(NeedKeyframe(rules, e));
}

TEST(KeyframeDecisionTest, RuleNamesRoundTrip) {
  for (KeyframeRule r : {KeyframeRule::kEager, KeyframeRule::kOrbSlam}) {
    EXPECT_EQ(KeyframeRuleFromString(ToString(r)), r);
  }
  EXPECT_STREQ(ToString(KeyframeRule::kOrbSlam), "orbslam");
  EXPECT_THROW(KeyframeRuleFromString("sometimes"), std::invalid_argument);
}

}  // namespace
}  // namespace cairn::frontend
