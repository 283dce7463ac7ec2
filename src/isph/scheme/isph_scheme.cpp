#include "isph/scheme/isph_scheme.hpp"

#include "isph/scheme/anchoring.hpp"

#include "isph/boundary/marker_interpolation.hpp"
#include "isph/boundary/virtual_marker.hpp"
#include "isph/core/error.hpp"
#include "isph/linsolve/system_io.hpp"
#include "isph/sph/operators.hpp"
#include "isph/sph/shifting.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fmt/format.h>
#include <limits>

namespace isph::scheme
{
namespace
{

using std::size_t;

/// Scoped phase timer.
class PhaseTimer
{
public:
    PhaseTimer(double& slot) : slot_(slot), start_(omp_get_wtime()) {}
    ~PhaseTimer() { slot_ += omp_get_wtime() - start_; }

private:
    double& slot_;
    double start_;
};

/// Calls f(k, d2) for every wall neighbour k (wall index, particle n_fluid + k) of fluid
/// particle i whose piece of wall surface lies across from x, d2 the squared distance of x from
/// k's surface point. "Across": the offset of x from the particle's surface point, along the
/// surface, is at most 0.75 dp. Without that condition a fluid particle beside a convex corner
/// of an obstacle could pick a wall particle of the other face (a corner particle is equally
/// near both faces and carries one face's plane), appear to be inside the wall and be moved
/// round the corner (below a submerged box: the first fluid row displaced in the first step).
template <int Dim, class F>
void for_each_wall_across(const particles::ParticleSet<Dim>& ps,
                          const neighbors::NeighborList& neighbors, Index i, const Vec<Dim>& x,
                          Real dp, F&& f)
{
    const Index nf = ps.n_fluid;
    const Real max_offset2 = 0.75 * 0.75 * dp * dp;
    for (Index a = neighbors.offsets[us(i)]; a < neighbors.offsets[us(i) + 1]; ++a)
    {
        const Index j = neighbors.indices[us(a)];
        if (j < nf)
            continue;
        const auto k = us(j - nf);
        const Vec<Dim>& n = ps.wall_normal[k];
        const Vec<Dim> from_surface = x - (ps.position[us(j)] + ps.wall_distance[k] * n);
        const Vec<Dim> along = from_surface - from_surface.dot(n) * n;
        if (along.squaredNorm() <= max_offset2)
            f(j - nf, from_surface.squaredNorm());
    }
}

/// The wall particle whose surface point is nearest to x among those across from it
/// (for_each_wall_across), or -1 if there is none: the shifting step's wall check.
/// "Nearest surface point" rather than "nearest particle": the surface points sample the
/// wall's surface, so the nearest one lies on the face x is really closest to; the nearest
/// particle can be a corner particle carrying the other face's plane (beside the girder
/// section's 56-degree corners it moved fluid 1.4 dp through the deck).
template <int Dim>
Index nearest_wall_particle(const particles::ParticleSet<Dim>& ps,
                            const neighbors::NeighborList& neighbors, Index i, const Vec<Dim>& x,
                            Real dp)
{
    Real best = std::numeric_limits<Real>::max();
    Index nearest = -1;
    for_each_wall_across(ps, neighbors, i, x, dp,
                         [&](Index k, Real d2)
                         {
                             if (d2 < best)
                             {
                                 best = d2;
                                 nearest = k;
                             }
                         });
    return nearest;
}

/// The same per wall body (the wall guard): for each body among fluid particle i's wall
/// neighbours across from x, its wall particle whose surface point is nearest to x (at most
/// `capacity` bodies). Where two walls meet (a side wall on a bed, a box standing in a tank) a
/// particle next to the junction is held off both, not only the one whose particle happens to
/// be nearest. Returns the count written to `out`.
template <int Dim>
int nearest_wall_particle_per_body(const particles::ParticleSet<Dim>& ps,
                                   const neighbors::NeighborList& neighbors, Index i,
                                   const Vec<Dim>& x, Real dp, Index* out, int capacity)
{
    Real best[8];
    std::int32_t group[8];
    int count = 0;
    capacity = std::min(capacity, 8);
    for_each_wall_across(ps, neighbors, i, x, dp,
                         [&](Index k, Real d2)
                         {
                             const std::int32_t body = ps.wall_group[us(k)];
                             int slot = 0;
                             while (slot < count && group[slot] != body)
                                 ++slot;
                             if (slot == count)
                             {
                                 if (count == capacity)
                                     return;
                                 group[slot] = body;
                                 best[slot] = std::numeric_limits<Real>::max();
                                 ++count;
                             }
                             if (d2 < best[slot])
                             {
                                 best[slot] = d2;
                                 out[slot] = k;
                             }
                         });
    return count;
}

/// Signed distance of x from the surface of wall particle k, along its inward normal.
template <int Dim>
Real gap_to_wall_surface(const particles::ParticleSet<Dim>& ps, size_t k, const Vec<Dim>& x)
{
    const Vec<Dim>& n = ps.wall_normal[k];
    const Vec<Dim> surface = ps.position[us(ps.n_fluid) + k] + ps.wall_distance[k] * n;
    return (x - surface).dot(n);
}

} // namespace

template <int Dim> Real lattice_kernel_sum(const sph::Kernel<Dim>& kernel, Real dp)
{
    const int n = static_cast<int>(std::ceil(kernel.support() / dp)) + 1;
    Real sum = 0;
    const Real vol = std::pow(dp, Dim);
    for (int a = -n; a <= n; ++a)
        for (int b = -n; b <= n; ++b)
            for (int c = (Dim == 3 ? -n : 0); c <= (Dim == 3 ? n : 0); ++c)
            {
                const Real r2 = dp * dp * (a * a + b * b + c * c);
                sum += vol * kernel.value(std::sqrt(r2));
            }
    return sum;
}

template <int Dim>
IsphScheme<Dim>::IsphScheme(const SchemeParameters<Dim>& parameters,
                            std::vector<bodies::WallBody<Dim>> bodies)
    : parameters_(parameters), bodies_(std::move(bodies)), kernel_(parameters.kernel, parameters.h)
{
    lattice_sum_ = scheme::lattice_kernel_sum<Dim>(kernel_, parameters_.dp);
    // Mass calibrated so that a particle with full lattice support has rho = rho_0 exactly;
    // otherwise the relaxed density term would compress the fluid by the kernel's sum error.
    mass_ = parameters_.rho_0 * std::pow(parameters_.dp, Dim) / lattice_sum_;
    eta2_ = 0.01 * parameters_.h * parameters_.h;
    // Lattice normalisation of the operators (docs/theory.md): on the initial lattice the
    // discrete gradient and Laplacian fall short of the exact ones by constant factors (their
    // kernel moments); dividing by them keeps the hydrostatic balance exact on the lattice.
    // Constants preserve the pair antisymmetry, so momentum is still conserved. The moments are
    // taken with the particles' own volume m / rho_0 = dp^D / lattice_sum, the V_j of the pair
    // sums, so that the symmetric gradient of a linear field is exact on the lattice.
    {
        const Real dp = parameters_.dp, vol = mass_ / parameters_.rho_0;
        const int n = static_cast<int>(std::ceil(kernel_.support() / dp)) + 1;
        Real m1 = 0, m2 = 0;
        for (int a = -n; a <= n; ++a)
            for (int b = -n; b <= n; ++b)
                for (int c = (Dim == 3 ? -n : 0); c <= (Dim == 3 ? n : 0); ++c)
                {
                    if (a == 0 && b == 0 && c == 0)
                        continue;
                    Vec<Dim> x_j;
                    if constexpr (Dim == 2)
                        x_j = Vec<Dim>(a * dp, b * dp);
                    else
                        x_j = Vec<Dim>(a * dp, b * dp, c * dp);
                    const Vec<Dim> r_ij = -x_j;
                    const Vec<Dim> g = kernel_.gradient(r_ij, r_ij.norm());
                    m1 += vol * x_j[0] * g[0]; // d(x)/dx = 1 exactly
                    m2 += 2.0 * vol * sph::laplacian_factor<Dim>(r_ij, g, eta2_) *
                          (-x_j.squaredNorm()); // lap |x|^2 = 2 Dim exactly
                }
        gradient_scale_ = 1.0 / m1;
        laplacian_scale_ = 2.0 * Dim / m2;
    }
    lattice_moment_det_ = boundary::lattice_moment_determinant<Dim>(
        [&](Real r) { return kernel_.value(r); }, kernel_.support(), parameters_.dp, parameters_.h);
    grid_ =
        neighbors::CellGrid<Dim>(parameters_.domain_lo, parameters_.domain_hi, kernel_.support());
    loads_.resize(bodies_.size());
}

template <int Dim> void IsphScheme<Dim>::remove_walls_due(particles::ParticleSet<Dim>& ps, Real t)
{
    bool any = false;
    for (auto& b : bodies_)
        if (!b.removed && b.remove_at >= 0 && t >= b.remove_at - 1e-12)
        {
            b.removed = true;
            any = true;
        }
    if (!any)
        return;
    std::vector<std::uint8_t> keep(us(ps.n_wall));
    for (Index k = 0; k < ps.n_wall; ++k)
        keep[us(k)] = bodies_[us(ps.wall_group[us(k)])].removed ? 0 : 1;
    ps.compact_wall(keep);
}

template <int Dim> void IsphScheme<Dim>::update_neighbors(particles::ParticleSet<Dim>& ps)
{
    PhaseTimer timer(seconds_[neighbor_search]);
    // Sort the fluid block by cell (memory order = space order); walls are sorted at set-up.
    std::span<const Vec<Dim>> fluid_pos(ps.position.data(), us(ps.n_fluid));
    const auto order = grid_.sort_order(fluid_pos);
    ps.permute_fluid(order);
    grid_.bin(std::span<const Vec<Dim>>(ps.position.data(), us(ps.size())));
    // The old lists are stale once the fluid block is re-sorted: the new ones are built in
    // their storage, so that a rebuild adds no second copy of the lists to the run's memory
    // peak.
    fluid_neighbors_ = neighbors::build_neighbor_list(
        grid_, std::span<const Vec<Dim>>(ps.position.data(), us(ps.n_fluid)), kernel_.support(), 0,
        std::move(fluid_neighbors_));
    collect_fluid_wall_pairs(ps.n_fluid);
    marker_neighbors_ = neighbors::build_neighbor_list(
        grid_, std::span<const Vec<Dim>>(ps.marker.data(), us(ps.n_wall)), kernel_.support(), -1,
        std::move(marker_neighbors_));
    // Where each marker's fluid-neighbour weights start (marker_weights_).
    const Index nf = ps.n_fluid;
    marker_weight_offsets_.assign(us(ps.n_wall) + 1, 0);
#pragma omp parallel for schedule(static)
    for (Index k = 0; k < ps.n_wall; ++k)
    {
        Index count = 0;
        for (Index a = marker_neighbors_.offsets[us(k)]; a < marker_neighbors_.offsets[us(k) + 1];
             ++a)
            count += marker_neighbors_.indices[us(a)] < nf ? 1 : 0;
        marker_weight_offsets_[us(k) + 1] = count;
    }
    for (Index k = 0; k < ps.n_wall; ++k)
        marker_weight_offsets_[us(k) + 1] += marker_weight_offsets_[us(k)];
}

template <int Dim> void IsphScheme<Dim>::collect_fluid_wall_pairs(Index n_fluid)
{
    // The body loads sum over the fluid-wall pairs serially (fixed bits). Scanning the whole
    // fluid list for them, three times a step, was serial work over every pair while the other
    // threads waited; the wall pairs are found here once, in one parallel pass: each thread
    // collects those of one contiguous run of fluid particles, and the runs are joined in
    // order (list order for any thread count).
    std::vector<std::vector<std::pair<Index, Index>>> runs;
    std::vector<std::size_t> at;
#pragma omp parallel if (n_fluid >= parallel_min_work())
    {
        const int threads = omp_get_num_threads(), t = omp_get_thread_num();
#pragma omp single
        {
            runs.resize(us(threads));
            at.assign(us(threads) + 1, 0);
        }
        auto& mine = runs[us(t)];
        const Index begin = n_fluid * t / threads, end = n_fluid * (t + 1) / threads;
        for (Index i = begin; i < end; ++i)
            for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
                 ++a)
            {
                const Index j = fluid_neighbors_.indices[us(a)];
                if (j >= n_fluid)
                    mine.emplace_back(i, j);
            }
#pragma omp barrier
#pragma omp single
        {
            for (int u = 0; u < threads; ++u)
                at[us(u) + 1] = at[us(u)] + runs[us(u)].size();
            fluid_wall_pairs_.resize(at[us(threads)]);
        }
        std::copy(mine.begin(), mine.end(),
                  fluid_wall_pairs_.begin() + static_cast<std::ptrdiff_t>(at[us(t)]));
    }
}

