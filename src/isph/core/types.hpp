// core: basic types shared by every module (Real, Vec<Dim>, Index); SI units throughout.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <cstddef>
#include <cstdint>

namespace isph
{

/// Floating-point type of every field (positions included: double, as DualSPHysics does).
using Real = double;
/// Index of a particle or matrix row.
using Index = std::int64_t;
/// Fixed-size spatial vector in Dim dimensions (x along the flume, z up; 2D is [x, z]).
template <int Dim> using Vec = Eigen::Matrix<Real, Dim, 1>;
/// Fixed-size Dim x Dim matrix (mirror operators M, R of the wall boundary).
template <int Dim> using Mat = Eigen::Matrix<Real, Dim, Dim>;

/// An Index as the std::size_t that containers take (indices are never negative).
inline std::size_t us(Index i)
{
    return static_cast<std::size_t>(i);
}

/// Particle kind, stored in a std::uint8_t field.
enum class Kind : std::uint8_t
{
    fluid = 0,
    wall = 1,
};

} // namespace isph
