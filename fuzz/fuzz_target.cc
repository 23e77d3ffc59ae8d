// libFuzzer target for one entry point of fuzz_entry_points.h, chosen at compile time
// (CAIRN_FUZZ_ENTRY_POINT, e.g. "g2o"; CAIRN_FUZZ_SYSTEM_ENTRY_POINT for config and vocabulary,
// which link system/ and plugins/). The fixture lives in $CAIRN_FUZZ_DIR, else under
// /dev/shm (or the temp folder), one per process.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_entry_points.h"

namespace {

const cairn::fuzz::EntryPoint* g_entry = nullptr;
std::string g_root;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  namespace fs = std::filesystem;
  const char* dir = std::getenv("CAIRN_FUZZ_DIR");
  std::error_code ec;
  const fs::path base =
      dir != nullptr
          ? fs::path(dir)
          : (fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path());
  g_root =
      (base / ("cairn_fuzz_" CAIRN_FUZZ_ENTRY_POINT "_" + std::to_string(::getpid()))).string();
  cairn::fuzz::CreateFixture(g_root);
#ifdef CAIRN_FUZZ_SYSTEM_ENTRY_POINT
  const std::vector<cairn::fuzz::EntryPoint>& entries = cairn::fuzz::SystemEntryPoints();
#else
  const std::vector<cairn::fuzz::EntryPoint>& entries = cairn::fuzz::ReaderEntryPoints();
#endif
  g_entry = &cairn::fuzz::FindEntryPoint(entries, CAIRN_FUZZ_ENTRY_POINT);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cairn::fuzz::RunOne(*g_entry, std::string_view(reinterpret_cast<const char*>(data), size),
                      g_root);
  return 0;
}
