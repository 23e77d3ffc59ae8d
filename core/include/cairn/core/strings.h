// Small string helpers shared by every module: concatenation of mixed values and joining.
#pragma once

#include <sstream>
#include <string>
#include <string_view>
#include <utility>

namespace cairn::core {

// The concatenation of `parts` as operator<< writes them ("a", 3, 'b', 1.5 -> "a3b1.5").
template <typename... Parts>
std::string StrCat(const Parts&... parts) {
  std::ostringstream out;
  ((out << parts), ...);
  return out.str();
}

// `x` with `digits` significant digits (17, the default, round-trips every double exactly).
inline std::string FormatDouble(double x, int digits = 17) {
  std::ostringstream out;
  out.precision(digits);
  out << x;
  return out.str();
}

// The elements of `names` separated by `separator`; `empty` when there are none
// (Join({"a", "b"}) == "a, b", Join({}) == "none").
template <typename Container>
std::string Join(const Container& names, std::string_view separator = ", ",
                 std::string_view empty = "none") {
  std::string out;
  bool first = true;
  for (const auto& name : names) {
    if (!first) out += separator;
    out += name;
    first = false;
  }
  return first ? std::string(empty) : out;
}

}  // namespace cairn::core
