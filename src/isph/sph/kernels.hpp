// sph: smoothing kernels with support radius 2h, in 2D and 3D. Free of containers and I/O.
#pragma once

#include "isph/core/types.hpp"

#include <algorithm>
#include <numbers>
#include <string>

namespace isph::sph
{

/// Kernel family.
enum class KernelType
{
    wendland_c2, ///< Wendland 1995 C2; Dehnen & Aly 2012 normalisation, support 2h
    cubic_spline ///< Monaghan & Lattanzio 1985 M4 spline, support 2h
};

/// A kernel W(r, h) with its radial derivative; q = r / h, support q < 2. Every evaluation
/// tests the support on r itself (r >= 2h gives 0), since q = r (1/h) can round below 2 at
/// r = 2h, and clamps 1 - q/2 (2 - q) at 0, since q can round above 2 just inside it.
template <int Dim> class Kernel
{
public:
    Kernel(KernelType type, Real h) : type_(type), h_(h), inv_h_(1.0 / h), support_(2.0 * h)
    {
        const Real pi = std::numbers::pi;
        if (type == KernelType::wendland_c2)
            norm_ = (Dim == 2) ? 7.0 / (4.0 * pi * h * h) : 21.0 / (16.0 * pi * h * h * h);
        else
            norm_ = (Dim == 2) ? 10.0 / (7.0 * pi * h * h) : 1.0 / (pi * h * h * h);
    }

    Real h() const { return h_; }
    /// Support radius 2h.
    Real support() const { return support_; }
    KernelType type() const { return type_; }

    /// W(r).
    Real value(Real r) const
    {
        if (r >= support_)
            return 0.0;
        const Real q = r * inv_h_;
        if (type_ == KernelType::wendland_c2)
        {
            // W = a_d (1 - q/2)^4 (2q + 1)
            const Real t = std::max(0.0, 1.0 - 0.5 * q);
            const Real t2 = t * t;
            return norm_ * t2 * t2 * (2.0 * q + 1.0);
        }
        if (q < 1.0)
            return norm_ * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
        const Real t = std::max(0.0, 2.0 - q);
        return norm_ * 0.25 * t * t * t;
    }

    /// dW/dr (<= 0).
    Real derivative(Real r) const
    {
        if (r >= support_)
            return 0.0;
        const Real q = r * inv_h_;
        if (type_ == KernelType::wendland_c2)
        {
            // dW/dq = -5 q (1 - q/2)^3
            const Real t = std::max(0.0, 1.0 - 0.5 * q);
            return norm_ * (-5.0 * q * t * t * t) * inv_h_;
        }
        if (q < 1.0)
            return norm_ * (-3.0 * q + 2.25 * q * q) * inv_h_;
        const Real t = std::max(0.0, 2.0 - q);
        return norm_ * (-0.75 * t * t) * inv_h_;
    }

    /// (dW/dr) / r, the factor of the gradient (finite at r -> 0 for both kernels). Written
    /// without dividing by r where the kernel allows it: the pair loops evaluate it for every
    /// neighbour, and three divisions per pair are a measurable share of them.
    Real derivative_over_r(Real r) const
    {
        return derivative_over_r_by(r, [r](Real x) { return x / r; });
    }

    /// The same with 1 / r given (r > 0): a pair loop that finds 1 / r from a division it shares
    /// with other factors of the pair avoids the division here.
    Real derivative_over_r(Real r, Real inv_r) const
    {
        return derivative_over_r_by(r, [inv_r](Real x) { return x * inv_r; });
    }

    /// grad_i W_ij = dW/dr * r_ij / |r_ij|, with r_ij = x_i - x_j (zero at r = 0).
    Vec<Dim> gradient(const Vec<Dim>& r_ij, Real r) const
    {
        if (r <= 0.0)
            return Vec<Dim>::Zero();
        return derivative_over_r(r) * r_ij;
    }

private:
    /// (dW/dr) / r with `over_r(x)` = x / r where the kernel needs the division (the cubic
    /// spline's outer part).
    template <class OverR> Real derivative_over_r_by(Real r, OverR&& over_r) const
    {
        if (r >= support_)
            return 0.0;
        const Real q = r * inv_h_;
        if (type_ == KernelType::wendland_c2)
        {
            // (dW/dq) / (h r) = -5 (1 - q/2)^3 / h^2
            const Real t = std::max(0.0, 1.0 - 0.5 * q);
            return norm_ * (-5.0 * t * t * t) * inv_h_ * inv_h_;
        }
        if (q < 1.0)
            return norm_ * (-3.0 + 2.25 * q) * inv_h_ * inv_h_;
        const Real t = std::max(0.0, 2.0 - q);
        return over_r(norm_ * (-0.75 * t * t) * inv_h_);
    }

    KernelType type_;
    Real h_;
    Real inv_h_;   ///< 1 / h: the pair loops multiply by it rather than divide
    Real support_; ///< 2 h
    Real norm_ = 0;
};

/// Parse "wendland_c2" | "cubic_spline" (validated by the case reader already).
inline KernelType kernel_type_from_name(const std::string& name)
{
    return name == "cubic_spline" ? KernelType::cubic_spline : KernelType::wendland_c2;
}

} // namespace isph::sph
