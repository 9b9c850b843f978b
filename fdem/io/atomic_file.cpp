#include "io/atomic_file.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <unistd.h>

namespace fdem::io
{

std::filesystem::path part_path(const std::filesystem::path& path)
{
  auto p = path;
  p += ".part";
  return p;
}

namespace
{
[[noreturn]] void io_fail(const std::filesystem::path& p, const char* what)
{
  throw std::runtime_error(
      fmt::format("{}: cannot {}: {}", p.string(), what, std::strerror(errno)));
}
} // namespace

void write_file_atomic(const std::filesystem::path& path, std::string_view content)
{
  AtomicTextFile f(path);
  f.write(content);
  f.commit();
}

AtomicTextFile::AtomicTextFile(std::filesystem::path path)
    : path_(std::move(path)), part_(part_path(path_))
{
  fp_ = std::fopen(part_.c_str(), "w");
  if (!fp_)
    io_fail(part_, "open for writing");
}

AtomicTextFile::~AtomicTextFile()
{
  if (fp_)
    std::fclose(fp_); // not committed: leave the .part file as evidence
}

void AtomicTextFile::write(std::string_view text)
{
  if (!fp_)
    throw std::logic_error("AtomicTextFile: write after commit");
  if (std::fwrite(text.data(), 1, text.size(), fp_) != text.size())
    io_fail(part_, "write");
}

void AtomicTextFile::flush()
{
  if (fp_ && std::fflush(fp_) != 0)
    io_fail(part_, "flush");
}

void AtomicTextFile::commit()
{
  if (!fp_)
    return;
  flush();
  if (::fsync(fileno(fp_)) != 0)
    io_fail(part_, "sync");
  if (std::fclose(fp_) != 0)
  {
    fp_ = nullptr;
    io_fail(part_, "close");
  }
  fp_ = nullptr;
  std::error_code ec;
  std::filesystem::rename(part_, path_, ec);
  if (ec)
    throw std::runtime_error(
        fmt::format("{}: cannot rename to {}: {}", part_.string(), path_.string(), ec.message()));
}

} // namespace fdem::io
