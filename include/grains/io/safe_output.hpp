#pragma once
// Output that fails loudly: a file written whole to a temporary and renamed over its name (a
// reader or a crash sees the old file or the new one, never half of one), and the exit code of a
// tool whose standard output could not be written (a full disk, a closed pipe).
//
// Only a regular file is ever replaced. The name given may be:
// - absent or a regular file: written to NAME.tmp in its folder and renamed over NAME;
// - a symbolic link: followed (every link of the chain) to its final target, which is then
//   written as above, in the target's folder: the link stays a link, its target gets the data;
// - a character or block device or a FIFO (`/dev/null`, `/dev/stdout`, a named pipe): written
//   in place, opened for writing without creating or truncating it and never renamed over (a
//   rename would put a regular file where the device was: as root, `--trace /dev/null` replaced
//   /dev/null); a FIFO's open waits for a reader, as a shell's `> FIFO` does;
// - anything else (a folder, a socket): refused, named.
// Every failure names the file, the step that failed and the system's reason (strerror).
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#endif

namespace grains::io {

/// Where and how `write_atomically` writes a name (output_target).
struct OutputTarget {
  std::filesystem::path path;  ///< the name with every symbolic link followed
  bool in_place = false;       ///< a device or FIFO: written in place; else replaced whole
};

/// The system's reason for errno value `e`, for messages.
inline std::string error_text(int e) {
  return e ? std::strerror(e) : "unknown error (errno not set)";
}

/// Follows the symbolic links of `file` (at most 40, as the kernel does) and says how it is
/// written. Throws std::runtime_error for a target that is neither absent, a regular file, a
/// device nor a FIFO, and when its type cannot be read.
inline OutputTarget output_target(const std::filesystem::path& file) {
  namespace fs = std::filesystem;
  auto refused = [&](const std::string& why) {
    return std::runtime_error("cannot write '" + file.string() + "': " + why);
  };
  fs::path p = file;
  for (int hops = 0;; ++hops) {
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(p, ec);
    if (ec && st.type() != fs::file_type::not_found)
      throw refused("cannot read the type of '" + p.string() + "' (" + ec.message() + ")");
    switch (st.type()) {
      case fs::file_type::not_found:
      case fs::file_type::regular:
        return {p, false};
      case fs::file_type::character:
      case fs::file_type::block:
      case fs::file_type::fifo:
        return {p, true};
      case fs::file_type::symlink: {
        if (hops == 40) throw refused(error_text(ELOOP));
        const fs::path to = fs::read_symlink(p, ec);
        if (ec) throw refused("cannot read the link '" + p.string() + "' (" + ec.message() + ")");
        p = to.is_absolute() ? to : p.parent_path() / to;
        break;
      }
      case fs::file_type::directory:
        throw refused(
            (p == file ? std::string("it is") : "its target '" + p.string() + "' is") +
            " a folder; give a file name (a regular file, a device such as /dev/null, or a FIFO)");
      default:
        throw refused(
            (p == file ? std::string("it is") : "its target '" + p.string() + "' is") +
            " neither a regular file, a device nor a FIFO (a socket?); give another name");
    }
  }
}

namespace detail {

#if defined(__unix__) || defined(__APPLE__)
/// Writes `pieces`, one after the other, into the device or FIFO `target` (of `file`), every
/// write checked.
inline void write_in_place(const std::filesystem::path& file, const std::filesystem::path& target,
                           std::span<const std::string_view> pieces) {
  auto fail = [&](const char* what, int e) {
    throw std::runtime_error(
        "cannot write '" + file.string() + "' (" + what +
        (target == file ? std::string() : " of its target '" + target.string() + "'") +
        "): " + error_text(e));
  };
  int fd;
  do fd = ::open(target.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);  // no O_CREAT, no O_TRUNC
  while (fd < 0 && errno == EINTR);
  if (fd < 0) fail("open", errno);
  // What was opened must still be what output_target saw: a regular file put there in between
  // would be overwritten in place, neither truncated nor atomically.
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    fail("fstat", e);
  }
  if (!(S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) || S_ISFIFO(st.st_mode))) {
    ::close(fd);
    throw std::runtime_error("cannot write '" + file.string() + "': '" + target.string() +
                             "' stopped being a device or FIFO while it was opened; not written");
  }
  for (const std::string_view bytes : pieces)
    for (std::size_t done = 0; done < bytes.size();) {
      const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const int e =
            n < 0 ? errno : EIO;  // (a write of 0 bytes for a non-empty buffer: no progress)
        ::close(fd);
        fail("write", e);
      }
      done += static_cast<std::size_t>(n);
    }
  if (::close(fd) != 0 && errno != EINTR) fail("close", errno);
}
#endif

}  // namespace detail

