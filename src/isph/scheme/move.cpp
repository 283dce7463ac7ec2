// scheme: the move, x^{n+1} = x^n + dt u^{n+1}, with the wall guard; the prescribed bodies'
// kinematics and the walls carried with them (docs/bodies.md); the particles that left the
// domain.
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
}

template <int Dim> void IsphScheme<Dim>::set_body_kinematics(Real t, Real dt)
{
    for (auto& body : bodies_)
        if (body.motion)
        {
            body.velocity = body.motion->velocity_at(t);
            body.acceleration = (body.motion->velocity_at(t + dt) - body.velocity) / dt;
        }
}

namespace
{

/// A body to displacement d: its surface elements follow (moving bodies keep their set-up
/// elements in setup_surface).
template <int Dim> void displace_body(bodies::WallBody<Dim>& body, const Vec<Dim>& d)
{
    body.displacement = d;
    for (std::size_t e = 0; e < body.surface.size(); ++e)
        body.surface[e].point = body.setup_surface[e].point + d;
}

/// Each wall particle and its marker moved by its body's change of position.
template <int Dim>
void carry_walls(particles::ParticleSet<Dim>& ps, const std::vector<Vec<Dim>>& change)
{
    for (Index k = 0; k < ps.n_wall; ++k)
    {
        const Vec<Dim>& c = change[us(ps.wall_group[us(k)])];
        if (c.squaredNorm() > 0)
        {
            ps.position[us(ps.n_fluid + k)] += c;
            ps.marker[us(k)] += c;
        }
    }
}

} // namespace

template <int Dim>
void IsphScheme<Dim>::move_bodies(particles::ParticleSet<Dim>& ps, Real t, Real dt)
{
    // The change of each body's position over the step: a prescribed body's d(t + dt) - d(t)
    // (exact positions at every step); a body given only a velocity moves by dt v.
    std::vector<Vec<Dim>> change(bodies_.size(), Vec<Dim>::Zero());
    bool any = false;
    for (std::size_t b = 0; b < bodies_.size(); ++b)
    {
        auto& body = bodies_[b];
        body.previous_displacement = body.displacement;
        if (body.motion)
        {
            const Vec<Dim> d = body.motion->displacement(t + dt);
            change[b] = d - body.displacement;
            displace_body(body, d);
        }
        else
            change[b] = dt * body.velocity;
        any = any || change[b].squaredNorm() > 0;
    }
    if (any)
        carry_walls(ps, change);
}

template <int Dim>
void IsphScheme<Dim>::place_bodies(particles::ParticleSet<Dim>& ps, Real t, bool carry)
{
    std::vector<Vec<Dim>> change(bodies_.size(), Vec<Dim>::Zero());
    for (std::size_t b = 0; b < bodies_.size(); ++b)
    {
        auto& body = bodies_[b];
        if (!body.motion)
            continue;
        const Vec<Dim> d = body.motion->displacement(t);
        change[b] = d - body.displacement;
        displace_body(body, d);
        body.previous_displacement = d;
    }
    if (carry)
        carry_walls(ps, change);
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
template void IsphScheme<2>::set_body_kinematics(Real, Real);
template void IsphScheme<2>::move_bodies(particles::ParticleSet<2>&, Real, Real);
template void IsphScheme<2>::place_bodies(particles::ParticleSet<2>&, Real, bool);
template Index IsphScheme<2>::remove_escaped(particles::ParticleSet<2>&);
template void IsphScheme<3>::move_particles(particles::ParticleSet<3>&, Real);
template void IsphScheme<3>::set_body_kinematics(Real, Real);
template void IsphScheme<3>::move_bodies(particles::ParticleSet<3>&, Real, Real);
template void IsphScheme<3>::place_bodies(particles::ParticleSet<3>&, Real, bool);
template Index IsphScheme<3>::remove_escaped(particles::ParticleSet<3>&);

} // namespace isph::scheme
