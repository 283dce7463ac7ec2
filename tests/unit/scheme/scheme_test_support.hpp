// Helpers shared by the scheme's unit tests.
#pragma once

#include "isph/app/setup.hpp"
#include "isph/scheme/isph_scheme.hpp"

namespace isph::test
{

/// Scheme parameters at spacing dp and smoothing length h over the set-up's domain, every
/// other setting at its default.
template <int Dim>
scheme::SchemeParameters<Dim> basic_parameters(const app::Setup<Dim>& setup, Real dp, Real h)
{
    scheme::SchemeParameters<Dim> p;
    p.dp = dp;
    p.h = h;
    p.domain_lo = setup.domain_lo;
    p.domain_hi = setup.domain_hi;
    return p;
}

/// Give every particle the scheme's mass and the rest density rho_0, as a run's set-up does.
template <int Dim>
void set_rest_mass_and_density(particles::ParticleSet<Dim>& ps,
                               const scheme::IsphScheme<Dim>& scheme, Real rho_0)
{
    for (auto& m : ps.mass)
        m = scheme.particle_mass();
    for (auto& r : ps.density)
        r = rho_0;
}

} // namespace isph::test
