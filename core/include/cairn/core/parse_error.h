// ParseError: malformed input read from a file (configuration, trajectory, dataset, calibration),
// located by file and 1-based line. Every reader and loader throws it (io::ParseError is this
// type), so that callers catch one type and print "<file>:<line>: <what>".
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>

namespace cairn::core {

class ParseError : public std::runtime_error {
 public:
  // what() is "<file>:<line>: <what>", or "<file>: <what>" when line == 0 (the error concerns the
  // whole file, e.g. it cannot be opened).
  ParseError(const std::string& file, std::size_t line, const std::string& what)
      : std::runtime_error(Location(file, line) + ": " + what), file_(file), line_(line) {}

  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }

  // "<file>:<line>", or "<file>" when line == 0.
  static std::string Location(const std::string& file, std::size_t line) {
    return line == 0 ? file : file + ":" + std::to_string(line);
  }

 private:
  std::string file_;
  std::size_t line_;
};

}  // namespace cairn::core
