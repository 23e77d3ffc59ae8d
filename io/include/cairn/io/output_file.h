// Output files that are either whole or absent.
//
// An OutputFile writes into a temporary file beside its path ("<path>.tmp.<pid>"); Commit()
// flushes and closes it, checking every error, and renames it over the path. Destroyed without a
// successful Commit() (an error, an exception on the way), it removes the temporary file, so the
// path keeps its earlier content (or stays absent) and no truncated file is ever left. A path
// that exists and is not a regular file (a device such as /dev/full or /dev/stdout, a FIFO) is
// written directly, with the same error checks.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

namespace cairn::io {

class OutputFile {
 public:
  // Throws std::runtime_error "<path>: cannot open for writing (<reason>)".
  explicit OutputFile(std::string path);
  ~OutputFile();
  OutputFile(OutputFile&& other) noexcept;
  OutputFile& operator=(OutputFile&& other) = delete;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  std::FILE* get() const { return file_; }
  const std::string& path() const { return path_; }
  void Write(std::string_view text);
  // Flush, close, rename; throws std::runtime_error "<path>: write error (<reason>)" and removes
  // the temporary file when any step fails.
  void Commit();

 private:
  void Discard() noexcept;

  std::string path_;
  std::string temp_path_;  // empty when writing directly
  std::FILE* file_ = nullptr;
};

// Writes `contents` to `path` through an OutputFile (whole or not at all).
void WriteFileAtomically(const std::string& path, std::string_view contents);

}  // namespace cairn::io
