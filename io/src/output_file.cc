#include "cairn/io/output_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <utility>

namespace cairn::io {

namespace fs = std::filesystem;

namespace {

std::string Reason() { return std::strerror(errno); }

// True when `path` exists and is something other than a regular file (a device, a FIFO).
bool IsSpecialFile(const std::string& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  return !ec && fs::exists(status) && !fs::is_regular_file(status) && !fs::is_directory(status);
}

}  // namespace

OutputFile::OutputFile(std::string path) : path_(std::move(path)) {
  if (!IsSpecialFile(path_)) temp_path_ = path_ + ".tmp." + std::to_string(::getpid());
  const std::string& target = temp_path_.empty() ? path_ : temp_path_;
  file_ = std::fopen(target.c_str(), "w");
  if (file_ == nullptr) {
    throw std::runtime_error(path_ + ": cannot open for writing (" + Reason() + ")");
  }
}

OutputFile::OutputFile(OutputFile&& other) noexcept
    : path_(std::move(other.path_)),
      temp_path_(std::move(other.temp_path_)),
      file_(std::exchange(other.file_, nullptr)) {}

OutputFile::~OutputFile() { Discard(); }

void OutputFile::Discard() noexcept {
  if (file_ == nullptr) return;
  std::fclose(file_);
  file_ = nullptr;
  if (!temp_path_.empty()) std::remove(temp_path_.c_str());
}

void OutputFile::Write(std::string_view text) {
  if (!text.empty()) std::fwrite(text.data(), 1, text.size(), file_);
}

void OutputFile::Commit() {
  if (file_ == nullptr) throw std::logic_error(path_ + ": OutputFile committed twice");
  std::string failure;
  if (std::fflush(file_) != 0 || std::ferror(file_) != 0) failure = Reason();
  if (std::fclose(std::exchange(file_, nullptr)) != 0 && failure.empty()) failure = Reason();
  if (failure.empty() && !temp_path_.empty() &&
      std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    failure = Reason();
  }
  if (!failure.empty()) {
    if (!temp_path_.empty()) std::remove(temp_path_.c_str());
    throw std::runtime_error(path_ + ": write error (" + failure + ")");
  }
}

void WriteFileAtomically(const std::string& path, std::string_view contents) {
  OutputFile file(path);
  file.Write(contents);
  file.Commit();
}

}  // namespace cairn::io
