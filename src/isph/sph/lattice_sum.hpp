// sph: sums over the full initial lattice (spacing dp) around a particle, the reference values
// of the lattice normalisations (particle mass, operator scales, marker conditioning).
#pragma once

#include "isph/core/types.hpp"

#include <array>

namespace isph::sph
{

/// Call f(offset) for every lattice offset (a, b[, c]) in units of dp with |a|, |b|, |c| <= n
/// (c = 0 in 2D), a slowest and c fastest: one fixed order, so every sum over it is the same to
/// the bit wherever it is taken. `offset` is an std::array<int, 3>.
template <int Dim, class F> void for_each_lattice_offset(int n, F&& f)
{
    static_assert(Dim == 2 || Dim == 3);
    for (int a = -n; a <= n; ++a)
        for (int b = -n; b <= n; ++b)
            for (int c = (Dim == 3 ? -n : 0); c <= (Dim == 3 ? n : 0); ++c)
                f(std::array<int, 3>{a, b, c});
}

} // namespace isph::sph
