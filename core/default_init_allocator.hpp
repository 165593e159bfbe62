#pragma once
// An allocator whose value-less construct() default-initialises: a std::vector of trivial
// elements then grows by resize() without writing the new elements. For large arrays whose
// elements are all written before they are read (each under its own "known" bit, say), so that
// the pages' first touch — the kernel zeroing them — happens where the elements are first
// written, by whichever thread writes them, not all at once in the thread that grows the vector.
#include <memory>
#include <utility>

namespace umbra {

template <class T>
class DefaultInitAllocator : public std::allocator<T> {
 public:
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() noexcept = default;
  template <class U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}

  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    std::allocator_traits<std::allocator<T>>::construct(static_cast<std::allocator<T>&>(*this), p,
                                                        std::forward<Args>(args)...);
  }
};

}  // namespace umbra
