// linsolve: smoothed-aggregation algebraic multigrid (one V-cycle = one preconditioner apply).
//
// Hand-written rather than taken from ViennaCL or hypre (both measured on the real PPE matrices,
// docs/linsolve.md, "AMG": "Why hand-written, not a library"):
//  - isph promises bit-identical results for any OpenMP thread count and after a restart
//    (tests/regression/threads.sh, restart.sh). ViennaCL 1.7.1's aggregation coarsening writes
//    aggregate ids from several threads into the same entries ("write races between threads are
//    harmless here", amg_operations.hpp) and its MIS(2) variant draws from the global rand(), so
//    its hierarchy, and the pressure, depend on the thread count and on the run's history;
//  - Debian's hypre is built without threads (one core on one process) and needs MPI initialised
//    even in a serial run (OpenMPI singleton start-up, leak reports under AddressSanitizer).
// Every step gives the bits of a sequential build, whatever the thread count:
//  - sequential: the greedy aggregation, the greedy colouring of the smoother's blocks, the dense
//    coarse LU;
//  - parallel, each output row computed by one thread in a fixed order: the strength graph and
//    the smoothed prolongator (each thread builds a fixed contiguous share of the rows into its
//    own buffers, copied into place in row order), the matrix products, the diagonals;
//  - the transposes: a counting sort with one histogram per thread over a fixed contiguous
//    share of the rows, placed in thread order, which is the order of the sequential sort;
//  - the smoother: its blocks are coloured by the matrix's pattern so that the blocks of a
//    colour are uncoupled, and a sweep (threads sharing a colour's blocks) is the sequential
//    Gauss-Seidel sweep in the order colour, block, row.
// So the hierarchy and every apply are thread-count independent (docs/linsolve.md, "AMG":
// "Determinism").
#pragma once

#include "isph/linsolve/csr_matrix.hpp"

#include <optional>
#include <span>
#include <vector>

namespace isph::linsolve
{

/// Settings of the smoothed-aggregation hierarchy (defaults chosen on the PPE matrices).
struct AmgOptions
{
    /// j is a strong neighbour of i if |a_ij| >= strength * max_k!=i |a_ik| (row-relative, so the
    /// fluid rows, scaled ~1/dp^2, and the wall rows, scaled ~1, are treated alike); the graph is
    /// then symmetrised.
    Real strength = 0.25;
    /// Prolongator smoothing P = (I - omega D^-1 A) P0 with omega = prolongation_weight / rho,
    /// rho the spectral radius of D^-1 A (4/3 is the classical choice, Vanek et al. 1996).
    Real prolongation_weight = 4.0 / 3.0;
    /// rho is estimated on each level by this many Arnoldi steps (the largest Ritz value,
    /// capped by the Gershgorin bound); 0 takes the Gershgorin bound itself, max_i sum_j |a_ij| /
    /// |a_ii|, which on the PPE's dense SPH stencils lies far above rho (2.3-3.6 against 1.6 on
    /// 3D systems, set by a few wall rows) and under-smooths P: BiCGSTAB then takes 1.3-1.4x the
    /// iterations (docs/linsolve.md, "AMG").
    int spectral_radius_iterations = 12;
    /// Prolongator truncation: entries of a row of P below this times the row's largest |p_ij|
    /// are dropped and the rest rescaled to keep the row sum (0 keeps P whole).
    Real truncation = 0.1;
    /// Gauss-Seidel sweeps before the coarse correction (forward order) and after it (backward
    /// order, the exact reverse). None before and two after: with x = 0 the residual is b itself,
    /// so a cycle makes one pass over each level's matrix fewer than with one sweep each side. In
    /// the measured runs it takes less PPE solve time than the symmetric 1 + 1, at a similar
    /// number of BiCGSTAB iterations (docs/linsolve.md, "AMG"). CG needs the symmetric cycle
    /// (pre_sweeps == post_sweeps, see symmetric()), which solve() builds for itself.
    int pre_sweeps = 0;
    int post_sweeps = 2;
    Index max_coarse = 256; ///< a level with at most this many rows is solved by dense LU
    int max_levels = 12;
    /// Levels whose rows all start with their diagonal (the PPE's finest) are smoothed by a
    /// path without the per-entry diagonal test; false takes the general path everywhere (the
    /// same bits, slower: for the test that compares the two).
    bool diagonal_first_path = true;
};

/// Wall seconds of the parts of the set-up (summed over the levels).
struct AmgSetupTimes
{
    double aggregation = 0; ///< strength graph (parallel by rows) and aggregates (sequential)
    double prolongator = 0; ///< smoothed P and its transpose R
    double galerkin = 0;    ///< A_c = R (A P)
    double coarse = 0;      ///< diagonals and the dense LU of the coarsest level
};

/// What a kept hierarchy needs to be rebuilt exactly elsewhere (a checkpoint): the coarse
/// levels' operators (levels 1 .. L-1) and the prolongators (levels 0 .. L-2, the finest one in
/// the numbering of the matrix it was last built or refreshed for). Everything else (restrictions,
/// diagonals, smoother schedules, the coarsest level's LU) follows from these deterministically.
struct AmgState
{
    std::vector<CsrMatrix> coarse_operators;
    std::vector<CsrMatrix> prolongators;
};

/// The hierarchy of one matrix. Build once, apply many times (each apply is one V-cycle).
class AmgHierarchy
{
public:
    /// Builds the levels of A (square, columns unique per row; single or double values). A must
    /// outlive the hierarchy: the finest level uses it in place (no copy of the largest matrix).
    /// The coarse levels are double whatever A stores: their entries are sums of many products,
    /// and their rounding in single precision cost iterations (docs/linsolve.md).
    AmgHierarchy(CsrMatrixRef a, const AmgOptions& options = {});
    /// Rebuilds a hierarchy from state() (at least two levels, shapes consistent; throws
    /// InputError otherwise) with the same options it was built with. It has no finest matrix
    /// until refresh_finest() gives it one: apply() before that throws. Applied after the same
    /// refresh, it gives the same bits as the hierarchy the state was taken from.
    AmgHierarchy(AmgState state, const AmgOptions& options = {});
    AmgHierarchy(const AmgHierarchy&) = delete; // levels point into their own storage
    AmgHierarchy& operator=(const AmgHierarchy&) = delete;

