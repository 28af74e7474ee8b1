#pragma once
// Special files for the tests of safe writes: a FIFO read while something writes into it.
#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include "grains_test.hpp"

namespace grains_test {

/// Reads a FIFO while `write` runs (opened without blocking, so that a writer that never opens it
/// cannot hang the test), and returns what came through.
template <class Write>
inline std::string read_fifo_while(const std::filesystem::path& fifo, Write&& write) {
  const int fd = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  REQUIRE(fd >= 0);
  std::atomic<bool> done{false};
  std::string got;
  std::thread reader([&] {
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n > 0) {
        got.append(buf, static_cast<std::size_t>(n));
        continue;
      }
      if (done) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  write();
  done = true;
  reader.join();
  ::close(fd);
  return got;
}

}  // namespace grains_test
