#pragma once
// grains::detail::UserOrder: the map between the add_particle() numbering the API uses and the
// order bodies are stored in (state/body_order.hpp): order[k] is the add_particle() index of
// stored body k, rank its inverse; both empty while the two are the same. It also keeps the
// arrays in add_particle() order for Simulation::bodies() and spheres(), refreshed when the state
// changed (a stamp).
#include <cstddef>
#include <cstdint>
#include <grains/state/body_arrays.hpp>
#include <grains/state/body_order.hpp>
#include <vector>

namespace grains::detail {

template <std::size_t SpheresPerBody>
class UserOrder {
 public:
  /// The stored order is the add_particle() order.
  bool identity() const noexcept { return order_.empty(); }
  /// The add_particle() index of stored body b, and of stored sphere s.
  std::uint32_t user_body(std::uint32_t b) const { return order_.empty() ? b : order_[b]; }
  std::uint32_t user_sphere(std::uint32_t s) const {
    constexpr auto N = static_cast<std::uint32_t>(SpheresPerBody);
    return order_.empty() ? s : order_[s / N] * N + s % N;
  }
  /// The stored place of add_particle() body i.
  std::size_t stored(std::size_t i) const { return order_.empty() ? i : rank_[i]; }

  /// Body b was added after an initialize() that threw (the order exists): it keeps its place.
  void added(std::uint32_t b) {
    if (order_.empty()) return;
    order_.push_back(b);
    rank_.push_back(b);
  }

  /// Stores the bodies along the space-filling curve (before anything per body or per contact
  /// exists beside them), and `per_body` (a vector of [body]) in the same order.
  template <class PerBody>
  void sort(BodyArrays& bodies, SphereArrays& spheres, PerBody& per_body) {
    order_ = space_filling_order(bodies);
    bool same = true;
    for (std::size_t k = 0; k < order_.size(); ++k) same = same && order_[k] == k;
    if (same) {
      order_.clear();
      return;
    }
    reorder_bodies(bodies, spheres, order_, SpheresPerBody);
    if (!per_body.empty()) {
      PerBody sorted(order_.size());
      for (std::size_t k = 0; k < order_.size(); ++k) sorted[k] = per_body[order_[k]];
      per_body.swap(sorted);
    }
    rank_from_order();
  }

  /// The bodies and spheres in add_particle() order (the stored ones while the orders agree),
  /// copied when `stamp` differs from the copy's.
  const BodyArrays& bodies(const BodyArrays& b, const SphereArrays& s, std::uint64_t stamp) const {
    if (order_.empty()) return b;
    refresh(b, s, stamp);
    return user_bodies_;
  }
  const SphereArrays& spheres(const BodyArrays& b, const SphereArrays& s,
                              std::uint64_t stamp) const {
    if (order_.empty()) return s;
    refresh(b, s, stamp);
    return user_spheres_;
  }

  /// The order a checkpoint holds ("order"; rank follows on load, loaded()).
  template <class Archive>
  void checkpoint(Archive& a) {
    a.state("order", order_);
  }
  void loaded() { rank_from_order(); }

 private:
  void rank_from_order() {
    rank_.resize(order_.size());
    for (std::size_t k = 0; k < order_.size(); ++k)
      rank_[order_[k]] = static_cast<std::uint32_t>(k);
  }
  void refresh(const BodyArrays& b, const SphereArrays& s, std::uint64_t stamp) const {
    if (view_stamp_ == stamp) return;
    user_order(b, s, order_, SpheresPerBody, user_bodies_, user_spheres_);
    view_stamp_ = stamp;
  }

  std::vector<std::uint32_t> order_;  ///< add_particle() index of stored body k; empty: the same
  std::vector<std::uint32_t> rank_;   ///< stored place of body i (the inverse of order_)
  mutable std::uint64_t view_stamp_ = ~std::uint64_t{0};
  mutable BodyArrays user_bodies_;  ///< bodies() in add_particle() order, when order_ is not empty
  mutable SphereArrays user_spheres_;
};

}  // namespace grains::detail
