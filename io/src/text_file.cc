#include "text_file.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace cairn::io::internal {

File OpenForWriting(const std::string& path) { return File(path); }

void FinishWriting(File f, const std::string& path) { f.Commit(); }

std::string Location(const std::string& file, std::size_t line) {
  return ParseError::Location(file, line);
}

// Reads `path` line by line, calling visit(line_number, line) for every line that is neither
// blank nor a '#' comment (after stripping a trailing '\r').
void ForEachDataLine(const std::string& path,
                     const std::function<void(std::size_t, std::string_view)>& visit) {
  std::ifstream in(path);
  if (!in) {
    throw ParseError(path, 0,
                     std::string("cannot open for reading (") + std::strerror(errno) + ")");
  }
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    std::string_view view(line);
    if (!view.empty() && view.back() == '\r') view.remove_suffix(1);
    const std::size_t first = view.find_first_not_of(" \t");
    if (first == std::string_view::npos || view[first] == '#') continue;
    visit(line_number, view.substr(first));
  }
  if (in.bad()) throw ParseError(path, line_number, "read error");
}

// Splits on any of `separators`, trimming blanks. With whitespace separators, runs of blanks
// count as one separator; with ',' every comma separates (an empty field is kept, and rejected
// later as non-numeric).
std::vector<std::string_view> Split(std::string_view line, bool comma_separated) {
  std::vector<std::string_view> fields;
  if (comma_separated) {
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      std::string_view field = line.substr(
          start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
      const std::size_t b = field.find_first_not_of(" \t");
      const std::size_t e = field.find_last_not_of(" \t");
      fields.push_back(b == std::string_view::npos ? std::string_view()
                                                   : field.substr(b, e - b + 1));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
  } else {
    std::size_t pos = 0;
    while (pos < line.size()) {
      const std::size_t b = line.find_first_not_of(" \t", pos);
      if (b == std::string_view::npos) break;
      std::size_t e = line.find_first_of(" \t", b);
      if (e == std::string_view::npos) e = line.size();
      fields.push_back(line.substr(b, e - b));
      pos = e;
    }
  }
  return fields;
}

// Parses every field as a double (locale independent).
std::vector<double> ParseNumbers(const std::vector<std::string_view>& fields,
                                 const std::string& path, std::size_t line_number,
                                 bool allow_non_finite) {
  std::vector<double> values(fields.size());
  for (std::size_t i = 0; i < fields.size(); ++i) {
    std::string_view f = fields[i];
    if (!f.empty() && f.front() == '+') f.remove_prefix(1);
    const char* end = f.data() + f.size();
    const auto [ptr, ec] = std::from_chars(f.data(), end, values[i]);
    if (f.empty() || ec != std::errc() || ptr != end) {
      throw ParseError(
          path, line_number,
          "column " + std::to_string(i + 1) + ": '" + std::string(fields[i]) + "' is not a number");
    }
    if (!allow_non_finite && !std::isfinite(values[i])) {
      throw ParseError(path, line_number,
                       "column " + std::to_string(i + 1) + ": non-finite value '" +
                           std::string(fields[i]) + "'");
    }
  }
  return values;
}

std::vector<double> ParseLine(std::string_view line, bool comma_separated,
                              const std::vector<std::size_t>& allowed_columns,
                              const std::string& path, std::size_t line_number) {
  const std::vector<std::string_view> fields = Split(line, comma_separated);
  bool ok = false;
  for (const std::size_t n : allowed_columns) ok = ok || fields.size() == n;
  if (!ok) {
    std::string expected = std::to_string(allowed_columns[0]);
    for (std::size_t i = 1; i < allowed_columns.size(); ++i) {
      expected += " or " + std::to_string(allowed_columns[i]);
    }
    throw ParseError(path, line_number,
                     "expected " + expected + " columns, found " + std::to_string(fields.size()));
  }
  return ParseNumbers(fields, path, line_number);
}

std::vector<std::string_view> SplitExactly(std::string_view line, bool comma_separated,
                                           std::size_t columns, const std::string& path,
                                           std::size_t line_number) {
  std::vector<std::string_view> fields = Split(line, comma_separated);
  if (fields.size() != columns) {
    throw ParseError(
        path, line_number,
        "expected " + std::to_string(columns) + " columns, found " + std::to_string(fields.size()));
  }
  return fields;
}

std::int64_t ParseNanoseconds(std::string_view field, const std::string& what,
                              const std::string& path, std::size_t line_number) {
  std::string_view f = field;
  if (!f.empty() && f.front() == '+') f.remove_prefix(1);
  std::int64_t value = 0;
  const char* end = f.data() + f.size();
  const auto [ptr, ec] = std::from_chars(f.data(), end, value);
  if (f.empty() || ec != std::errc() || ptr != end || value < 0) {
    throw ParseError(
        path, line_number,
        what + ": '" + std::string(field) + "' is not a timestamp in integer nanoseconds");
  }
  return value;
}

std::int64_t ParseSecondsAsNanoseconds(std::string_view field, const std::string& what,
                                       const std::string& path, std::size_t line_number) {
  const auto fail = [&]() {
    throw ParseError(path, line_number,
                     what + ": '" + std::string(field) + "' is not a time in seconds");
  };
  std::string_view f = field;
  if (!f.empty() && f.front() == '+') f.remove_prefix(1);
  if (f.empty()) fail();
  if (f.find_first_of("eE") != std::string_view::npos) {
    double seconds = 0.0;
    const char* end = f.data() + f.size();
    const auto [ptr, ec] = std::from_chars(f.data(), end, seconds);
    if (ec != std::errc() || ptr != end || !std::isfinite(seconds) || seconds < 0.0 ||
        seconds > 9.2e9) {
      fail();
    }
    return std::llround(seconds * 1e9);
  }
  const std::size_t dot = f.find('.');
  const std::string_view whole = f.substr(0, dot);
  const std::string_view fraction =
      dot == std::string_view::npos ? std::string_view() : f.substr(dot + 1);
  if (whole.empty() && fraction.empty()) fail();
  std::int64_t seconds = 0;
  if (!whole.empty()) {
    const auto [ptr, ec] = std::from_chars(whole.data(), whole.data() + whole.size(), seconds);
    if (ec != std::errc() || ptr != whole.data() + whole.size() || seconds < 0 ||
        seconds > 9'000'000'000LL) {
      fail();
    }
  }
  std::int64_t nanoseconds = 0;
  for (std::size_t i = 0; i < fraction.size(); ++i) {
    const char c = fraction[i];
    if (c < '0' || c > '9') fail();
    if (i < 9) {
      nanoseconds = nanoseconds * 10 + (c - '0');
    } else if (i == 9 && c >= '5') {
      ++nanoseconds;  // Round half up on the tenth decimal.
    }
  }
  for (std::size_t i = fraction.size(); i < 9; ++i) nanoseconds *= 10;
  return seconds * 1'000'000'000LL + nanoseconds;
}

void CheckIncreasing(std::int64_t previous, std::int64_t current, bool has_previous,
                     const std::string& path, std::size_t line_number) {
  if (!has_previous) return;
  if (current == previous) {
    throw ParseError(path, line_number, "duplicate timestamp " + std::to_string(current) + " ns");
  }
  if (current < previous) {
    throw ParseError(path, line_number,
                     "non-monotonic timestamp " + std::to_string(current) + " ns after " +
                         std::to_string(previous) + " ns");
  }
}

}  // namespace cairn::io::internal
