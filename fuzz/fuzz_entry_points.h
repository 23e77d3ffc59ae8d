// The readers under fuzzing, one entry point each, shared by the libFuzzer targets
// (fuzz_target.cc, CAIRN_BUILD_FUZZERS) and the corpus replay test (replay_test.cc, every build).
//
// Every reader takes a path, so an input is written to the file the entry point reads inside a
// fixture folder (Fixture: a minimal valid dataset layout around it, e.g. mav0/cam0/sensor.yaml and
// two images beside the fuzzed mav0/cam0/data.csv) and the reader runs on it. A reader may throw
// (std::exception with a message): that is the expected answer to bad input; anything else (a
// crash, a hang, a sanitizer report, a non-std exception) is a bug.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace cairn::fuzz {

struct EntryPoint {
  const char* name;        // e.g. "euroc_index" (the fuzzer is cairn_fuzz_<name>)
  const char* input_file;  // the file the input becomes, relative to the fixture folder
  // Runs the reader on the fixture (the input already written to input_file).
  void (*run)(const std::string& fixture);
  // A valid input (written by the project's writer, using `scratch` as a temporary folder).
  std::string (*valid_seed)(const std::string& name, const std::string& scratch);
};

// The io/ and backend/ readers (library cairn_fuzz_readers, fuzz_entry_points.cc).
const std::vector<EntryPoint>& ReaderEntryPoints();
// The YAML configuration (system::LoadSystemOptions) and the bow vocabularies (library
// cairn_fuzz_system, fuzz_system_entry_points.cc: links system/ and plugins/).
const std::vector<EntryPoint>& SystemEntryPoints();
// Both, in a fixed order (cairn_fuzz_system).
const std::vector<EntryPoint>& EntryPoints();
// The entry point named `name` in `entries`; throws std::invalid_argument listing the known names.
const EntryPoint& FindEntryPoint(const std::vector<EntryPoint>& entries, const std::string& name);

// Creates the fixture folders of every entry point under `root` (created if missing).
void CreateFixture(const std::string& root);

// What one input gave.
struct Outcome {
  bool accepted = false;  // the reader returned
  std::string error;      // else its exception's message
};

// Writes `input` to the entry point's file under `root` (a fixture from CreateFixture) and runs
// it. std::exceptions become Outcome::error; anything else propagates.
Outcome RunOne(const EntryPoint& entry, std::string_view input, const std::string& root);

// Seeds of one entry point: (file name, bytes). Files named "valid_*" are accepted by the reader
// (the replay test checks it, so a fixture that stops reaching the parser fails); the others are
// malformed variants. Generated with the project's own writers (WriteRigYaml, WriteG2o, ...).
std::vector<std::pair<std::string, std::string>> Seeds(const EntryPoint& entry,
                                                       const std::string& scratch);

}  // namespace cairn::fuzz