template <int Dim> void IsphScheme<Dim>::compute_density(particles::ParticleSet<Dim>& ps)
{
    PhaseTimer timer(seconds_[density_free_surface]);
    const Real w0 = kernel_.value(0.0);
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < ps.n_fluid; ++i)
    {
        // Summation density over fluid and wall neighbours (walls fill the support).
        Real rho = ps.mass[us(i)] * w0;
        for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
             ++a)
        {
            const auto j = us(fluid_neighbors_.indices[us(a)]);
            rho += ps.mass[j] * kernel_.value((ps.position[us(i)] - ps.position[j]).norm());
        }
        ps.density[us(i)] = rho;
    }
    for (Index i = ps.n_fluid; i < ps.size(); ++i)
        ps.density[us(i)] = parameters_.rho_0;
}

template <int Dim> void IsphScheme<Dim>::detect_free_surface(particles::ParticleSet<Dim>& ps)
{
    PhaseTimer timer(seconds_[density_free_surface]);
    // Density criterion (docs/theory.md): rho_i / rho_0 < threshold -> free surface; and the
    // position divergence, which also sees a support that is sparse or one-sided but dense
    // enough by the summation (a splash particle among splash particles).
    const Real limit = parameters_.free_surface_threshold * parameters_.rho_0;
    const Real divergence_limit = parameters_.free_surface_divergence * Dim;
    const Real volume = mass_ / parameters_.rho_0; // the lattice volume of gradient_scale_
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < ps.n_fluid; ++i)
    {
        bool surface = ps.density[us(i)] < limit;
        if (!surface && divergence_limit > 0)
        {
            Real div_r = 0;
            for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
                 ++a)
            {
                const auto j = us(fluid_neighbors_.indices[us(a)]);
                const Vec<Dim> r_ij = ps.position[us(i)] - ps.position[j];
                div_r -= volume * r_ij.dot(kernel_.gradient(r_ij, r_ij.norm()));
            }
            surface = gradient_scale_ * div_r < divergence_limit;
        }
        ps.free_surface[us(i)] = surface ? 1 : 0;
    }
}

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
               (u_star_v - body.velocity - dt * body.acceleration).dot(x - x_v);
    return boundary::wall_pressure_offset<Dim>(x, x_v, parameters_.rho_0, parameters_.gravity,
                                               body.acceleration);
}

template <int Dim>
void IsphScheme<Dim>::interpolate_markers(particles::ParticleSet<Dim>& ps, bool use_predicted)
{
    PhaseTimer timer(seconds_[marker_interpolation]);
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
                ps.marker_velocity[us(k)] = body.velocity;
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
            const Vec<Dim> v_w = boundary::wall_velocity<Dim>(
                ps.marker_velocity[us(k)], ps.wall_normal[us(k)], body.beta_slip, body.velocity);
            if (use_predicted)
                ps.velocity_star[us(i)] = v_w;
            else
                ps.velocity[us(i)] = v_w;
        }
    }
}

