#pragma once
// grains::detail::SmoothedAggregation: an algebraic multigrid V-cycle for a sparse symmetric
// positive definite matrix, the preconditioner of the stiff damping's multilevel conjugate
// gradients (StiffDampingSolver::Method::multilevel_conjugate_gradient, passes/stiff_damping.hpp;
// docs/contacts.md "Stiff damping"). Smoothed aggregation after Vanek, Mandel & Brezina,
// Computing 56, 179 (1996), written from the paper's equations:
//
//  - strength of connection at level l: j is strongly connected to i where
//    |a_ij| >= theta_l sqrt(a_ii a_jj), theta_l = theta 2^-l (the paper's eps = 0.08 halved per
//    level);
//  - aggregation in the paper's three passes, in row order: (1) each row whose strong
//    neighbourhood is still free becomes an aggregate with it; (2) each free row joins the
//    aggregate of pass 1 it is most strongly connected to; (3) each row still free becomes an
//    aggregate with its free strong neighbours. Rows without strong neighbours stay out of the
//    coarse space (their error is local, the smoother's);
//  - the tentative prolongator: the near null vector (1 on the finest level) cut to each
//    aggregate and normalised; the coarse near null vector its norms;
//  - the smoothed prolongator P = (I - omega D^-1 A^F) P_tentative, A^F the filtered matrix
//    (weak connections lumped into the diagonal), D its diagonal, omega = 4 / (3 rho), rho the
//    spectral radius of D^-1 A^F estimated by a fixed number of power steps;
//  - Galerkin coarse operators A_{l+1} = P^T A_l P; the coarsest level (at most
//    `dense_limit` rows) factored densely by Cholesky.
//
// The V-cycle smooths with block Gauss-Seidel over each level's aggregates (each aggregate's rows
// solved together by its dense Cholesky factor; block_smoothing, point Gauss-Seidel without it),
// forward before the coarse correction and backward after it, so that the cycle is a symmetric
// positive definite operator for any SPD coarse operators (the pre- and post-smoothers are each
// other's adjoints and convergent: M + M^T - A is the block diagonal of A, SPD): a valid
// preconditioner for conjugate gradients even where the coarse levels were computed from an older
// matrix (refresh with keep_coarse), or from an older contact graph (remap: the finest level's
// rows mapped to those the hierarchy was built on). Why blocks: in the settled bed the slowest
// modes of point Gauss-Seidel are local, a few contacts of a cluster (docs/contacts.md, "Stiff
// damping", Cost). Everything runs on one thread in a fixed order, so the result does not depend
// on the thread count.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

namespace grains::detail {

/// A sparse matrix in compressed rows, each row's columns ascending.
struct SparseRows {
  std::size_t rows = 0, cols = 0;
  std::vector<std::uint32_t> first{0};  ///< [rows + 1] where each row starts in col and val
  std::vector<std::uint32_t> col;
  std::vector<double> val;

