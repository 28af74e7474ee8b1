#pragma once
// grains::LinkedCells: the NeighborSearch (and BodyNeighborSearch) policy of grains.
//
// One object keeps two Verlet half lists, each built by a CellList (neighbor/cell_list.hpp):
//  - pairs():      primary spheres i < j of different owners, |x_i - x_j| < r_i + r_j + gap + skin;
//  - body_pairs(): bodies i < j, |X_i - X_j| < cutoff + body_skin (centres of mass, BodyArrays),
//                  for the long-range potential; never built when a scene does not ask for it.
// Both lists are sorted by (i, j). A list is rebuilt only when asked; the step asks when
// needs_rebuild() / bodies_need_rebuild() say that some point moved more than half its skin since
// the last build (a vectorised pass over the positions, see neighbor/verlet_skin.hpp).
//
// Typical use in a step:
//   if (nl.needs_rebuild(spheres)) nl.rebuild(spheres, 0.0);
//   if (nl.bodies_need_rebuild(bodies)) nl.rebuild_bodies(bodies, potential.cutoff());
//   for (auto [i, j] : nl.pairs()) ... contact test and law ...
//   for (auto [a, b] : nl.body_pairs()) ... long-range pair ...
//
// Sphere search strategy (SphereSearch): `direct` puts the spheres in the cells; `through_bodies`
// first lists body pairs whose bounding spheres (centre = mean of the body's sphere centres,
// radius = max |x_i - c| + r_i) are within gap + skin, then tests the sphere pairs of each. Both
// give exactly the same list. through_bodies is the default: for the paper's triplets it rebuilds
// faster (docs/neighbor-search.md has the numbers and the command); for
// single-sphere particles `direct` saves the grouping pass.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/concepts/neighbor_search.hpp>
#include <grains/core/aligned_vector.hpp>
#include <grains/core/message_number.hpp>
#include <grains/core/parallel.hpp>
#include <grains/neighbor/cell_list.hpp>
#include <grains/neighbor/verlet_skin.hpp>
#include <grains/state/body_arrays.hpp>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace grains {

/// How LinkedCells finds sphere pairs: spheres in the cells, or bodies' bounding spheres first.
enum class SphereSearch { direct, through_bodies };

class LinkedCells {
 public:
  LinkedCells() = default;
  /// `subdivision`: cells per reach along each axis (see CellList), for the sphere and body lists.
  explicit LinkedCells(VerletSkin skins, SphereSearch search = SphereSearch::through_bodies,
                       int subdivision = 1)
      : skins_(skins), search_(search), cells_(subdivision), body_cells_(subdivision) {
    validate();
  }

  void validate() const { skins_.validate("grains::LinkedCells"); }
  /// Threads a rebuild may use (Simulation sets its own count); the lists do not depend on it.
  void set_threads(int threads) {
    if (threads < 1)
      throw std::invalid_argument(
          "grains::LinkedCells::set_threads: the thread count must be >= 1, got " +
          std::to_string(threads));
    threads_ = threads;
  }

