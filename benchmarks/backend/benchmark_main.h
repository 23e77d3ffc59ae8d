// The main() of the whole-run benchmark drivers of backend/: an exception that escapes the run (a
// bad option, unreadable input) ends it with its message on stderr and exit status 1.
#pragma once

#include <cstdio>
#include <exception>

namespace cairn::benchmarks {

inline int RunOrReport(int (*run)(int, char**), int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", argv[0], e.what());
    return 1;
  }
}

}  // namespace cairn::benchmarks
