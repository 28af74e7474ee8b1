#pragma once
// Cache-line aligned std::vector for the structure-of-arrays hot loops.
#include <cstddef>
#include <new>
#include <vector>

namespace grains {

/// Allocator handing out storage aligned to Alignment bytes (default: one cache line / AVX-512
/// vector).
template <class T, std::size_t Alignment = 64>
struct AlignedAllocator {
  using value_type = T;
  static_assert(Alignment >= alignof(T) && (Alignment & (Alignment - 1)) == 0,
                "grains::AlignedAllocator: Alignment must be a power of two >= alignof(T)");
  template <class U>
  struct rebind {
    using other = AlignedAllocator<U, Alignment>;
  };
  AlignedAllocator() noexcept = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U, Alignment>&) noexcept {}

  T* allocate(std::size_t n) {
    return static_cast<T*>(::operator new (n * sizeof(T), std::align_val_t{Alignment}));
  }
  void deallocate(T* p, std::size_t) noexcept {
    ::operator delete (p, std::align_val_t{Alignment});
  }

  template <class U>
  bool operator==(const AlignedAllocator<U, Alignment>&) const noexcept {
    return true;
  }
};

/// The storage type of every per-body and per-sphere array in grains.
template <class T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

}  // namespace grains
