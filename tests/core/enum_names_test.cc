// core/enum_names.h: one table gives ToString, FromString (errors list the names) and Names.
#include "cairn/core/enum_names.h"

#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace cairn::core {
namespace {

using ::testing::ElementsAre;
using ::testing::ThrowsMessage;

enum class Colour { kRed, kGreen, kBlue };

constexpr EnumNames<Colour, 4> kColourNames("colour", {{{Colour::kRed, "red"},
                                                        {Colour::kGreen, "green"},
                                                        {Colour::kBlue, "blue"},
                                                        {Colour::kGreen, "verde"}}});

TEST(EnumNamesTest, RoundTripsEveryValue) {
  for (const Colour c : {Colour::kRed, Colour::kGreen, Colour::kBlue}) {
    EXPECT_EQ(kColourNames.FromString(kColourNames.ToString(c)), c);
  }
  EXPECT_STREQ(kColourNames.ToString(Colour::kBlue), "blue");
  EXPECT_STREQ(kColourNames.what(), "colour");
}

TEST(EnumNamesTest, AliasesMapToTheirValueAndToStringGivesTheFirstName) {
  EXPECT_EQ(kColourNames.FromString("verde"), Colour::kGreen);
  EXPECT_STREQ(kColourNames.ToString(Colour::kGreen), "green");
  EXPECT_TRUE(kColourNames.Has("verde"));
  EXPECT_FALSE(kColourNames.Has("Green"));  // case-sensitive
}

TEST(EnumNamesTest, UnknownNamesListTheKnownOnes) {
  EXPECT_THAT([] { kColourNames.FromString("purple"); },
              ThrowsMessage<std::invalid_argument>(
                  "unknown colour 'purple' (known: red, green, blue, verde)"));
  EXPECT_THROW(kColourNames.FromString(""), std::invalid_argument);
  EXPECT_THAT(kColourNames.Names(), ElementsAre("red", "green", "blue", "verde"));
}

TEST(EnumNamesTest, ValueOutsideTheTableIsUnknown) {
  EXPECT_STREQ(kColourNames.ToString(static_cast<Colour>(42)), "unknown");
}

}  // namespace
}  // namespace cairn::core