template <int Dim> void IsphScheme<Dim>::predict_velocity(particles::ParticleSet<Dim>& ps, Real dt)
{
    PhaseTimer timer(seconds_[predictor]);
    const Real nu = parameters_.nu;
    const Real cs2 = std::pow(parameters_.smagorinsky_constant * parameters_.dp, 2);
    const Index nf = ps.n_fluid;
    // Sub-particle-scale eddy viscosity nu_t = (C_s dp)^2 |S| (Smagorinsky; Gotoh et al. 2001).
    std::vector<Real> nu_eff(us(nf), nu);
    if (cs2 > 0)
    {
#pragma omp parallel for schedule(static)
        for (Index i = 0; i < nf; ++i)
        {
            Mat<Dim> grad_u = Mat<Dim>::Zero();
            for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
                 ++a)
            {
                const auto j = us(fluid_neighbors_.indices[us(a)]);
                const Vec<Dim> r_ij = ps.position[us(i)] - ps.position[j];
                const Vec<Dim> g = kernel_.gradient(r_ij, r_ij.norm());
                grad_u += (ps.mass[j] / ps.density[j]) * (ps.velocity[j] - ps.velocity[us(i)]) *
                          g.transpose();
            }
            const Mat<Dim> s = 0.5 * (grad_u + grad_u.transpose());
            nu_eff[us(i)] = nu + cs2 * std::sqrt(2.0 * (s.array() * s.array()).sum());
        }
    }
    const int nb = static_cast<int>(bodies_.size());
    // Per-particle wall contributions are stored so the body sums below run in a fixed order.
    std::vector<Vec<Dim>> wall_viscous(us(ps.n_wall), Vec<Dim>::Zero());
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < nf; ++i)
    {
        const Vec<Dim>& x_i = ps.position[us(i)];
        const Vec<Dim>& u_i = ps.velocity[us(i)];
        Vec<Dim> lap = Vec<Dim>::Zero();
        for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
             ++a)
        {
            const auto j = us(fluid_neighbors_.indices[us(a)]);
            const Vec<Dim> r_ij = x_i - ps.position[j];
            const Real r = r_ij.norm();
            const Vec<Dim> g = kernel_.gradient(r_ij, r);
            const Real f_ij = sph::laplacian_factor<Dim>(r_ij, g, eta2_);
            const Real nu_j = static_cast<Index>(j) < nf ? nu_eff[j] : nu_eff[us(i)];
            // Morris et al. 1997 viscous term (walls carry the marker-derived velocity).
            lap += sph::viscous_term<Dim>(ps.mass[j], ps.density[us(i)], ps.density[j],
                                          nu_eff[us(i)], nu_j, f_ij, u_i - ps.velocity[j]);
        }
        ps.velocity_star[us(i)] = u_i + dt * (laplacian_scale_ * lap + parameters_.gravity);
    }
    // Viscous force of the fluid on each body: minus the wall terms acting on the fluid.
    if (nb > 0)
        for_each_fluid_wall_pair(ps,
                                 [&](Index i, Index j, const Vec<Dim>& r_ij, const Vec<Dim>& g)
                                 {
                                     const Real f_ij = sph::laplacian_factor<Dim>(r_ij, g, eta2_);
                                     const Vec<Dim> f_on_fluid =
                                         ps.mass[us(i)] *
                                         sph::viscous_term<Dim>(
                                             ps.mass[us(j)], ps.density[us(i)], ps.density[us(j)],
                                             nu_eff[us(i)], nu_eff[us(i)], f_ij,
                                             ps.velocity[us(i)] - ps.velocity[us(j)]);
                                     wall_viscous[us(j - nf)] -= laplacian_scale_ * f_on_fluid;
                                 });
    for (auto& l : loads_)
        l = bodies::BodyLoad<Dim>{};
    for (Index k = 0; k < ps.n_wall; ++k)
    {
        const auto b = us(ps.wall_group[us(k)]);
        loads_[b].viscous_force += wall_viscous[us(k)];
        loads_[b].viscous_moment_y += bodies::moment_about_y<Dim>(
            ps.position[us(ps.n_fluid + k)] - bodies_[b].moment_point, wall_viscous[us(k)]);
    }
}

template <int Dim> void IsphScheme<Dim>::anchor_free_surface(particles::ParticleSet<Dim>& ps)
{
    // Every connected group of PPE unknowns must touch a Dirichlet value (a free-surface fluid
    // particle or a dry wall particle); otherwise its pressure is fixed only up to a constant
    // (walls give Neumann rows) and the solve diverges. Such a group is a small enclosed clump,
    // e.g. a blob pinned in a corner by a splash: its fluid particles are put on the free
    // surface (p = 0). The search is `free_unanchored_groups` (anchoring.hpp).
    unanchored_count_ = free_unanchored_groups(
        AnchorGraph{ps.n_fluid, ps.n_wall, fluid_neighbors_, fluid_wall_pairs_, marker_neighbors_},
        wall_known_, std::span<std::uint8_t>(ps.free_surface.data(), us(ps.n_fluid)));
}

template <int Dim> void IsphScheme<Dim>::assemble_ppe(particles::ParticleSet<Dim>& ps, Real dt)
{
    PhaseTimer timer(seconds_[ppe_assembly]);
    // The parameters fix the precision for the run: the other matrix is never filled.
    if (parameters_.single_precision_matrix)
        assemble_ppe_into(matrix_single_, ps, dt);
    else
        assemble_ppe_into(matrix_double_, ps, dt);
}

template <int Dim> linsolve::CsrMatrixRef IsphScheme<Dim>::ppe_matrix() const
{
    if (parameters_.single_precision_matrix)
        return matrix_single_;
    return matrix_double_;
}

template <int Dim>
template <class Matrix>
void IsphScheme<Dim>::assemble_ppe_into(Matrix& matrix, particles::ParticleSet<Dim>& ps, Real dt)
{
    const Index nf = ps.n_fluid, n = ps.size();
    anchor_free_surface(ps);
    // Unknowns: fluid particles not on the free surface, wall particles with a wet marker.
    // Free-surface particles with a physical-surface row (docs/theory.md, "Free surface"): p = 0
    // lies d = free_surface_offset * dp outside the particle along its outward normal n, so
    // p_i + d n . grad(p)_i = 0 with the corrected gradient grad(p)_i = B_i^-1 sum_j V_j (p_j -
    // p_i) grad_w_ij over the same neighbours as the corrector's (known walls left out). Where
    // B is degenerate (a lone droplet) the row falls back to the Dirichlet p_i = 0.
    const bool physical_surface = parameters_.physical_free_surface;
    const bool skip_known_walls = parameters_.wall_free_surface;
    std::vector<std::uint8_t> surface_row(us(nf), 0);
    if (physical_surface)
    {
        surface_row_normal_.assign(us(nf), Vec<Dim>::Zero());
#pragma omp parallel for schedule(static)
        for (Index i = 0; i < nf; ++i)
        {
            if (!ps.free_surface[us(i)])
                continue;
            Mat<Dim> b = Mat<Dim>::Zero();
            Vec<Dim> sum_grad = Vec<Dim>::Zero();
            for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
                 ++a)
            {
                const auto j = us(fluid_neighbors_.indices[us(a)]);
                if (skip_known_walls && static_cast<Index>(j) >= nf && wall_known_[j - us(nf)])
                    continue;
                const Vec<Dim> r_ij = ps.position[us(i)] - ps.position[j];
                const Vec<Dim> g = kernel_.gradient(r_ij, r_ij.norm());
                const Real v_j = ps.mass[j] / ps.density[j];
                b -= v_j * g * r_ij.transpose();
                sum_grad += v_j * g;
            }
            if (!(std::abs(b.determinant()) > parameters_.min_correction_determinant))
                continue;
            const Mat<Dim> b_inv = b.inverse();
            // Outward normal: the corrected gradient of the colour function, reversed.
            const Vec<Dim> normal = -(b_inv * sum_grad);
            const Real length = normal.norm();
            if (!(length > 1e-12))
                continue;
            surface_row_normal_[us(i)] = b_inv.transpose() * (normal / length);
            surface_row[us(i)] = 1;
        }
    }
    unknown_.assign(us(n), -1);
    Index m = 0;
    for (Index i = 0; i < nf; ++i)
        if (!ps.free_surface[us(i)] || surface_row[us(i)])
            unknown_[us(i)] = m++;
    for (Index k = 0; k < ps.n_wall; ++k)
        if (!wall_known_[us(k)])
            unknown_[us(nf + k)] = m++;
    if (m > std::numeric_limits<linsolve::ColumnIndex>::max())
        throw Error(fmt::format("the PPE of this process has {} unknowns, more than the {} its "
                                "32-bit column indices can address; run with more MPI ranks",
                                m, std::numeric_limits<linsolve::ColumnIndex>::max()));
    // Row sizes (diagonal + unknown neighbours), then fill; rows in unknown order.
    matrix.rows = m;
    matrix.columns = m;
    matrix.offsets.assign(us(m) + 1, 0);