  std::size_t nonzeros() const { return col.size(); }
  /// y = A x.
  void multiply(const double* x, double* y) const {
    for (std::size_t i = 0; i < rows; ++i) {
      double s = 0.0;
      for (std::uint32_t q = first[i]; q < first[i + 1]; ++q) s += val[q] * x[col[q]];
      y[i] = s;
    }
  }
  /// y += A x.
  void multiply_add(const double* x, double* y) const {
    for (std::size_t i = 0; i < rows; ++i) {
      double s = 0.0;
      for (std::uint32_t q = first[i]; q < first[i + 1]; ++q) s += val[q] * x[col[q]];
      y[i] += s;
    }
  }
  /// Entry (i, j), 0 where it is not stored.
  double at(std::size_t i, std::size_t j) const {
    const auto b = col.begin() + first[i], e = col.begin() + first[i + 1];
    const auto it = std::lower_bound(b, e, static_cast<std::uint32_t>(j));
    return it != e && *it == j ? val[static_cast<std::size_t>(it - col.begin())] : 0.0;
  }
};

/// A^T (columns ascending in each row, as the rows of A are visited in order).
inline SparseRows transpose(const SparseRows& A) {
  SparseRows T;
  T.rows = A.cols;
  T.cols = A.rows;
  T.first.assign(T.rows + 1, 0);
  for (std::uint32_t c : A.col) ++T.first[c + 1];
  for (std::size_t r = 0; r < T.rows; ++r) T.first[r + 1] += T.first[r];
  T.col.resize(A.nonzeros());
  T.val.resize(A.nonzeros());
  std::vector<std::uint32_t> fill(T.first.begin(), T.first.end() - 1);
  for (std::size_t i = 0; i < A.rows; ++i)
    for (std::uint32_t q = A.first[i]; q < A.first[i + 1]; ++q) {
      const std::uint32_t at = fill[A.col[q]]++;
      T.col[at] = static_cast<std::uint32_t>(i);
      T.val[at] = A.val[q];
    }
  return T;
}

/// A B (Gustavson's row-by-row product; each entry summed in the order of A's row, then B's; the
/// structural entries kept, zeros among them).
inline SparseRows product(const SparseRows& A, const SparseRows& B) {
  SparseRows C;
  C.rows = A.rows;
  C.cols = B.cols;
  C.first.assign(C.rows + 1, 0);
  std::vector<std::uint32_t> where(B.cols, 0xffffffffu), cols;
  std::vector<double> acc(B.cols, 0.0);
  for (std::size_t i = 0; i < A.rows; ++i) {
    cols.clear();
    for (std::uint32_t q = A.first[i]; q < A.first[i + 1]; ++q) {
      const std::uint32_t k = A.col[q];
      const double a = A.val[q];
      for (std::uint32_t p = B.first[k]; p < B.first[k + 1]; ++p) {
        const std::uint32_t j = B.col[p];
        if (where[j] != i) {
          where[j] = static_cast<std::uint32_t>(i);
          acc[j] = 0.0;
          cols.push_back(j);
        }
        acc[j] += a * B.val[p];
      }
    }
    std::sort(cols.begin(), cols.end());
    for (std::uint32_t j : cols) {
      C.col.push_back(j);
      C.val.push_back(acc[j]);
    }
    C.first[i + 1] = static_cast<std::uint32_t>(C.col.size());
  }
  return C;
}

/// The smoothed-aggregation hierarchy of one SPD matrix and its V-cycle (see the file's head).
class SmoothedAggregation {
 public:
  /// theta, the finest level's strength threshold [1] (Vanek, Mandel & Brezina's 0.08).
  double strength = 0.08;
  /// The coarsest level is factored densely once it has at most this many rows.
  std::size_t dense_limit = 100;
  std::size_t max_levels = 12;
  /// Power steps for the spectral radius of D^-1 A^F (the prolongator's smoothing weight).
  int power_steps = 12;
  /// Gauss-Seidel sweeps before (forward) and after (backward) each coarse correction.
  int sweeps = 1;
  /// Block Gauss-Seidel over each level's aggregates (each aggregate's rows solved together,
  /// densely) instead of point Gauss-Seidel.
  bool block_smoothing = true;
  /// The most rows of a smoothing block: a larger aggregate (a body in very many contacts) is
  /// smoothed in pieces of its rows, so that no block's factor costs more than limit^3 / 3.
  std::size_t block_limit = 64;

  /// Builds the hierarchy of A (levels, prolongators, coarse operators, the coarsest factor).
  /// Throws std::runtime_error where a coarse operator is not positive definite (a rank-deficient
  /// prolongator, which smoothed aggregates of an SPD matrix do not give in practice).
  void setup(const SparseRows& A, const std::vector<double>* near_null = nullptr) {
    levels_.clear();
    levels_.emplace_back();
    levels_[0].A = A;
    std::vector<double> near =
        near_null ? *near_null : std::vector<double>(A.rows, 1.0);  // level 0's near null vector
    double theta = strength;
    built_p_ = SparseRows{};
    built_agg_.clear();
    while (levels_.size() < max_levels && levels_.back().A.rows > dense_limit) {
      Level& fine = levels_.back();
      std::vector<double> coarse_near;
      std::vector<std::uint32_t> agg;
      SparseRows P = prolongator(fine.A, near, theta, coarse_near, agg);
      if (P.cols == 0 || P.cols >= fine.A.rows) break;  // no coarsening left: smooth instead
      if (block_smoothing) make_blocks(fine, agg, P.cols, block_limit);
      if (levels_.size() == 1) {
        built_p_ = P;
        built_agg_ = agg;
      }
      fine.P = std::move(P);
      fine.R = transpose(fine.P);
      Level next;
      next.A = product(fine.R, product(fine.A, fine.P));
      levels_.push_back(std::move(next));
      near = std::move(coarse_near);
      theta *= 0.5;
    }
    for (Level& l : levels_) {
      diagonal(l);
      refresh_blocks(l);
    }
    factor_coarsest();
  }

