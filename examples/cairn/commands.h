// Subcommands of the `cairn` tool that live in their own files. Each Register...Command adds one
// subcommand to `app` and does its work in the subcommand's CLI11 callback; a std::exception thrown
// there is printed by main() as "cairn: <what>" with exit status 1.
#pragma once

#include <CLI/CLI.hpp>

// Registers every subcommand below; one line per command in commands.cc.
void RegisterExtraCommands(CLI::App* app);

// `cairn sim`: render a simulated sequence (sim_command.cc).
void RegisterSimCommand(CLI::App* app);

// `cairn run`: visual SLAM on a dataset (run_command.cc).
void RegisterRunCommand(CLI::App* app);

// `cairn demo`: render a built-in stereo sequence and run stereo SLAM on it (demo_command.cc).
void RegisterDemoCommand(CLI::App* app);
