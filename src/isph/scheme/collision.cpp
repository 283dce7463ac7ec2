// scheme: the particle collision of approaching close pairs (docs/theory.md, "Optional
// corrections") and its impulse on the walls.
#include "isph/scheme/isph_scheme.hpp"

#include "isph/scheme/scheme_detail.hpp"

#include <cmath>

namespace isph::scheme
{

template <int Dim> void IsphScheme<Dim>::collide_particles(particles::ParticleSet<Dim>& ps, Real dt)
{
    detail::PhaseTimer timer(seconds_[move]);
    collision_count_ = 0;
    if (!(parameters_.collision_distance > 0))
        return;
    // docs/theory.md, "Particle collision": for every pair closer than r_c that approaches,
    // (u_i - u_j) . e_ij < 0 with e_ij = (x_i - x_j) / r_ij, particle i gets
    // du_i = -m_j / (m_i + m_j) ((u_i - u_j) . e_ij) e_ij (a wall particle: mass infinite, u_j its
    // body's velocity). Every particle sums its own pairs from the same velocities (Jacobi), so
    // m_i du_i = -m_j du_j pair by pair (momentum conserved) and the result does not depend on
    // the thread count.
    const Index nf = ps.n_fluid;
    const Real rc = parameters_.collision_distance * parameters_.dp;
    collision_du_.assign(us(nf), Vec<Dim>::Zero());
    Index pairs = 0, wall_pairs = 0;
#pragma omp parallel for schedule(static) reduction(+ : pairs, wall_pairs)
    for (Index i = 0; i < nf; ++i)
    {
        const Vec<Dim>& x_i = ps.position[us(i)];
        const Vec<Dim>& u_i = ps.velocity[us(i)];
        Vec<Dim> du = Vec<Dim>::Zero();
        for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
             ++a)
        {
            const auto j = us(fluid_neighbors_.indices[us(a)]);
            const Vec<Dim> r_ij = x_i - ps.position[j];
            const Real r2 = r_ij.squaredNorm();
            if (!(r2 < rc * rc) || r2 == 0)
                continue;
            const Vec<Dim> e = r_ij / std::sqrt(r2);
            const bool wall = static_cast<Index>(j) >= nf;
            const Vec<Dim> u_j =
                wall ? bodies_[us(ps.wall_group[j - us(nf)])].velocity_at(ps.position[j])
                     : ps.velocity[j];
            const Real approach = (u_i - u_j).dot(e);
            if (approach >= 0)
                continue;
            const Real share = wall ? 1 : ps.mass[j] / (ps.mass[us(i)] + ps.mass[j]);
            du -= share * approach * e;
            ++pairs;
            wall_pairs += wall ? 1 : 0;
        }
        collision_du_[us(i)] = du;
    }
    collision_count_ = pairs;
    if (pairs == 0)
        return;
    Real energy = 0;
#pragma omp parallel for schedule(static) reduction(+ : energy)
    for (Index i = 0; i < nf; ++i)
    {
        const Vec<Dim> before = ps.velocity[us(i)];
        ps.velocity[us(i)] += collision_du_[us(i)];
        energy += 0.5 * ps.mass[us(i)] * (ps.velocity[us(i)].squaredNorm() - before.squaredNorm());
    }
    correction_energy_ += energy;
    if (wall_pairs == 0)
        return;
    // The walls' share: the impulse -m_i du_i of each fluid-wall collision, as a force over dt,
    // the collision part of the body load; summed serially in pair order.
    for_each_fluid_wall_pair(
        ps,
        [&](Index i, Index j, const Vec<Dim>& r_ij, const Vec<Dim>&)
        {
            const Real r2 = r_ij.squaredNorm();
            if (!(r2 < rc * rc) || r2 == 0)
                return;
            const Vec<Dim> e = r_ij / std::sqrt(r2);
            const auto b = us(ps.wall_group[us(j - nf)]);
            // The approach uses the velocity before this step's correction.
            const Vec<Dim> u_before = ps.velocity[us(i)] - collision_du_[us(i)];
            const Real approach = (u_before - bodies_[b].velocity_at(ps.position[us(j)])).dot(e);
            if (approach >= 0)
                return;
            const Vec<Dim> force = ps.mass[us(i)] * approach * e / dt; // = -m_i du_i / dt
            loads_[b].collision_force += force;
            add_moment(b, ps.position[us(j)], force, &bodies::BodyLoad<Dim>::collision_moment_y);
        });
}

template void IsphScheme<2>::collide_particles(particles::ParticleSet<2>&, Real);
template void IsphScheme<3>::collide_particles(particles::ParticleSet<3>&, Real);

} // namespace isph::scheme