    /// z = M^-1 r, one V-cycle from z = 0 (a fixed linear operator; r and z must not overlap).
    void apply(std::span<const Real> r, std::span<Real> z) const;

    /// Reuses the hierarchy for a new matrix of the same problem (the PPE a few time steps on,
    /// with the unknowns renumbered): the finest level becomes `a` (its smoother and residual
    /// use the new matrix), row i of the finest prolongator is row old_row[i] of the old one
    /// (old_row[i] < 0: an empty row, that unknown is left to the smoother), the coarse levels
    /// are kept. A must outlive the hierarchy, as in the constructor. Returns false and leaves
    /// the hierarchy unchanged if it has a single level (a direct solve of the old matrix).
    bool refresh_finest(CsrMatrixRef a, std::span<const Index> old_row);

    /// Copies of what the constructor from AmgState needs.
    AmgState state() const;
    /// The same without copies: the operator of coarse level k (1 .. levels() - 1) and the
    /// prolongator of level k (0 .. levels() - 2), as state() would copy them.
    const CsrMatrix& coarse_operator(int k) const;
    const CsrMatrix& prolongator(int k) const;

    int levels() const { return static_cast<int>(levels_.size()); }
    /// One V-cycle is a symmetric operator for a symmetric A (as CG requires): as many forward
    /// sweeps before the coarse correction as backward sweeps after it.
    bool symmetric() const { return options_.pre_sweeps == options_.post_sweeps; }
    /// Operator of level k (0 = A itself), for diagnostics and tests.
    CsrMatrixRef level_operator(int k) const { return *level_with_matrix(k).a; }
    /// Rows per block of the smoother on a level of `rows` rows (block q holds rows
    /// q * smoother_block_rows(rows) onwards): 512, halved down to 128 while the level would
    /// have fewer than 32 blocks, so that a small level still has blocks enough in each colour
    /// for the threads to share (amg.cpp, colour_blocks). Depends on the rows alone, so the
    /// sweep's order and result are the same for any thread count.
    static Index smoother_block_rows(Index rows);
    /// Rows per block of level k's smoother.
    Index smoother_block_rows_of_level(int k) const
    {
        return levels_.at(static_cast<std::size_t>(k)).block_rows;
    }
    /// The smoother's order on level k: the blocks colour by colour, and where each colour starts
    /// in that list (colour c is entries [start[c], start[c + 1])). For tests and diagnostics.
    std::pair<std::vector<Index>, std::vector<Index>> smoother_colours(int k) const
    {
        const Level& l = levels_.at(static_cast<std::size_t>(k));
        return {l.block_order, l.colour_start};
    }
    /// The first rows of the 8-row groups of x outside block q of level k that the block's rows
    /// read (what the sweep prefetches on several threads). For tests and diagnostics.
    std::vector<ColumnIndex> smoother_remote_lines(int k, Index q) const
    {
        const Level& l = levels_.at(static_cast<std::size_t>(k));
        return {l.remote_lines.begin() + l.remote_offsets.at(static_cast<std::size_t>(q)),
                l.remote_lines.begin() + l.remote_offsets.at(static_cast<std::size_t>(q) + 1)};
    }
    /// Whether level k's smoother sweeps run on the whole OpenMP team (as many threads as
    /// omp_get_max_threads() here) or on one thread: only where the colours hold enough blocks to
    /// share (sweep_pays_in_parallel). For tests and diagnostics; the bits are the same either way.
    bool sweeps_in_parallel(int k) const
    {
        const Level& l = level_with_matrix(k);
        return l.a->nonzeros() >= parallel_min_work() && sweep_pays_in_parallel(l);
    }
    /// The spectral radius estimate of D^-1 A that level k's prolongator was smoothed with
    /// (AmgOptions::spectral_radius_iterations; 0 where it was not built here). For tests and
    /// diagnostics.
    Real smoothing_spectral_radius(int k) const
    {
        return levels_.at(static_cast<std::size_t>(k)).smoothing_rho;
    }
    /// Rows of each level, finest first.
    std::vector<Index> level_rows() const;
    /// Sum of the non-zeros of all levels over those of A.
    Real operator_complexity() const;
    const AmgSetupTimes& setup_times() const { return times_; }
    /// Time and compulsory bytes of the sparse-matrix passes of all applies so far.
    const MatrixTraffic& traffic() const { return traffic_; }

private:
    struct Level
    {
        CsrMatrix a_owned;             ///< operator of a coarse level (empty on the finest)
        std::optional<CsrMatrixRef> a; ///< operator of this level (always set)
        std::vector<Real> inv_diag;    ///< 1 / a_ii (1 where a_ii is zero or not finite)
        bool diagonal_first = false;   ///< every row's first entry is its diagonal
        /// The smoother's blocks of rows, colour by colour (blocks of a colour ascending), and
        /// where each colour starts in that list: no two blocks of a colour are coupled.
        std::vector<Index> block_order, colour_start;
        Index block_rows = 0; ///< rows per block (smoother_block_rows of its rows)
        /// For each block (remote_offsets, blocks + 1 entries), the rows outside it whose x its
        /// rows read, one per 8-row group: prefetched at the block's start when threads share
        /// the sweep.
        std::vector<Index> remote_offsets;
        std::vector<ColumnIndex> remote_lines;
        CsrMatrix p; ///< prolongation to this level from the next coarser
        /// The rho of D^-1 A its prolongator was smoothed with (0 on the coarsest level and on
        /// a hierarchy restored from AmgState, which keeps P itself).
        Real smoothing_rho = 0;
        CsrMatrix r; ///< restriction P^T
        mutable std::vector<Real> x, b, res;
    };

