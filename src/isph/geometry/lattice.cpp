// geometry: lattice fill of boxes and wall layers of shapes.
#include "isph/geometry/lattice.hpp"

#include "isph/core/error.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>

namespace isph::geometry
{
namespace
{

constexpr Real lattice_tol = 1e-9; // in units of dp

void check_dp(Real dp, const char* where)
{
    if (!std::isfinite(dp) || !(dp > 0))
        throw InputError(std::string(where) + ": dp must be positive and finite, got " +
                         std::to_string(dp));
}

/// Call f(x) for every lattice point (k + 1/2) dp in [lo, hi], x fastest.
template <int Dim, class F>
void for_each_lattice_point(const Vec<Dim>& lo, const Vec<Dim>& hi, Real dp, F&& f)
{
    check_dp(dp, "lattice");
    if (!lo.allFinite() || !hi.allFinite())
        throw InputError("lattice: box bounds must be finite");
    std::array<std::int64_t, Dim> k_lo{}, k_hi{};
    Real count = 1;
    for (int d = 0; d < Dim; ++d)
    {
        const Real a = std::ceil(lo[d] / dp - 0.5 - lattice_tol);
        const Real b = std::floor(hi[d] / dp - 0.5 + lattice_tol);
        if (b < a)
            return;
        count *= b - a + 1;
        if (count > 1e12)
            throw InputError("lattice: the box would hold more than 1e12 points at dp = " +
                             std::to_string(dp));
        k_lo[d] = static_cast<std::int64_t>(a);
        k_hi[d] = static_cast<std::int64_t>(b);
    }
    std::array<std::int64_t, Dim> k = k_lo;
    Vec<Dim> x;
    for (;;)
    {
        for (int d = 0; d < Dim; ++d)
            x[d] = (static_cast<Real>(k[d]) + 0.5) * dp;
        f(x);
        int d = 0;
        for (; d < Dim; ++d)
        {
            if (++k[d] <= k_hi[d])
                break;
            k[d] = k_lo[d];
        }
        if (d == Dim)
            return;
    }
}

/// Unit normal into the fluid from the gradient of the signed distance (central differences),
/// for a point on the surface where x_s - x_w vanishes.
template <int Dim>
Vec<Dim> gradient_normal(const Shape<Dim>& shape, const Vec<Dim>& x, bool fluid_inside, Real dp)
{
    const Real h = 1e-3 * dp;
    Vec<Dim> g;
    for (int d = 0; d < Dim; ++d)
    {
        Vec<Dim> e = Vec<Dim>::Zero();
        e[d] = h;
        g[d] =
            (shape.closest(x + e).signed_distance - shape.closest(x - e).signed_distance) / (2 * h);
    }
    const Real len = g.norm();
    if (!(len > 0))
        throw Error("wall_layers: no surface normal at a wall particle (degenerate shape)");
    // The gradient points out of the shape; the fluid is inside a container.
    return fluid_inside ? Vec<Dim>(-g / len) : Vec<Dim>(g / len);
}

} // namespace

template <int Dim>
std::vector<Vec<Dim>> lattice_points_in_box(const Vec<Dim>& lo, const Vec<Dim>& hi, Real dp)
{
    std::vector<Vec<Dim>> points;
    for_each_lattice_point<Dim>(lo, hi, dp, [&](const Vec<Dim>& x) { points.push_back(x); });
    return points;
}

template <int Dim>
std::vector<WallParticle<Dim>> wall_layers(const Shape<Dim>& shape, bool fluid_inside,
                                           bool open_top, int layers, Real dp)
{
    check_dp(dp, "wall_layers");
    if (layers < 1)
        throw InputError("wall_layers: layers must be >= 1, got " + std::to_string(layers));
    Vec<Dim> lo, hi;
    shape.bounds(lo, hi);
    const Vec<Dim> margin = Vec<Dim>::Constant((layers + 1) * dp);
    const Real tol = lattice_tol * dp;
    const Real max_depth = layers * dp + tol;
    const Real top = hi[Dim - 1] + tol;
    std::vector<WallParticle<Dim>> walls;
    for_each_lattice_point<Dim>(
        lo - margin, hi + margin, dp,
        [&](const Vec<Dim>& x)
        {
            if (open_top && x[Dim - 1] > top)
                return;
            const SurfacePoint<Dim> s = shape.closest(x);
            // Depth into the solid: positive on the solid side.
            const Real depth = fluid_inside ? s.signed_distance : -s.signed_distance;
            if (!(depth > tol && depth < max_depth))
                return;
            WallParticle<Dim> w;
            w.position = x;
            w.surface_point = s.point;
            w.wall_distance = std::abs(s.signed_distance);
            const Vec<Dim> to_surface = s.point - x;
            const Real len = to_surface.norm();
            w.wall_normal = len > tol ? Vec<Dim>(to_surface / len)
                                      : gradient_normal<Dim>(shape, x, fluid_inside, dp);
            w.marker = 2 * s.point - x;
            walls.push_back(w);
        });
    return walls;
}

template <int Dim> Real interior_depth(const Shape<Dim>& shape, Real step, Real enough)
{
    Vec<Dim> lo, hi;
    shape.bounds(lo, hi);
    Real deepest = 0;
    for_each_lattice_point<Dim>(lo, hi, step,
                                [&](const Vec<Dim>& x)
                                {
                                    if (deepest < enough)
                                        deepest =
                                            std::max(deepest, -shape.closest(x).signed_distance);
                                });
    return std::min(deepest, enough);
}

template std::vector<Vec<2>> lattice_points_in_box<2>(const Vec<2>&, const Vec<2>&, Real);
template std::vector<Vec<3>> lattice_points_in_box<3>(const Vec<3>&, const Vec<3>&, Real);
template std::vector<WallParticle<2>> wall_layers<2>(const Shape<2>&, bool, bool, int, Real);
template std::vector<WallParticle<3>> wall_layers<3>(const Shape<3>&, bool, bool, int, Real);
template Real interior_depth<2>(const Shape<2>&, Real, Real);
template Real interior_depth<3>(const Shape<3>&, Real, Real);

} // namespace isph::geometry
