// scheme: the virtual markers (founding paper): each wall particle's marker, mirrored into the
// fluid, takes the fluid's velocity and pressure by interpolation (docs/theory.md, "Marker
// interpolation"); the wall particle carries them back by eq. 3 and the wall rows.
#include "isph/scheme/isph_scheme.hpp"

#include "isph/boundary/marker_interpolation.hpp"
#include "isph/boundary/virtual_marker.hpp"
#include "isph/scheme/scheme_detail.hpp"

#include <algorithm>
#include <span>

namespace isph::scheme
{

template <int Dim> bool IsphScheme<Dim>::marker_on_free_surface(const MarkerSupport& support) const
{
    // Marker on the free surface by the fluid's own criterion: a fluid particle there would
    // carry p = 0, so does its image (docs/theory.md, "contact line").
    return parameters_.wall_free_surface &&
           support.density < parameters_.free_surface_threshold * parameters_.rho_0;
}

template <int Dim> bool IsphScheme<Dim>::marker_air_point(const MarkerSupport& support) const
{
    return std::max<Real>(0.0, 1.0 - support.sum_fluid - support.sum_wall) >
           parameters_.marker_air_min_share;
}

template <int Dim>
bool IsphScheme<Dim>::pressure_weights(const Vec<Dim>& x_v, const MarkerSupport& support,
                                       std::vector<Vec<Dim>>& x_nb, std::vector<Real>& psi,
                                       std::vector<Real>& s) const
{
    if (marker_on_free_surface(support))
        return false;
    // The part of the support filled neither by fluid nor by walls is air at p = 0. It joins
    // the interpolation as one more point, of weight psi_air = 1 - S_fluid - S_wall, at the
    // centroid of the missing support (a full lattice support has no first moment: x_air = x_v -
    // moment / psi_air, kept inside the support). A marker at or above the free surface then
    // reads p -> 0 instead of the pressure of the few fluid particles below it (docs/theory.md).
    const std::size_t n_fluid_nb = psi.size();
    const Real air = std::max<Real>(0.0, 1.0 - support.sum_fluid - support.sum_wall);
    std::size_t n_p = n_fluid_nb;
    if (marker_air_point(support))
    {
        Vec<Dim> offset = -support.moment / air;
        const Real len = offset.norm();
        if (len > kernel_.support())
            offset *= kernel_.support() / len;
        x_nb.push_back(x_v + offset);
        psi.push_back(air);
        n_p += 1;
    }
    s.resize(n_p);
    const std::span<Real> sp(s.data(), n_p);
    interpolation_weights(x_v, std::span<const Vec<Dim>>(x_nb.data(), n_p),
                          std::span<const Real>(psi.data(), n_p),
                          support.sum_fluid + (n_p > n_fluid_nb ? air : 0.0), sp);
    return true;
}

template <int Dim>
void IsphScheme<Dim>::interpolation_weights(const Vec<Dim>& x_v, std::span<const Vec<Dim>> x,
                                            std::span<const Real> psi, Real shepard_sum,
                                            std::span<Real> s) const
{
    if (parameters_.linear_marker_interpolation)
        boundary::linear_marker_weights<Dim>(x_v, x, psi, parameters_.h, lattice_moment_det_,
                                             parameters_.marker_min_determinant, s);
    else
        for (std::size_t j = 0; j < psi.size(); ++j)
            s[j] = psi[j] / shepard_sum;
}

template <int Dim>
Real IsphScheme<Dim>::wall_pressure_change(const Vec<Dim>& u_star_v,
                                           const bodies::WallBody<Dim>& body, const Vec<Dim>& x,
                                           const Vec<Dim>& x_v, Real dt) const
{
    if (parameters_.wall_flux_neumann)
        return parameters_.rho_0 / dt *
               (u_star_v - body.velocity_at(x) - dt * body.acceleration_at(x)).dot(x - x_v);
    return boundary::wall_pressure_offset<Dim>(x, x_v, parameters_.rho_0, parameters_.gravity,
                                               body.acceleration_at(x));
}

template <int Dim>
typename IsphScheme<Dim>::MarkerSupport
IsphScheme<Dim>::marker_support_of(const particles::ParticleSet<Dim>& ps, Index k,
                                   std::vector<Vec<Dim>>& x_nb, std::vector<Real>& psi) const
{
    // The marker's fluid neighbours x_j and kernel weights psi_j = V_j W(x_v - x_j), in list
    // order, and what its support holds.
    const Vec<Dim>& x_v = ps.marker[us(k)];
    const Index nf = ps.n_fluid;
    x_nb.clear();
    psi.clear();
    MarkerSupport support;
    for (Index a = marker_neighbors_.offsets[us(k)]; a < marker_neighbors_.offsets[us(k) + 1]; ++a)
    {
        const Index j = marker_neighbors_.indices[us(a)];
        const Vec<Dim> d = ps.position[us(j)] - x_v;
        const Real w_ij = kernel_.value(d.norm());
        const Real w = volume_[us(j)] * w_ij;
        support.density += ps.mass[us(j)] * w_ij;
        support.moment += w * d;
        if (j >= nf)
        {
            support.sum_wall += w;
            continue;
        }
        x_nb.push_back(ps.position[us(j)]);
        psi.push_back(w);
    }
    for (const Real w : psi)
        support.sum_fluid += w;
    return support;
}

template <int Dim> void IsphScheme<Dim>::weigh_markers(particles::ParticleSet<Dim>& ps)
{
    // What depends on the positions only, the same for u^n and u*: each marker's support, its
    // velocity weights (stored in marker_weights_) and how its pressure is found.
    marker_weights_.assign(us(marker_weight_offsets_.back()), 0.0);
    wall_known_.assign(us(ps.n_wall), 0);
    marker_class_.assign(us(ps.n_wall), MarkerClass::dry);
#pragma omp parallel
    {
        // Per-thread buffers: the marker's fluid neighbours and their kernel weights.
        std::vector<Vec<Dim>> x_nb;
        std::vector<Real> psi;
        // Dynamic: wet markers (the work) cluster in one part of the wall block; a static split
        // left one thread with most of them (each marker's result is its own, so the bits do
        // not depend on the schedule). Chunks of 128: with 32, two threads' chunks share the
        // cache lines of the one-byte wall_known_ flags, which slows the phase.
#pragma omp for schedule(dynamic, 128)
        for (Index k = 0; k < ps.n_wall; ++k)
        {
            const MarkerSupport support = marker_support_of(ps, k, x_nb, psi);
            ps.marker_support[us(k)] = support.sum_fluid;
            if (support.sum_fluid < parameters_.marker_min_support)
            {
                // Dry marker: the wall particle moves with its wall and carries no pressure.
                wall_known_[us(k)] = 1;
                continue;
            }
            // Velocity from the fluid particles: linear-consistent weights (Shepard where the
            // moment matrix is ill-conditioned).
            const Index at = marker_weight_offsets_[us(k)];
            interpolation_weights(ps.marker[us(k)], std::span<const Vec<Dim>>(x_nb),
                                  std::span<const Real>(psi), support.sum_fluid,
                                  std::span<Real>(marker_weights_.data() + at, psi.size()));
            if (marker_on_free_surface(support))
            {
                marker_class_[us(k)] = MarkerClass::surface;
                wall_known_[us(k)] = 1;
            }
            else
                marker_class_[us(k)] =
                    marker_air_point(support) ? MarkerClass::air : MarkerClass::velocity_weights;
        }
    }
    marker_weights_velocity_ = true;
}

template <int Dim>
void IsphScheme<Dim>::interpolate_markers(particles::ParticleSet<Dim>& ps, bool use_predicted)
{
    detail::PhaseTimer timer(seconds_[marker_interpolation]);
    // The weights depend on the positions only: found for u^n and kept for u* (the positions do
    // not change in between); the pressure, needed with u* only, is interpolated then.
    if (!use_predicted || !marker_weights_velocity_)
        weigh_markers(ps);
    const auto& u = use_predicted ? ps.velocity_star : ps.velocity;
    const Index nf = ps.n_fluid;
#pragma omp parallel
    {
        std::vector<Vec<Dim>> x_nb;
        std::vector<Real> psi, s;
#pragma omp for schedule(dynamic, 128)
        for (Index k = 0; k < ps.n_wall; ++k)
        {
            const auto& body = bodies_[us(ps.wall_group[us(k)])];
            const Index i = nf + k;
            const MarkerClass kind = marker_class_[us(k)];
            const Index at = marker_weight_offsets_[us(k)];
            if (kind == MarkerClass::dry)
            {
                ps.marker_velocity[us(k)] = body.velocity_at(ps.position[us(i)]);
                ps.marker_pressure[us(k)] = 0;
            }
            else
            {
                Vec<Dim> v = Vec<Dim>::Zero();
                Index w = at;
                for (Index a = marker_neighbors_.offsets[us(k)];
                     a < marker_neighbors_.offsets[us(k) + 1]; ++a)
                {
                    const Index j = marker_neighbors_.indices[us(a)];
                    if (j < nf)
                        v += marker_weights_[us(w++)] * u[us(j)];
                }
                ps.marker_velocity[us(k)] = v;
            }
            if (use_predicted && kind == MarkerClass::surface)
                ps.marker_pressure[us(k)] = 0;
            else if (use_predicted &&
                     (kind == MarkerClass::velocity_weights || kind == MarkerClass::air))
            {
                if (kind == MarkerClass::air)
                {
                    // The air point joins: the pressure weights differ from the velocity's.
                    const MarkerSupport support = marker_support_of(ps, k, x_nb, psi);
                    const std::size_t n_fluid_nb = psi.size();
                    pressure_weights(ps.marker[us(k)], support, x_nb, psi, s);
                    std::copy(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(n_fluid_nb),
                              marker_weights_.begin() + static_cast<std::ptrdiff_t>(at));
                }
                Real p = 0; // the air point carries p = 0
                Index w = at;
                for (Index a = marker_neighbors_.offsets[us(k)];
                     a < marker_neighbors_.offsets[us(k) + 1]; ++a)
                {
                    const Index j = marker_neighbors_.indices[us(a)];
                    if (j < nf)
                        p += marker_weights_[us(w++)] * ps.pressure[us(j)];
                }
                ps.marker_pressure[us(k)] = p;
            }
            // Founding paper eq. 3: v_w = beta M v_v + (1 - beta) R v_v (relative to the wall).
            const Vec<Dim> v_w =
                boundary::wall_velocity<Dim>(ps.marker_velocity[us(k)], ps.wall_normal[us(k)],
                                             body.beta_slip, body.velocity_at(ps.position[us(i)]));
            if (use_predicted)
                ps.velocity_star[us(i)] = v_w;
            else
                ps.velocity[us(i)] = v_w;
        }
    }
    // With u* the weights of the markers with an air point are the pressure's now.
    if (use_predicted)
        marker_weights_velocity_ = false;
}

template bool IsphScheme<2>::pressure_weights(const Vec<2>&, const MarkerSupport&,
                                              std::vector<Vec<2>>&, std::vector<Real>&,
                                              std::vector<Real>&) const;
template void IsphScheme<2>::interpolation_weights(const Vec<2>&, std::span<const Vec<2>>,
                                                   std::span<const Real>, Real,
                                                   std::span<Real>) const;
template Real IsphScheme<2>::wall_pressure_change(const Vec<2>&, const bodies::WallBody<2>&,
                                                  const Vec<2>&, const Vec<2>&, Real) const;
template void IsphScheme<2>::interpolate_markers(particles::ParticleSet<2>&, bool);
template void IsphScheme<2>::weigh_markers(particles::ParticleSet<2>&);
template bool IsphScheme<3>::pressure_weights(const Vec<3>&, const MarkerSupport&,
                                              std::vector<Vec<3>>&, std::vector<Real>&,
                                              std::vector<Real>&) const;
template void IsphScheme<3>::interpolation_weights(const Vec<3>&, std::span<const Vec<3>>,
                                                   std::span<const Real>, Real,
                                                   std::span<Real>) const;
template Real IsphScheme<3>::wall_pressure_change(const Vec<3>&, const bodies::WallBody<3>&,
                                                  const Vec<3>&, const Vec<3>&, Real) const;
template void IsphScheme<3>::interpolate_markers(particles::ParticleSet<3>&, bool);
template void IsphScheme<3>::weigh_markers(particles::ParticleSet<3>&);

} // namespace isph::scheme
