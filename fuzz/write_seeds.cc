// cairn_fuzz_seeds OUT: writes the seed corpus of every entry point to OUT/<entry point>/
// (fuzz_entry_points.h Seeds), for run_fuzzers.sh.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>

#include "fuzz_entry_points.h"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  if (argc != 2) {
    std::fprintf(stderr, "usage: cairn_fuzz_seeds OUT_DIR\n");
    return 2;
  }
  try {
    const fs::path out(argv[1]);
    for (const cairn::fuzz::EntryPoint& e : cairn::fuzz::EntryPoints()) {
      const fs::path dir = out / e.name;
      fs::create_directories(dir);
      for (const auto& [name, bytes] : cairn::fuzz::Seeds(e, (out / ".scratch").string())) {
        std::ofstream f(dir / name, std::ios::binary | std::ios::trunc);
        f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        if (!f) throw std::runtime_error("cannot write " + (dir / name).string());
      }
    }
    fs::remove_all(out / ".scratch");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cairn_fuzz_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
