// Kernel properties: normalisation, gradient = derivative of the value, compact support.
#include "isph/scheme/isph_scheme.hpp"
#include "isph/sph/kernels.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace isph;

namespace
{

// Integral of W over the plane / space by the radial quadrature int W(r) 2 pi r dr (2D),
// 4 pi r^2 dr (3D), Simpson's rule with 20000 intervals: quadrature error << 1e-8.
template <int Dim> double radial_integral(const sph::Kernel<Dim>& k)
{
    const int n = 20000;
    const double R = k.support(), hstep = R / n;
    double s = 0;
    for (int i = 0; i <= n; ++i)
    {
        const double r = i * hstep;
        const double f =
            k.value(r) * (Dim == 2 ? 2 * std::numbers::pi * r : 4 * std::numbers::pi * r * r);
        s += f * (i == 0 || i == n ? 1 : (i % 2 ? 4 : 2));
    }
    return s * hstep / 3;
}

} // namespace

TEST(Kernels, NormalisedToOne)
{
    for (auto type : {sph::KernelType::wendland_c2, sph::KernelType::cubic_spline})
    {
        EXPECT_NEAR(radial_integral(sph::Kernel<2>(type, 0.013)), 1.0, 1e-8);
        EXPECT_NEAR(radial_integral(sph::Kernel<3>(type, 0.013)), 1.0, 1e-8);
    }
}

TEST(Kernels, DerivativeMatchesFiniteDifference)
{
    for (auto type : {sph::KernelType::wendland_c2, sph::KernelType::cubic_spline})
    {
        const sph::Kernel<3> k(type, 0.02);
        for (double q = 0.05; q < 1.99; q += 0.1)
        {
            const double r = q * k.h(), e = 1e-7 * k.h();
            const double fd = (k.value(r + e) - k.value(r - e)) / (2 * e);
            // central difference error O(e^2 W''') ~ 1e-10 relative to the peak slope
            EXPECT_NEAR(k.derivative(r), fd, 1e-6 * std::abs(k.derivative(0.5 * k.h())));
            EXPECT_LE(k.derivative(r), 0.0);
        }
        EXPECT_EQ(k.value(k.support()), 0.0);
        EXPECT_EQ(k.derivative(k.support() * 1.01), 0.0);
    }
}

TEST(Kernels, LatticeSumCloseToOneAndGradientSumZero)
{
    // On a full lattice the discrete sum approximates the integral: within 3 % at h/dp = 1.3
    // for both kernels (the remaining deviation is what the mass calibration removes), and
    // the gradient sum vanishes exactly by symmetry.
    for (auto type : {sph::KernelType::wendland_c2, sph::KernelType::cubic_spline})
    {
        const double dp = 0.01;
        const sph::Kernel<2> k2(type, 1.3 * dp);
        const sph::Kernel<3> k3(type, 1.3 * dp);
        EXPECT_NEAR(scheme::lattice_kernel_sum<2>(k2, dp), 1.0, 0.03);
        EXPECT_NEAR(scheme::lattice_kernel_sum<3>(k3, dp), 1.0, 0.03);
        Vec<2> g = Vec<2>::Zero();
        for (int a = -4; a <= 4; ++a)
            for (int b = -4; b <= 4; ++b)
            {
                const Vec<2> r(-a * dp, -b * dp);
                g += dp * dp * k2.gradient(r, r.norm());
            }
        EXPECT_LT(g.norm(), 1e-9);
    }
}

TEST(Kernels, DerivativeOverRIsTheQuotientToRoundOff)
{
    // The closed form of (dW/dr) / r used by the gradient (no division by r or h) must equal
    // the quotient derivative(r) / r to a few ulp: both are a handful of correctly rounded
    // operations on the same q, so 1e-14 relative is round-off, not a model difference.
    for (auto type : {sph::KernelType::wendland_c2, sph::KernelType::cubic_spline})
    {
        const sph::Kernel<2> k(type, 0.013);
        for (double q = 0.001; q < 2.0; q += 0.0137)
        {
            const double r = q * k.h();
            const double quotient = k.derivative(r) / r;
            EXPECT_NEAR(k.derivative_over_r(r), quotient, 1e-14 * std::abs(quotient) + 1e-300) << q;
            const Vec<2> r_ij(0.6 * r, -0.8 * r);
            const Vec<2> g = k.gradient(r_ij, r);
            EXPECT_NEAR(g[0], quotient * r_ij[0], 1e-14 * std::abs(quotient * r_ij[0]));
        }
        // Finite at r -> 0 (the limit of a smooth kernel's (dW/dr)/r), zero outside.
        EXPECT_TRUE(std::isfinite(k.derivative_over_r(1e-12 * k.h())));
        EXPECT_LT(k.derivative_over_r(1e-12 * k.h()), 0.0);
        EXPECT_EQ(k.derivative_over_r(k.support()), 0.0);
    }
}