#pragma omp parallel for schedule(dynamic, 256) if (n >= parallel_min_work())
    for (Index i = 0; i < n; ++i)
    {
        const Index row = unknown_[us(i)];
        if (row < 0)
            continue;
        Index count = 1;
        if (i < nf && surface_row[us(i)])
        {
            for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
                 ++a)
                count += unknown_[us(fluid_neighbors_.indices[us(a)])] >= 0 ? 1 : 0;
        }
        else if (i < nf)
        {
            for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
                 ++a)
                count += unknown_[us(fluid_neighbors_.indices[us(a)])] >= 0 ? 1 : 0;
        }
        else
        {
            const Index k = i - nf;
            for (Index a = marker_neighbors_.offsets[us(k)];
                 a < marker_neighbors_.offsets[us(k) + 1]; ++a)
            {
                const Index j = marker_neighbors_.indices[us(a)];
                count += (j < nf && unknown_[us(j)] >= 0) ? 1 : 0;
            }
        }
        matrix.offsets[us(row) + 1] = count;
    }
    for (Index r = 0; r < m; ++r)
        matrix.offsets[us(r) + 1] += matrix.offsets[us(r)];
    // Every entry is written below, by the thread that fills its row: sized without a write
    // (UninitializedVector), and on growth without copying the stale entries to the new storage.
    // The headroom (an eighth) keeps the matrix from being reallocated at every small growth as
    // the flow wets more wall; the part not yet used is never touched, so it adds no resident
    // memory (beyond the page it starts in).
    const auto entries = us(matrix.offsets.back());
    if (entries > matrix.cols.capacity())
    {
        matrix.cols.clear();
        matrix.values.clear();
        matrix.cols.reserve(entries + entries / 8);
        matrix.values.reserve(entries + entries / 8);
    }
    matrix.cols.resize(entries);
    matrix.values.resize(entries);
    rhs_.assign(us(m), 0.0);
    const Real rho_0 = parameters_.rho_0;
    const bool flux_neumann = parameters_.wall_flux_neumann;
    const bool consistent = parameters_.consistent_laplacian;
    // Dynamic, as the row counts above: the wall rows, all at the end, and the fluid rows near
    // the free surface cost more than the others; each row is filled by one thread alone.
#pragma omp parallel for schedule(dynamic, 256)
    for (Index i = 0; i < n; ++i)
    {
        const Index row = unknown_[us(i)];
        if (row < 0)
            continue;
        Index pos = matrix.offsets[us(row)];
        const Index diag_pos = pos++;
        matrix.cols[us(diag_pos)] = row;
        if (i < nf && surface_row[us(i)])
        {
            // Physical-surface row: p_i (1 - sum_j c_j) + sum_j c_j p_j = 0,
            // c_j = d V_j (B_i^-T n_i) . grad_w_ij. Known walls carry p = 0 and stay out of the
            // gradient, as in the corrector.
            const Real d = parameters_.free_surface_offset * parameters_.dp;
            const Vec<Dim>& bn = surface_row_normal_[us(i)];
            Real diag = 1;
            for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
                 ++a)
            {
                const auto j = us(fluid_neighbors_.indices[us(a)]);
                const bool known_wall = static_cast<Index>(j) >= nf && wall_known_[j - us(nf)] != 0;
                if (skip_known_walls && known_wall)
                    continue;
                const Vec<Dim> r_ij = ps.position[us(i)] - ps.position[j];
                const Vec<Dim> g = kernel_.gradient(r_ij, r_ij.norm());
                const auto c = static_cast<typename Matrix::value_type>(
                    d * (ps.mass[j] / ps.density[j]) * bn.dot(g));
                diag -= c;
                const Index col = unknown_[j];
                if (col >= 0)
                {
                    matrix.cols[us(pos)] = col;
                    matrix.values[us(pos)] = c;
                    ++pos;
                }
            }
            matrix.values[us(diag_pos)] = static_cast<typename Matrix::value_type>(diag);
            rhs_[us(row)] = 0;
        }
        else if (i < nf)
        {
            // Fluid row: -lap(p)_i = -source_i (sign flipped for a positive diagonal).
            const Vec<Dim>& x_i = ps.position[us(i)];
            Real diag = 0, div_u = 0;
            // Consistent Laplacian (docs/theory.md, "surface layer"): where a free-surface
            // neighbour truncates the support, lap(p) - M_i . grad(p) with M_i = sum_j c_ij r_ij
            // and grad(p) the corrected difference form over the same neighbours is exact for
            // a linear p (same stencil): c'_ij = c_ij + V_j M_i . B_i^-1 grad_w_ij.
            bool surface_neighbor = false;
            for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
                 ++a)
            {
                const auto j = us(fluid_neighbors_.indices[us(a)]);
                surface_neighbor =
                    surface_neighbor || (static_cast<Index>(j) < nf && ps.free_surface[j]);
            }
            Vec<Dim> m_i = Vec<Dim>::Zero();
            Mat<Dim> b_inv = Mat<Dim>::Zero();
            bool correct = false;
            if (consistent && surface_neighbor)
            {
                Mat<Dim> b = Mat<Dim>::Zero();
                for (Index a = fluid_neighbors_.offsets[us(i)];
                     a < fluid_neighbors_.offsets[us(i) + 1]; ++a)
                {
                    const auto j = us(fluid_neighbors_.indices[us(a)]);
                    const Vec<Dim> r_ij = x_i - ps.position[j];
                    const Vec<Dim> g = kernel_.gradient(r_ij, r_ij.norm());
                    const Real f_ij = sph::laplacian_factor<Dim>(r_ij, g, eta2_);
                    m_i += laplacian_scale_ *
                           sph::ppe_laplacian_coefficient(ps.mass[j], ps.density[us(i)],
                                                          ps.density[j], rho_0, f_ij) *
                           r_ij;
                    b -= (ps.mass[j] / ps.density[j]) * g * r_ij.transpose();
                }
                if (std::abs(b.determinant()) > parameters_.min_correction_determinant)
                {
                    b_inv = b.inverse();
                    correct = true;
                }
            }
            for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
                 ++a)
            {
                const auto j = us(fluid_neighbors_.indices[us(a)]);
                const Vec<Dim> r_ij = x_i - ps.position[j];
                const Vec<Dim> g = kernel_.gradient(r_ij, r_ij.norm());
                const Real f_ij = sph::laplacian_factor<Dim>(r_ij, g, eta2_);
                Real c =
                    laplacian_scale_ * sph::ppe_laplacian_coefficient(ps.mass[j], ps.density[us(i)],
                                                                      ps.density[j], rho_0, f_ij);
                if (correct)
                    c += (ps.mass[j] / ps.density[j]) * m_i.dot(b_inv * g);
                // The coefficient as stored (single or double, ppe.matrix_precision); the
                // diagonal sums the stored ones, so the row still sums to zero up to the
                // diagonal's own rounding.
                const auto c_stored = static_cast<typename Matrix::value_type>(c);
                diag -= c_stored;
                const Index col = unknown_[j];
                if (col >= 0)
                {
                    matrix.cols[us(pos)] = col;
                    matrix.values[us(pos)] = c_stored;
                    ++pos;
                }
                // Walls: with the flux form of the Neumann condition the wall particle carries
                // the marker's u* (the smooth extension of the fluid's u*), since the normal
                // flux through the wall enters through the wall rows (docs/theory.md).
                const Vec<Dim>& u_j = (flux_neumann && static_cast<Index>(j) >= nf)
                                          ? ps.marker_velocity[j - us(nf)]
                                          : ps.velocity_star[j];
                div_u += sph::divergence_term<Dim>(ps.mass[j] / ps.density[j],
                                                   ps.velocity_star[us(i)], u_j, g);
            }
            matrix.values[us(diag_pos)] = static_cast<typename Matrix::value_type>(diag);
            // Asai et al. 2012: source = (rho_0/dt) div u* + alpha (rho_0 - rho_i)/dt^2.
            const Real alpha = (parameters_.relaxation_full_support_only && surface_neighbor)
                                   ? 0.0
                                   : parameters_.alpha_relax;
            rhs_[us(row)] = -sph::ppe_source(gradient_scale_ * div_u, ps.density[us(i)], rho_0,
                                             alpha, dt, parameters_.relaxation_reference_dt);
        }
        else
        {
            // Wall row (Neumann through the marker): p_w - sum_j s_j p_j = rho_0 (g - a).(x_w -
            // x_v)
            const Index k = i - nf;
            const auto& body = bodies_[us(ps.wall_group[us(k)])];
            const Vec<Dim>& x_v = ps.marker[us(k)];
            // s_j: the marker's pressure interpolation weights (interpolate_markers), one per
            // fluid neighbour in list order.
            Index w = marker_weight_offsets_[us(k)];
            for (Index a = marker_neighbors_.offsets[us(k)];
                 a < marker_neighbors_.offsets[us(k) + 1]; ++a)
            {
                const Index j = marker_neighbors_.indices[us(a)];
                if (j >= nf)
                    continue;
                const Real s_j = marker_weights_[us(w++)];
                if (unknown_[us(j)] < 0)
                    continue;
                matrix.cols[us(pos)] = unknown_[us(j)];
                matrix.values[us(pos)] = static_cast<typename Matrix::value_type>(-s_j);
                ++pos;
            }
            matrix.values[us(diag_pos)] = 1.0;
            // Flux form: dp/dn = (rho_0 / dt) (u*_v - u_wall^{n+1}) . n integrated from the marker
            // to the wall particle; at rest (u*_v = g dt) it is the hydrostatic offset below.
            rhs_[us(row)] =
                wall_pressure_change(ps.marker_velocity[us(k)], body, ps.position[us(i)], x_v, dt);
        }
    }
    // The marker weights live on in the wall rows; released so that they do not add to the
    // memory peak of the solve.
    marker_weights_ = std::vector<Real>();
}

