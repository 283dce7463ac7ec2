// core: an allocator whose value-less construct() default-initialises, so that a std::vector of
// numbers resized with it leaves the new entries unwritten.
#pragma once

#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

namespace isph
{

/// std::allocator, except that construct(p) with no value default-initialises (for numbers: writes
/// nothing) instead of value-initialising (zeroing). For arrays whose every entry a parallel loop
/// writes right after they are sized, such as the PPE matrix and the AMG products: resize() then
/// touches no page, and each thread's first write places and zeroes the pages it fills, instead
/// of one thread zeroing them all before the loop (the first touches' page faults are then shared
/// by the threads; on a two-socket node, the pages land near the thread that uses them).
/// Hand-written because the standard library has no such allocator and Boost's default_init
/// would be a dependency for ten lines.
template <class T> struct DefaultInitAllocator : std::allocator<T>
{
    using value_type = T;
    template <class U> struct rebind
    {
        using other = DefaultInitAllocator<U>;
    };
    DefaultInitAllocator() noexcept = default;
    template <class U> DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}

    template <class U> void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>)
    {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args> void construct(U* p, Args&&... args)
    {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

/// A std::vector whose resize() leaves new entries unwritten (DefaultInitAllocator): every entry
/// must be written before it is read.
template <class T> using UninitializedVector = std::vector<T, DefaultInitAllocator<T>>;

} // namespace isph
