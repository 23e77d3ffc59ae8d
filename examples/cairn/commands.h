// Subcommands of the `cairn` tool that live in their own files. Each Register...Command adds one
// subcommand to `app` and does its work in the subcommand's CLI11 callback; a std::exception thrown
// there is printed by main() as "cairn: <what>" with exit status 1.
#pragma once

#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

// Thrown by a command that ends with a status other than 1: main() prints "cairn: <what>" and
// returns `status` (e.g. 130 after an interrupt).
class CommandExit : public std::runtime_error {
 public:
  CommandExit(int status, const std::string& what) : std::runtime_error(what), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

// Rejects an empty path argument (`--out ""` would write nothing and exit 0).
inline const CLI::Validator kNonEmptyPath(
    [](std::string& value) {
      return value.empty() ? std::string("must not be empty") : std::string();
    },
    "PATH", "NonEmptyPath");

// A count or index: digits only ("-1" would wrap round an unsigned option).
inline const CLI::Validator kNonNegativeInteger(
    [](std::string& value) {
      const bool digits =
          !value.empty() && value.find_first_not_of("0123456789") == std::string::npos;
      return digits ? std::string() : "must be a non-negative integer (got '" + value + "')";
    },
    "UINT", "NonNegativeInteger");

// Registers every subcommand below; one line per command in commands.cc.
void RegisterExtraCommands(CLI::App* app);

// `cairn sim`: render a simulated sequence (sim_command.cc).
void RegisterSimCommand(CLI::App* app);

// `cairn run`: visual SLAM on a dataset (run_command.cc).
void RegisterRunCommand(CLI::App* app);

// `cairn demo`: render a built-in stereo sequence and run stereo SLAM on it (demo_command.cc).
void RegisterDemoCommand(CLI::App* app);

// `cairn vocab train|info`: bag-of-words vocabularies (vocab_command.cc).
void RegisterVocabCommand(CLI::App* app);
