// Enum <-> string conversion from one table per enum (STYLE.md 8: enums have ToString /
// FromString), instead of a switch and an if-chain written by hand for each:
//
//   // in the .cc next to the enum:
//   constexpr core::EnumNames<SensorMode, 3> kSensorModeNames("sensor mode",
//       {{{SensorMode::kMono, "mono"}, {SensorMode::kStereo, "stereo"}, {SensorMode::kRgbd,
//       "rgbd"}}});
//   const char* ToString(SensorMode m) { return kSensorModeNames.ToString(m); }
//   SensorMode SensorModeFromString(const std::string& s) { return kSensorModeNames.FromString(s);
//   }
//
// FromString throws std::invalid_argument "unknown <what> '<name>' (known: a, b, c)" (names in
// table order). Several names may map to one value (aliases): ToString gives the first.
#pragma once

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cairn/core/strings.h"

namespace cairn::core {

template <typename Enum, std::size_t N>
class EnumNames {
 public:
  using Entry = std::pair<Enum, const char*>;

  // `what` names the enum in messages ("sensor mode"); `entries` pairs values with names.
  constexpr EnumNames(const char* what, const std::array<Entry, N>& entries)
      : what_(what), entries_(entries) {}

  // The first name of `value`; "unknown" for a value not in the table (e.g. a cast integer).
  const char* ToString(Enum value) const {
    for (const Entry& e : entries_) {
      if (e.first == value) return e.second;
    }
    return "unknown";
  }

  // The value named `name` (exact, case-sensitive); throws std::invalid_argument listing the
  // known names.
  Enum FromString(std::string_view name) const {
    for (const Entry& e : entries_) {
      if (name == e.second) return e.first;
    }
    throw std::invalid_argument("unknown " + std::string(what_) + " '" + std::string(name) +
                                "' (known: " + Join(Names()) + ")");
  }

  // True when `name` names a value.
  bool Has(std::string_view name) const {
    for (const Entry& e : entries_) {
      if (name == e.second) return true;
    }
    return false;
  }

  // Every name, in table order.
  std::vector<std::string> Names() const {
    std::vector<std::string> names;
    for (const Entry& e : entries_) names.emplace_back(e.second);
    return names;
  }

  const char* what() const { return what_; }

 private:
  const char* what_;
  std::array<Entry, N> entries_;
};

}  // namespace cairn::core