/// Writes `bytes` (text or binary) to `file` as the header says: a regular file (or an absent
/// one) through `file` + ".tmp" in the same folder, every write and the close checked, then
/// renamed over `file`; a symbolic link's final target the same way; a device or FIFO in place.
/// With `durable`, a replaced file's data and its rename are flushed to the disk (fsync of the
/// file and of its folder) before returning. Throws std::runtime_error naming the file, the step
/// and the system's reason; the temporary is removed then. `pieces` are written one after the
/// other, as their concatenation would be (a large state needs no copy to join a header).
inline void write_atomically(const std::filesystem::path& file,
                             std::span<const std::string_view> pieces, bool durable = false) {
  const OutputTarget target = output_target(file);
#if defined(__unix__) || defined(__APPLE__)
  if (target.in_place) return detail::write_in_place(file, target.path, pieces);
#else
  if (target.in_place)
    throw std::runtime_error("cannot write '" + file.string() + "': not a regular file");
#endif
  const std::filesystem::path& dest = target.path;
  const std::filesystem::path tmp = dest.string() + ".tmp";
  auto fail = [&](const char* what, int e) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(
        "cannot write '" + file.string() + "' (" + what +
        (dest == file ? std::string() : " of its target '" + dest.string() + "'") +
        "): " + error_text(e));
  };
  // A stale temporary (a killed run's) is removed, not opened: were it a link, "wb" would write
  // through it. "x": created here, or the open fails.
  {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
  }
  errno = 0;
  std::FILE* f = std::fopen(tmp.c_str(), "wbx");
  if (!f) fail("open", errno);
  errno = 0;
  bool ok = true;
  for (const std::string_view bytes : pieces)
    ok = ok && (bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size());
  ok = ok && std::fflush(f) == 0;
#if defined(__unix__) || defined(__APPLE__)
  if (durable) ok = ok && ::fsync(fileno(f)) == 0;
#endif
  int e = errno;  // the first failure's reason, before the close may set another
  if (std::fclose(f) != 0 && ok) {
    ok = false;
    e = errno;
  }
  if (!ok) fail("write", e);
  std::error_code ec;
  std::filesystem::rename(tmp, dest, ec);
  if (ec) fail("rename", ec.value());
#if defined(__unix__) || defined(__APPLE__)
  if (durable) {  // the rename reaches the disk with the folder's entry
    const std::filesystem::path dir =
        dest.has_parent_path() ? dest.parent_path() : std::filesystem::path(".");
    if (const int d = ::open(dir.c_str(), O_RDONLY); d >= 0) {
      ::fsync(d);
      ::close(d);
    }
  }
#endif
}

/// write_atomically of one piece, `bytes`.
inline void write_atomically(const std::filesystem::path& file, std::string_view bytes,
                             bool durable = false) {
  write_atomically(file, std::span<const std::string_view>(&bytes, 1), durable);
}

/// The exit code a tool returns: `code`, or 1 (when `code` is 0) if its standard output could
/// not be written, which is then said on stderr with the system's reason (`> /dev/full` must not
/// look like success). The reason is taken where the failure shows: the first flush (std::cout's,
/// through stdio) sets errno, and a second flush of an already failed stream may not.
inline int checked_exit(const char* program, int code) {
  errno = 0;
  std::cout.flush();
  const bool cpp_bad = !std::cout;
  int e = cpp_bad ? errno : 0;
  errno = 0;
  const bool c_bad = std::fflush(stdout) != 0 || std::ferror(stdout);
  if (c_bad && !e) e = errno;
  if (!cpp_bad && !c_bad) return code;
  std::fprintf(stderr, "%s: error: writing the standard output failed (%s)\n", program,
               error_text(e).c_str());
  return code == 0 ? 1 : code;
}

}  // namespace grains::io
