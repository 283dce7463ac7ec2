// scheme: helpers shared by the files of IsphScheme (private to src/isph/scheme/): the phase
// timer and the search for the wall surface a fluid particle lies across from (the wall guard and
// the shifting step's wall check).
#pragma once

#include "isph/core/types.hpp"
#include "isph/neighbors/cell_grid.hpp"
#include "isph/particles/particle_set.hpp"

#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace isph::scheme::detail
{

/// Scoped phase timer.
class PhaseTimer
{
public:
    PhaseTimer(double& slot) : slot_(slot), start_(omp_get_wtime()) {}
    ~PhaseTimer() { slot_ += omp_get_wtime() - start_; }

private:
    double& slot_;
    double start_;
};

/// Calls f(k, d2) for every wall neighbour k (wall index, particle n_fluid + k) of fluid
/// particle i whose piece of wall surface lies across from x, d2 the squared distance of x from
/// k's surface point. "Across": the offset of x from the particle's surface point, along the
/// surface, is at most 0.75 dp. Without that condition a fluid particle beside a convex corner
/// of an obstacle could pick a wall particle of the other face (a corner particle is equally
/// near both faces and carries one face's plane), appear to be inside the wall and be moved
/// round the corner (below a submerged box: the first fluid row displaced in the first step).
template <int Dim, class F>
void for_each_wall_across(const particles::ParticleSet<Dim>& ps,
                          const neighbors::NeighborList& neighbors, Index i, const Vec<Dim>& x,
                          Real dp, F&& f)
{
    const Index nf = ps.n_fluid;
    const Real max_offset2 = 0.75 * 0.75 * dp * dp;
    for (Index a = neighbors.offsets[us(i)]; a < neighbors.offsets[us(i) + 1]; ++a)
    {
        const Index j = neighbors.indices[us(a)];
        if (j < nf)
            continue;
        const auto k = us(j - nf);
        const Vec<Dim>& n = ps.wall_normal[k];
        const Vec<Dim> from_surface = x - (ps.position[us(j)] + ps.wall_distance[k] * n);
        const Vec<Dim> along = from_surface - from_surface.dot(n) * n;
        if (along.squaredNorm() <= max_offset2)
            f(j - nf, from_surface.squaredNorm());
    }
}

/// The wall particle whose surface point is nearest to x among those across from it
/// (for_each_wall_across), or -1 if there is none: the shifting step's wall check.
/// "Nearest surface point" rather than "nearest particle": the surface points sample the
/// wall's surface, so the nearest one lies on the face x is really closest to; the nearest
/// particle can be a corner particle carrying the other face's plane (beside the girder
/// section's 56-degree corners it moved fluid 1.4 dp through the deck).
template <int Dim>
Index nearest_wall_particle(const particles::ParticleSet<Dim>& ps,
                            const neighbors::NeighborList& neighbors, Index i, const Vec<Dim>& x,
                            Real dp)
{
    Real best = std::numeric_limits<Real>::max();
    Index nearest = -1;
    for_each_wall_across(ps, neighbors, i, x, dp,
                         [&](Index k, Real d2)
                         {
                             if (d2 < best)
                             {
                                 best = d2;
                                 nearest = k;
                             }
                         });
    return nearest;
}

/// The same per wall body (the wall guard): for each body among fluid particle i's wall
/// neighbours across from x, its wall particle whose surface point is nearest to x (at most
/// `capacity` bodies). Where two walls meet (a side wall on a bed, a box standing in a tank) a
/// particle next to the junction is held off both, not only the one whose particle happens to
/// be nearest. Returns the count written to `out`.
template <int Dim>
int nearest_wall_particle_per_body(const particles::ParticleSet<Dim>& ps,
                                   const neighbors::NeighborList& neighbors, Index i,
                                   const Vec<Dim>& x, Real dp, Index* out, int capacity)
{
    Real best[8];
    std::int32_t group[8];
    int count = 0;
    capacity = std::min(capacity, 8);
    for_each_wall_across(ps, neighbors, i, x, dp,
                         [&](Index k, Real d2)
                         {
                             const std::int32_t body = ps.wall_group[us(k)];
                             int slot = 0;
                             while (slot < count && group[slot] != body)
                                 ++slot;
                             if (slot == count)
                             {
                                 if (count == capacity)
                                     return;
                                 group[slot] = body;
                                 best[slot] = std::numeric_limits<Real>::max();
                                 ++count;
                             }
                             if (d2 < best[slot])
                             {
                                 best[slot] = d2;
                                 out[slot] = k;
                             }
                         });
    return count;
}

/// Signed distance of x from the surface of wall particle k, along its inward normal.
template <int Dim>
Real gap_to_wall_surface(const particles::ParticleSet<Dim>& ps, std::size_t k, const Vec<Dim>& x)
{
    const Vec<Dim>& n = ps.wall_normal[k];
    const Vec<Dim> surface = ps.position[us(ps.n_fluid) + k] + ps.wall_distance[k] * n;
    return (x - surface).dot(n);
}

} // namespace isph::scheme::detail
