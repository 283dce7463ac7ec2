#include "isph/measure/gauges.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace isph::measure
{

template <int Dim>
Real gauge_level(const particles::ParticleSet<Dim>& ps, const neighbors::CellGrid<Dim>& grid,
                 const sph::Kernel<Dim>& kernel, Real x, Real y, Real z_lo, Real z_hi, Real dp)
{
    const Real step = 0.25 * dp;
    for (Real z = z_hi; z >= z_lo; z -= step)
    {
        Vec<Dim> p;
        if constexpr (Dim == 2)
            p = Vec<Dim>(x, z);
        else
            p = Vec<Dim>(x, y, z);
        Real colour = 0;
        grid.for_each_near(p, kernel.support(),
                           [&](Index j, const Vec<Dim>&, Real r)
                           {
                               if (j < ps.n_fluid)
                                   colour += ps.mass[static_cast<std::size_t>(j)] /
                                             ps.density[static_cast<std::size_t>(j)] *
                                             kernel.value(r);
                           });
        if (colour >= 0.5)
            return z;
    }
    return std::numeric_limits<Real>::quiet_NaN();
}

Real gauge_depth(Real level, Real bed_z)
{
    if (std::isnan(bed_z))
        return std::numeric_limits<Real>::quiet_NaN();
    if (std::isnan(level))
        return 0;
    return std::max<Real>(0, level - bed_z);
}

void DepthArrival::sample(Real t, Real depth, Real threshold)
{
    if (std::isnan(arrival_time) && !missed && !std::isnan(depth) && depth >= threshold)
    {
        if (!std::isnan(previous_depth)) // below the threshold, else it would have arrived
            arrival_time = previous_time + (t - previous_time) * (threshold - previous_depth) /
                                               (depth - previous_depth);
        else if (history_unknown)
            missed = true;
        else
            arrival_time = t;
    }
    if (!std::isnan(depth))
        history_unknown = false;
    previous_time = t;
    previous_depth = depth;
}

template <int Dim>
Real probe_pressure(const particles::ParticleSet<Dim>& ps, const neighbors::CellGrid<Dim>& grid,
                    const sph::Kernel<Dim>& kernel, const Vec<Dim>& x, Real min_fluid_support)
{
    Real sum_w = 0, sum_fluid = 0, sum_p = 0;
    grid.for_each_near(x, kernel.support(),
                       [&](Index j, const Vec<Dim>&, Real r)
                       {
                           const auto u = static_cast<std::size_t>(j);
                           const Real w = ps.mass[u] / ps.density[u] * kernel.value(r);
                           sum_w += w;
                           sum_p += w * ps.pressure[u];
                           if (j < ps.n_fluid)
                               sum_fluid += w;
                       });
    if (sum_fluid < min_fluid_support || sum_w <= 0)
        return std::numeric_limits<Real>::quiet_NaN();
    return sum_p / sum_w;
}

template <int Dim>
Real front_position(const particles::ParticleSet<Dim>& ps, Real dp, Real min_depth, Real start_x)
{
    if (ps.n_fluid == 0)
        return std::numeric_limits<Real>::quiet_NaN();
    // x bins of width dp over the fluid's x range (bounded by the domain: particles that leave
    // it are removed), each with its largest particle x. Dense arrays and, in 3D, one sort of the
    // column keys, rather than ordered maps, which are markedly slower at 10^5 particles; the
    // result is the same.
    const auto n = static_cast<std::size_t>(ps.n_fluid);
    std::vector<long> bx(n), by(n, 0);
    long x_lo = std::numeric_limits<long>::max(), x_hi = std::numeric_limits<long>::min();
    long y_lo = 0, y_hi = 0;
    for (std::size_t i = 0; i < n; ++i)
    {
        const auto& x = ps.position[i];
        bx[i] = static_cast<long>(std::floor(x[0] / dp));
        x_lo = std::min(x_lo, bx[i]);
        x_hi = std::max(x_hi, bx[i]);
        if constexpr (Dim == 3)
        {
            by[i] = static_cast<long>(std::floor(x[1] / dp));
            y_lo = i == 0 ? by[i] : std::min(y_lo, by[i]);
            y_hi = i == 0 ? by[i] : std::max(y_hi, by[i]);
        }
    }
    const auto nx = static_cast<std::size_t>(x_hi - x_lo + 1);
    std::vector<Real> bin_max_x(nx, -std::numeric_limits<Real>::infinity());
    for (std::size_t i = 0; i < n; ++i)
    {
        Real& m = bin_max_x[static_cast<std::size_t>(bx[i] - x_lo)];
        m = std::max(m, ps.position[i][0]);
    }
    // A column (x bin, y bin) is wet when count * dp >= min_depth.
    auto is_wet = [&](std::size_t count)
    { return static_cast<Real>(count) * dp >= min_depth * (1 - 1e-9); };
    std::vector<std::uint8_t> wet(nx, 0);
    if constexpr (Dim == 2)
    {
        std::vector<long> count(nx, 0);
        for (std::size_t i = 0; i < n; ++i)
            ++count[static_cast<std::size_t>(bx[i] - x_lo)];
        for (std::size_t b = 0; b < nx; ++b)
            wet[b] = is_wet(static_cast<std::size_t>(count[b])) ? 1 : 0;
    }
    else
    {
        const auto ny = static_cast<std::uint64_t>(y_hi - y_lo + 1);
        std::vector<std::uint64_t> key(n);
        for (std::size_t i = 0; i < n; ++i)
            key[i] = static_cast<std::uint64_t>(bx[i] - x_lo) * ny +
                     static_cast<std::uint64_t>(by[i] - y_lo);
        std::sort(key.begin(), key.end());
        for (std::size_t a = 0; a < n;)
        {
            std::size_t b = a;
            while (b < n && key[b] == key[a])
                ++b;
            if (is_wet(b - a))
                wet[static_cast<std::size_t>(key[a] / ny)] = 1;
            a = b;
        }
    }
    // Wet bin nearest to start_x (the smaller on a tie), then downstream while the gaps between
    // wet bins are at most one dry bin.
    const long start_bin = static_cast<long>(std::floor(start_x / dp));
    long best = 0;
    bool any = false;
    for (std::size_t b = 0; b < nx; ++b)
    {
        const long bin = x_lo + static_cast<long>(b);
        if (wet[b] && (!any || std::labs(bin - start_bin) < std::labs(best - start_bin)))
        {
            best = bin;
            any = true;
        }
    }
    if (!any)
        return std::numeric_limits<Real>::quiet_NaN();
    long last = best;
    for (long bin = best; bin <= x_hi; ++bin)
    {
        if (!wet[static_cast<std::size_t>(bin - x_lo)])
            continue;
        if (bin - last > 2) // a gap of more than one dry bin ends the bulk
            break;
        last = bin;
    }
    return bin_max_x[static_cast<std::size_t>(last - x_lo)];
}

template Real gauge_level<2>(const particles::ParticleSet<2>&, const neighbors::CellGrid<2>&,
                             const sph::Kernel<2>&, Real, Real, Real, Real, Real);
template Real gauge_level<3>(const particles::ParticleSet<3>&, const neighbors::CellGrid<3>&,
                             const sph::Kernel<3>&, Real, Real, Real, Real, Real);
template Real probe_pressure<2>(const particles::ParticleSet<2>&, const neighbors::CellGrid<2>&,
                                const sph::Kernel<2>&, const Vec<2>&, Real);
template Real probe_pressure<3>(const particles::ParticleSet<3>&, const neighbors::CellGrid<3>&,
                                const sph::Kernel<3>&, const Vec<3>&, Real);
template Real front_position<2>(const particles::ParticleSet<2>&, Real, Real, Real);
template Real front_position<3>(const particles::ParticleSet<3>&, Real, Real, Real);

} // namespace isph::measure
