// VTU snapshots composed in pieces: the lines of consecutive sphere ranges, joined, are the whole
// snapshot's text byte for byte, and write_vtu writes that text.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <grains/io/vtu.hpp>
#include <iterator>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "grains_test.hpp"

namespace file_test_vtu {

namespace {
/// n bodies of three spheres each with random state (17 significant digits in every number).
void random_scene(std::size_t n, grains::BodyArrays& b, grains::SphereArrays& s) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  b.resize(n);
  s.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    b.x[i] = 1e-6 * u(rng), b.y[i] = 1e-6 * u(rng), b.z[i] = 1e-6 * u(rng);
    b.vx[i] = u(rng), b.vy[i] = u(rng), b.vz[i] = u(rng);
    b.owx[i] = 1e6 * u(rng), b.owy[i] = 1e6 * u(rng), b.owz[i] = 1e6 * u(rng);
    b.fx[i] = 1e-12 * u(rng), b.fy[i] = 1e-12 * u(rng), b.fz[i] = 1e-12 * u(rng);
    for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) {
      s.x[k] = b.x[i] + 1e-7 * u(rng), s.y[k] = b.y[i] + 1e-7 * u(rng);
      s.z[k] = b.z[i] + 1e-7 * u(rng);
      s.radius[k] = 1e-7 * (1.5 + u(rng));
      s.owner[k] = static_cast<std::uint32_t>(i);
    }
  }
}
/// The snapshot's text: its pieces (grains::io::vtu_pieces) one after the other, each checked
/// non-empty.
std::string text_of(double time, std::size_t n, std::span<const std::string> lines) {
  std::string tags, text;
  for (const std::string_view p : grains::io::vtu_pieces(tags, time, n, lines)) {
    CHECK_FALSE(p.empty());
    text += p;
  }
  return text;
}
}  // namespace

TEST_CASE("vtu: the pieces of consecutive ranges join into the whole snapshot's text", "[io]") {
  grains::BodyArrays b;
  grains::SphereArrays s;
  random_scene(41, b, s);
  const std::size_t n = s.size();
  constexpr std::size_t K = grains::io::vtu_arrays;
  std::vector<std::string> whole(K);
  grains::io::vtu_lines(std::span<std::string, K>(whole.data(), K), s, b, 0, n);
  const std::string text = text_of(2.5e-4, n, whole);
  // Uneven ranges, an empty one among them (a rank with no share), into strings that held other
  // lines before (a writer's kept buffers).
  const std::size_t cuts[] = {0, 7, 7, 64, n};
  std::vector<std::string> pieces(4 * K, std::string(100, 'x'));
  for (std::size_t p = 0; p < 4; ++p)
    grains::io::vtu_lines(std::span<std::string, K>(pieces.data() + K * p, K), s, b, cuts[p],
                          cuts[p + 1]);
  CHECK(text_of(2.5e-4, n, pieces) == text);
  // Each array holds one line per sphere.
  for (const std::string& lines : whole)
    CHECK(static_cast<std::size_t>(std::count(lines.begin(), lines.end(), '\n')) == n);
  std::string tags;
  CHECK_THROWS_AS(grains::io::vtu_pieces(tags, 0.0, n, std::span(pieces).first(K + 1)),
                  std::invalid_argument);

  // write_vtu writes the same bytes.
  const std::filesystem::path dir = "grains_test_vtu_out";
  std::filesystem::create_directories(dir);
  grains::io::write_vtu(dir / "whole.vtu", s, b, 2.5e-4);
  std::ifstream in(dir / "whole.vtu", std::ios::binary);
  const std::string written((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(written == text);
  // A sphere whose owner is not a body is refused before anything is written.
  s.owner[5] = 41;
  CHECK_THROWS_AS(grains::io::write_vtu(dir / "bad.vtu", s, b, 0.0), std::invalid_argument);
  CHECK_FALSE(std::filesystem::exists(dir / "bad.vtu"));
}

}  // namespace file_test_vtu