  /// Rebuilds the sphere list for surface gap `gap` >= 0 [m] (0 for contacts) plus the skin.
  void rebuild(const SphereArrays& s, double gap) {
    static constexpr const char* who = "grains::LinkedCells::rebuild";
    check_gap(gap, who);
    const std::size_t n = s.size();
    const double skin = skins_.skin ? *skins_.skin : skins_.skin_fraction * max_radius(s, who);
    if (search_ == SphereSearch::direct) {
      const PointSet p{s.x.data(), s.y.data(), s.z.data(), s.radius.data(), 0.0, s.owner.data(), n};
      cells_.build(p, gap + skin, pairs_, who, threads_);
    } else {
      build_through_bodies(s, gap + skin, who);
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

  /// Rebuilds the body list for a centre-of-mass cut-off `cutoff` > 0 [m] plus the body skin.
  void rebuild_bodies(const BodyArrays& b, double cutoff) {
    static constexpr const char* who = "grains::LinkedCells::rebuild_bodies";
    check_cutoff(cutoff, who);
    const double skin = skins_.body_skin ? *skins_.body_skin : skins_.skin_fraction * 0.5 * cutoff;
    const PointSet p{b.x.data(), b.y.data(), b.z.data(), nullptr, 0.5 * cutoff, nullptr, b.size()};
    body_cells_.build(p, skin, body_pairs_, who, threads_);
    body_anchor_.record(b.x.data(), b.y.data(), b.z.data(), b.size(), skin);
  }

  bool bodies_need_rebuild(const BodyArrays& b) const {
    return body_anchor_.moved(b.x.data(), b.y.data(), b.z.data(), b.size());
  }

  std::span<const BodyPair> body_pairs() const noexcept { return body_pairs_; }

  /// Skins in use since the last rebuilds [m].
  double skin() const noexcept { return anchor_.skin(); }
  double body_skin() const noexcept { return body_anchor_.skin(); }
  const VerletSkin& skins() const noexcept { return skins_; }
  SphereSearch search() const noexcept { return search_; }
  int subdivision() const noexcept { return cells_.subdivision(); }
  /// Its parameters (compared on load) and state, for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) {
    skins_.checkpoint(a);
    a.param("search", search_);
    a.param("subdivision", cells_.subdivision());
    anchor_.checkpoint(a);
    body_anchor_.checkpoint(a);
    a.state("pairs", pairs_);
    a.state("body_pairs", body_pairs_);
  }

  static void check_gap(double gap, const char* who) {
    if (!(gap >= 0.0) || !std::isfinite(gap))
      throw std::invalid_argument(std::string(who) +
                                  ": the surface gap must be finite and >= 0 [m] "
                                  "(0 for contacts), got " +
                                  message_number(gap));
  }
  static void check_cutoff(double cutoff, const char* who) {
    if (!(cutoff > 0.0) || !std::isfinite(cutoff))
      throw std::invalid_argument(std::string(who) +
                                  ": the cut-off must be finite and > 0 [m], got " +
                                  message_number(cutoff));
  }
  static double max_radius(const SphereArrays& s, const char* who) {
    double r = 0.0, bad = 0.0;
    for (const double v : s.radius) {
      r = std::max(r, v);
      bad += (v < 0.0 ? 1.0 : 0.0) + (v - v);
    }
    if (!(bad == 0.0))
      throw std::invalid_argument(std::string(who) + ": a sphere radius is negative or not finite");
    return r;
  }

 private:
  void build_through_bodies(const SphereArrays& s, double margin, const char* who) {
    pairs_.clear();
    const std::size_t n = s.size();
    if (n < 2) return;
    // Group spheres by owner (counting sort; stable, so members stay ascending).
    std::uint32_t nb = 0;
    bool monotone = true;
    for (std::size_t i = 0; i < n; ++i) {
      nb = std::max(nb, s.owner[i] + 1);
      if (i > 0 && s.owner[i] < s.owner[i - 1]) monotone = false;
    }
    first_.assign(nb + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++first_[s.owner[i] + 1];
    for (std::uint32_t b = 0; b < nb; ++b) first_[b + 1] += first_[b];
    fill_.assign(first_.begin(), first_.end() - 1);
    members_.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      members_[fill_[s.owner[i]]++] = static_cast<std::uint32_t>(i);

    cx_.assign(nb, 0.0);
    cy_.assign(nb, 0.0);
    cz_.assign(nb, 0.0);
    cr_.assign(nb, 0.0);
    for (std::uint32_t b = 0; b < nb; ++b) {
      const std::uint32_t k0 = first_[b], k1 = first_[b + 1];
      if (k0 == k1) continue;
      double x = 0, y = 0, z = 0;
      for (std::uint32_t k = k0; k < k1; ++k) {
        const std::uint32_t i = members_[k];
        x += s.x[i];
        y += s.y[i];
        z += s.z[i];
      }
      const double w = 1.0 / (k1 - k0);
      x *= w;
      y *= w;
      z *= w;
      double r = 0.0;
      for (std::uint32_t k = k0; k < k1; ++k) {
        const std::uint32_t i = members_[k];
        const double dx = s.x[i] - x, dy = s.y[i] - y, dz = s.z[i] - z;
        r = std::max(r, std::sqrt(dx * dx + dy * dy + dz * dz) + s.radius[i]);
      }
      cx_[b] = x;
      cy_[b] = y;
      cz_[b] = z;
      // Slack far above rounding (of the centre, the root, the distances), so the bound is never
      // tighter than the exact one: it may only admit a few more candidate bodies.
      cr_[b] = r + 1e-12 * (r + std::abs(x) + std::abs(y) + std::abs(z));
    }
    const PointSet p{cx_.data(), cy_.data(), cz_.data(), cr_.data(), 0.0, nullptr, nb};
    cells_.build(p, margin, body_scratch_, who, threads_);

    // Pairs of body a are contiguous in the sorted body list; with monotone owners, emitting
    // "for sphere i of a, for partner b, for sphere j of b" is already (i, j) order. Pieces of
    // body_piece bodies on up to threads_ threads, joined in piece order (the same list for any
    // thread count).
    const std::size_t pieces = (nb + body_piece - 1) / body_piece;
    if (piece_pairs_.size() < pieces) piece_pairs_.resize(pieces);
    const auto first_pair_of = [&](std::size_t a) {
      return static_cast<std::size_t>(
          std::lower_bound(body_scratch_.begin(), body_scratch_.end(), a,
                           [](const BodyPair& u, std::size_t v) { return u.i < v; }) -
          body_scratch_.begin());
    };
    parallel::for_each_index(
        parallel::team_for(threads_, pieces, 1), pieces, 1, [&](std::size_t pc, int) {
          std::vector<SpherePair>& out = piece_pairs_[pc];
          out.clear();
          std::size_t q = first_pair_of(pc * body_piece);
          const std::size_t nq = first_pair_of(std::min<std::size_t>(nb, (pc + 1) * body_piece));
          while (q < nq) {
            const std::uint32_t a = body_scratch_[q].i;
            std::size_t q1 = q;
            while (q1 < nq && body_scratch_[q1].i == a) ++q1;
            for (std::uint32_t ka = first_[a]; ka < first_[a + 1]; ++ka) {
              const std::uint32_t i = members_[ka];
              const double xi = s.x[i], yi = s.y[i], zi = s.z[i], ri = s.radius[i] + margin;
              for (std::size_t t = q; t < q1; ++t) {
                const std::uint32_t b = body_scratch_[t].j;
                for (std::uint32_t kb = first_[b]; kb < first_[b + 1]; ++kb) {
                  const std::uint32_t j = members_[kb];
                  const double dx = s.x[j] - xi, dy = s.y[j] - yi, dz = s.z[j] - zi;
                  const double reach = ri + s.radius[j];
                  if (dx * dx + dy * dy + dz * dz < reach * reach)
                    out.push_back(i < j ? SpherePair{i, j} : SpherePair{j, i});
                }
              }
            }
            q = q1;
          }
        });
    std::size_t total = 0;
    for (std::size_t pc = 0; pc < pieces; ++pc) total += piece_pairs_[pc].size();
    pairs_.reserve(total);
    for (std::size_t pc = 0; pc < pieces; ++pc)
      pairs_.insert(pairs_.end(), piece_pairs_[pc].begin(), piece_pairs_[pc].end());
    if (!monotone)
      std::sort(pairs_.begin(), pairs_.end(), [](const SpherePair& u, const SpherePair& v) {
        return u.i != v.i ? u.i < v.i : u.j < v.j;
      });
  }

  VerletSkin skins_{};
  SphereSearch search_ = SphereSearch::through_bodies;
  CellList cells_, body_cells_;
  VerletAnchor anchor_, body_anchor_;
  std::vector<SpherePair> pairs_;
  std::vector<BodyPair> body_pairs_;
  int threads_ = 1;
  static constexpr std::size_t body_piece = 1024;  ///< bodies per piece of the threaded expansion
  // through_bodies scratch
  std::vector<BodyPair> body_scratch_;
  std::vector<std::vector<SpherePair>> piece_pairs_;  ///< [piece] its sphere pairs, before the join
  AlignedVector<std::uint32_t> first_, fill_, members_;
  AlignedVector<double> cx_, cy_, cz_, cr_;
};

}  // namespace grains