  /// Replaces the finest matrix by A (the pattern the hierarchy was built on, new values) and,
  /// unless keep_coarse, the coarse operators by the Galerkin products of the new values through
  /// the prolongators built at setup(); with keep_coarse they stay those of setup()'s matrix (the
  /// cycle stays SPD: see the file's head). A hierarchy of one level (the finest factored
  /// densely) keeps its factor with keep_coarse (a stale exact solve: a factor costs rows^3 / 3,
  /// a cycle rows^2) and is factored again without.
  void refresh(const SparseRows& A, bool keep_coarse) {
    levels_[0].A.val = A.val;
    diagonal(levels_[0]);
    refresh_blocks(levels_[0]);
    if (levels_.size() == 1) {
      if (!keep_coarse) factor_coarsest();
      return;
    }
    if (keep_coarse) return;
    for (std::size_t l = 0; l + 1 < levels_.size(); ++l) {
      Level& next = levels_[l + 1];
      next.A.val = product(levels_[l].R, product(levels_[l].A, levels_[l].P)).val;
      diagonal(next);
      refresh_blocks(next);
    }
    factor_coarsest();
  }

  /// The finest matrix replaced by A of another pattern, whose row i is row built_row[i] of the
  /// matrix setup() was given (no_row: a row that was not there); the coarse levels kept as
  /// setup() built them (the cycle stays SPD), the finest level's prolongator and smoothing blocks
  /// those rows' of setup() (a new row in no aggregate, a block of its own). A hierarchy of one
  /// level is set up again.
  static constexpr std::uint32_t no_row = 0xffffffffu;
  void remap(const SparseRows& A, const std::vector<std::uint32_t>& built_row) {
    if (levels_.size() == 1) {
      setup(A);
      return;
    }
    Level& f = levels_[0];
    f.A = A;
    const std::size_t n = A.rows, count = built_p_.cols;
    f.P = SparseRows{};
    f.P.rows = n;
    f.P.cols = count;
    f.P.first.assign(n + 1, 0);
    std::vector<std::uint32_t> agg(n, no_row);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t o = built_row[i];
      if (o != no_row) {
        agg[i] = built_agg_[o];
        for (std::uint32_t q = built_p_.first[o]; q < built_p_.first[o + 1]; ++q) {
          f.P.col.push_back(built_p_.col[q]);
          f.P.val.push_back(built_p_.val[q]);
        }
      }
      f.P.first[i + 1] = static_cast<std::uint32_t>(f.P.col.size());
    }
    f.R = transpose(f.P);
    if (block_smoothing) make_blocks(f, agg, count, block_limit);
    diagonal(f);
    refresh_blocks(f);
  }

  bool empty() const { return levels_.empty(); }
  void clear() { levels_.clear(); }
  std::size_t levels() const { return levels_.size(); }
  std::size_t rows(std::size_t l) const { return levels_[l].A.rows; }
  const SparseRows& matrix(std::size_t l) const { return levels_[l].A; }
  /// Nonzeros of all levels over the finest's (the operator complexity) [1].
  double complexity() const {
    double s = 0.0;
    for (const Level& l : levels_) s += static_cast<double>(l.A.nonzeros());
    return levels_.empty() ? 0.0 : s / static_cast<double>(levels_[0].A.nonzeros());
  }

  /// z = B r, one V-cycle from zero.
  void apply(const std::vector<double>& r, std::vector<double>& z) {
    z.assign(r.size(), 0.0);
    cycle(0, r, z);
  }