template <int Dim>
linsolve::SolverReport IsphScheme<Dim>::solve_ppe(particles::ParticleSet<Dim>& ps)
{
    PhaseTimer timer(seconds_[ppe_solve]);
    const Index n = ps.size();
    // Warm start from the current pressures.
    auto warm_start = [&]
    {
        x_.assign(us(ppe_matrix().rows()), 0.0);
        for (Index i = 0; i < n; ++i)
            if (unknown_[us(i)] >= 0)
                x_[us(unknown_[us(i)])] = ps.pressure[us(i)];
    };
    warm_start();
    dump_ppe();
    linsolve::SolverReport report;
    if (parameters_.amg_reuse_steps > 1 && parameters_.solver.preconditioner == "amg")
        report = solve_ppe_reusing_amg(ps, warm_start);
    else
        report = linsolve::solve(ppe_matrix(), rhs_, x_, parameters_.solver);
    for (Index i = 0; i < n; ++i)
        ps.pressure[us(i)] = unknown_[us(i)] >= 0 ? x_[us(unknown_[us(i)])] : 0.0;
    if (parameters_.clamp_negative_pressure)
        for (Index i = 0; i < n; ++i)
            ps.pressure[us(i)] = std::max<Real>(ps.pressure[us(i)], 0.0);
    return report;
}

template <int Dim>
template <class WarmStart>
linsolve::SolverReport IsphScheme<Dim>::solve_ppe_reusing_amg(particles::ParticleSet<Dim>& ps,
                                                              WarmStart&& warm_start)
{
    // The AMG set-up costs about nine BiCGSTAB iterations (docs/linsolve.md, "Reuse across
    // steps") and the PPE changes little from one step to the next: the hierarchy is kept for up to
    // amg_reuse_steps solves, its finest level re-pointed to the new matrix and its prolongator's
    // rows carried to the new unknowns by particle id (docs/linsolve.md, "Reuse across steps").
    // Every decision depends only on the run's state, so results are thread-count independent; a
    // checkpoint holds the kept hierarchy (preconditioner_view), so a restart is exact.
    const Index n = ps.size(), m = ppe_matrix().rows();
    const auto start = std::chrono::steady_clock::now();
    bool fresh = !amg_ || amg_rebuild_next_;
    if (!fresh)
    {
        amg_old_row_.assign(us(m), -1);
        Index unmapped = m;
        for (Index i = 0; i < n; ++i)
        {
            const Index row = unknown_[us(i)];
            const auto id = ps.id[us(i)];
            if (row < 0 || id < 0 || id >= static_cast<std::int64_t>(unknown_of_id_.size()))
                continue;
            amg_old_row_[us(row)] = unknown_of_id_[static_cast<std::size_t>(id)];
            unmapped -= amg_old_row_[us(row)] >= 0 ? 1 : 0;
        }
        // More than a tenth of new unknowns (a wave of wetting, bodies removed): rebuild.
        fresh = 10 * unmapped > m || !amg_->refresh_finest(ppe_matrix(), amg_old_row_);
    }
    auto build = [&]
    {
        amg_.reset(); // free the old hierarchy before the new one is built
        amg_ = std::make_unique<linsolve::AmgHierarchy>(ppe_matrix());
        amg_age_ = 0;
    };
    if (fresh)
        build();
    double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    auto report = linsolve::solve(ppe_matrix(), rhs_, x_, parameters_.solver, *amg_);
    if (!report.converged && !fresh)
    {
        // A kept hierarchy that no longer converges: build it afresh and solve again from the
        // warm start; the report counts both attempts' iterations and passes.
        const auto retry = std::chrono::steady_clock::now();
        build();
        fresh = true;
        setup += std::chrono::duration<double>(std::chrono::steady_clock::now() - retry).count();
        warm_start();
        auto second = linsolve::solve(ppe_matrix(), rhs_, x_, parameters_.solver, *amg_);
        second.iterations += report.iterations;
        second.matrix_traffic += report.matrix_traffic;
        report = second;
    }
    report.setup_seconds = setup;
    report.preconditioner_fresh = fresh;
    if (fresh)
        amg_fresh_iterations_ = report.iterations;
    ++amg_age_;
    amg_last_iterations_ = report.iterations;
    amg_rebuild_next_ = amg_age_ >= parameters_.amg_reuse_steps ||
                        report.iterations > amg_fresh_iterations_ + parameters_.amg_reuse_slack;
    // Rows of the next step: each particle id's unknown now.
    std::int64_t max_id = -1;
    for (Index i = 0; i < n; ++i)
        max_id = std::max(max_id, ps.id[us(i)]);
    unknown_of_id_.assign(static_cast<std::size_t>(max_id + 1), -1);
    for (Index i = 0; i < n; ++i)
        if (ps.id[us(i)] >= 0)
            unknown_of_id_[static_cast<std::size_t>(ps.id[us(i)])] = unknown_[us(i)];
    return report;
}

template <int Dim> void IsphScheme<Dim>::restore_preconditioner_state(PreconditionerState state)
{
    if (!state.hierarchy)
    {
        amg_.reset();
        amg_rebuild_next_ = true;
        return;
    }
    // The hierarchy is always built with the default options (solve_ppe_reusing_amg).
    auto amg = std::make_unique<linsolve::AmgHierarchy>(std::move(*state.hierarchy));
    // Every mapped unknown must be a row of the finest prolongator (else the next refresh
    // would fail mid-run rather than here, at the restart).
    const Index rows = amg->prolongator(0).rows;
    for (const Index u : state.unknown_of_id)
        if (u < -1 || u >= rows)
            throw InputError("the kept AMG hierarchy maps a particle to unknown " +
                             std::to_string(u) + ", outside its " + std::to_string(rows) + " rows");
    amg_ = std::move(amg);
    amg_age_ = state.age;
    amg_fresh_iterations_ = state.fresh_iterations;
    amg_last_iterations_ = state.last_iterations;
    unknown_of_id_ = std::move(state.unknown_of_id);
    // The rule as after the last solve, with this run's settings (ppe.amg_reuse_steps and
    // amg_reuse_slack may change on a restart): unchanged settings keep the hierarchy.
    amg_rebuild_next_ = amg_age_ >= parameters_.amg_reuse_steps ||
                        amg_last_iterations_ > amg_fresh_iterations_ + parameters_.amg_reuse_slack;
}

template <int Dim> void IsphScheme<Dim>::dump_ppe()
{
    // Debug and benchmark aid (bench/ppe_solvers replays the files): with ISPH_DUMP_PPE=DIR set,
    // the system of solve number k (1-based) is written to DIR/ppe_<k>.bin, for k in
    // ISPH_DUMP_PPE_STEPS=FIRST-LAST if that is set, else for every solve.
    ++ppe_solves_;
    const char* dir = std::getenv("ISPH_DUMP_PPE");
    if (dir == nullptr || *dir == 0)
        return;
    long first = 1, last = std::numeric_limits<long>::max();
    if (const char* steps = std::getenv("ISPH_DUMP_PPE_STEPS"))
        if (std::sscanf(steps, "%ld-%ld", &first, &last) == 1)
            last = first;
    if (ppe_solves_ < first || ppe_solves_ > last)
        return;
    linsolve::write_system(fmt::format("{}/ppe_{}.bin", dir, ppe_solves_), ppe_matrix(), rhs_, x_);
}

