// scheme: the pressure Poisson equation of the projection (Asai et al. 2012): its unknowns, the
// fluid rows with the blended source, the physical free-surface rows and the wall rows through
// the virtual markers (docs/theory.md).
#include "isph/scheme/isph_scheme.hpp"

#include "isph/core/error.hpp"
#include "isph/scheme/anchoring.hpp"
#include "isph/scheme/scheme_detail.hpp"
#include "isph/sph/operators.hpp"

#include <cmath>
#include <fmt/format.h>
#include <limits>

namespace isph::scheme
{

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
    detail::PhaseTimer timer(seconds_[ppe_assembly]);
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
void IsphScheme<Dim>::mark_surface_rows(const particles::ParticleSet<Dim>& ps,
                                        std::vector<std::uint8_t>& surface_row)
{
    // Free-surface particles with a physical-surface row (docs/theory.md, "Free surface"): p = 0
    // lies d = free_surface_offset * dp outside the particle along its outward normal n, so
    // p_i + d n . grad(p)_i = 0 with the corrected gradient grad(p)_i = B_i^-1 sum_j V_j (p_j -
    // p_i) grad_w_ij over the same neighbours as the corrector's (known walls left out). Where
    // B is degenerate (a lone droplet) the row falls back to the Dirichlet p_i = 0.
    if (!parameters_.physical_free_surface)
        return;
    const Index nf = ps.n_fluid;
    const bool skip_known_walls = parameters_.wall_free_surface;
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
            const Real v_j = volume_[j];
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

template <int Dim>
Index IsphScheme<Dim>::number_unknowns(const particles::ParticleSet<Dim>& ps,
                                       const std::vector<std::uint8_t>& surface_row)
{
    // Unknowns: fluid particles not on the free surface or with a physical-surface row, wall
    // particles with a wet marker; fluid first, each block in memory order.
    const Index nf = ps.n_fluid, n = ps.size();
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
    return m;
}

template <int Dim>
template <class Matrix>
void IsphScheme<Dim>::size_rows(Matrix& matrix, const particles::ParticleSet<Dim>& ps,
                                const std::vector<std::uint8_t>& surface_row, Index m)
{
    const Index nf = ps.n_fluid, n = ps.size();
    // Row sizes (diagonal + unknown neighbours), rows in unknown order; then the storage.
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
}

template <int Dim>
template <class Matrix>
void IsphScheme<Dim>::fill_surface_row(Matrix& matrix, const particles::ParticleSet<Dim>& ps,
                                       Index i, Index row)
{
    const Index nf = ps.n_fluid;
    const bool skip_known_walls = parameters_.wall_free_surface;
    const Index diag_pos = matrix.offsets[us(row)];
    Index pos = diag_pos + 1;
    // Physical-surface row: p_i (1 - sum_j c_j) + sum_j c_j p_j = 0,
    // c_j = d V_j (B_i^-T n_i) . grad_w_ij. Known walls carry p = 0 and stay out of the
    // gradient, as in the corrector.
    const Real d = parameters_.free_surface_offset * parameters_.dp;
    const Vec<Dim>& bn = surface_row_normal_[us(i)];
    Real diag = 1;
    for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1]; ++a)
    {
        const auto j = us(fluid_neighbors_.indices[us(a)]);
        const bool known_wall = static_cast<Index>(j) >= nf && wall_known_[j - us(nf)] != 0;
        if (skip_known_walls && known_wall)
            continue;
        const Vec<Dim> r_ij = ps.position[us(i)] - ps.position[j];
        const Vec<Dim> g = kernel_.gradient(r_ij, r_ij.norm());
        const auto c = static_cast<typename Matrix::value_type>(d * volume_[j] * bn.dot(g));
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

template <int Dim>
template <class Matrix>
void IsphScheme<Dim>::fill_fluid_row(Matrix& matrix, const particles::ParticleSet<Dim>& ps, Index i,
                                     Index row, Real dt)
{
    const Index nf = ps.n_fluid;
    const Real rho_0 = parameters_.rho_0;
    const bool flux_neumann = parameters_.wall_flux_neumann;
    const bool consistent = parameters_.consistent_laplacian;
    const Index diag_pos = matrix.offsets[us(row)];
    Index pos = diag_pos + 1;
    // Fluid row: -lap(p)_i = -source_i (sign flipped for a positive diagonal).
    const Vec<Dim>& x_i = ps.position[us(i)];
    Real diag = 0, div_u = 0;
    // Consistent Laplacian (docs/theory.md, "surface layer"): where a free-surface
    // neighbour truncates the support, lap(p) - M_i . grad(p) with M_i = sum_j c_ij r_ij
    // and grad(p) the corrected difference form over the same neighbours is exact for
    // a linear p (same stencil): c'_ij = c_ij + V_j M_i . B_i^-1 grad_w_ij.
    bool surface_neighbor = false;
    for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1]; ++a)
    {
        const auto j = us(fluid_neighbors_.indices[us(a)]);
        surface_neighbor = surface_neighbor || (static_cast<Index>(j) < nf && ps.free_surface[j]);
    }
    Vec<Dim> m_i = Vec<Dim>::Zero();
    Mat<Dim> b_inv = Mat<Dim>::Zero();
    bool correct = false;
    if (consistent && surface_neighbor)
    {
        Mat<Dim> b = Mat<Dim>::Zero();
        for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1];
             ++a)
        {
            const auto j = us(fluid_neighbors_.indices[us(a)]);
            const Vec<Dim> r_ij = x_i - ps.position[j];
            const Vec<Dim> g = kernel_.gradient(r_ij, r_ij.norm());
            const Real f_ij = sph::laplacian_factor<Dim>(r_ij, g, eta2_);
            m_i += laplacian_scale_ *
                   sph::ppe_laplacian_coefficient(ps.mass[j], ps.density[us(i)], ps.density[j],
                                                  rho_0, f_ij) *
                   r_ij;
            b -= volume_[j] * g * r_ij.transpose();
        }
        if (std::abs(b.determinant()) > parameters_.min_correction_determinant)
        {
            b_inv = b.inverse();
            correct = true;
        }
    }
    for (Index a = fluid_neighbors_.offsets[us(i)]; a < fluid_neighbors_.offsets[us(i) + 1]; ++a)
    {
        const auto j = us(fluid_neighbors_.indices[us(a)]);
        const Vec<Dim> r_ij = x_i - ps.position[j];
        const auto pair = sph::ppe_laplacian_pair<Dim>(kernel_, r_ij, ps.mass[j], ps.density[us(i)],
                                                       ps.density[j], rho_0, eta2_);
        const Vec<Dim>& g = pair.grad_w;
        Real c = laplacian_scale_ * pair.c;
        if (correct)
            c += volume_[j] * m_i.dot(b_inv * g);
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
        div_u += sph::divergence_term<Dim>(volume_[j], ps.velocity_star[us(i)], u_j, g);
    }
    matrix.values[us(diag_pos)] = static_cast<typename Matrix::value_type>(diag);
    // Asai et al. 2012: source = (rho_0/dt) div u* + alpha (rho_0 - rho_i)/dt^2.
    const Real alpha = (parameters_.relaxation_full_support_only && surface_neighbor)
                           ? 0.0
                           : parameters_.alpha_relax;
    rhs_[us(row)] = -sph::ppe_source(gradient_scale_ * div_u, ps.density[us(i)], rho_0, alpha, dt,
                                     parameters_.relaxation_reference_dt);
}

