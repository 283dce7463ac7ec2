#include "isph/bodies/motion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace isph::bodies
{
namespace
{

/// The table segment [times[k], times[k + 1]] holding t (t inside the table's span).
std::size_t segment_of(const std::vector<Real>& times, Real t)
{
    const auto it = std::upper_bound(times.begin(), times.end(), t);
    const auto k = static_cast<std::size_t>(it - times.begin());
    return std::min(k == 0 ? 0 : k - 1, times.size() - 2);
}

} // namespace

template <int Dim> Vec<Dim> PrescribedMotion<Dim>::displacement(Real t) const
{
    const Real s = std::min(t, end_time);
    switch (law)
    {
    case Law::constant_velocity:
        return s <= start_time ? Vec<Dim>::Zero() : Vec<Dim>(velocity * (s - start_time));
    case Law::table:
    {
        if (times.empty())
            return Vec<Dim>::Zero();
        if (s <= times.front())
            return displacements.front();
        if (s >= times.back())
            return displacements.back();
        const std::size_t k = segment_of(times, s);
        const Real f = (s - times[k]) / (times[k + 1] - times[k]);
        return displacements[k] + f * (displacements[k + 1] - displacements[k]);
    }
    case Law::sinusoid:
    {
        if (s <= start_time)
            return Vec<Dim>::Zero();
        const Real w = 2 * std::numbers::pi / period;
        return amplitude * (std::sin(w * (s - start_time) + phase) - std::sin(phase));
    }
    }
    return Vec<Dim>::Zero();
}

template <int Dim> Vec<Dim> PrescribedMotion<Dim>::velocity_at(Real t) const
{
    if (t < start_time || t >= end_time)
        return Vec<Dim>::Zero();
    switch (law)
    {
    case Law::constant_velocity:
        return velocity;
    case Law::table:
    {
        if (times.size() < 2 || t < times.front() || t >= times.back())
            return Vec<Dim>::Zero();
        const std::size_t k = segment_of(times, t);
        return (displacements[k + 1] - displacements[k]) / (times[k + 1] - times[k]);
    }
    case Law::sinusoid:
    {
        const Real w = 2 * std::numbers::pi / period;
        return amplitude * (w * std::cos(w * (t - start_time) + phase));
    }
    }
    return Vec<Dim>::Zero();
}

template <int Dim> Vec<Dim> PrescribedMotion<Dim>::acceleration_at(Real t) const
{
    if (law != Law::sinusoid || t < start_time || t >= end_time)
        return Vec<Dim>::Zero();
    const Real w = 2 * std::numbers::pi / period;
    return amplitude * (-w * w * std::sin(w * (t - start_time) + phase));
}

template struct PrescribedMotion<2>;
template struct PrescribedMotion<3>;

} // namespace isph::bodies