 private:
  struct Level {
    SparseRows A, P, R;            ///< the operator; the prolongator to the next level, P^T
    std::vector<double> inv_diag;  ///< 1 / a_ii
    std::vector<double> b, x, r;   ///< the next level's right-hand side and solution; residual
    std::vector<double> chol;      ///< the coarsest level's Cholesky factor (cholesky()'s layout)
    /// Block smoothing: the blocks' rows (block_rows[block_first[b] ...], ascending), each row's
    /// block; each block's s x s entries (block_src: where in A.val, no_entry where A has none;
    /// block_chol: their Cholesky factor), from block_at[b]; the rows' entries outside their
    /// block, in block order (off_first, off_col, off_src into A.val, off_val); a block's scratch.
    std::vector<std::uint32_t> block_first, block_rows, block_of, block_src;
    std::vector<std::size_t> block_at;
    std::vector<double> block_chol, block_rhs;
    std::vector<std::uint32_t> off_first, off_col, off_src;
    std::vector<double> off_val;
  };
  std::vector<Level> levels_;
  SparseRows built_p_;                    ///< setup()'s finest prolongator (remap)
  std::vector<std::uint32_t> built_agg_;  ///< setup()'s finest aggregates (remap)
  static constexpr std::uint32_t no_entry = 0xffffffffu;

  static void diagonal(Level& l) {
    l.inv_diag.resize(l.A.rows);
    for (std::size_t i = 0; i < l.A.rows; ++i) l.inv_diag[i] = 1.0 / l.A.at(i, i);
  }

