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

} // namespace isph::test