template <int Dim> void IsphScheme<Dim>::correct_velocity(particles::ParticleSet<Dim>& ps, Real dt)
{
    PhaseTimer timer(seconds_[corrector]);
    const Index nf = ps.n_fluid;
    using PG = typename SchemeParameters<Dim>::PressureGradient;
    const PG gradient = parameters_.pressure_gradient;
    const bool skip_known_walls = parameters_.wall_free_surface;
    std::vector<Vec<Dim>> wall_pressure_force(us(ps.n_wall), Vec<Dim>::Zero());
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < nf; ++i)
    {
        const Vec<Dim>& x_i = ps.position[us(i)];
        const Real p_i = ps.pressure[us(i)], rho_i = ps.density[us(i)];
        // Hybrid: the corrected difference form where the support is truncated (free surface),
        // the symmetric form elsewhere.
        const bool truncated = ps.free_surface[us(i)] != 0;
        const Real rho_difference = parameters_.gradient_rho_0 ? parameters_.rho_0 : rho_i;
        const PG form =
            gradient == PG::hybrid ? (truncated ? PG::corrected : PG::symmetric) : gradient;
        Vec<Dim> grad_p = Vec<Dim>::Zero(); // grad(p)_i / rho_i
        Mat<Dim> moment = Mat<Dim>::Zero(); // B_i = sum_j V_j grad_w_ij (x_j - x_i)^T
        for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
             ++a)
        {
            const auto j = us(fluid_neighbors_.indices[us(a)]);
            // Contact line: a wall particle with p = 0 given (dry or free-surface marker) is no
            // image of fluid; in a truncated support it would tilt B (docs/theory.md).
            if (skip_known_walls && form == PG::corrected && static_cast<Index>(j) >= nf &&
                wall_known_[j - us(nf)])
                continue;
            const Vec<Dim> r_ij = x_i - ps.position[j];
            const Vec<Dim> g = kernel_.gradient(r_ij, r_ij.norm());
            if (form == PG::symmetric)
                grad_p += sph::pressure_gradient_symmetric<Dim>(ps.mass[j], p_i, rho_i,
                                                                ps.pressure[j], ps.density[j], g);
            else
            {
                const Real v_j = ps.mass[j] / ps.density[j];
                grad_p += sph::pressure_gradient_difference<Dim>(v_j, p_i, rho_difference,
                                                                 ps.pressure[j], g);
                if (form == PG::corrected)
                    moment -= v_j * g * r_ij.transpose();
            }
        }
        if (form == PG::corrected)
        {
            // Kernel-gradient correction (Bonet & Lok 1999): grad f = B^-1 sum V_j (f_j - f_i)
            // grad W, exact for linear fields also where the support is truncated (free
            // surface). Particles with a degenerate support (|det B| small) keep B = I.
            const Real det = moment.determinant();
            if (std::abs(det) > parameters_.min_correction_determinant)
                grad_p = sph::corrected_gradient<Dim>(moment, grad_p);
            else
                grad_p *= gradient_scale_;
        }
        else
            grad_p *= gradient_scale_;
        // Projection: u^{n+1} = u* - dt grad(p^{n+1}) / rho.
        ps.velocity[us(i)] = ps.velocity_star[us(i)] - dt * grad_p;
    }
    // Pressure force of the fluid on each wall particle: the symmetric pair term (Newton's third
    // law), in a fixed order for reproducibility. It is the discrete surface integral
    // sum_i sum_w V_i V_w (p_i + p_w) grad_w_iw with the lattice volumes V = dp^D, for which
    // gradient_scale_ was computed (exact for uniform and linear p on the lattice); the masses
    // m = rho_0 dp^D / lattice_sum give V = m / rho = dp^D / lattice_sum instead, hence the
    // factor lattice_sum^2 (1.021 for Wendland C2 at h/dp = 1.3 in 2D: without it the still tank's
    // wall force came out 2.1 % low, row by row).
    // With the surface method, bodies with surface elements get their pressure force from
    // add_surface_pressure_loads instead: the pair sum is exact only on the lattice and drifts
    // with the particle disorder in proportion to the absolute pressure (docs/theory.md).
    const bool surface = parameters_.surface_force;
    const Real force_scale = gradient_scale_;
    for_each_fluid_wall_pair(
        ps,
        [&](Index i, Index j, const Vec<Dim>&, const Vec<Dim>& g)
        {
            if (surface && !bodies_[us(ps.wall_group[us(j - nf)])].surface.empty())
                return;
            wall_pressure_force[us(j - nf)] +=
                force_scale * ps.mass[us(i)] *
                sph::pressure_gradient_symmetric<Dim>(ps.mass[us(j)], ps.pressure[us(i)],
                                                      ps.density[us(i)], ps.pressure[us(j)],
                                                      ps.density[us(j)], g);
        });
    for (Index k = 0; k < ps.n_wall; ++k)
    {
        const auto b = us(ps.wall_group[us(k)]);
        loads_[b].pressure_force += wall_pressure_force[us(k)];
        loads_[b].pressure_moment_y += bodies::moment_about_y<Dim>(
            ps.position[us(nf + k)] - bodies_[b].moment_point, wall_pressure_force[us(k)]);
    }
    if (surface)
        add_surface_pressure_loads(ps, dt);
}

template <int Dim>
std::optional<Real> IsphScheme<Dim>::surface_pressure(const particles::ParticleSet<Dim>& ps,
                                                      const neighbors::CellGrid<Dim>& grid,
                                                      const Vec<Dim>& x_e, const Vec<Dim>& n_e,
                                                      const bodies::WallBody<Dim>& body, Real dt,
                                                      SurfaceScratch& scratch) const
{
    // p(x_e): the marker interpolation at the probe x_v = x_e + (dp/2) n_e (where a first-layer
    // wall particle's marker lies), carried to x_e by the Neumann condition of the wall rows.
    const Index nf = ps.n_fluid;
    const Vec<Dim> x_v = x_e + 0.5 * parameters_.dp * n_e;
    auto& nb = scratch.nb;
    auto& x_nb = scratch.x_nb;
    auto& psi = scratch.psi;
    auto& s = scratch.s;
    nb.clear();
    x_nb.clear();
    psi.clear();
    MarkerSupport support;
    grid.for_each_near(x_v, kernel_.support(),
                       [&](Index j, const Vec<Dim>&, Real r)
                       {
                           const Real w_ij = kernel_.value(r);
                           const Real w = ps.mass[us(j)] / ps.density[us(j)] * w_ij;
                           support.density += ps.mass[us(j)] * w_ij;
                           support.moment += w * (ps.position[us(j)] - x_v);
                           if (j >= nf)
                           {
                               support.sum_wall += w;
                               return;
                           }
                           nb.push_back(j);
                           x_nb.push_back(ps.position[us(j)]);
                           psi.push_back(w);
                           support.sum_fluid += w;
                       });
    if (support.sum_fluid < parameters_.marker_min_support)
        return std::nullopt; // dry
    // The probe's u* (velocity weights without the air point, as for markers).
    Vec<Dim> u_star = Vec<Dim>::Zero();
    if (parameters_.wall_flux_neumann)
    {
        s.resize(nb.size());
        interpolation_weights(x_v, std::span<const Vec<Dim>>(x_nb.data(), nb.size()),
                              std::span<const Real>(psi.data(), nb.size()), support.sum_fluid,
                              std::span<Real>(s.data(), nb.size()));
        for (std::size_t j = 0; j < nb.size(); ++j)
            u_star += s[j] * ps.velocity_star[us(nb[j])];
    }
    if (!pressure_weights(x_v, support, x_nb, psi, s))
        return Real(0); // on the free surface: p = 0
    Real p = 0;
    for (std::size_t j = 0; j < nb.size(); ++j)
        p += s[j] * ps.pressure[us(nb[j])];
    p += wall_pressure_change(u_star, body, x_e, x_v, dt);
    return parameters_.clamp_negative_pressure ? std::max<Real>(p, 0.0) : p;
}

template <int Dim>
void IsphScheme<Dim>::add_surface_pressure_loads(const particles::ParticleSet<Dim>& ps, Real dt)
{
    // F_p = -sum_e p(x_e) n_e A_e over the body's exact surface (midpoint rule per element,
    // exact for a linear p on flat faces), independent of how the particles are arranged.
    for (std::size_t b = 0; b < bodies_.size(); ++b)
    {
        const auto& body = bodies_[b];
        const auto& elements = body.surface;
        if (body.removed || elements.empty())
            continue;
        const auto n_elements = static_cast<Index>(elements.size());
        std::vector<Real> element_pressure(elements.size(), 0.0);
#pragma omp parallel
        {
            SurfaceScratch scratch;
#pragma omp for schedule(dynamic, 16)
            for (Index e = 0; e < n_elements; ++e)
            {
                const auto& element = elements[us(e)];
                element_pressure[us(e)] =
                    surface_pressure(ps, grid_, element.point, element.normal, body, dt, scratch)
                        .value_or(0.0);
            }
        }
        // Summed in element order (reproducible for any thread count).
        for (std::size_t e = 0; e < elements.size(); ++e)
        {
            const Vec<Dim> f = -element_pressure[e] * elements[e].area * elements[e].normal;
            loads_[b].pressure_force += f;
            loads_[b].pressure_moment_y +=
                bodies::moment_about_y<Dim>(elements[e].point - body.moment_point, f);
        }
    }
}