  /// The smoothed prolongator of A for near null vector `near` at strength theta, and the coarse
  /// level's near null vector.
  SparseRows prolongator(const SparseRows& A, const std::vector<double>& near, double theta,
                         std::vector<double>& coarse_near, std::vector<std::uint32_t>& agg) const {
    const std::size_t n = A.rows;
    std::vector<double> d(n);
    for (std::size_t i = 0; i < n; ++i) d[i] = A.at(i, i);
    // Strong connections, and the filtered matrix: weak entries lumped into the diagonal.
    std::vector<std::uint8_t> strong(A.nonzeros(), 0);
    SparseRows F = A;
    for (std::size_t i = 0; i < n; ++i) {
      double lumped = 0.0;
      std::uint32_t diag = 0;
      for (std::uint32_t q = A.first[i]; q < A.first[i + 1]; ++q) {
        const std::size_t j = A.col[q];
        if (j == i) {
          diag = q;
          continue;
        }
        if (std::abs(A.val[q]) >= theta * std::sqrt(d[i] * d[j])) {
          strong[q] = 1;
        } else {
          lumped += A.val[q];
          F.val[q] = 0.0;
        }
      }
      F.val[diag] -= lumped;
    }
    constexpr std::uint32_t free = 0xffffffffu;
    agg.assign(n, free);
    std::uint32_t count = 0;
    auto has_strong = [&](std::size_t i) {
      for (std::uint32_t q = A.first[i]; q < A.first[i + 1]; ++q)
        if (strong[q]) return true;
      return false;
    };
    // Pass 1: whole free neighbourhoods.
    for (std::size_t i = 0; i < n; ++i) {
      if (agg[i] != free || !has_strong(i)) continue;
      bool all_free = true;
      for (std::uint32_t q = A.first[i]; q < A.first[i + 1] && all_free; ++q)
        if (strong[q] && agg[A.col[q]] != free) all_free = false;
      if (!all_free) continue;
      agg[i] = count;
      for (std::uint32_t q = A.first[i]; q < A.first[i + 1]; ++q)
        if (strong[q]) agg[A.col[q]] = count;
      ++count;
    }
    // Pass 2: free rows join the pass-1 aggregate they are most strongly connected to.
    const std::vector<std::uint32_t> first_pass = agg;
    for (std::size_t i = 0; i < n; ++i) {
      if (agg[i] != free) continue;
      double best = 0.0;
      std::uint32_t to = free;
      for (std::uint32_t q = A.first[i]; q < A.first[i + 1]; ++q) {
        if (!strong[q] || first_pass[A.col[q]] == free) continue;
        const double s = std::abs(A.val[q]) / std::sqrt(d[A.col[q]]);
        if (s > best) {
          best = s;
          to = first_pass[A.col[q]];
        }
      }
      agg[i] = to;
    }
    // Pass 3: what is left, with its free strong neighbours.
    for (std::size_t i = 0; i < n; ++i) {
      if (agg[i] != free || !has_strong(i)) continue;
      agg[i] = count;
      for (std::uint32_t q = A.first[i]; q < A.first[i + 1]; ++q)
        if (strong[q] && agg[A.col[q]] == free) agg[A.col[q]] = count;
      ++count;
    }
    // The tentative prolongator: `near` on each aggregate, normalised.
    coarse_near.assign(count, 0.0);
    for (std::size_t i = 0; i < n; ++i)
      if (agg[i] != free) coarse_near[agg[i]] += near[i] * near[i];
    for (double& c : coarse_near) c = std::sqrt(c);
    SparseRows T;
    T.rows = n;
    T.cols = count;
    T.first.assign(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      if (agg[i] != free) {
        T.col.push_back(agg[i]);
        T.val.push_back(near[i] / coarse_near[agg[i]]);
      }
      T.first[i + 1] = static_cast<std::uint32_t>(T.col.size());
    }
    if (count == 0) return T;
    // omega = 4 / (3 rho(D^-1 A^F)), rho by power steps from a fixed start (the Rayleigh
    // quotient in D's inner product).
    std::vector<double> x(n), y(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = 1.0 + static_cast<double>(i % 7) / 7.0;
    double rho = 1.0;
    std::vector<double> fd(n);
    for (std::size_t i = 0; i < n; ++i) fd[i] = F.at(i, i);
    for (int s = 0; s < power_steps; ++s) {
      F.multiply(x.data(), y.data());
      double xy = 0.0, xdx = 0.0, top = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        xy += x[i] * y[i];
        xdx += x[i] * fd[i] * x[i];
        y[i] /= fd[i];
        top = std::max(top, std::abs(y[i]));
      }
      rho = xy / xdx;
      if (!(top > 0.0)) break;
      for (std::size_t i = 0; i < n; ++i) x[i] = y[i] / top;
    }
    const double omega = 4.0 / (3.0 * rho);
    SparseRows P = product(F, T);  // A^F T; then P = T - omega D^-1 A^F T
    for (std::size_t i = 0; i < n; ++i) {
      const double t = T.first[i + 1] > T.first[i] ? T.val[T.first[i]] : 0.0;
      for (std::uint32_t q = P.first[i]; q < P.first[i + 1]; ++q) {
        P.val[q] *= -omega / fd[i];
        if (t != 0.0 && P.col[q] == agg[i]) P.val[q] += t;
      }
    }
    return P;
  }

