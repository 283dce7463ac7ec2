// scheme: IsphScheme's constructor (mass and lattice normalisation), step() as the algorithm's
// table of contents, and the state at the start of a step: neighbours, summation density and free
// surface. The other parts of the step live in the files of their concern (README.md).
#include "isph/scheme/isph_scheme.hpp"

#include "isph/boundary/marker_interpolation.hpp"
#include "isph/core/error.hpp"
#include "isph/scheme/scheme_detail.hpp"
#include "isph/sph/lattice_sum.hpp"
#include "isph/sph/operators.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

namespace isph::scheme
{

namespace
{

/// Stops the run where the PPE solve did not converge (RunAborted "ppe_not_converged"), naming
/// the likely cause.
void require_converged(const linsolve::SolverReport& solver, Real t, Real tolerance)
{
    if (solver.converged)
        return;
    // A residual stalled within a decade of the tolerance is round-off, not divergence: at
    // fine spacings the fluid rows' terms (~p / dp^2) dwarf the right-hand side of a flow
    // near rest (docs/benchmarks.md, 2D dam break at dp = 0.0025 m).
    const bool near = solver.final_residual < 10 * tolerance;
    throw RunAborted(
        "ppe_not_converged",
        fmt::format("the pressure Poisson equation did not converge at t = {:.6g} s ({}: "
                    "relative residual {:.3e} after {} iterations, tolerance {:.1e}); {}",
                    t, solver.reason, solver.final_residual, solver.iterations, tolerance,
                    near ? "the residual stalled just above the tolerance: likely the "
                           "round-off floor of this resolution; raise ppe.tolerance (e.g. "
                           "to 1e-7)"
                         : "likely cause: dt too large for the particle spacing, or a "
                           "disordered particle distribution"));
}

} // namespace

template <int Dim> Real lattice_kernel_sum(const sph::Kernel<Dim>& kernel, Real dp)
{
    Real sum = 0;
    const Real vol = std::pow(dp, Dim);
    sph::for_each_lattice_offset<Dim>(static_cast<int>(std::ceil(kernel.support() / dp)) + 1,
                                      [&](const std::array<int, 3>& o)
                                      {
                                          const auto [a, b, c] = o;
                                          const Real r2 = dp * dp * (a * a + b * b + c * c);
                                          sum += vol * kernel.value(std::sqrt(r2));
                                      });
    return sum;
}

template <int Dim>
IsphScheme<Dim>::IsphScheme(const SchemeParameters<Dim>& parameters, bodies::BodySet<Dim> bodies)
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
        Real m1 = 0, m2 = 0;
        sph::for_each_lattice_offset<Dim>(
            static_cast<int>(std::ceil(kernel_.support() / dp)) + 1,
            [&](const std::array<int, 3>& o)
            {
                const auto [a, b, c] = o;
                if (a == 0 && b == 0 && c == 0)
                    return;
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
            });
        gradient_scale_ = 1.0 / m1;
        laplacian_scale_ = 2.0 * Dim / m2;
    }
    lattice_moment_det_ = boundary::lattice_moment_determinant<Dim>(
        [&](Real r) { return kernel_.value(r); }, kernel_.support(), parameters_.dp, parameters_.h);
    grid_ =
        neighbors::CellGrid<Dim>(parameters_.domain_lo, parameters_.domain_hi, kernel_.support());
    loads_.resize(bodies_.size());
    pressure_solver_ = linsolve::make_pressure_solver(
        parameters_.solver, parameters_.amg_reuse_steps, parameters_.amg_reuse_slack);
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
    detail::PhaseTimer timer(seconds_[neighbor_search]);
    marker_weights_velocity_ = false; // the lists and the order change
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
    detail::PhaseTimer timer(seconds_[density_free_surface]);
    const Real w0 = kernel_.value(0.0);
    // The position divergence of the free-surface test is summed in the same pass over the
    // pairs: -sum_j V r_ij . grad W_ij = -V sum_j r dW/dr, with V the lattice volume of
    // gradient_scale_ (detect_free_surface).
    const bool divergence = parameters_.free_surface_divergence > 0;
    const Real volume = mass_ / parameters_.rho_0;
    position_divergence_.resize(divergence ? us(ps.n_fluid) : 0);
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < ps.n_fluid; ++i)
    {
        // Summation density over fluid and wall neighbours (walls fill the support).
        Real rho = ps.mass[us(i)] * w0, div_r = 0;
        for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
             ++a)
        {
            const auto j = us(fluid_neighbors_.indices[us(a)]);
            const Real r = (ps.position[us(i)] - ps.position[j]).norm();
            rho += ps.mass[j] * kernel_.value(r);
            if (divergence)
                div_r -= r * kernel_.derivative(r);
        }
        ps.density[us(i)] = rho;
        if (divergence)
            position_divergence_[us(i)] = gradient_scale_ * volume * div_r;
    }
    for (Index i = ps.n_fluid; i < ps.size(); ++i)
        ps.density[us(i)] = parameters_.rho_0;
    // V_j = m_j / rho_j, once per step: every pair loop after this reads it instead of
    // dividing per pair (a division is a large share of a pair's cost).
    volume_.resize(us(ps.size()));
#pragma omp parallel for schedule(static) if (ps.size() >= parallel_min_work())
    for (Index i = 0; i < ps.size(); ++i)
        volume_[us(i)] = ps.mass[us(i)] / ps.density[us(i)];
}

