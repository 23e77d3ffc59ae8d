// Wall-clock intervals on the steady clock, for the timings in Summary structs.
#pragma once

#include <chrono>

namespace cairn::core {

using SteadyClock = std::chrono::steady_clock;

// Milliseconds from `a` to `b`.
inline double MillisecondsBetween(SteadyClock::time_point a, SteadyClock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Seconds from `since` to now.
inline double SecondsSince(SteadyClock::time_point since) {
  return std::chrono::duration<double>(SteadyClock::now() - since).count();
}

}  // namespace cairn::core
