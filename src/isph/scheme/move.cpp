// scheme: the move, x^{n+1} = x^n + dt u^{n+1}, with the wall guard, and the walls carried with
// their bodies; the particles that left the domain.
#include "isph/scheme/isph_scheme.hpp"

#include "isph/scheme/scheme_detail.hpp"

#include <algorithm>

namespace isph::scheme
{

template <int Dim> void IsphScheme<Dim>::move_particles(particles::ParticleSet<Dim>& ps, Real dt)
{
    detail::PhaseTimer timer(seconds_[corrector]);
    const Index nf = ps.n_fluid;
    const Real min_gap = parameters_.wall_min_distance * parameters_.dp;
    const bool guard = min_gap > 0;
    Index corrected = 0;
    Real energy = 0; // correction_energy of the guard
    // Each guard correction that removes velocity, (particle, wall particle, du), in a list per
    // thread: a static schedule gives every thread one ascending block of particles in thread
    // order, so the lists joined in thread order are in particle order whatever the thread
    // count (memory only for the few corrected particles, none per particle).
    guard_exchanges_.resize(us(omp_get_max_threads()));
    for (auto& exchanges : guard_exchanges_) // also those of threads this team may lack
        exchanges.clear();
#pragma omp parallel reduction(+ : corrected, energy)
    {
        auto& exchanges = guard_exchanges_[us(omp_get_thread_num())];
#pragma omp for schedule(static)
        for (Index i = 0; i < nf; ++i)
        {
            Vec<Dim>& x = ps.position[us(i)];
            const Vec<Dim> x_moved_from = x;
            x += dt * ps.velocity[us(i)];
            // The wall guard (wall_guard.cpp): held off a wall surface it came too close to.
            if (guard)
                hold_off_walls(ps, i, x_moved_from, min_gap, exchanges, corrected, energy);
        }
    }
    wall_guard_count_ = corrected;
    correction_energy_ += energy;
    add_guard_loads(ps, dt);
    // Walls translate rigidly with their body's velocity (fixed walls: zero).
    for (Index k = 0; k < ps.n_wall; ++k)
    {
        const auto& body = bodies_[us(ps.wall_group[us(k)])];
        if (body.velocity.squaredNorm() > 0)
        {
            ps.position[us(ps.n_fluid + k)] += dt * body.velocity;
            ps.marker[us(k)] += dt * body.velocity;
        }
    }
}

template <int Dim> Index IsphScheme<Dim>::remove_escaped(particles::ParticleSet<Dim>& ps)
{
    std::vector<std::uint8_t> keep(us(ps.n_fluid), 1);
    Index removed = 0;
    for (Index i = 0; i < ps.n_fluid; ++i)
        if (!grid_.contains(ps.position[us(i)]))
        {
            keep[us(i)] = 0;
            ++removed;
        }
    if (removed > 0)
        ps.compact_fluid(keep);
    return removed;
}

template void IsphScheme<2>::move_particles(particles::ParticleSet<2>&, Real);
template Index IsphScheme<2>::remove_escaped(particles::ParticleSet<2>&);
template void IsphScheme<3>::move_particles(particles::ParticleSet<3>&, Real);
template Index IsphScheme<3>::remove_escaped(particles::ParticleSet<3>&);

} // namespace isph::scheme
