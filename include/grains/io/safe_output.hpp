#pragma once
// Output that fails loudly: a file written whole to a temporary and renamed over its name (a
// reader or a crash sees the old file or the new one, never half of one), and the exit code of a
// tool whose standard output could not be written (a full disk, a closed pipe).
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <string_view>

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <unistd.h>
#endif

namespace grains::io {

/// Writes `bytes` (text or binary) to `file` + ".tmp", checks every write and the close, then renames it over
/// `file`. With `durable`, the data and the rename are flushed to the disk (fsync of the file and
/// of its folder) before returning. Throws std::runtime_error naming the file and the system's
/// reason; the temporary is removed then.
inline void write_atomically(const std::filesystem::path& file, std::string_view bytes, bool durable = false) {
  const std::filesystem::path tmp = file.string() + ".tmp";
  auto fail = [&](const char* what) {
    const std::string why = errno ? std::strerror(errno) : "unknown error";
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("cannot write '" + file.string() + "' (" + what + "): " + why);
  };
  errno = 0;
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) fail("open");
  bool ok = (bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size()) && std::fflush(f) == 0;
#if defined(__unix__) || defined(__APPLE__)
  if (durable) ok = ok && ::fsync(fileno(f)) == 0;
#endif
  if (std::fclose(f) != 0 || !ok) fail("write");
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    errno = ec.value();
    fail("rename");
  }
#if defined(__unix__) || defined(__APPLE__)
  if (durable) {  // the rename reaches the disk with the folder's entry
    const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
    if (const int d = ::open(dir.c_str(), O_RDONLY); d >= 0) {
      ::fsync(d);
      ::close(d);
    }
  }
#endif
}

/// The exit code a tool returns: `code`, or 1 (when `code` is 0) if its standard output could
/// not be written, which is then said on stderr (`> /dev/full` must not look like success).
inline int checked_exit(const char* program, int code) {
  std::cout.flush();
  const bool cpp_bad = !std::cout;
  errno = 0;
  const bool c_bad = std::fflush(stdout) != 0 || std::ferror(stdout);
  if (!cpp_bad && !c_bad) return code;
  std::fprintf(stderr, "%s: error: writing the standard output failed (%s)\n", program,
               errno ? std::strerror(errno) : "stream error");
  return code == 0 ? 1 : code;
}

}  // namespace grains::io
