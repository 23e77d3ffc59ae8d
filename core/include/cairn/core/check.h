// Checks of user input and invariants (STYLE.md 10: errors in three tiers).
//
//  - Bad user input (options, data, API arguments): Require / Fail throw std::invalid_argument
//    whose message is the concatenation of the parts (StrCat), built only on failure:
//      core::Require(n >= 1, "OrbExtractorOptions.num_features must be >= 1, got ", n);
//    Checker prefixes every message with an owner ("OrbExtractorOptions."), for Options::Check():
//      const core::Checker check("OrbExtractorOptions");
//      check(n >= 1, "num_features must be >= 1");  // "OrbExtractorOptions.num_features ..."
//    RequirePositive / RequireFinite name "<owner>.<field>" and the value.
//  - Broken invariants (a bug, not the user's input): RequireInvariant throws std::logic_error
//    "invariant broken: ...".
//  - Numerical failure inside a cost function returns false (Ceres) and is not handled here.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>

#include "cairn/core/strings.h"

namespace cairn::core {

// Throws std::invalid_argument(StrCat(parts...)).
template <typename... Parts>
[[noreturn]] void Fail(const Parts&... parts) {
  throw std::invalid_argument(StrCat(parts...));
}

// Throws std::invalid_argument(StrCat(parts...)) unless `ok`.
template <typename... Parts>
void Require(bool ok, const Parts&... parts) {
  if (!ok) Fail(parts...);
}

// Throws std::logic_error("invariant broken: " + StrCat(parts...)) unless `ok`.
template <typename... Parts>
void RequireInvariant(bool ok, const Parts&... parts) {
  if (!ok) throw std::logic_error(StrCat("invariant broken: ", parts...));
}

// "<owner>.<field> must be finite and positive, got <value>" unless value is finite and > 0.
inline void RequirePositive(std::string_view owner, std::string_view field, double value) {
  Require(std::isfinite(value) && value > 0.0, owner, ".", field,
          " must be finite and positive, got ", value);
}

// "<owner>.<field> must be finite, got <value>" unless value is finite.
inline void RequireFinite(std::string_view owner, std::string_view field, double value) {
  Require(std::isfinite(value), owner, ".", field, " must be finite, got ", value);
}

// Require with a fixed owner prefix "<owner>." (empty owner: no prefix).
class Checker {
 public:
  explicit Checker(const std::string& owner) : prefix_(owner.empty() ? owner : owner + ".") {}

  template <typename... Parts>
  void operator()(bool ok, const Parts&... parts) const {
    if (!ok) core::Fail(prefix_, parts...);
  }
  template <typename... Parts>
  [[noreturn]] void Fail(const Parts&... parts) const {
    core::Fail(prefix_, parts...);
  }

 private:
  std::string prefix_;
};

}  // namespace cairn::core
