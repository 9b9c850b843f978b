#pragma once
/// Files that appear whole or not at all: written under a temporary name
/// ("<name>.part") and renamed into place when complete.

#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace fdem::io
{

/// Write `content` to `path` atomically (temporary file, fsync, rename).
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

/// A text file streamed under "<path>.part" and renamed to `path` by
/// commit(). If never committed (crash, exception) only the .part remains,
/// which no reader mistakes for a complete result.
class AtomicTextFile
{
public:
  explicit AtomicTextFile(std::filesystem::path path);
  ~AtomicTextFile();
  AtomicTextFile(const AtomicTextFile&) = delete;
  AtomicTextFile& operator=(const AtomicTextFile&) = delete;

  void write(std::string_view text);
  void flush();
  /// Flush, fsync, close and rename into place.
  void commit();
  const std::filesystem::path& path() const { return path_; }

private:
  std::filesystem::path path_, part_;
  std::FILE* fp_ = nullptr;
};

/// The temporary name used while a file is being written.
std::filesystem::path part_path(const std::filesystem::path& path);

} // namespace fdem::io
