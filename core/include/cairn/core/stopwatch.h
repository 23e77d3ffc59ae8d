// Wall-clock intervals on the steady clock, for the timings in Summary structs, and the calling
// thread's CPU time (figures that hold on a loaded machine).
#pragma once

#include <chrono>
#include <ctime>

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

// CPU time consumed by the calling thread so far [s] (CLOCK_THREAD_CPUTIME_ID): unlike wall time,
// it does not grow while other processes hold the cores.
inline double ThreadCpuSeconds() {
  std::timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

}  // namespace cairn::core