    /// What a sweep starts from: x as it is, or x = 0.
    enum class SweepStart
    {
        as_is,
        zero
    };
    void smooth(const Level& l, std::span<const Real> b, std::span<Real> x, bool backward,
                SweepStart start) const;
    template <class Matrix>
    void smooth_with(const Matrix& a, const Level& l, std::span<const Real> b, std::span<Real> x,
                     bool backward, SweepStart start) const;
    /// Whether the team sweeps level l faster than one thread (its colours' block counts).
    static bool sweep_pays_in_parallel(const Level& l);
    /// Level l's diagonals, smoother block size and schedule, and scratch vectors (x, b only for a
    /// coarse level): for a build, a restore and refresh_finest alike.
    void set_up_smoother(Level& l, bool coarse) const;
    /// Level k, which must have its matrix (a restored finest level has none until
    /// refresh_finest; InputError otherwise).
    const Level& level_with_matrix(int k) const;
    void cycle(std::size_t k, std::span<const Real> b, std::span<Real> x) const;
    void factor_coarse(CsrMatrixRef a);
    void solve_coarse(std::span<const Real> b, std::span<Real> x) const;

    AmgOptions options_;
    AmgSetupTimes times_;
    mutable MatrixTraffic traffic_;
    std::vector<Level> levels_;
    Index fine_nonzeros_ = 0;
    // Dense LU (partial pivoting) of the coarsest level, row-major.
    Index coarse_n_ = 0;
    std::vector<Real> lu_;
    std::vector<Index> pivot_;
};

} // namespace isph::linsolve
