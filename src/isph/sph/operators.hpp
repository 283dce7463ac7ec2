// sph: pair terms of the SPH operators, as functions of the pair's values. The loops that sum
// them live in scheme/ and boundary/. Notation: r_ij = x_i - x_j, grad_w_ij = grad_i W_ij.
#pragma once

#include "isph/core/types.hpp"

#include <cmath>

namespace isph::sph
{

/// F_ij = r_ij . grad_i W_ij / (|r_ij|^2 + eta^2) (<= 0), the radial factor shared by the
/// Laplacians of Morris et al. 1997 and Cummins & Rudman 1999; eta^2 = 0.01 h^2 avoids r = 0.
template <int Dim>
inline Real laplacian_factor(const Vec<Dim>& r_ij, const Vec<Dim>& grad_w_ij, Real eta2)
{
    return r_ij.dot(grad_w_ij) / (r_ij.squaredNorm() + eta2);
}

/// Pair coefficient of the PPE Laplacian rho_0 * div(grad p / rho) (Cummins & Rudman 1999,
/// Shao & Lo 2003): lap_i = sum_j c_ij (p_i - p_j), c_ij = 8 rho_0 m_j F_ij / (rho_i + rho_j)^2.
inline Real ppe_laplacian_coefficient(Real m_j, Real rho_i, Real rho_j, Real rho_0, Real f_ij)
{
    const Real s = rho_i + rho_j;
    return 8.0 * rho_0 * m_j * f_ij / (s * s);
}

/// A pair's kernel gradient and its PPE Laplacian coefficient (ppe_laplacian_coefficient with
/// the F_ij of laplacian_factor), found with one division, 1 / (r (r^2 + eta^2) (rho_i +
/// rho_j)^2), where the separate functions take three (the kernel's 1 / r, F_ij's and the
/// coefficient's): the same values up to rounding. Zero for r = 0.
template <int Dim> struct LaplacianPair
{
    Vec<Dim> grad_w = Vec<Dim>::Zero();
    Real c = 0;
};
template <int Dim, class Kernel>
inline LaplacianPair<Dim> ppe_laplacian_pair(const Kernel& kernel, const Vec<Dim>& r_ij, Real m_j,
                                             Real rho_i, Real rho_j, Real rho_0, Real eta2)
{
    LaplacianPair<Dim> pair;
    const Real r2 = r_ij.squaredNorm();
    const Real r = std::sqrt(r2);
    if (!(r > 0))
        return pair;
    const Real s2 = (rho_i + rho_j) * (rho_i + rho_j);
    const Real ds2 = (r2 + eta2) * s2;
    const Real inv = 1.0 / (r * ds2);
    const Real f_over_r = kernel.derivative_over_r(r, inv * ds2); // 1 / r = inv d s^2
    pair.grad_w = f_over_r * r_ij;
    // c = 8 rho_0 m_j F_ij / s^2 with F_ij = f_over_r r^2 / d, and 1 / (d s^2) = inv r.
    pair.c = 8.0 * rho_0 * m_j * f_over_r * r2 * (inv * r);
    return pair;
}

/// The viscous pair term of viscous_term, found with one division, 1 / (r (r^2 + eta^2)), where
/// the separate functions take three: v_j = m_j / rho_j, inv_rho_i = 1 / rho_i, so that
/// m_j / (rho_i rho_j) = v_j inv_rho_i. The same value up to rounding; zero for r = 0.
template <int Dim, class Kernel>
inline Vec<Dim> viscous_pair(const Kernel& kernel, const Vec<Dim>& r_ij, Real v_j, Real inv_rho_i,
                             Real mu_i, Real mu_j, Real eta2, const Vec<Dim>& u_ij)
{
    const Real r2 = r_ij.squaredNorm();
    const Real r = std::sqrt(r2);
    if (!(r > 0))
        return Vec<Dim>::Zero();
    const Real d = r2 + eta2;
    const Real inv = 1.0 / (r * d);
    const Real f_over_r = kernel.derivative_over_r(r, inv * d); // 1 / r = inv d
    const Real f_ij = f_over_r * r2 * (inv * r);                // F_ij = f_over_r r^2 / d
    return (v_j * (mu_i + mu_j) * f_ij * inv_rho_i) * u_ij;
}

/// Divergence pair term (difference form): div(u)_i = sum_j V_j (u_j - u_i) . grad_w_ij.
template <int Dim>
inline Real divergence_term(Real v_j, const Vec<Dim>& u_i, const Vec<Dim>& u_j,
                            const Vec<Dim>& grad_w_ij)
{
    return v_j * (u_j - u_i).dot(grad_w_ij);
}

/// Viscous pair term of Morris et al. 1997 (eq. 8 with mu = rho nu):
/// (div(mu grad u)/rho)_i = sum_j m_j (mu_i + mu_j) F_ij (u_i - u_j) / (rho_i rho_j).
template <int Dim>
inline Vec<Dim> viscous_term(Real m_j, Real rho_i, Real rho_j, Real nu_i, Real nu_j, Real f_ij,
                             const Vec<Dim>& u_ij)
{
    return (m_j * (rho_i * nu_i + rho_j * nu_j) * f_ij / (rho_i * rho_j)) * u_ij;
}

/// Symmetric pressure-gradient pair term (momentum conserving; Monaghan 1992):
/// (grad p / rho)_i = sum_j m_j (p_i / rho_i^2 + p_j / rho_j^2) grad_w_ij.
template <int Dim>
inline Vec<Dim> pressure_gradient_symmetric(Real m_j, Real p_i, Real rho_i, Real p_j, Real rho_j,
                                            const Vec<Dim>& grad_w_ij)
{
    return (m_j * (p_i / (rho_i * rho_i) + p_j / (rho_j * rho_j))) * grad_w_ij;
}

/// The same from the particles' p / rho^2 (found once per particle by a pair loop).
template <int Dim>
inline Vec<Dim> pressure_gradient_symmetric(Real m_j, Real p_over_rho2_i, Real p_over_rho2_j,
                                            const Vec<Dim>& grad_w_ij)
{
    return (m_j * (p_over_rho2_i + p_over_rho2_j)) * grad_w_ij;
}

/// Difference-form pressure-gradient pair term (zero for uniform p):
/// (grad p / rho)_i = (1 / rho_i) sum_j V_j (p_j - p_i) grad_w_ij.
template <int Dim>
inline Vec<Dim> pressure_gradient_difference(Real v_j, Real p_i, Real rho_i, Real p_j,
                                             const Vec<Dim>& grad_w_ij)
{
    return (v_j * (p_j - p_i) / rho_i) * grad_w_ij;
}

/// Kernel-gradient correction (Bonet & Lok 1999): solve B g = raw for the corrected gradient,
/// B = sum_j V_j grad_w_ij (x_j - x_i)^T.
template <int Dim> inline Vec<Dim> corrected_gradient(const Mat<Dim>& moment, const Vec<Dim>& raw)
{
    return moment.inverse() * raw;
}

/// Asai et al. 2012 stabilised PPE source: lap(p)_i = (rho_0 / dt) div(u*)_i
/// + alpha_relax (rho_0 - rho_i) / dt^2 (the blend of the velocity-divergence and the relaxed
/// density-invariance conditions; form as reconstructed in docs/theory.md).
/// With an adaptive step, dt^2 becomes dt * max(dt, dt_ref): for dt = dt_ref it is the paper's
/// form; for shorter steps the density error relaxes at the same rate per second instead of per
/// step (otherwise a collapsing dt makes the density term grow like 1/dt^2).
inline Real ppe_source(Real div_u_star, Real rho_i, Real rho_0, Real alpha_relax, Real dt,
                       Real dt_ref = 0)
{
    const Real dt2 = dt * (dt_ref > dt ? dt_ref : dt);
    return rho_0 * div_u_star / dt + alpha_relax * (rho_0 - rho_i) / dt2;
}

} // namespace isph::sph
