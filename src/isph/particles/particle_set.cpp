#include "isph/particles/particle_set.hpp"

#include "isph/core/threads.hpp"

#include <memory>

namespace isph::particles
{
namespace
{

// Apply `order` to the slice [begin, begin + order.size()) of v.
template <class T> void permute_range(std::vector<T>& v, Index begin, std::span<const Index> order)
{
    // Element-wise, so the threads change nothing but the speed (small slices serial: waking
    // the team would cost more, see core/threads.hpp).
    const auto n = static_cast<std::ptrdiff_t>(order.size());
    // Not value-initialised (every entry is written below): a std::vector would zero-fill each
    // field in a serial memset on the calling thread at every re-sort, while the other threads
    // wait.
    const auto tmp = std::make_unique_for_overwrite<T[]>(order.size());
#pragma omp parallel for schedule(static) if (n >= parallel_min_work())
    for (std::ptrdiff_t a = 0; a < n; ++a)
        tmp[static_cast<std::size_t>(a)] =
            v[static_cast<std::size_t>(begin + order[static_cast<std::size_t>(a)])];
#pragma omp parallel for schedule(static) if (n >= parallel_min_work())
    for (std::ptrdiff_t a = 0; a < n; ++a)
        v[static_cast<std::size_t>(begin + a)] = tmp[static_cast<std::size_t>(a)];
}

// Remove entries of [begin, begin + keep.size()) with keep == 0, shifting the rest down.
template <class T>
void compact_range(std::vector<T>& v, Index begin, std::span<const std::uint8_t> keep)
{
    std::size_t out = static_cast<std::size_t>(begin);
    for (std::size_t a = 0; a < keep.size(); ++a)
        if (keep[a])
            v[out++] = v[static_cast<std::size_t>(begin) + a];
    v.erase(v.begin() + static_cast<std::ptrdiff_t>(out),
            v.begin() + static_cast<std::ptrdiff_t>(begin + static_cast<Index>(keep.size())));
}

} // namespace

template <int Dim> void ParticleSet<Dim>::resize(Index fluid, Index wall)
{
    n_fluid = fluid;
    n_wall = wall;
    const auto n = static_cast<std::size_t>(fluid + wall);
    const auto nw = static_cast<std::size_t>(wall);
    position.resize(n, Vec<Dim>::Zero());
    velocity.resize(n, Vec<Dim>::Zero());
    pressure.resize(n, 0.0);
    density.resize(n, 0.0);
    mass.resize(n, 0.0);
    kind.resize(n, 0);
    id.resize(n, 0);
    velocity_star.resize(n, Vec<Dim>::Zero());
    free_surface.resize(n, 0);
    wall_normal.resize(nw, Vec<Dim>::Zero());
    wall_distance.resize(nw, 0.0);
    marker.resize(nw, Vec<Dim>::Zero());
    wall_group.resize(nw, 0);
    marker_velocity.resize(nw, Vec<Dim>::Zero());
    marker_pressure.resize(nw, 0.0);
    marker_support.resize(nw, 0.0);
}

template <int Dim> void ParticleSet<Dim>::permute_fluid(std::span<const Index> order)
{
    for_each_particle_field([&](auto& v) { permute_range(v, 0, order); });
}

template <int Dim> void ParticleSet<Dim>::permute_wall(std::span<const Index> order)
{
    for_each_particle_field([&](auto& v) { permute_range(v, n_fluid, order); });
    for_each_wall_field([&](auto& v) { permute_range(v, 0, order); });
}

namespace
{
Index count_kept(std::span<const std::uint8_t> keep)
{
    Index kept = 0;
    for (auto k : keep)
        kept += k ? 1 : 0;
    return kept;
}
} // namespace

template <int Dim> void ParticleSet<Dim>::compact_fluid(std::span<const std::uint8_t> keep)
{
    for_each_particle_field([&](auto& v) { compact_range(v, 0, keep); });
    n_fluid = count_kept(keep);
}

template <int Dim> void ParticleSet<Dim>::compact_wall(std::span<const std::uint8_t> keep)
{
    for_each_particle_field([&](auto& v) { compact_range(v, n_fluid, keep); });
    for_each_wall_field([&](auto& v) { compact_range(v, 0, keep); });
    n_wall = count_kept(keep);
}

template struct ParticleSet<2>;
template struct ParticleSet<3>;

} // namespace isph::particles