  /// The blocks of level l: its aggregates (`count` of them, agg[i] row i's, >= count for none),
  /// then each row in none alone; where their entries are in A.
  static void make_blocks(Level& l, const std::vector<std::uint32_t>& agg, std::size_t count,
                          std::size_t limit) {
    const std::size_t n = l.A.rows;
    l.block_of.resize(n);
    // Each aggregate's rows in order, `limit` at a time, then each row in none alone.
    std::vector<std::uint32_t> piece(count, 0xffffffffu), filled(count, 0);
    std::size_t blocks = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (agg[i] >= count) continue;
      if (piece[agg[i]] == 0xffffffffu || filled[agg[i]] == limit) {
        piece[agg[i]] = static_cast<std::uint32_t>(blocks++);
        filled[agg[i]] = 0;
      }
      l.block_of[i] = piece[agg[i]];
      ++filled[agg[i]];
    }
    for (std::size_t i = 0; i < n; ++i)
      if (agg[i] >= count) l.block_of[i] = static_cast<std::uint32_t>(blocks++);
    l.block_first.assign(blocks + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++l.block_first[l.block_of[i] + 1];
    for (std::size_t b = 0; b < blocks; ++b) l.block_first[b + 1] += l.block_first[b];
    l.block_rows.resize(n);
    std::vector<std::uint32_t> fill(l.block_first.begin(), l.block_first.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      l.block_rows[fill[l.block_of[i]]++] = static_cast<std::uint32_t>(i);
    l.block_at.assign(blocks + 1, 0);
    for (std::size_t b = 0; b < blocks; ++b) {
      const std::size_t s = l.block_first[b + 1] - l.block_first[b];
      l.block_at[b + 1] = l.block_at[b] + s * s;
    }
    l.block_src.assign(l.block_at[blocks], no_entry);
    l.off_first.assign(n + 1, 0);
    l.off_col.clear();
    l.off_src.clear();
    std::vector<std::uint32_t> slot(n, 0);  // a row's place in its block
    for (std::size_t b = 0; b < blocks; ++b)
      for (std::uint32_t a = l.block_first[b]; a < l.block_first[b + 1]; ++a)
        slot[l.block_rows[a]] = a - l.block_first[b];
    for (std::size_t b = 0; b < blocks; ++b) {
      const std::size_t s = l.block_first[b + 1] - l.block_first[b];
      for (std::uint32_t a = l.block_first[b]; a < l.block_first[b + 1]; ++a) {
        const std::uint32_t i = l.block_rows[a];
        for (std::uint32_t q = l.A.first[i]; q < l.A.first[i + 1]; ++q) {
          const std::uint32_t j = l.A.col[q];
          if (l.block_of[j] == b) {
            l.block_src[l.block_at[b] + (a - l.block_first[b]) * s + slot[j]] = q;
          } else {
            l.off_col.push_back(j);
            l.off_src.push_back(q);
          }
        }
        l.off_first[a + 1] = static_cast<std::uint32_t>(l.off_col.size());
      }
    }
  }

  /// Level l's blocks' values from A, and their dense Cholesky factors (where it has blocks).
  static void refresh_blocks(Level& l) {
    if (l.block_first.empty()) return;
    const std::size_t blocks = l.block_first.size() - 1;
    l.block_chol.resize(l.block_at[blocks]);
    for (std::size_t q = 0; q < l.block_src.size(); ++q)
      l.block_chol[q] = l.block_src[q] == no_entry ? 0.0 : l.A.val[l.block_src[q]];
    l.off_val.resize(l.off_src.size());
    for (std::size_t q = 0; q < l.off_src.size(); ++q) l.off_val[q] = l.A.val[l.off_src[q]];
    for (std::size_t b = 0; b < blocks; ++b)
      cholesky(l.block_chol.data() + l.block_at[b], l.block_first[b + 1] - l.block_first[b],
               "a smoothing block");
  }

  /// In place: the lower Cholesky factor of the s x s row-major matrix L (its lower part read).
  static void cholesky(double* L, std::size_t s, const char* what) {
    for (std::size_t j = 0; j < s; ++j) {
      double d = L[j * s + j];
      for (std::size_t k = 0; k < j; ++k) d -= L[j * s + k] * L[j * s + k];
      if (!(d > 0.0)) {
        std::ostringstream m;
        m << "grains: the stiff damping's multilevel solve: " << what << " (" << s
          << " rows) is not positive definite at row " << j
          << "; use StiffDampingSolver::Method::conjugate_gradient for this network";
        throw std::runtime_error(m.str());
      }
      L[j * s + j] = std::sqrt(d);
      for (std::size_t i = j + 1; i < s; ++i) {
        double t = L[i * s + j];
        for (std::size_t k = 0; k < j; ++k) t -= L[i * s + k] * L[j * s + k];
        L[i * s + j] = t / L[j * s + j];
      }
    }
    for (std::size_t j = 0; j < s; ++j) {  // the layout cholesky_solve reads
      L[j * s + j] = 1.0 / L[j * s + j];
      for (std::size_t i = j + 1; i < s; ++i) L[j * s + i] = L[i * s + j];
    }
  }

  /// x = L^-T L^-1 x (s rows; L's diagonal holds the reciprocals of the factor's, as cholesky
  /// leaves it, and its upper triangle L^T, so that both substitutions read rows).
  static void cholesky_solve(const double* L, std::size_t s, double* x) {
    for (std::size_t i = 0; i < s; ++i) {
      double t = x[i];
      for (std::size_t k = 0; k < i; ++k) t -= L[i * s + k] * x[k];
      x[i] = t * L[i * s + i];
    }
    for (std::size_t i = s; i-- > 0;) {
      double t = x[i];
      for (std::size_t k = i + 1; k < s; ++k) t -= L[i * s + k] * x[k];
      x[i] = t * L[i * s + i];
    }
  }

  /// One block Gauss-Seidel sweep of A x = b over level l's blocks, forward or backward.
  static void block_sweep(Level& l, const std::vector<double>& b, std::vector<double>& x,
                          bool forward) {
    const std::size_t blocks = l.block_first.size() - 1;
    for (std::size_t t = 0; t < blocks; ++t) {
      const std::size_t k = forward ? t : blocks - 1 - t;
      const std::uint32_t first = l.block_first[k];
      const std::size_t s = l.block_first[k + 1] - first;
      if (l.block_rhs.size() < s) l.block_rhs.resize(s);
      for (std::size_t a = 0; a < s; ++a) {
        double r = b[l.block_rows[first + a]];
        for (std::uint32_t q = l.off_first[first + a]; q < l.off_first[first + a + 1]; ++q)
          r -= l.off_val[q] * x[l.off_col[q]];
        l.block_rhs[a] = r;
      }
      cholesky_solve(l.block_chol.data() + l.block_at[k], s, l.block_rhs.data());
      for (std::size_t a = 0; a < s; ++a) x[l.block_rows[first + a]] = l.block_rhs[a];
    }
  }

  void factor_coarsest() {
    Level& c = levels_.back();
    c.chol.clear();
    if (c.A.rows > dense_limit) return;  // coarsening stopped early: smoothed instead
    const std::size_t n = c.A.rows;
    c.chol.assign(n * n, 0.0);
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t q = c.A.first[i]; q < c.A.first[i + 1]; ++q)
        c.chol[i * n + c.A.col[q]] = c.A.val[q];
    cholesky(c.chol.data(), n, "the coarsest operator");
  }

