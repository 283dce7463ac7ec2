// boundary: interpolation weights at a virtual marker. Linear-consistent (moving least squares of
// first order, i.e. the first-order corrected Shepard interpolation) with a fall-back to Shepard
// where the moment matrix is ill-conditioned (docs/theory.md, "Marker interpolation").
#pragma once

#include "isph/core/types.hpp"
#include "isph/sph/lattice_sum.hpp"

#include <Eigen/Dense>

#include <array>
#include <cmath>
#include <span>

namespace isph::boundary
{

/// Interpolation weights s_j at the marker x_v from the points x_j with kernel weights
/// psi_j = V_j W(x_v - x_j) (psi_j >= 0), so that f(x_v) ~ sum_j s_j f_j.
///
/// Linear-consistent: s_j = psi_j [1, (x_j - x_v)^T / h] A^-1 e_1 with the moment matrix
/// A = sum_j psi_j P_j P_j^T, P_j = [1, (x_j - x_v) / h]; then sum_j s_j = 1 and
/// sum_j s_j (x_j - x_v) = 0, i.e. every linear field is reproduced exactly, also where the
/// support is one-sided (near a wall, in a corner). Shepard (s_j = psi_j / sum_k psi_k) keeps only
/// the first property: for a one-sided support it returns the field at the weighted centroid
/// of the x_j instead of at x_v.
///
/// Falls back to Shepard when det(A / sum psi) < min_determinant * reference_determinant (too
/// few or collinear points, e.g. a splash; reference_determinant is the value of a full
/// lattice support, so min_determinant is a fraction of it). Returns true for the linear
/// weights, false for the fall-back. `weights` must have the size of `x`.
template <int Dim>
bool linear_marker_weights(const Vec<Dim>& x_v, std::span<const Vec<Dim>> x,
                           std::span<const Real> psi, Real h, Real reference_determinant,
                           Real min_determinant, std::span<Real> weights)
{
    using MatA = Eigen::Matrix<Real, Dim + 1, Dim + 1>;
    using VecA = Eigen::Matrix<Real, Dim + 1, 1>;
    Real sum = 0;
    MatA a = MatA::Zero();
    for (std::size_t j = 0; j < x.size(); ++j)
    {
        VecA p;
        p[0] = 1;
        p.template tail<Dim>() = (x[j] - x_v) / h;
        a += psi[j] * (p * p.transpose());
        sum += psi[j];
    }
    if (!(sum > 0))
    {
        for (auto& w : weights)
            w = 0;
        return false;
    }
    const MatA a_n = a / sum;
    if (a_n.determinant() >= min_determinant * reference_determinant)
    {
        // A^-1 e_1 (A is symmetric): the weights are psi_j P_j . c.
        const VecA c = a_n.ldlt().solve(VecA::Unit(0)) / sum;
        for (std::size_t j = 0; j < x.size(); ++j)
        {
            VecA p;
            p[0] = 1;
            p.template tail<Dim>() = (x[j] - x_v) / h;
            weights[j] = psi[j] * p.dot(c);
        }
        return true;
    }
    for (std::size_t j = 0; j < x.size(); ++j)
        weights[j] = psi[j] / sum;
    return false;
}

/// det(A / sum psi) of a full lattice support (spacing dp, kernel value w(r)), the reference of
/// linear_marker_weights' conditioning test: diag(1, s2, ..., s2) with s2 = sum psi x^2 / (h^2
/// sum psi), i.e. s2^Dim.
template <int Dim, class KernelValue>
Real lattice_moment_determinant(KernelValue&& w, Real support, Real dp, Real h)
{
    Real sum = 0, s2 = 0;
    sph::for_each_lattice_offset<Dim>(static_cast<int>(support / dp) + 2,
                                      [&](const std::array<int, 3>& o)
                                      {
                                          const auto [a, b, c] = o;
                                          const Real r =
                                              dp * std::sqrt(Real(a * a + b * b + c * c));
                                          const Real psi = w(r);
                                          sum += psi;
                                          s2 += psi * (a * dp) * (a * dp) / (h * h);
                                      });
    Real det = 1;
    for (int d = 0; d < Dim; ++d)
        det *= s2 / sum;
    return det;
}

} // namespace isph::boundary
