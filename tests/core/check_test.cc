// core/check.h and core/strings.h: messages built from their parts, thrown only on failure.
#include "cairn/core/check.h"

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cairn/core/strings.h"

namespace cairn::core {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

TEST(StringsTest, StrCatAndJoin) {
  EXPECT_EQ(StrCat("n = ", 3, ", x = ", 1.5, ", c = ", 'c'), "n = 3, x = 1.5, c = c");
  EXPECT_EQ(StrCat(), "");
  EXPECT_EQ(Join(std::vector<std::string>{"a", "b", "c"}), "a, b, c");
  EXPECT_EQ(Join(std::vector<std::string>{"a", "b"}, "|"), "a|b");
  EXPECT_EQ(Join(std::vector<std::string>{}), "none");
  EXPECT_EQ(Join(std::vector<std::string>{}, ", ", ""), "");
  EXPECT_EQ(Join(std::vector<std::string>{"only"}), "only");
}

TEST(CheckTest, RequireThrowsTheConcatenatedMessageOnlyOnFailure) {
  EXPECT_NO_THROW(Require(true, "never ", "built"));
  EXPECT_THAT([] { Require(false, "num_features must be >= 1, got ", 0); },
              ThrowsMessage<std::invalid_argument>("num_features must be >= 1, got 0"));
  EXPECT_THAT([] { Fail("bad ", 2.5); }, ThrowsMessage<std::invalid_argument>("bad 2.5"));
}

TEST(CheckTest, FieldChecksNameOwnerFieldAndValue) {
  EXPECT_NO_THROW(RequirePositive("ImuNoise", "gyro_noise_density", 0.5));
  EXPECT_THAT([] { RequirePositive("ImuNoise", "gyro_noise_density", 0.0); },
              ThrowsMessage<std::invalid_argument>(
                  "ImuNoise.gyro_noise_density must be finite and positive, got 0"));
  EXPECT_THROW(RequirePositive("A", "b", std::numeric_limits<double>::infinity()),
               std::invalid_argument);
  EXPECT_THROW(RequirePositive("A", "b", std::numeric_limits<double>::quiet_NaN()),
               std::invalid_argument);
  EXPECT_NO_THROW(RequireFinite("A", "b", -3.0));
  EXPECT_THAT([] { RequireFinite("A", "b", std::numeric_limits<double>::quiet_NaN()); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("A.b must be finite")));
}

TEST(CheckTest, CheckerPrefixesTheOwner) {
  const Checker check("OrbMatcherOptions");
  EXPECT_NO_THROW(check(true, "ratio must be in (0, 1]"));
  EXPECT_THAT(
      [&] { check(false, "ratio must be in (0, 1], got ", 1.5); },
      ThrowsMessage<std::invalid_argument>("OrbMatcherOptions.ratio must be in (0, 1], got 1.5"));
  EXPECT_THAT([&] { check.Fail("histogram_keep too large"); },
              ThrowsMessage<std::invalid_argument>("OrbMatcherOptions.histogram_keep too large"));
  const Checker plain("");
  EXPECT_THAT([&] { plain(false, "no prefix"); },
              ThrowsMessage<std::invalid_argument>("no prefix"));
}

TEST(CheckTest, InvariantsAreLogicErrors) {
  EXPECT_NO_THROW(RequireInvariant(true, "fine"));
  EXPECT_THAT([] { RequireInvariant(false, "landmark ", 7, " has no observation"); },
              ThrowsMessage<std::logic_error>("invariant broken: landmark 7 has no observation"));
  // A logic_error is not an invalid_argument: user-input handlers do not swallow bugs.
  try {
    RequireInvariant(false, "x");
  } catch (const std::invalid_argument&) {
    FAIL() << "an invariant must not be reported as bad input";
  } catch (const std::logic_error&) {
  }
}

}  // namespace
}  // namespace cairn::core
