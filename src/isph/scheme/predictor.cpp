// scheme: the projection's predictor, u* = u^n + dt (nu lap u + g) (Asai et al. 2012), with the
// Smagorinsky eddy viscosity; it starts the step's body loads with their viscous part.
#include "isph/scheme/isph_scheme.hpp"

#include "isph/scheme/scheme_detail.hpp"
#include "isph/sph/operators.hpp"

#include <cmath>

namespace isph::scheme
{

template <int Dim> void IsphScheme<Dim>::predict_velocity(particles::ParticleSet<Dim>& ps, Real dt)
{
    detail::PhaseTimer timer(seconds_[predictor]);
    const Real nu = parameters_.nu;
    const Real cs2 = std::pow(parameters_.smagorinsky_constant * parameters_.dp, 2);
    const Index nf = ps.n_fluid;
    // Sub-particle-scale eddy viscosity nu_t = (C_s dp)^2 |S| (Smagorinsky; Gotoh et al. 2001).
    std::vector<Real> nu_eff(us(nf), nu);
    if (cs2 > 0)
    {
#pragma omp parallel for schedule(static)
        for (Index i = 0; i < nf; ++i)
        {
            Mat<Dim> grad_u = Mat<Dim>::Zero();
            for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
                 ++a)
            {
                const auto j = us(fluid_neighbors_.indices[us(a)]);
                const Vec<Dim> r_ij = ps.position[us(i)] - ps.position[j];
                const Vec<Dim> g = kernel_.gradient(r_ij, r_ij.norm());
                grad_u += volume_[j] * (ps.velocity[j] - ps.velocity[us(i)]) * g.transpose();
            }
            const Mat<Dim> s = 0.5 * (grad_u + grad_u.transpose());
            nu_eff[us(i)] = nu + cs2 * std::sqrt(2.0 * (s.array() * s.array()).sum());
        }
    }
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < nf; ++i)
    {
        const Vec<Dim>& x_i = ps.position[us(i)];
        const Vec<Dim>& u_i = ps.velocity[us(i)];
        const Real rho_i = ps.density[us(i)], inv_rho_i = 1.0 / rho_i;
        const Real mu_i = rho_i * nu_eff[us(i)];
        Vec<Dim> lap = Vec<Dim>::Zero();
        for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
             ++a)
        {
            const auto j = us(fluid_neighbors_.indices[us(a)]);
            const Real nu_j = static_cast<Index>(j) < nf ? nu_eff[j] : nu_eff[us(i)];
            // Morris et al. 1997 viscous term (walls carry the marker-derived velocity).
            lap += sph::viscous_pair<Dim>(kernel_, x_i - ps.position[j], volume_[j], inv_rho_i,
                                          mu_i, ps.density[j] * nu_j, eta2_, u_i - ps.velocity[j]);
        }
        ps.velocity_star[us(i)] = u_i + dt * (laplacian_scale_ * lap + parameters_.gravity);
    }
    // This step's body loads start here, with the viscous force on the bodies.
    for (auto& l : loads_)
        l = bodies::BodyLoad<Dim>{};
    add_viscous_loads(ps, nu_eff);
}

template void IsphScheme<2>::predict_velocity(particles::ParticleSet<2>&, Real);
template void IsphScheme<3>::predict_velocity(particles::ParticleSet<3>&, Real);

} // namespace isph::scheme