  /// One Gauss-Seidel sweep of A x = b, forward or backward.
  static void sweep(const Level& l, const std::vector<double>& b, std::vector<double>& x,
                    bool forward) {
    const std::size_t n = l.A.rows;
    for (std::size_t s = 0; s < n; ++s) {  // x_i += (b_i - (A x)_i) / a_ii: no branch per entry
      const std::size_t i = forward ? s : n - 1 - s;
      double t = b[i];
      for (std::uint32_t q = l.A.first[i]; q < l.A.first[i + 1]; ++q)
        t -= l.A.val[q] * x[l.A.col[q]];
      x[i] += t * l.inv_diag[i];
    }
  }

  /// x = (the cycle of level l) b, x zero on entry.
  void cycle(std::size_t l, const std::vector<double>& b, std::vector<double>& x) {
    Level& v = levels_[l];
    const std::size_t n = v.A.rows;
    if (l + 1 == levels_.size()) {
      if (v.chol.empty()) {  // no coarser level and too large to factor: smooth only
        sweep(v, b, x, true);
        sweep(v, b, x, false);
        return;
      }
      x = b;
      cholesky_solve(v.chol.data(), n, x.data());
      return;
    }
    for (int s = 0; s < sweeps; ++s)
      if (v.block_first.empty())
        sweep(v, b, x, true);
      else
        block_sweep(v, b, x, true);
    v.r.resize(n);
    v.A.multiply(x.data(), v.r.data());
    for (std::size_t i = 0; i < n; ++i) v.r[i] = b[i] - v.r[i];
    v.b.resize(v.P.cols);
    v.R.multiply(v.r.data(), v.b.data());
    v.x.assign(v.P.cols, 0.0);
    cycle(l + 1, v.b, v.x);
    v.P.multiply_add(v.x.data(), x.data());
    for (int s = 0; s < sweeps; ++s)
      if (v.block_first.empty())
        sweep(v, b, x, false);
      else
        block_sweep(v, b, x, false);
  }
};

}  // namespace grains::detail
