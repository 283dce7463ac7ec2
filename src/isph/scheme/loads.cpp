// scheme: the loads of the fluid on the bodies: the sums of the fluid-wall pair terms per body,
// the pressure on a wall's surface and the surface integral of the "surface" force method
// (docs/theory.md, "Body forces").
#include "isph/scheme/isph_scheme.hpp"

#include "isph/sph/operators.hpp"

#include <algorithm>
#include <span>

namespace isph::scheme
{

template <int Dim>
void IsphScheme<Dim>::add_moment(std::size_t b, const Vec<Dim>& x, const Vec<Dim>& f,
                                 Real bodies::BodyLoad<Dim>::*moment_y)
{
    // About the moment point where the body has carried it.
    const Vec<Dim> r = x - bodies_[b].to_world(bodies_[b].moment_point);
    loads_[b].*moment_y += bodies::moment_about_y<Dim>(r, f);
    loads_[b].moment += bodies::moment_about<Dim>(r, f);
}

template <int Dim>
void IsphScheme<Dim>::add_wall_loads(const particles::ParticleSet<Dim>& ps,
                                     std::span<const Vec<Dim>> wall_force,
                                     Vec<Dim> bodies::BodyLoad<Dim>::*force,
                                     Real bodies::BodyLoad<Dim>::*moment_y)
{
    // Wall particle by wall particle, in memory order: the body sums have fixed bits.
    for (Index k = 0; k < ps.n_wall; ++k)
    {
        const auto b = us(ps.wall_group[us(k)]);
        loads_[b].*force += wall_force[us(k)];
        add_moment(b, ps.position[us(ps.n_fluid + k)], wall_force[us(k)], moment_y);
    }
}

template <int Dim>
void IsphScheme<Dim>::add_viscous_loads(const particles::ParticleSet<Dim>& ps,
                                        std::span<const Real> nu_eff)
{
    // Viscous force of the fluid on each body: minus the wall terms acting on the fluid
    // (predict_velocity), per wall particle first so that the body sums run in a fixed order.
    const Index nf = ps.n_fluid;
    std::vector<Vec<Dim>> wall_viscous(us(ps.n_wall), Vec<Dim>::Zero());
    if (!bodies_.empty())
        for_each_fluid_wall_pair(
            ps,
            [&](Index i, Index j, const Vec<Dim>& r_ij, const Vec<Dim>&)
            {
                // The pair term of predict_velocity, to the bit.
                const Real rho_i = ps.density[us(i)];
                const Vec<Dim> f_on_fluid =
                    ps.mass[us(i)] *
                    sph::viscous_pair<Dim>(kernel_, r_ij, volume_[us(j)], 1.0 / rho_i,
                                           rho_i * nu_eff[us(i)], ps.density[us(j)] * nu_eff[us(i)],
                                           eta2_, ps.velocity[us(i)] - ps.velocity[us(j)]);
                wall_viscous[us(j - nf)] -= laplacian_scale_ * f_on_fluid;
            });
    add_wall_loads(ps, wall_viscous, &bodies::BodyLoad<Dim>::viscous_force,
                   &bodies::BodyLoad<Dim>::viscous_moment_y);
}

template <int Dim>
void IsphScheme<Dim>::add_pair_pressure_loads(const particles::ParticleSet<Dim>& ps)
{
    // Pressure force of the fluid on each wall particle: the symmetric pair term (Newton's third
    // law), in a fixed order for reproducibility. It is the discrete surface integral
    // sum_i sum_w V_i V_w (p_i + p_w) grad_w_iw with the lattice volumes V = dp^D, for which
    // gradient_scale_ was computed (exact for uniform and linear p on the lattice); the masses
    // m = rho_0 dp^D / lattice_sum give V = m / rho = dp^D / lattice_sum instead, hence the
    // factor lattice_sum^2 (1.021 for Wendland C2 at h/dp = 1.3 in 2D: without it the wall
    // force of a still tank falls short by that factor).
    // With the surface method, bodies with surface elements get their pressure force from
    // add_surface_pressure_loads instead: the pair sum is exact only on the lattice and drifts
    // with the particle disorder in proportion to the absolute pressure (docs/theory.md).
    const Index nf = ps.n_fluid;
    const bool surface = parameters_.surface_force;
    const Real force_scale = gradient_scale_;
    std::vector<Vec<Dim>> wall_pressure_force(us(ps.n_wall), Vec<Dim>::Zero());
    for_each_fluid_wall_pair(
        ps,
        [&](Index i, Index j, const Vec<Dim>&, const Vec<Dim>& g)
        {
            if (surface && !bodies_[us(ps.wall_group[us(j - nf)])].surface.empty())
                return;
            wall_pressure_force[us(j - nf)] +=
                force_scale * ps.mass[us(i)] *
                sph::pressure_gradient_symmetric<Dim>(ps.mass[us(j)], ps.pressure[us(i)],
                                                      ps.density[us(i)], ps.pressure[us(j)],
                                                      ps.density[us(j)], g);
        });
    add_wall_loads(ps, wall_pressure_force, &bodies::BodyLoad<Dim>::pressure_force,
                   &bodies::BodyLoad<Dim>::pressure_moment_y);
}

template <int Dim>
std::optional<Real> IsphScheme<Dim>::surface_pressure(const particles::ParticleSet<Dim>& ps,
                                                      const neighbors::CellGrid<Dim>& grid,
                                                      const Vec<Dim>& x_e, const Vec<Dim>& n_e,
                                                      const bodies::WallBody<Dim>& body, Real dt,
                                                      SurfaceScratch& scratch) const
{
    // p(x_e): the marker interpolation at the probe x_v = x_e + (dp/2) n_e (where a first-layer
    // wall particle's marker lies), carried to x_e by the Neumann condition of the wall rows.
    const Index nf = ps.n_fluid;
    const Vec<Dim> x_v = x_e + 0.5 * parameters_.dp * n_e;
    auto& nb = scratch.nb;
    auto& x_nb = scratch.x_nb;
    auto& psi = scratch.psi;
    auto& s = scratch.s;
    nb.clear();
    x_nb.clear();
    psi.clear();
    MarkerSupport support;
    grid.for_each_near(x_v, kernel_.support(),
                       [&](Index j, const Vec<Dim>&, Real r)
                       {
                           const Real w_ij = kernel_.value(r);
                           const Real w = ps.mass[us(j)] / ps.density[us(j)] * w_ij;
                           support.density += ps.mass[us(j)] * w_ij;
                           support.moment += w * (ps.position[us(j)] - x_v);
                           if (j >= nf)
                           {
                               support.sum_wall += w;
                               return;
                           }
                           nb.push_back(j);
                           x_nb.push_back(ps.position[us(j)]);
                           psi.push_back(w);
                           support.sum_fluid += w;
                       });
    if (support.sum_fluid < parameters_.marker_min_support)
        return std::nullopt; // dry
    // The probe's u* (velocity weights without the air point, as for markers).
    Vec<Dim> u_star = Vec<Dim>::Zero();
    if (parameters_.wall_flux_neumann)
    {
        s.resize(nb.size());
        interpolation_weights(x_v, std::span<const Vec<Dim>>(x_nb.data(), nb.size()),
                              std::span<const Real>(psi.data(), nb.size()), support.sum_fluid,
                              std::span<Real>(s.data(), nb.size()));
        for (std::size_t j = 0; j < nb.size(); ++j)
            u_star += s[j] * ps.velocity_star[us(nb[j])];
    }
    if (!pressure_weights(x_v, support, x_nb, psi, s))
        return Real(0); // on the free surface: p = 0
    Real p = 0;
    for (std::size_t j = 0; j < nb.size(); ++j)
        p += s[j] * ps.pressure[us(nb[j])];
    p += wall_pressure_change(u_star, body, x_e, x_v, dt);
    return parameters_.clamp_negative_pressure ? std::max<Real>(p, 0.0) : p;
}

template <int Dim>
void IsphScheme<Dim>::add_surface_pressure_loads(const particles::ParticleSet<Dim>& ps, Real dt)
{
    // F_p = -sum_e p(x_e) n_e A_e over the body's exact surface (midpoint rule per element,
    // exact for a linear p on flat faces), independent of how the particles are arranged.
    for (std::size_t b = 0; b < bodies_.size(); ++b)
    {
        const auto& body = bodies_[b];
        const auto& elements = body.surface;
        if (body.removed || elements.empty())
            continue;
        const auto n_elements = static_cast<Index>(elements.size());
        std::vector<Real> element_pressure(elements.size(), 0.0);
#pragma omp parallel
        {
            SurfaceScratch scratch;
#pragma omp for schedule(dynamic, 16)
            for (Index e = 0; e < n_elements; ++e)
            {
                const auto& element = elements[us(e)];
                element_pressure[us(e)] =
                    surface_pressure(ps, grid_, element.point, element.normal, body, dt, scratch)
                        .value_or(0.0);
            }
        }
        // Summed in element order (reproducible for any thread count).
        for (std::size_t e = 0; e < elements.size(); ++e)
        {
            const Vec<Dim> f = -element_pressure[e] * elements[e].area * elements[e].normal;
            loads_[b].pressure_force += f;
            add_moment(b, elements[e].point, f, &bodies::BodyLoad<Dim>::pressure_moment_y);
        }
    }
}

template void IsphScheme<2>::add_moment(std::size_t, const Vec<2>&, const Vec<2>&,
                                        Real bodies::BodyLoad<2>::*);
template void IsphScheme<2>::add_wall_loads(const particles::ParticleSet<2>&,
                                            std::span<const Vec<2>>, Vec<2> bodies::BodyLoad<2>::*,
                                            Real bodies::BodyLoad<2>::*);
template void IsphScheme<2>::add_viscous_loads(const particles::ParticleSet<2>&,
                                               std::span<const Real>);
template void IsphScheme<2>::add_pair_pressure_loads(const particles::ParticleSet<2>&);
template std::optional<Real> IsphScheme<2>::surface_pressure(const particles::ParticleSet<2>&,
                                                             const neighbors::CellGrid<2>&,
                                                             const Vec<2>&, const Vec<2>&,
                                                             const bodies::WallBody<2>&, Real,
                                                             SurfaceScratch&) const;
template void IsphScheme<2>::add_surface_pressure_loads(const particles::ParticleSet<2>&, Real);
template void IsphScheme<3>::add_moment(std::size_t, const Vec<3>&, const Vec<3>&,
                                        Real bodies::BodyLoad<3>::*);
template void IsphScheme<3>::add_wall_loads(const particles::ParticleSet<3>&,
                                            std::span<const Vec<3>>, Vec<3> bodies::BodyLoad<3>::*,
                                            Real bodies::BodyLoad<3>::*);
template void IsphScheme<3>::add_viscous_loads(const particles::ParticleSet<3>&,
                                               std::span<const Real>);
template void IsphScheme<3>::add_pair_pressure_loads(const particles::ParticleSet<3>&);
template std::optional<Real> IsphScheme<3>::surface_pressure(const particles::ParticleSet<3>&,
                                                             const neighbors::CellGrid<3>&,
                                                             const Vec<3>&, const Vec<3>&,
                                                             const bodies::WallBody<3>&, Real,
                                                             SurfaceScratch&) const;
template void IsphScheme<3>::add_surface_pressure_loads(const particles::ParticleSet<3>&, Real);

} // namespace isph::scheme
