// SPH operators on a regular lattice, interior particle with full support: gradient of a linear
// field and Laplacian of a quadratic field. The discrete sums approximate the continuous
// integrals up to the lattice quadrature error of the kernel's moments, which at h/dp = 1.3 is
// of the same order as the lattice kernel-sum deviation (< 3 %, tested in test_kernels).
#include "isph/sph/kernels.hpp"
#include "isph/sph/operators.hpp"

#include <gtest/gtest.h>

using namespace isph;

namespace
{

template <int Dim, class F> void lattice_loop(double dp, int n, F&& f)
{
    for (int a = -n; a <= n; ++a)
        for (int b = -n; b <= n; ++b)
            for (int c = (Dim == 3 ? -n : 0); c <= (Dim == 3 ? n : 0); ++c)
            {
                if (a == 0 && b == 0 && c == 0)
                    continue;
                Vec<Dim> x;
                if constexpr (Dim == 2)
                    x = Vec<Dim>(a * dp, b * dp);
                else
                    x = Vec<Dim>(a * dp, b * dp, c * dp);
                f(x);
            }
}

template <int Dim> void check_operators(sph::KernelType type)
{
    const double dp = 0.01, h = 1.3 * dp, vol = std::pow(dp, Dim);
    const sph::Kernel<Dim> k(type, h);
    const double eta2 = 0.01 * h * h;
    Vec<Dim> a = Vec<Dim>::LinSpaced(1.0, 2.0); // p = a . x
    Vec<Dim> grad = Vec<Dim>::Zero();
    double lap = 0, lap0 = 0, div = 0;
    // p = |x|^2 at x_i = 0: lap p = 2 Dim; u = x: div u = Dim.
    lattice_loop<Dim>(dp, 4,
                      [&](const Vec<Dim>& x_j)
                      {
                          const Vec<Dim> r_ij = -x_j;
                          const Vec<Dim> g = k.gradient(r_ij, r_ij.norm());
                          grad +=
                              sph::pressure_gradient_difference<Dim>(vol, 0.0, 1.0, a.dot(x_j), g);
                          const double f = sph::laplacian_factor<Dim>(r_ij, g, eta2);
                          // rho = rho_0 = 1: c_ij = 2 V_j F_ij
                          lap += sph::ppe_laplacian_coefficient(vol, 1.0, 1.0, 1.0, f) *
                                 (0.0 - x_j.squaredNorm());
                          const double f0 = sph::laplacian_factor<Dim>(r_ij, g, 0.0);
                          lap0 += sph::ppe_laplacian_coefficient(vol, 1.0, 1.0, 1.0, f0) *
                                  (0.0 - x_j.squaredNorm());
                          div += sph::divergence_term<Dim>(vol, Vec<Dim>::Zero(), x_j, g);
                      });
    EXPECT_NEAR((grad - a).norm() / a.norm(), 0.0, 0.03);
    EXPECT_NEAR(lap0 / (2.0 * Dim), 1.0, 0.03);
    // The eta^2 regularisation scales each pair by r^2 / (r^2 + eta^2): the sum shrinks by at
    // most eta^2 / (dp^2 + eta^2) (the nearest neighbours' factor), and never grows.
    EXPECT_LE(lap / lap0, 1.0);
    EXPECT_GE(lap / lap0, 1.0 - eta2 / (dp * dp + eta2));
    EXPECT_NEAR(div / Dim, 1.0, 0.03);
}

} // namespace

TEST(Operators, LatticeConsistency2D)
{
    check_operators<2>(sph::KernelType::wendland_c2);
    check_operators<2>(sph::KernelType::cubic_spline);
}

TEST(Operators, LatticeConsistency3D)
{
    check_operators<3>(sph::KernelType::wendland_c2);
    check_operators<3>(sph::KernelType::cubic_spline);
}

TEST(Operators, PpeSourceBlendsDivergenceAndDensity)
{
    // alpha = 0: pure divergence-free source rho_0 div / dt; density part scales with alpha.
    EXPECT_DOUBLE_EQ(sph::ppe_source(2.0, 990.0, 1000.0, 0.0, 1e-3), 1000.0 * 2.0 / 1e-3);
    EXPECT_DOUBLE_EQ(sph::ppe_source(0.0, 990.0, 1000.0, 0.5, 1e-3), 0.5 * 10.0 / 1e-6);
}

namespace
{

/// The one-division pair factors (ppe_laplacian_pair, viscous_pair, derivative_over_r(r, 1/r))
/// against the separate functions, over pairs from just above r = 0 to past the support, both
/// kernels, unequal densities: the same values up to the rounding of a few products, so 1e-13
/// relative (about 500 ulp) bounds them; r = 0 gives zero, as the kernel's gradient does.
template <int Dim> void check_one_division_pairs(sph::KernelType type)
{
    const double dp = 0.01, h = 1.3 * dp, eta2 = 0.01 * h * h;
    const sph::Kernel<Dim> k(type, h);
    const double m_j = 0.1, rho_i = 998.0, rho_j = 1003.0, rho_0 = 1000.0;
    const double nu_i = 1e-6, nu_j = 3e-6;
    Vec<Dim> u_ij = Vec<Dim>::LinSpaced(0.3, -0.2);
    for (int s = 1; s <= 400; ++s)
    {
        Vec<Dim> r_ij = Vec<Dim>::LinSpaced(1.0, 0.4).normalized() * (s * 2.2 * h / 400);
        const double r = r_ij.norm();
        const Vec<Dim> g = k.gradient(r_ij, r);
        const double f = sph::laplacian_factor<Dim>(r_ij, g, eta2);
        const double c = sph::ppe_laplacian_coefficient(m_j, rho_i, rho_j, rho_0, f);
        const auto pair = sph::ppe_laplacian_pair<Dim>(k, r_ij, m_j, rho_i, rho_j, rho_0, eta2);
        const double tol = 1e-13;
        EXPECT_LE((pair.grad_w - g).norm(), tol * (g.norm() + 1e-300)) << "r = " << r;
        EXPECT_NEAR(pair.c, c, tol * std::abs(c)) << "r = " << r;
        EXPECT_NEAR(k.derivative_over_r(r, 1.0 / r), k.derivative_over_r(r),
                    tol * std::abs(k.derivative_over_r(r)));
        const Vec<Dim> visc = sph::viscous_term<Dim>(m_j, rho_i, rho_j, nu_i, nu_j, f, u_ij);
        const Vec<Dim> visc1 = sph::viscous_pair<Dim>(k, r_ij, m_j / rho_j, 1.0 / rho_i,
                                                      rho_i * nu_i, rho_j * nu_j, eta2, u_ij);
        EXPECT_LE((visc1 - visc).norm(), tol * (visc.norm() + 1e-300)) << "r = " << r;
    }
    const auto zero =
        sph::ppe_laplacian_pair<Dim>(k, Vec<Dim>::Zero(), m_j, rho_i, rho_j, rho_0, eta2);
    EXPECT_EQ(zero.c, 0.0);
    EXPECT_EQ(zero.grad_w.norm(), 0.0);
    EXPECT_EQ(sph::viscous_pair<Dim>(k, Vec<Dim>::Zero(), 1.0, 1.0, 1.0, 1.0, eta2, u_ij).norm(),
              0.0);
}

} // namespace

TEST(Operators, OneDivisionPairFactorsMatchTheSeparateOnes)
{
    for (auto type : {sph::KernelType::wendland_c2, sph::KernelType::cubic_spline})
    {
        check_one_division_pairs<2>(type);
        check_one_division_pairs<3>(type);
    }
}
