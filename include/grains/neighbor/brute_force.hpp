#pragma once
// grains::BruteForceNeighbors: the O(n^2) reference for LinkedCells, with the same interface,
// skins, rebuild rule and output (half lists sorted by (i, j)). For tests and tiny scenes.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/concepts/neighbor_search.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/neighbor/verlet_skin.hpp>
#include <grains/state/body_arrays.hpp>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace grains {

class BruteForceNeighbors {
 public:
  BruteForceNeighbors() = default;
  explicit BruteForceNeighbors(VerletSkin skins) : skins_(skins) { validate(); }

  void validate() const { skins_.validate("grains::BruteForceNeighbors"); }
  /// Its parameters (compared on load) and state, for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) {
    skins_.checkpoint(a);
    anchor_.checkpoint(a);
    body_anchor_.checkpoint(a);
    a.state("pairs", pairs_);
    a.state("body_pairs", body_pairs_);
  }

  void rebuild(const SphereArrays& s, double gap) {
    static constexpr const char* who = "grains::BruteForceNeighbors::rebuild";
    LinkedCells::check_gap(gap, who);
    check_finite(s.x.data(), s.y.data(), s.z.data(), s.size(), who);
    const double skin =
        skins_.skin ? *skins_.skin : skins_.skin_fraction * LinkedCells::max_radius(s, who);
    const double margin = gap + skin;
    pairs_.clear();
    const std::size_t n = checked_size(s.size(), who);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        if (s.owner[i] == s.owner[j]) continue;
        const double dx = s.x[j] - s.x[i], dy = s.y[j] - s.y[i], dz = s.z[j] - s.z[i];
        const double reach = s.radius[i] + margin + s.radius[j];
        if (dx * dx + dy * dy + dz * dz < reach * reach)
          pairs_.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
      }
    anchor_.record(s.x.data(), s.y.data(), s.z.data(), n, skin);
  }

  bool needs_rebuild(const SphereArrays& s) const {
    return anchor_.moved(s.x.data(), s.y.data(), s.z.data(), s.size());
  }
  /// The same test for spheres [first, last) alone (a thread's share; the list is rebuilt when
  /// any share says so).
  bool needs_rebuild(const SphereArrays& s, std::size_t first, std::size_t last) const {
    return anchor_.moved(s.x.data(), s.y.data(), s.z.data(), s.size(), first, last);
  }
  std::span<const SpherePair> pairs() const noexcept { return pairs_; }

  void rebuild_bodies(const BodyArrays& b, double cutoff) {
    static constexpr const char* who = "grains::BruteForceNeighbors::rebuild_bodies";
    LinkedCells::check_cutoff(cutoff, who);
    check_finite(b.x.data(), b.y.data(), b.z.data(), b.size(), who);
    const double skin = skins_.body_skin ? *skins_.body_skin : skins_.skin_fraction * 0.5 * cutoff;
    // Same expression as the cell list (0.5 cutoff + margin + 0.5 cutoff), so ties agree bit for
    // bit.
    const double reach = 0.5 * cutoff + skin + 0.5 * cutoff;
    body_pairs_.clear();
    const std::size_t n = checked_size(b.size(), who);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        const double dx = b.x[j] - b.x[i], dy = b.y[j] - b.y[i], dz = b.z[j] - b.z[i];
        if (dx * dx + dy * dy + dz * dz < reach * reach)
          body_pairs_.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
      }
    body_anchor_.record(b.x.data(), b.y.data(), b.z.data(), n, skin);
  }

  bool bodies_need_rebuild(const BodyArrays& b) const {
    return body_anchor_.moved(b.x.data(), b.y.data(), b.z.data(), b.size());
  }
  std::span<const BodyPair> body_pairs() const noexcept { return body_pairs_; }

  double skin() const noexcept { return anchor_.skin(); }
  double body_skin() const noexcept { return body_anchor_.skin(); }

 private:
  static std::size_t checked_size(std::size_t n, const char* who) {
    if (n > std::numeric_limits<std::uint32_t>::max())
      throw std::invalid_argument(std::string(who) + ": more than 2^32 - 1 points");
    return n;
  }
  static void check_finite(const double* x, const double* y, const double* z, std::size_t n,
                           const char* who) {
    for (std::size_t i = 0; i < n; ++i)
      if (!std::isfinite(x[i]) || !std::isfinite(y[i]) || !std::isfinite(z[i]))
        throw std::invalid_argument(std::string(who) + ": position " + std::to_string(i) +
                                    " is not finite (NaN or infinite)");
  }

  VerletSkin skins_{};
  VerletAnchor anchor_, body_anchor_;
  std::vector<SpherePair> pairs_;
  std::vector<BodyPair> body_pairs_;
};

}  // namespace grains
