// scheme: Fickian particle shifting after the move (docs/theory.md, "Optional corrections").
#include "isph/scheme/isph_scheme.hpp"

#include "isph/scheme/scheme_detail.hpp"
#include "isph/sph/shifting.hpp"

#include <algorithm>
#include <cmath>

namespace isph::scheme
{

template <int Dim> void IsphScheme<Dim>::shift_particles(particles::ParticleSet<Dim>& ps, Real dt)
{
    max_shift_ = 0;
    if (!parameters_.shifting)
        return;
    detail::PhaseTimer timer(seconds_[move]);
    const Index nf = ps.n_fluid;
    const Real h = parameters_.h, support = kernel_.support();
    const Real w_dp = kernel_.value(parameters_.dp);
    const Real cap = parameters_.shifting_max * parameters_.dp;
    const Real min_gap = parameters_.wall_min_distance * parameters_.dp;
    // Pass 1 (positions and velocities unchanged): the shift and the Taylor-corrected velocity
    // of every particle, each from its own neighbours in list order (thread-count independent).
    std::vector<Vec<Dim>> shift(us(nf), Vec<Dim>::Zero()), velocity(us(nf));
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < nf; ++i)
    {
        const Vec<Dim>& x_i = ps.position[us(i)];
        const Vec<Dim>& u_i = ps.velocity[us(i)];
        velocity[us(i)] = u_i;
        bool near_surface = ps.free_surface[us(i)] != 0;
        Vec<Dim> grad_c = Vec<Dim>::Zero(), normal = Vec<Dim>::Zero();
        for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
             ++a)
        {
            const auto j = us(fluid_neighbors_.indices[us(a)]);
            const Vec<Dim> r_ij = x_i - ps.position[j];
            const Real r = r_ij.norm();
            if (r >= support)
                continue; // the list is from the start of the step
            if (static_cast<Index>(j) < nf && ps.free_surface[j])
                near_surface = true;
            const Vec<Dim> g = kernel_.gradient(r_ij, r);
            const Real v_j = ps.mass[j] / ps.density[j];
            grad_c += sph::shifting_gradient_term<Dim>(v_j, kernel_.value(r), w_dp, g);
            normal -= v_j * g; // -grad C without the anti-pairing term: outward at a surface
        }
        const Real diffusion = parameters_.shifting_coefficient * h * u_i.norm() * dt;
        const Vec<Dim> dr = sph::shifting_vector<Dim>(gradient_scale_ * grad_c, diffusion,
                                                      near_surface, normal, cap);
        shift[us(i)] = dr;
        if (dr.squaredNorm() == 0)
            continue;
        // u(x + dr) = u + (dr . grad) u, grad u from the lattice-normalised difference form
        // (walls carry their marker-derived velocity).
        Vec<Dim> du = Vec<Dim>::Zero();
        for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
             ++a)
        {
            const auto j = us(fluid_neighbors_.indices[us(a)]);
            const Vec<Dim> r_ij = x_i - ps.position[j];
            const Real r = r_ij.norm();
            if (r >= support)
                continue;
            const Vec<Dim> g = kernel_.gradient(r_ij, r);
            du += (ps.mass[j] / ps.density[j] * g.dot(dr)) * (ps.velocity[j] - u_i);
        }
        velocity[us(i)] = u_i + gradient_scale_ * du;
    }
    // Pass 2: apply. A shift that would bring a particle within the wall guard's distance of
    // its nearest wall surface is dropped (the shift must not do what the guard undoes).
    Real largest = 0;
    for (Index i = 0; i < nf; ++i)
    {
        const Vec<Dim>& dr = shift[us(i)];
        if (dr.squaredNorm() == 0)
            continue;
        const Vec<Dim> x = ps.position[us(i)] + dr;
        const Index nearest =
            detail::nearest_wall_particle(ps, fluid_neighbors_, i, x, parameters_.dp);
        if (nearest >= 0)
        {
            if (detail::gap_to_wall_surface(ps, us(nearest), x) < min_gap)
                continue;
        }
        correction_energy_ +=
            0.5 * ps.mass[us(i)] *
                (velocity[us(i)].squaredNorm() - ps.velocity[us(i)].squaredNorm()) -
            ps.mass[us(i)] * parameters_.gravity.dot(dr);
        ps.position[us(i)] = x;
        ps.velocity[us(i)] = velocity[us(i)];
        largest = std::max(largest, dr.norm());
    }
    max_shift_ = largest;
}

template void IsphScheme<2>::shift_particles(particles::ParticleSet<2>&, Real);
template void IsphScheme<3>::shift_particles(particles::ParticleSet<3>&, Real);

} // namespace isph::scheme