template <int Dim> void IsphScheme<Dim>::collide_particles(particles::ParticleSet<Dim>& ps, Real dt)
{
    PhaseTimer timer(seconds_[corrector]);
    collision_count_ = 0;
    if (!(parameters_.collision_distance > 0))
        return;
    // docs/theory.md, "Particle collision": for every pair closer than r_c that approaches,
    // (u_i - u_j) . e_ij < 0 with e_ij = (x_i - x_j) / r_ij, particle i gets
    // du_i = -m_j / (m_i + m_j) ((u_i - u_j) . e_ij) e_ij (a wall particle: mass infinite, u_j its
    // body's velocity). Every particle sums its own pairs from the same velocities (Jacobi), so
    // m_i du_i = -m_j du_j pair by pair (momentum conserved) and the result does not depend on
    // the thread count.
    const Index nf = ps.n_fluid;
    const Real rc = parameters_.collision_distance * parameters_.dp;
    collision_du_.assign(us(nf), Vec<Dim>::Zero());
    Index pairs = 0, wall_pairs = 0;
#pragma omp parallel for schedule(static) reduction(+ : pairs, wall_pairs)
    for (Index i = 0; i < nf; ++i)
    {
        const Vec<Dim>& x_i = ps.position[us(i)];
        const Vec<Dim>& u_i = ps.velocity[us(i)];
        Vec<Dim> du = Vec<Dim>::Zero();
        for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
             ++a)
        {
            const auto j = us(fluid_neighbors_.indices[us(a)]);
            const Vec<Dim> r_ij = x_i - ps.position[j];
            const Real r2 = r_ij.squaredNorm();
            if (!(r2 < rc * rc) || r2 == 0)
                continue;
            const Vec<Dim> e = r_ij / std::sqrt(r2);
            const bool wall = static_cast<Index>(j) >= nf;
            const Vec<Dim>& u_j =
                wall ? bodies_[us(ps.wall_group[j - us(nf)])].velocity : ps.velocity[j];
            const Real approach = (u_i - u_j).dot(e);
            if (approach >= 0)
                continue;
            const Real share = wall ? 1 : ps.mass[j] / (ps.mass[us(i)] + ps.mass[j]);
            du -= share * approach * e;
            ++pairs;
            wall_pairs += wall ? 1 : 0;
        }
        collision_du_[us(i)] = du;
    }
    collision_count_ = pairs;
    if (pairs == 0)
        return;
    Real energy = 0;
#pragma omp parallel for schedule(static) reduction(+ : energy)
    for (Index i = 0; i < nf; ++i)
    {
        const Vec<Dim> before = ps.velocity[us(i)];
        ps.velocity[us(i)] += collision_du_[us(i)];
        energy += 0.5 * ps.mass[us(i)] * (ps.velocity[us(i)].squaredNorm() - before.squaredNorm());
    }
    correction_energy_ += energy;
    if (wall_pairs == 0)
        return;
    // The walls' share: the impulse -m_i du_i of each fluid-wall collision, as a force over dt,
    // the collision part of the body load; summed serially in pair order.
    for_each_fluid_wall_pair(
        ps,
        [&](Index i, Index j, const Vec<Dim>& r_ij, const Vec<Dim>&)
        {
            const Real r2 = r_ij.squaredNorm();
            if (!(r2 < rc * rc) || r2 == 0)
                return;
            const Vec<Dim> e = r_ij / std::sqrt(r2);
            const auto b = us(ps.wall_group[us(j - nf)]);
            // The approach uses the velocity before this step's correction.
            const Vec<Dim> u_before = ps.velocity[us(i)] - collision_du_[us(i)];
            const Real approach = (u_before - bodies_[b].velocity).dot(e);
            if (approach >= 0)
                return;
            const Vec<Dim> force = ps.mass[us(i)] * approach * e / dt; // = -m_i du_i / dt
            loads_[b].collision_force += force;
            loads_[b].collision_moment_y +=
                bodies::moment_about_y<Dim>(ps.position[us(j)] - bodies_[b].moment_point, force);
        });
}

template <int Dim> void IsphScheme<Dim>::move_particles(particles::ParticleSet<Dim>& ps, Real dt)
{
    PhaseTimer timer(seconds_[corrector]);
    const Index nf = ps.n_fluid;
    const Real min_gap = parameters_.wall_min_distance * parameters_.dp;
    const bool guard = min_gap > 0;
    Index corrected = 0;
    Real energy = 0;
    // Each guard correction that removes velocity, (particle, wall particle, du), in a list per
    // thread: a static schedule gives every thread one ascending block of particles in thread
    // order, so the lists joined in thread order are in particle order whatever the thread
    // count (memory only for the few corrected particles, none per particle).
    guard_exchanges_.resize(us(omp_get_max_threads()));
    for (auto& exchanges : guard_exchanges_) // also those of threads this team may lack
        exchanges.clear();
#pragma omp parallel reduction(+ : corrected, energy)
    {
        auto& exchanges = guard_exchanges_[us(omp_get_thread_num())];
#pragma omp for schedule(static)
        for (Index i = 0; i < nf; ++i)
        {
            Vec<Dim>& x = ps.position[us(i)];
            const Vec<Dim> x_moved_from = x;
            x += dt * ps.velocity[us(i)];
            if (!guard)
                continue;
            // Wall guard (docs/theory.md): the pressure keeps fluid off the walls, except where
            // particles carry no pressure (thin jets, spray), which nothing would stop.
            // A particle may not move closer than min_gap to the surface of its nearest wall
            // particle, nor, if it already was closer, any closer than it was; if it would, it is
            // held at that gap and loses its velocity into the wall (relative to the wall). It is
            // never pushed away: a particle that starts within min_gap (a lattice cut by a slanted
            // or off-lattice face) stays where the set-up put it.
            Index nearest_of_body[8];
            const int bodies_near = nearest_wall_particle_per_body(
                ps, fluid_neighbors_, i, x, parameters_.dp, nearest_of_body, 8);
            for (int w = 0; w < bodies_near; ++w)
            {
                const Index nearest = nearest_of_body[w];
                const Vec<Dim> x_before = x_moved_from;
                const auto k = us(nearest);
                Vec<Dim> n = ps.wall_normal[k];
                Real gap = gap_to_wall_surface(ps, k, x);
                Real gap_before = gap_to_wall_surface(ps, k, x_before);
                // An obstacle's exact shape where known: a wall particle carries one face's plane,
                // and at a convex corner or edge (the girder's deck edges, the ends of a 3D girder)
                // no wall particle may carry the face a fluid particle is really next to.
                if (const auto* shape = bodies_[us(ps.wall_group[k])].obstacle_shape)
                {
                    const auto s = shape->closest(x);
                    const Vec<Dim> away = x - s.point;
                    const Real len = away.norm();
                    if (len > 1e-9 * parameters_.dp)
                    {
                        gap = s.signed_distance;
                        n = (s.signed_distance >= 0 ? 1.0 : -1.0) * away / len;
                        gap_before = shape->closest(x_before).signed_distance;
                    }
                }
                const Real floor = gap_before < 0 ? min_gap : std::min(min_gap, gap_before);
                if (gap < floor)
                {
                    const Vec<Dim> u_before = ps.velocity[us(i)];
                    x += (floor - gap) * n;
                    const Vec<Dim>& u_wall = bodies_[us(ps.wall_group[k])].velocity;
                    const Real un = (ps.velocity[us(i)] - u_wall).dot(n);
                    if (un < 0)
                    {
                        ps.velocity[us(i)] -= un * n;
                        exchanges.push_back({i, nearest, -un * n});
                    }
                    ++corrected;
                    // Its energy: the velocity removed, and the height the push back changed.
                    energy += 0.5 * ps.mass[us(i)] *
                                  (ps.velocity[us(i)].squaredNorm() - u_before.squaredNorm()) -
                              ps.mass[us(i)] * parameters_.gravity.dot((floor - gap) * n);
                }
            }
        }
    }
    wall_guard_count_ = corrected;
    correction_energy_ += energy;
    // The guard's momentum exchange with the wall: -m_i du_i / dt on the body of the wall the
    // particle was held off (only the velocity change; moving the particle exchanges no
    // momentum). Moments about the wall particle's position, as for the collision part.
    for (const auto& exchanges : guard_exchanges_)
        for (const auto& e : exchanges)
        {
            const auto b = us(ps.wall_group[us(e.wall)]);
            const Vec<Dim> force = -ps.mass[us(e.fluid)] * e.du / dt;
            loads_[b].guard_force += force;
            loads_[b].guard_moment_y += bodies::moment_about_y<Dim>(
                ps.position[us(nf + e.wall)] - bodies_[b].moment_point, force);
        }
    // Walls translate rigidly with their body's velocity (fixed walls: zero).
    for (Index k = 0; k < ps.n_wall; ++k)
    {
        const auto& body = bodies_[us(ps.wall_group[us(k)])];
        if (body.velocity.squaredNorm() > 0)
        {
            ps.position[us(ps.n_fluid + k)] += dt * body.velocity;
            ps.marker[us(k)] += dt * body.velocity;
        }
    }
}

