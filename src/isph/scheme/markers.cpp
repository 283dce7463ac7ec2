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

template <int Dim>
bool IsphScheme<Dim>::pressure_weights(const Vec<Dim>& x_v, const MarkerSupport& support,
                                       std::vector<Vec<Dim>>& x_nb, std::vector<Real>& psi,
                                       std::vector<Real>& s) const
{
    // Marker on the free surface by the fluid's own criterion: a fluid particle there would
    // carry p = 0, so does its image (docs/theory.md, "contact line").
    if (parameters_.wall_free_surface &&
        support.density < parameters_.free_surface_threshold * parameters_.rho_0)
        return false;
    // The part of the support filled neither by fluid nor by walls is air at p = 0. It joins
    // the interpolation as one more point, of weight psi_air = 1 - S_fluid - S_wall, at the
    // centroid of the missing support (a full lattice support has no first moment: x_air = x_v -
    // moment / psi_air, kept inside the support). A marker at or above the free surface then
    // reads p -> 0 instead of the pressure of the few fluid particles below it (docs/theory.md).
    const std::size_t n_fluid_nb = psi.size();
    const Real air = std::max<Real>(0.0, 1.0 - support.sum_fluid - support.sum_wall);
    std::size_t n_p = n_fluid_nb;
    if (air > parameters_.marker_air_min_share)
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
void IsphScheme<Dim>::interpolate_markers(particles::ParticleSet<Dim>& ps, bool use_predicted)
{
    detail::PhaseTimer timer(seconds_[marker_interpolation]);
    const auto& u = use_predicted ? ps.velocity_star : ps.velocity;
    const Index nf = ps.n_fluid;
    marker_weights_.assign(us(marker_weight_offsets_.back()), 0.0);
    wall_known_.assign(us(ps.n_wall), 0);
#pragma omp parallel
    {
        // Per-thread buffers: the marker's fluid neighbours (and the air point), their kernel
        // weights psi_j = V_j W(x_v - x_j) and the interpolation weights.
        std::vector<Vec<Dim>> x_nb;
        std::vector<Real> psi, s;
        std::vector<Index> slot;
        // Dynamic: wet markers (the work) cluster in one part of the wall block; a static split
        // left one thread with most of them (each marker's result is its own, so the bits do
        // not depend on the schedule). Chunks of 128: with 32, two threads' chunks share the
        // cache lines of the one-byte wall_known_ flags, which slows the phase.
#pragma omp for schedule(dynamic, 128)
        for (Index k = 0; k < ps.n_wall; ++k)
        {
            const Vec<Dim>& x_v = ps.marker[us(k)];
            x_nb.clear();
            psi.clear();
            slot.clear();
            Real sum_wall = 0, density = 0;     // density: sum_j m_j W, fluid and walls
            Vec<Dim> moment = Vec<Dim>::Zero(); // sum over fluid and walls of psi_j (x_j - x_v)
            for (Index a = marker_neighbors_.offsets[us(k)];
                 a < marker_neighbors_.offsets[us(k) + 1]; ++a)
            {
                const Index j = marker_neighbors_.indices[us(a)];
                const Vec<Dim> d = ps.position[us(j)] - x_v;
                const Real w_ij = kernel_.value(d.norm());
                const Real w = ps.mass[us(j)] / ps.density[us(j)] * w_ij;
                density += ps.mass[us(j)] * w_ij;
                moment += w * d;
                if (j >= nf)
                {
                    sum_wall += w;
                    continue;
                }
                x_nb.push_back(ps.position[us(j)]);
                psi.push_back(w);
                slot.push_back(a);
            }
            Real sum_w = 0;
            for (const Real w : psi)
                sum_w += w;
            const auto n_fluid_nb = psi.size();
            s.resize(n_fluid_nb + 1);
            const auto& body = bodies_[us(ps.wall_group[us(k)])];
            ps.marker_support[us(k)] = sum_w;
            const Index i = nf + k;
            if (sum_w < parameters_.marker_min_support)
            {
                // Dry marker: the wall particle moves with its wall and carries no pressure.
                ps.marker_velocity[us(k)] = body.velocity_at(ps.position[us(i)]);
                ps.marker_pressure[us(k)] = 0;
                wall_known_[us(k)] = 1;
            }
            else
            {
                // Velocity from the fluid particles: linear-consistent weights (Shepard where
                // the moment matrix is ill-conditioned).
                interpolation_weights(x_v, std::span<const Vec<Dim>>(x_nb.data(), n_fluid_nb),
                                      std::span<const Real>(psi.data(), n_fluid_nb), sum_w,
                                      std::span<Real>(s.data(), n_fluid_nb));
                Vec<Dim> v = Vec<Dim>::Zero();
                for (std::size_t j = 0; j < n_fluid_nb; ++j)
                    v += s[j] * u[us(marker_neighbors_.indices[us(slot[j])])];
                ps.marker_velocity[us(k)] = v;
                if (!pressure_weights(x_v, {sum_w, sum_wall, density, moment}, x_nb, psi, s))
                {
                    ps.marker_pressure[us(k)] = 0;
                    wall_known_[us(k)] = 1;
                }
                else
                {
                    Real p = 0;
                    for (std::size_t j = 0; j < n_fluid_nb; ++j)
                    {
                        const Index jj = marker_neighbors_.indices[us(slot[j])];
                        marker_weights_[us(marker_weight_offsets_[us(k)]) + j] = s[j];
                        p += s[j] * ps.pressure[us(jj)];
                    }
                    ps.marker_pressure[us(k)] = p; // the air point carries p = 0
                }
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
template bool IsphScheme<3>::pressure_weights(const Vec<3>&, const MarkerSupport&,
                                              std::vector<Vec<3>>&, std::vector<Real>&,
                                              std::vector<Real>&) const;
template void IsphScheme<3>::interpolation_weights(const Vec<3>&, std::span<const Vec<3>>,
                                                   std::span<const Real>, Real,
                                                   std::span<Real>) const;
template Real IsphScheme<3>::wall_pressure_change(const Vec<3>&, const bodies::WallBody<3>&,
                                                  const Vec<3>&, const Vec<3>&, Real) const;
template void IsphScheme<3>::interpolate_markers(particles::ParticleSet<3>&, bool);

} // namespace isph::scheme