template <int Dim>
template <class Matrix>
void IsphScheme<Dim>::fill_wall_row(Matrix& matrix, const particles::ParticleSet<Dim>& ps, Index i,
                                    Index row, Real dt)
{
    const Index nf = ps.n_fluid;
    const Index diag_pos = matrix.offsets[us(row)];
    Index pos = diag_pos + 1;
    // Wall row (Neumann through the marker): p_w - sum_j s_j p_j = the pressure change from the
    // marker x_v to the wall particle (wall_pressure_change).
    const Index k = i - nf;
    const auto& body = bodies_[us(ps.wall_group[us(k)])];
    const Vec<Dim>& x_v = ps.marker[us(k)];
    // s_j: the marker's pressure interpolation weights (interpolate_markers), one per
    // fluid neighbour in list order.
    Index w = marker_weight_offsets_[us(k)];
    for (Index a = marker_neighbors_.offsets[us(k)]; a < marker_neighbors_.offsets[us(k) + 1]; ++a)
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

template <int Dim>
template <class Matrix>
void IsphScheme<Dim>::assemble_ppe_into(Matrix& matrix, particles::ParticleSet<Dim>& ps, Real dt)
{
    const Index nf = ps.n_fluid, n = ps.size();
    anchor_free_surface(ps);
    std::vector<std::uint8_t> surface_row(us(nf), 0);
    mark_surface_rows(ps, surface_row);
    const Index m = number_unknowns(ps, surface_row);
    size_rows(matrix, ps, surface_row, m);
    rhs_.assign(us(m), 0.0);
    // Dynamic, as the row counts: the wall rows, all at the end, and the fluid rows near the
    // free surface cost more than the others; each row is filled by one thread alone, its
    // diagonal first.
#pragma omp parallel for schedule(dynamic, 256)
    for (Index i = 0; i < n; ++i)
    {
        const Index row = unknown_[us(i)];
        if (row < 0)
            continue;
        matrix.cols[us(matrix.offsets[us(row)])] = row;
        if (i < nf && surface_row[us(i)])
            fill_surface_row(matrix, ps, i, row);
        else if (i < nf)
            fill_fluid_row(matrix, ps, i, row, dt);
        else
            fill_wall_row(matrix, ps, i, row, dt);
    }
    // The marker weights live on in the wall rows; released so that they do not add to the
    // memory peak of the solve.
    marker_weights_ = std::vector<Real>();
    marker_weights_velocity_ = false;
}

template void IsphScheme<2>::anchor_free_surface(particles::ParticleSet<2>&);
template void IsphScheme<2>::assemble_ppe(particles::ParticleSet<2>&, Real);
template linsolve::CsrMatrixRef IsphScheme<2>::ppe_matrix() const;
template void IsphScheme<2>::assemble_ppe_into(linsolve::CsrMatrixSingle&,
                                               particles::ParticleSet<2>&, Real);
template void IsphScheme<2>::assemble_ppe_into(linsolve::CsrMatrix&, particles::ParticleSet<2>&,
                                               Real);
template void IsphScheme<3>::anchor_free_surface(particles::ParticleSet<3>&);
template void IsphScheme<3>::assemble_ppe(particles::ParticleSet<3>&, Real);
template linsolve::CsrMatrixRef IsphScheme<3>::ppe_matrix() const;
template void IsphScheme<3>::assemble_ppe_into(linsolve::CsrMatrixSingle&,
                                               particles::ParticleSet<3>&, Real);
template void IsphScheme<3>::assemble_ppe_into(linsolve::CsrMatrix&, particles::ParticleSet<3>&,
                                               Real);

} // namespace isph::scheme
