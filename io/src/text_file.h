// Internal helpers of cairn::io for line-oriented text files (not installed): iteration over the
// data lines of a file, field splitting and strict, locale-independent number parsing. Every
// error is a ParseError "<file>:<line>: <what>".
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "cairn/io/output_file.h"
#include "cairn/io/trajectory_io.h"

namespace cairn::io::internal {

// The writers' files: whole or absent (output_file.h).
using File = OutputFile;

// Opens `path` for writing (a temporary file beside it); throws std::runtime_error naming the
// file and the reason.
File OpenForWriting(const std::string& path);
// Flushes, closes and renames `f` over its path; throws std::runtime_error naming the file when
// a write, the close or the rename failed (the temporary file is then removed).
void FinishWriting(File f, const std::string& path);

// Reads `path` line by line, calling visit(line_number, line) for every line that is neither
// blank nor a '#' comment (after stripping a trailing '\r' and leading blanks). Line numbers start
// at 1. Throws ParseError(path, 0, ...) when the file cannot be opened.
void ForEachDataLine(const std::string& path,
                     const std::function<void(std::size_t, std::string_view)>& visit);

// Splits on commas (every comma separates; fields are trimmed, empty fields kept) or on runs of
// blanks.
std::vector<std::string_view> Split(std::string_view line, bool comma_separated);

// Parses every field as a finite double (allow_non_finite: "nan", "inf" and "-inf" too); the
// message names the 1-based column.
std::vector<double> ParseNumbers(const std::vector<std::string_view>& fields,
                                 const std::string& path, std::size_t line_number,
                                 bool allow_non_finite = false);

// Split + a column-count check against allowed_columns + ParseNumbers.
std::vector<double> ParseLine(std::string_view line, bool comma_separated,
                              const std::vector<std::size_t>& allowed_columns,
                              const std::string& path, std::size_t line_number);

// Split + a column-count check (exactly `columns`), fields as strings.
std::vector<std::string_view> SplitExactly(std::string_view line, bool comma_separated,
                                           std::size_t columns, const std::string& path,
                                           std::size_t line_number);

// Integer nanoseconds (EuRoC/ASL timestamps): an optional '+', digits only, within int64.
// `what` names the field in the message.
std::int64_t ParseNanoseconds(std::string_view field, const std::string& what,
                              const std::string& path, std::size_t line_number);

// Seconds written as a decimal ("1341847980.722988", TUM) converted EXACTLY to integer
// nanoseconds (digits past the ninth decimal are rounded half up); a number in exponent notation
// ("1.037359e-01", KITTI times) is parsed as a double and rounded to the nearest nanosecond.
std::int64_t ParseSecondsAsNanoseconds(std::string_view field, const std::string& what,
                                       const std::string& path, std::size_t line_number);

// Throws ParseError when `current` is not strictly after `previous` (has_previous false: no
// check): "duplicate timestamp <t>" or "non-monotonic timestamp <t> after <previous>" (both in
// nanoseconds).
void CheckIncreasing(std::int64_t previous, std::int64_t current, bool has_previous,
                     const std::string& path, std::size_t line_number);

// "<file>" or "<file>:<line>".
std::string Location(const std::string& file, std::size_t line);

}  // namespace cairn::io::internal
