#pragma once
// The output folder of one triplet_packing run (docs/reliability.md, "One folder, one run"): a
// folder belongs to one run at a time (an exclusive lock for the process's life), a new run does
// not write into another run's outputs unless told to remove them first (--overwrite), and a
// checkpoint names the run and the files it was written beside, so a resume cannot continue
// another run's state or splice into files changed since.
//
// This header belongs to the tool (examples/), not to the library.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <grains/io/checkpoint.hpp>
#include <iterator>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace packing {

namespace fs = std::filesystem;

/// A folder that a run may not use (busy, holding another run's outputs, or a checkpoint of
/// another run): the tool's exit code 2, before any work.
struct FolderError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// `text` quoted for a POSIX shell when it needs it (the resume command a tool prints).
inline std::string shell_quoted(const std::string& text) {
  const bool plain = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("/._-+=:,@%", c) != nullptr;
  });
  if (plain) return text;
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// An exclusive lock on DIR/.lock for this object's life. flock(2): the kernel drops it when the
/// process ends however it ends (SIGKILL included), so no stale lock outlives its holder; the
/// file itself stays (removing it would race with the next run taking it). The file holds the
/// holder's pid, for the message a second run gets.
class FolderLock {
 public:
  explicit FolderLock(const fs::path& dir) {
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))  // (a link to a folder is a folder)
      throw FolderError("--out " + dir.string() + " exists and is not a folder (" +
                        (fs::is_fifo(dir, ec)           ? "a FIFO"
                         : fs::is_regular_file(dir, ec) ? "a regular file"
                                                        : "a special file") +
                        "); give the name of a folder, new or a run's");
    fs::create_directories(dir);
    const fs::path file = dir / ".lock";
    fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw std::runtime_error("cannot open '" + file.string() +
                               "' to lock the folder: " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      std::string holder;
      std::ifstream(file) >> holder;
      ::close(fd_);
      fd_ = -1;
      if (err != EWOULDBLOCK)
        throw std::runtime_error("cannot lock '" + file.string() + "': " + std::strerror(err));
      throw FolderError(dir.string() + " is in use by another run (pid " +
                        (holder.empty() ? "unknown" : holder) + ", holding " + file.string() +
                        "); wait for it to end, or choose another --out");
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd_, 0) != 0 ||
        ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size()))
      throw std::runtime_error("cannot write '" + file.string() + "': " + std::strerror(errno));
  }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  ~FolderLock() {
    if (fd_ >= 0) ::close(fd_);
  }

 private:
  int fd_ = -1;
};

/// Whether `name` is a file triplet_packing writes in a run's folder (or a realization's
/// subfolder), or the temporary of one. Nothing else in a folder is the tool's to remove.
inline bool is_run_output(const std::string& name) {
  static const std::regex ours(
      R"((config\.toml|checkpoint\.grains|series\.csv|series\.pvd|snapshot_[0-9]{4,}\.vtu|final\.csv|)"
      R"(final_spheres\.csv|final_summary\.csv|summary\.csv|rdf\.csv|g6\.csv|g6_spheres\.csv|zeta_n\.csv|)"
      R"(zeta_lj\.csv|run\.txt)(\.tmp)?)");
  return std::regex_match(name, ours);
}

/// Whether `name` is a realization's subfolder (realization_N).
inline bool is_realization_folder(const std::string& name) {
  static const std::regex realization(R"(realization_[0-9]+)");
  return std::regex_match(name, realization);
}

/// The run outputs in `dir` and in its realization_N subfolders, sorted (none if `dir` does not
/// exist). Symlinks are listed by their own names and never followed.
inline std::vector<fs::path> run_outputs(const fs::path& dir) {
  std::vector<fs::path> found;
  std::error_code ec;
  if (!fs::is_directory(fs::symlink_status(dir, ec))) return found;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (e.is_symlink() || !e.is_directory()) {
      if (is_run_output(name)) found.push_back(e.path());
    } else if (is_realization_folder(name)) {
      for (const auto& f : fs::directory_iterator(e.path()))
        if (is_run_output(f.path().filename().string())) found.push_back(f.path());
    }
  }
  std::sort(found.begin(), found.end());
  return found;
}

/// Prepares `dir` for a new run: refuses a folder holding another run's outputs unless
/// `overwrite`, and with it removes those outputs (only those: other files stay) and the
/// realization_N subfolders they leave empty, so the folder never mixes two runs.
inline void claim_for_new_run(const fs::path& dir, bool overwrite) {
  const std::vector<fs::path> old = run_outputs(dir);
  if (old.empty()) return;
  if (!overwrite) {
    std::string names;
    for (std::size_t k = 0; k < old.size() && k < 3; ++k)
      names += (k ? ", " : "") + fs::relative(old[k], dir).string();
    throw FolderError(
        dir.string() + " holds the outputs of another run (" + names +
        (old.size() > 3 ? ", ... " + std::to_string(old.size()) + " files" : std::string()) +
        "); give --overwrite to remove them first, --resume " + shell_quoted(dir.string()) +
        " to continue that run, or another --out");
  }
  for (const auto& f : old) {
    std::error_code ec;
    fs::remove(f, ec);
    if (ec)
      throw std::runtime_error("--overwrite: cannot remove '" + f.string() + "': " + ec.message());
  }
  for (const auto& e : fs::directory_iterator(dir)) {
    std::error_code ec;
    if (!e.is_symlink() && e.is_directory() && is_realization_folder(e.path().filename().string()))
      fs::remove(e.path(), ec);  // only if empty: a user's own file there keeps it
  }
}

/// The checkpoint's digest of a file's first `bytes` bytes (the whole file when `bytes` is
/// npos); npos if the file is shorter or cannot be read.
inline std::uint64_t file_digest(const fs::path& file, std::size_t bytes = std::string::npos) {
  // One read of the bytes asked for: a snapshot of a large scene is tens of MB, which a character
  // iterator reads at a fraction of the disk's speed.
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in) return std::string::npos;
  const std::streamoff end = in.tellg();
  if (end < 0) return std::string::npos;
  const auto size = static_cast<std::size_t>(end);
  if (bytes != std::string::npos && size < bytes) return std::string::npos;
  std::string data(bytes == std::string::npos ? size : bytes, '\0');
  in.seekg(0);
  if (!in.read(data.data(), static_cast<std::streamsize>(data.size()))) return std::string::npos;
  return grains::checkpoint::checksum(std::span<const char>(data.data(), data.size()));
}

/// The first line where two configuration texts differ, as "KEY = A" against "KEY = B" (empty
/// when they are equal).
inline std::string first_difference(const std::string& recorded, const std::string& current) {
  std::istringstream a(recorded), b(current);
  std::string la, lb;
  for (;;) {
    const bool ha = static_cast<bool>(std::getline(a, la)),
               hb = static_cast<bool>(std::getline(b, lb));
    if (!ha && !hb) return {};
    if (!ha) la = "(nothing)";
    if (!hb) lb = "(nothing)";
    if (la != lb)
      return "its checkpoint was written for " + la + ", the folder's config.toml says " + lb;
  }
}

}  // namespace packing
