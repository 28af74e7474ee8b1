// Safe writes (grains/io/safe_output.hpp): only a regular file is replaced; a symbolic link's
// target is written and the link kept; a device or FIFO is written in place, never replaced; a
// folder is refused; every failure carries the system's reason. Tables (CsvWriter) are written
// whole at their close.
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <grains/io/analysis_csv.hpp>
#include <grains/io/csv.hpp>
#include <grains/io/safe_output.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "grains_test.hpp"
#include "special_files.hpp"

namespace file_test_safe_output {

namespace safe_output_test {
namespace fs = std::filesystem;
using grains_test::read_fifo_while;

/// A fresh folder in the working directory (CTest runs each test in the build tree).
fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::absolute("grains_test_safe_output") / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
/// The message of what `f` throws ("" when it does not throw).
template <class F>
std::string thrown(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}
/// A character device at p: (1, 3) is like /dev/null, (1, 7) like /dev/full; false where mknod
/// is not permitted. The tests write into their own devices, never into /dev's: a regression
/// that renames over its target would replace /dev/full itself when the tests run as root.
bool make_device(const fs::path& p, unsigned minor) {
  if (::mknod(p.c_str(), S_IFCHR | 0666, makedev(1, minor)) == 0) return true;
  const int e = errno;
  if (e == EPERM || e == EACCES) {
    WARN("mknod is not permitted here (" << std::strerror(e)
                                         << "): the device case is not checked");
    return false;
  }
  FAIL("mknod " << p << ": " << std::strerror(e));
  return false;
}
}  // namespace safe_output_test

using namespace safe_output_test;

TEST_CASE("write_atomically replaces a regular file and creates an absent one",
          "[io][safe_output]") {
  const auto d = fresh_dir("regular");
  grains::io::write_atomically(d / "a.txt", "first\n");
  CHECK(slurp(d / "a.txt") == "first\n");
  grains::io::write_atomically(d / "a.txt", "second\n", true);
  CHECK(slurp(d / "a.txt") == "second\n");
  CHECK(fs::is_regular_file(fs::symlink_status(d / "a.txt")));
  CHECK_FALSE(fs::exists(d / "a.txt.tmp"));
  // A stale temporary that is a link is removed, not written through.
  std::ofstream(d / "victim.txt") << "keep";
  fs::create_symlink(d / "victim.txt", d / "b.txt.tmp");
  grains::io::write_atomically(d / "b.txt", "b");
  CHECK(slurp(d / "b.txt") == "b");
  CHECK(slurp(d / "victim.txt") == "keep");
}

TEST_CASE("write_atomically writes a symbolic link's target and keeps the link",
          "[io][safe_output][reliability]") {
  const auto d = fresh_dir("symlink");
  fs::create_directories(d / "real");
  std::ofstream(d / "real" / "target.csv") << "old\n";
  fs::create_symlink("real/target.csv", d / "link.csv");  // relative, as `ln -s` makes them
  fs::create_symlink(d / "link.csv", d / "link2.csv");    // a chain of two
  grains::io::write_atomically(d / "link2.csv", "new\n");
  CHECK(fs::is_symlink(d / "link.csv"));
  CHECK(fs::is_symlink(d / "link2.csv"));
  CHECK(fs::read_symlink(d / "link.csv") == "real/target.csv");
  CHECK(slurp(d / "real" / "target.csv") == "new\n");
  CHECK(fs::is_regular_file(fs::symlink_status(d / "real" / "target.csv")));
  CHECK_FALSE(fs::exists(d / "real" / "target.csv.tmp"));
  CHECK_FALSE(fs::exists(d / "link2.csv.tmp"));
  // A dangling link: its target is created, the link kept.
  fs::create_symlink("real/later.csv", d / "dangling.csv");
  grains::io::write_atomically(d / "dangling.csv", "x");
  CHECK(fs::is_symlink(d / "dangling.csv"));
  CHECK(slurp(d / "real" / "later.csv") == "x");
  // A loop is refused with the system's reason.
  fs::create_symlink("loop_b", d / "loop_a");
  fs::create_symlink("loop_a", d / "loop_b");
  CHECK_THAT(thrown([&] { grains::io::write_atomically(d / "loop_a", "x"); }),
             grains_test::contains(std::strerror(ELOOP)));
  CHECK(fs::is_symlink(d / "loop_a"));
}

TEST_CASE("write_atomically writes a device in place and never replaces it",
          "[io][safe_output][reliability]") {
  const auto d = fresh_dir("device");
  const fs::path dev = d / "null";
  if (!make_device(dev, 3)) return;
  struct stat before {};
  REQUIRE(::stat(dev.c_str(), &before) == 0);
  grains::io::write_atomically(dev, "written into the device\n");
  grains::io::write_atomically(dev, "again", true);
  struct stat after {};
  REQUIRE(::stat(dev.c_str(), &after) == 0);
  CHECK(S_ISCHR(after.st_mode));  // was: a regular file of 5 bytes
  CHECK(after.st_rdev == before.st_rdev);
  CHECK(after.st_ino == before.st_ino);
  CHECK_FALSE(fs::exists(d / "null.tmp"));
  // Through a link to it, too; and as a table's name.
  fs::create_symlink("null", d / "to_null");
  grains::io::write_atomically(d / "to_null", "x");
  CHECK(fs::is_symlink(d / "to_null"));
  {
    grains::io::CsvWriter w(dev, {"a"});
    w.row({1.0});
    w.close();
  }
  REQUIRE(::stat(dev.c_str(), &after) == 0);
  CHECK(S_ISCHR(after.st_mode));
  CHECK(after.st_ino == before.st_ino);
}

TEST_CASE("write_atomically writes a FIFO in place", "[io][safe_output][reliability]") {
  const auto d = fresh_dir("fifo");
  const fs::path fifo = d / "pipe";
  REQUIRE(::mkfifo(fifo.c_str(), 0666) == 0);
  const std::string got =
      read_fifo_while(fifo, [&] { grains::io::write_atomically(fifo, "through the pipe\n"); });
  CHECK(got == "through the pipe\n");
  CHECK(fs::is_fifo(fs::symlink_status(fifo)));
  CHECK_FALSE(fs::exists(d / "pipe.tmp"));
}

TEST_CASE("write_atomically refuses a folder and names the reason of every failure",
          "[io][safe_output][reliability]") {
  const auto d = fresh_dir("refused");
  fs::create_directories(d / "folder");
  CHECK_THAT(thrown([&] { grains::io::write_atomically(d / "folder", "x"); }),
             grains_test::contains("a folder"));
  CHECK(fs::is_directory(d / "folder"));
  fs::create_symlink("folder", d / "to_folder");
  CHECK_THAT(thrown([&] { grains::io::write_atomically(d / "to_folder", "x"); }),
             grains_test::contains("its target"));
  CHECK(fs::is_symlink(d / "to_folder"));
  // A missing folder and a full disk: the system's reason, not only "failed".
  CHECK_THAT(thrown([&] { grains::io::write_atomically(d / "missing" / "a.txt", "x"); }),
             grains_test::contains(std::strerror(ENOENT)));
  if (const fs::path full = d / "full"; make_device(full, 7)) {
    CHECK_THAT(thrown([&] { grains::io::write_atomically(full, "x"); }),
               grains_test::contains(std::strerror(ENOSPC)));
    CHECK(fs::is_character_file(fs::symlink_status(full)));
  }
}

TEST_CASE("a CSV table is written whole at its close", "[io][csv][reliability]") {
  const auto d = fresh_dir("table");
  std::ofstream(d / "final.csv") << "old,table\n1,2\n";
  {
    grains::io::CsvWriter w(d / "final.csv", {"a", "b"});
    w.row({1.0, 2.0});
    CHECK(slurp(d / "final.csv") == "old,table\n1,2\n");  // was: truncated at the construction
    w.close();
  }
  CHECK(slurp(d / "final.csv") == "a,b\n1,2\n");
  // An exception while the table is made: the old file stays (was: a cut-off table).
  try {
    grains::io::CsvWriter w(d / "final.csv", {"x"});
    w.row({3.0});
    throw std::runtime_error("the run failed");
  } catch (const std::runtime_error&) {
  }
  CHECK(slurp(d / "final.csv") == "a,b\n1,2\n");
  // A table whose close() is forgotten is written by the destructor, as before.
  { grains::io::CsvWriter(d / "unclosed.csv", {"v"}).row({0.5}); }
  CHECK(slurp(d / "unclosed.csv") == "v\n0.5\n");
  // A table's close on a full disk names the system's reason.
  if (const fs::path full = d / "full"; make_device(full, 7)) {
    grains::io::CsvWriter w(full, {"a"});
    w.row({1.0});
    CHECK_THAT(thrown([&] { w.close(); }), grains_test::contains(std::strerror(ENOSPC)));
    CHECK(fs::is_character_file(fs::symlink_status(full)));
  }
}

TEST_CASE("a streamed CSV (series.csv) appends row by row and names the reason of a failure",
          "[io][csv][reliability]") {
  const auto d = fresh_dir("stream");
  std::uintmax_t kept = 0;
  {
    grains::io::CsvWriter w(d / "series.csv", {"t", "v"}, grains::io::CsvWriter::streamed);
    w.row({0.0, 1.0});
    w.flush();
    CHECK(slurp(d / "series.csv") == "t,v\n0,1\n");  // readable mid-run
    kept = w.bytes();
    w.row({1.0, 2.0});
    w.close();
  }
  CHECK(slurp(d / "series.csv") == "t,v\n0,1\n1,2\n");
  {
    grains::io::CsvWriter w(d / "series.csv", {"t", "v"}, kept);  // a resume drops the later rows
    w.row({2.0, 3.0});
    w.close();
  }
  CHECK(slurp(d / "series.csv") == "t,v\n0,1\n2,3\n");
  if (const fs::path full = d / "full"; make_device(full, 7)) {
    CHECK_THAT(thrown([&] {
                 grains::io::SeriesCsv s(full);
                 s.write({.t = 1.0});
               }),
               grains_test::contains(std::strerror(ENOSPC)));
  }
}

}  // namespace file_test_safe_output