template <int Dim> void IsphScheme<Dim>::detect_free_surface(particles::ParticleSet<Dim>& ps)
{
    detail::PhaseTimer timer(seconds_[density_free_surface]);
    // Density criterion (docs/theory.md): rho_i / rho_0 < threshold -> free surface; and the
    // position divergence (compute_density), which also sees a support that is sparse or
    // one-sided but dense enough by the summation (a splash particle among splash particles).
    const Real limit = parameters_.free_surface_threshold * parameters_.rho_0;
    const Real divergence_limit = parameters_.free_surface_divergence * Dim;
    const bool divergence = divergence_limit > 0;
    if (divergence && position_divergence_.size() != us(ps.n_fluid))
        throw Error("detect_free_surface needs compute_density of the same particles first");
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < ps.n_fluid; ++i)
    {
        const bool surface = ps.density[us(i)] < limit ||
                             (divergence && position_divergence_[us(i)] < divergence_limit);
        ps.free_surface[us(i)] = surface ? 1 : 0;
    }
    position_divergence_ = std::vector<Real>(); // used up: not part of the memory peak
}

template <int Dim>
StepReport<Dim> IsphScheme<Dim>::step(particles::ParticleSet<Dim>& ps, Real t, Real dt)
{
    // The projection step of Asai et al. 2012 over the virtual-marker walls; the numbers are the
    // steps of docs/theory.md, "One time step".
    correction_energy_ = 0;
    remove_walls_due(ps, t);    // gates opened at t
    set_body_kinematics(t, dt); // prescribed bodies' velocity over the step
    // The state at t^n: neighbours, summation density, free surface, walls from the markers.
    update_neighbors(ps);           // 1
    compute_density(ps);            // 2
    detect_free_surface(ps);        // 3
    interpolate_markers(ps, false); // 4
    // Predict: u* = u^n + dt (nu lap(u) + g).
    predict_velocity(ps, dt); // 5
    // Pressure: the markers from u*, the stabilised PPE and its solve.
    interpolate_markers(ps, true); // 6
    assemble_ppe(ps, dt);          // 7
    const linsolve::SolverReport solver = solve_ppe(ps);
    require_converged(solver, t, parameters_.solver.tolerance);
    // Correct: u^{n+1} = u* - dt grad(p^{n+1}) / rho; the collision of close pairs (optional).
    correct_velocity(ps, dt);  // 8
    collide_particles(ps, dt); // 10
    // Move: the bodies to t^{n+1} (prescribed by their law, free under this step's load), then
    // x^{n+1} = x^n + dt u^{n+1} with the wall guard against them; shifting (optional);
    // particles that left the domain removed.
    update_bodies(ps, t, dt); // 9
    move_particles(ps, dt);   // 9
    shift_particles(ps, dt);  // 10
    const Index removed = remove_escaped(ps);
    return step_report(ps, solver, removed);
}

template <int Dim>
StepReport<Dim> IsphScheme<Dim>::step_report(const particles::ParticleSet<Dim>& ps,
                                             const linsolve::SolverReport& solver,
                                             Index removed) const
{
    StepReport<Dim> report;
    report.solver = solver;
    report.ppe_unknowns = ppe_matrix().rows();
    report.ppe_nonzeros = ppe_matrix().nonzeros();
    report.fluid_particles = ps.n_fluid;
    report.wall_particles = ps.n_wall;
    report.fluid_neighbor_entries = static_cast<Index>(fluid_neighbors_.indices.size());
    report.marker_neighbor_entries = static_cast<Index>(marker_neighbors_.indices.size());
    report.unanchored_particles = unanchored_count_;
    report.collisions = collision_count_;
    report.wall_guard_corrections = wall_guard_count_;
    report.max_shift = max_shift_;
    report.correction_energy = correction_energy_;
    report.removed_particles = removed;
    for (Index i = 0; i < ps.n_fluid; ++i)
        report.free_surface_count += ps.free_surface[us(i)];
    Real vmax2 = 0;
    for (Index i = 0; i < ps.n_fluid; ++i)
        vmax2 = std::max(vmax2, ps.velocity[us(i)].squaredNorm());
    report.max_speed = std::sqrt(vmax2);
    report.loads = loads_;
    return report;
}

template IsphScheme<2>::IsphScheme(const SchemeParameters<2>&, bodies::BodySet<2>);
template StepReport<2> IsphScheme<2>::step(particles::ParticleSet<2>&, Real, Real);
template StepReport<2> IsphScheme<2>::step_report(const particles::ParticleSet<2>&,
                                                  const linsolve::SolverReport&, Index) const;
template void IsphScheme<2>::remove_walls_due(particles::ParticleSet<2>&, Real);
template void IsphScheme<2>::update_neighbors(particles::ParticleSet<2>&);
template void IsphScheme<2>::collect_fluid_wall_pairs(Index);
template void IsphScheme<2>::compute_density(particles::ParticleSet<2>&);
template void IsphScheme<2>::detect_free_surface(particles::ParticleSet<2>&);
template Real lattice_kernel_sum<2>(const sph::Kernel<2>&, Real);
template IsphScheme<3>::IsphScheme(const SchemeParameters<3>&, bodies::BodySet<3>);
template StepReport<3> IsphScheme<3>::step(particles::ParticleSet<3>&, Real, Real);
template StepReport<3> IsphScheme<3>::step_report(const particles::ParticleSet<3>&,
                                                  const linsolve::SolverReport&, Index) const;
template void IsphScheme<3>::remove_walls_due(particles::ParticleSet<3>&, Real);
template void IsphScheme<3>::update_neighbors(particles::ParticleSet<3>&);
template void IsphScheme<3>::collect_fluid_wall_pairs(Index);
template void IsphScheme<3>::compute_density(particles::ParticleSet<3>&);
template void IsphScheme<3>::detect_free_surface(particles::ParticleSet<3>&);
template Real lattice_kernel_sum<3>(const sph::Kernel<3>&, Real);

} // namespace isph::scheme