template <int Dim> void IsphScheme<Dim>::shift_particles(particles::ParticleSet<Dim>& ps, Real dt)
{
    max_shift_ = 0;
    if (!parameters_.shifting)
        return;
    PhaseTimer timer(seconds_[corrector]);
    const Index nf = ps.n_fluid;
    const Real h = parameters_.h, support = kernel_.support();
    const Real w_dp = kernel_.value(parameters_.dp);
    const Real cap = parameters_.shifting_max * parameters_.dp;
    const Real min_gap = parameters_.wall_min_distance * parameters_.dp;
    // Pass 1 (positions and velocities unchanged): the shift and the Taylor-corrected velocity
    // of every particle, each from its own neighbours in list order (thread-count independent).
    std::vector<Vec<Dim>> shift(us(nf), Vec<Dim>::Zero()), velocity(us(nf));
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < nf; ++i)
    {
        const Vec<Dim>& x_i = ps.position[us(i)];
        const Vec<Dim>& u_i = ps.velocity[us(i)];
        velocity[us(i)] = u_i;
        bool near_surface = ps.free_surface[us(i)] != 0;
        Vec<Dim> grad_c = Vec<Dim>::Zero(), normal = Vec<Dim>::Zero();
        for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
             ++a)
        {
            const auto j = us(fluid_neighbors_.indices[us(a)]);
            const Vec<Dim> r_ij = x_i - ps.position[j];
            const Real r = r_ij.norm();
            if (r >= support)
                continue; // the list is from the start of the step
            if (static_cast<Index>(j) < nf && ps.free_surface[j])
                near_surface = true;
            const Vec<Dim> g = kernel_.gradient(r_ij, r);
            const Real v_j = ps.mass[j] / ps.density[j];
            grad_c += sph::shifting_gradient_term<Dim>(v_j, kernel_.value(r), w_dp, g);
            normal -= v_j * g; // -grad C without the anti-pairing term: outward at a surface
        }
        const Real diffusion = parameters_.shifting_coefficient * h * u_i.norm() * dt;
        const Vec<Dim> dr = sph::shifting_vector<Dim>(gradient_scale_ * grad_c, diffusion,
                                                      near_surface, normal, cap);
        shift[us(i)] = dr;
        if (dr.squaredNorm() == 0)
            continue;
        // u(x + dr) = u + (dr . grad) u, grad u from the lattice-normalised difference form
        // (walls carry their marker-derived velocity).
        Vec<Dim> du = Vec<Dim>::Zero();
        for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
             ++a)
        {
            const auto j = us(fluid_neighbors_.indices[us(a)]);
            const Vec<Dim> r_ij = x_i - ps.position[j];
            const Real r = r_ij.norm();
            if (r >= support)
                continue;
            const Vec<Dim> g = kernel_.gradient(r_ij, r);
            du += (ps.mass[j] / ps.density[j] * g.dot(dr)) * (ps.velocity[j] - u_i);
        }
        velocity[us(i)] = u_i + gradient_scale_ * du;
    }
    // Pass 2: apply. A shift that would bring a particle within the wall guard's distance of
    // its nearest wall surface is dropped (the shift must not do what the guard undoes).
    Real largest = 0;
    for (Index i = 0; i < nf; ++i)
    {
        const Vec<Dim>& dr = shift[us(i)];
        if (dr.squaredNorm() == 0)
            continue;
        const Vec<Dim> x = ps.position[us(i)] + dr;
        const Index nearest = nearest_wall_particle(ps, fluid_neighbors_, i, x, parameters_.dp);
        if (nearest >= 0)
        {
            if (gap_to_wall_surface(ps, us(nearest), x) < min_gap)
                continue;
        }
        correction_energy_ +=
            0.5 * ps.mass[us(i)] *
                (velocity[us(i)].squaredNorm() - ps.velocity[us(i)].squaredNorm()) -
            ps.mass[us(i)] * parameters_.gravity.dot(dr);
        ps.position[us(i)] = x;
        ps.velocity[us(i)] = velocity[us(i)];
        largest = std::max(largest, dr.norm());
    }
    max_shift_ = largest;
}

template <int Dim> Index IsphScheme<Dim>::remove_escaped(particles::ParticleSet<Dim>& ps)
{
    std::vector<std::uint8_t> keep(us(ps.n_fluid), 1);
    Index removed = 0;
    for (Index i = 0; i < ps.n_fluid; ++i)
        if (!grid_.contains(ps.position[us(i)]))
        {
            keep[us(i)] = 0;
            ++removed;
        }
    if (removed > 0)
        ps.compact_fluid(keep);
    return removed;
}

template <int Dim>
StepReport<Dim> IsphScheme<Dim>::step(particles::ParticleSet<Dim>& ps, Real t, Real dt)
{
    StepReport<Dim> report;
    correction_energy_ = 0;
    remove_walls_due(ps, t);
    update_neighbors(ps);
    compute_density(ps);
    detect_free_surface(ps);
    interpolate_markers(ps, false);
    predict_velocity(ps, dt);
    interpolate_markers(ps, true);
    assemble_ppe(ps, dt);
    report.solver = solve_ppe(ps);
    report.ppe_unknowns = ppe_matrix().rows();
    report.unanchored_particles = unanchored_count_;
    if (!report.solver.converged)
    {
        // A residual stalled within a decade of the tolerance is round-off, not divergence: at
        // fine spacings the fluid rows' terms (~p / dp^2) dwarf the right-hand side of a flow
        // near rest (docs/benchmarks.md, 2D dam break at dp = 0.0025 m).
        const bool near = report.solver.final_residual < 10 * parameters_.solver.tolerance;
        throw RunAborted(
            "ppe_not_converged",
            fmt::format("the pressure Poisson equation did not converge at t = {:.6g} s ({}: "
                        "relative residual {:.3e} after {} iterations, tolerance {:.1e}); {}",
                        t, report.solver.reason, report.solver.final_residual,
                        report.solver.iterations, parameters_.solver.tolerance,
                        near ? "the residual stalled just above the tolerance: likely the "
                               "round-off floor of this resolution; raise ppe.tolerance (e.g. "
                               "to 1e-7)"
                             : "likely cause: dt too large for the particle spacing, or a "
                               "disordered particle distribution"));
    }
    correct_velocity(ps, dt);
    collide_particles(ps, dt);
    report.collisions = collision_count_;
    move_particles(ps, dt);
    report.wall_guard_corrections = wall_guard_count_;
    shift_particles(ps, dt);
    report.max_shift = max_shift_;
    report.correction_energy = correction_energy_;
    report.removed_particles = remove_escaped(ps);
    for (Index i = 0; i < ps.n_fluid; ++i)
        report.free_surface_count += ps.free_surface[us(i)];
    Real vmax2 = 0;
    for (Index i = 0; i < ps.n_fluid; ++i)
        vmax2 = std::max(vmax2, ps.velocity[us(i)].squaredNorm());
    report.max_speed = std::sqrt(vmax2);
    report.loads = loads_;
    return report;
}

template class IsphScheme<2>;
template class IsphScheme<3>;
template Real lattice_kernel_sum<2>(const sph::Kernel<2>&, Real);
template Real lattice_kernel_sum<3>(const sph::Kernel<3>&, Real);

} // namespace isph::scheme
