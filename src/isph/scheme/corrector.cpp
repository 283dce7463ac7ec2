// scheme: the projection's corrector, u^{n+1} = u* - dt grad(p^{n+1}) / rho (Asai et al. 2012),
// with the pressure gradient of parameters().pressure_gradient; it adds the pressure part of the
// body loads.
#include "isph/scheme/isph_scheme.hpp"

#include "isph/scheme/scheme_detail.hpp"
#include "isph/sph/operators.hpp"

#include <cmath>

namespace isph::scheme
{

template <int Dim> void IsphScheme<Dim>::correct_velocity(particles::ParticleSet<Dim>& ps, Real dt)
{
    detail::PhaseTimer timer(seconds_[corrector]);
    const Index nf = ps.n_fluid;
    using PG = typename SchemeParameters<Dim>::PressureGradient;
    const PG gradient = parameters_.pressure_gradient;
    const bool skip_known_walls = parameters_.wall_free_surface;
    // p_j / rho_j^2 of the symmetric form, once per particle rather than once per pair.
    std::vector<Real> p_over_rho2;
    if (gradient != PG::corrected)
    {
        p_over_rho2.resize(us(ps.size()));
#pragma omp parallel for schedule(static) if (ps.size() >= parallel_min_work())
        for (Index j = 0; j < ps.size(); ++j)
            p_over_rho2[us(j)] = ps.pressure[us(j)] / (ps.density[us(j)] * ps.density[us(j)]);
    }
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < nf; ++i)
    {
        const Vec<Dim>& x_i = ps.position[us(i)];
        const Real p_i = ps.pressure[us(i)], rho_i = ps.density[us(i)];
        // Hybrid: the corrected difference form where the support is truncated (free surface),
        // the symmetric form elsewhere.
        const bool truncated = ps.free_surface[us(i)] != 0;
        const Real rho_difference = parameters_.gradient_rho_0 ? parameters_.rho_0 : rho_i;
        const PG form =
            gradient == PG::hybrid ? (truncated ? PG::corrected : PG::symmetric) : gradient;
        Vec<Dim> grad_p = Vec<Dim>::Zero(); // grad(p)_i / rho_i
        Mat<Dim> moment = Mat<Dim>::Zero(); // B_i = sum_j V_j grad_w_ij (x_j - x_i)^T
        for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
             ++a)
        {
            const auto j = us(fluid_neighbors_.indices[us(a)]);
            // Contact line: a wall particle with p = 0 given (dry or free-surface marker) is no
            // image of fluid; in a truncated support it would tilt B (docs/theory.md).
            if (skip_known_walls && form == PG::corrected && static_cast<Index>(j) >= nf &&
                wall_known_[j - us(nf)])
                continue;
            const Vec<Dim> r_ij = x_i - ps.position[j];
            const Vec<Dim> g = kernel_.gradient(r_ij, r_ij.norm());
            if (form == PG::symmetric)
                grad_p += sph::pressure_gradient_symmetric<Dim>(ps.mass[j], p_over_rho2[us(i)],
                                                                p_over_rho2[j], g);
            else
            {
                const Real v_j = volume_[j];
                grad_p += sph::pressure_gradient_difference<Dim>(v_j, p_i, rho_difference,
                                                                 ps.pressure[j], g);
                if (form == PG::corrected)
                    moment -= v_j * g * r_ij.transpose();
            }
        }
        if (form == PG::corrected)
        {
            // Kernel-gradient correction (Bonet & Lok 1999): grad f = B^-1 sum V_j (f_j - f_i)
            // grad W, exact for linear fields also where the support is truncated (free
            // surface). Particles with a degenerate support (|det B| small) keep B = I.
            const Real det = moment.determinant();
            if (std::abs(det) > parameters_.min_correction_determinant)
                grad_p = sph::corrected_gradient<Dim>(moment, grad_p);
            else
                grad_p *= gradient_scale_;
        }
        else
            grad_p *= gradient_scale_;
        // Projection: u^{n+1} = u* - dt grad(p^{n+1}) / rho.
        ps.velocity[us(i)] = ps.velocity_star[us(i)] - dt * grad_p;
    }
    // The pressure force on the bodies: the fluid-wall pair terms, or with the surface method
    // the surface integral for bodies with surface elements.
    add_pair_pressure_loads(ps);
    if (parameters_.surface_force)
        add_surface_pressure_loads(ps, dt);
}

template void IsphScheme<2>::correct_velocity(particles::ParticleSet<2>&, Real);
template void IsphScheme<3>::correct_velocity(particles::ParticleSet<3>&, Real);

} // namespace isph::scheme
