// AMG hierarchy kept across solves (AmgHierarchy::refresh_finest): a hierarchy built for one
// matrix, refreshed to a changed and renumbered one (the PPE a few steps on), still makes
// BiCGSTAB converge to the tolerance, in nearly the iterations of a fresh one, to the same
// solution; unknowns it has never seen are left to the smoother; misuse is refused.
#include "isph/core/error.hpp"
#include "isph/linsolve/amg.hpp"
#include "isph/linsolve/solver.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace
{

using isph::Index;
using isph::Real;
using isph::linsolve::AmgHierarchy;
using isph::linsolve::CsrMatrix;
using isph::linsolve::SolverControl;
using isph::linsolve::SolverReport;

constexpr Index m = 64; ///< intervals a side
constexpr Real tolerance = 1e-10;

/// -div(k grad u) = 1 on the unit square, five-point scheme with k = 1 + eps sin(phase + 3 x)
/// at the faces, Dirichlet rows (u = 0) on the boundary; unknown of node (i, j) is
/// number[(j (m + 1) + i)]. Rows scaled ~1/h^2 (interior) and 1 (Dirichlet), as in the PPE.
struct System
{
    CsrMatrix a;
    std::vector<Real> b;
};

System poisson(Real eps, Real phase, const std::vector<Index>& number)
{
    const Index side = m + 1, n = side * side;
    const Real h = 1.0 / static_cast<Real>(m);
    auto k = [&](Real x) { return 1.0 + eps * std::sin(phase + 3.0 * x); };
    std::vector<std::vector<std::pair<Index, Real>>> rows(static_cast<std::size_t>(n));
    System s;
    s.b.assign(static_cast<std::size_t>(n), 0.0);
    for (Index j = 0; j < side; ++j)
        for (Index i = 0; i < side; ++i)
        {
            const Index node = j * side + i;
            const Index row = number[static_cast<std::size_t>(node)];
            auto& r = rows[static_cast<std::size_t>(row)];
            if (i == 0 || j == 0 || i == m || j == m)
            {
                r.push_back({row, 1.0});
                continue;
            }
            const Real x = i * h;
            const Real kw = k(x - h / 2), ke = k(x + h / 2), kv = k(x);
            r.push_back({row, (kw + ke + 2 * kv) / (h * h)});
            r.push_back({number[static_cast<std::size_t>(node - 1)], -kw / (h * h)});
            r.push_back({number[static_cast<std::size_t>(node + 1)], -ke / (h * h)});
            r.push_back({number[static_cast<std::size_t>(node - side)], -kv / (h * h)});
            r.push_back({number[static_cast<std::size_t>(node + side)], -kv / (h * h)});
            s.b[static_cast<std::size_t>(row)] = 1.0;
        }
    s.a.rows = s.a.columns = n;
    for (const auto& r : rows)
    {
        for (const auto& [c, v] : r)
        {
            s.a.cols.push_back(static_cast<isph::linsolve::ColumnIndex>(c));
            s.a.values.push_back(v);
        }
        s.a.offsets.push_back(static_cast<Index>(s.a.cols.size()));
    }
    return s;
}

std::vector<Index> identity_numbering()
{
    std::vector<Index> number(static_cast<std::size_t>((m + 1) * (m + 1)));
    for (std::size_t q = 0; q < number.size(); ++q)
        number[q] = static_cast<Index>(q);
    return number;
}

/// A renumbering that is not a simple shift: the nodes in reverse, then pairs swapped.
std::vector<Index> scrambled_numbering()
{
    auto number = identity_numbering();
    const auto n = static_cast<Index>(number.size());
    for (Index q = 0; q < n; ++q)
        number[static_cast<std::size_t>(q)] = n - 1 - q;
    for (Index q = 0; q + 1 < n; q += 2)
        std::swap(number[static_cast<std::size_t>(q)], number[static_cast<std::size_t>(q + 1)]);
    return number;
}

/// old_row[new unknown] = old unknown of the same node, the old numbering being the identity
/// (the node index): the mapping refresh_finest takes after a renumbering to `number`.
std::vector<Index> old_rows_from_identity(const std::vector<Index>& number)
{
    std::vector<Index> old_row(number.size());
    for (std::size_t node = 0; node < number.size(); ++node)
        old_row[static_cast<std::size_t>(number[node])] = static_cast<Index>(node);
    return old_row;
}

Real relative_residual(const CsrMatrix& a, const std::vector<Real>& b, const std::vector<Real>& x)
{
    std::vector<Real> ax(b.size());
    isph::linsolve::multiply(a, x, ax);
    Real r = 0, nb = 0;
    for (std::size_t i = 0; i < b.size(); ++i)
    {
        r += (b[i] - ax[i]) * (b[i] - ax[i]);
        nb += b[i] * b[i];
    }
    return std::sqrt(r / nb);
}

} // namespace

TEST(AmgReuse, RefreshedHierarchySolvesAChangedRenumberedMatrix)
{
    const SolverControl control{"bicgstab", "amg", tolerance, 200};
    const System first = poisson(0.2, 0.0, identity_numbering());
    AmgHierarchy amg(first.a);
    ASSERT_GE(amg.levels(), 2);

    // The next "step": coefficients moved (phase) and every unknown renumbered.
    const auto number = scrambled_numbering();
    const System next = poisson(0.2, 0.3, number);
    const std::vector<Index> old_row = old_rows_from_identity(number);
    ASSERT_TRUE(amg.refresh_finest(next.a, old_row));
    EXPECT_EQ(amg.level_operator(0).as_double(), &next.a);

    std::vector<Real> x_kept(next.b.size(), 0.0), x_fresh(next.b.size(), 0.0);
    const SolverReport kept = isph::linsolve::solve(next.a, next.b, x_kept, control, amg);
    const SolverReport fresh = isph::linsolve::solve(next.a, next.b, x_fresh, control);
    ASSERT_TRUE(kept.converged) << kept.reason;
    ASSERT_TRUE(fresh.converged) << fresh.reason;
    // The stopping test is on the true residual, whatever the preconditioner.
    EXPECT_LE(relative_residual(next.a, next.b, x_kept), tolerance);
    // Both solutions are within the tolerance of the same system: A (x - x*) = r with
    // ||r||_inf <= ||r||_2 <= tolerance ||b||_2. A is an M-matrix (Dirichlet rows the identity),
    // so ||A^-1||_inf = max(A^-1 1) = max w for A w = 1: w = 1 on the boundary plus the
    // solution of -div(k grad v) = 1, v = 0 there, v <= 1 / (8 k_min) (comparison function
    // x (1 - x) / (2 k_min)); k_min = 0.8 gives ||A^-1||_inf <= 1.16. Each solution is within
    // 1.16 tolerance ||b||_2 of x*, so they are within twice that of each other.
    Real max_diff = 0;
    for (std::size_t i = 0; i < x_kept.size(); ++i)
        max_diff = std::max(max_diff, std::abs(x_kept[i] - x_fresh[i]));
    Real b_norm = 0;
    for (const Real v : next.b)
        b_norm += v * v;
    EXPECT_LE(max_diff, 2 * 1.16 * tolerance * std::sqrt(b_norm));
    // The kept hierarchy is a worse preconditioner for the changed matrix, not a useless one:
    // its aggregates still cover the same nodes. A bound of two iterations above the fresh
    // hierarchy's, the dam break's PPE measuring +0.1 to +1.5 per step on average
    // (docs/linsolve.md); here the kept one took 8 and the fresh one 9 (printed below).
    std::printf("amg reuse: %d iterations with the kept hierarchy, %d with a fresh one\n",
                kept.iterations, fresh.iterations);
    EXPECT_LE(kept.iterations, fresh.iterations + 2)
        << "kept " << kept.iterations << ", fresh " << fresh.iterations;
}

TEST(AmgReuse, UnknownsNewToTheHierarchyAreLeftToTheSmoother)
{
    const SolverControl control{"bicgstab", "amg", tolerance, 200};
    const System first = poisson(0.0, 0.0, identity_numbering());
    AmgHierarchy amg(first.a);
    const System next = poisson(0.0, 0.0, identity_numbering());
    // One unknown in twenty has no old row (as fluid newly wetted or reaching a wall).
    std::vector<Index> old_row(static_cast<std::size_t>(next.a.rows));
    for (Index i = 0; i < next.a.rows; ++i)
        old_row[static_cast<std::size_t>(i)] = i % 20 == 7 ? -1 : i;
    ASSERT_TRUE(amg.refresh_finest(next.a, old_row));
    std::vector<Real> x(next.b.size(), 0.0);
    const SolverReport r = isph::linsolve::solve(next.a, next.b, x, control, amg);
    ASSERT_TRUE(r.converged) << r.reason;
    EXPECT_LE(relative_residual(next.a, next.b, x), tolerance);
}

TEST(AmgReuse, SingleLevelAndBadMappingsAreRefused)
{
    // A diagonal matrix has no coarse level: nothing to keep, refresh says so.
    CsrMatrix d;
    d.rows = d.columns = 4;
    for (Index i = 0; i < 4; ++i)
    {
        d.cols.push_back(static_cast<isph::linsolve::ColumnIndex>(i));
        d.values.push_back(2.0);
        d.offsets.push_back(i + 1);
    }
    AmgHierarchy single(d);
    EXPECT_FALSE(single.refresh_finest(d, std::vector<Index>{0, 1, 2, 3}));

    const System first = poisson(0.0, 0.0, identity_numbering());
    AmgHierarchy amg(first.a);
    EXPECT_THROW(amg.refresh_finest(first.a, std::vector<Index>(3, 0)), isph::InputError);
    std::vector<Index> beyond(static_cast<std::size_t>(first.a.rows), 0);
    beyond[5] = first.a.rows; // no such old row
    EXPECT_THROW(amg.refresh_finest(first.a, beyond), isph::InputError);
    // A hierarchy for other rows than the matrix handed to solve() is refused too.
    std::vector<Real> b(4, 1.0), x(4, 0.0);
    EXPECT_THROW(isph::linsolve::solve(d, b, x, SolverControl{}, amg), isph::InputError);
}

// A kept hierarchy written to a checkpoint and read back (AmgHierarchy::state and the
// constructor from it) must continue with the same bits: refreshed to the next step's matrix,
// the restored and the original hierarchy give bit-identical V-cycles and BiCGSTAB solves.
TEST(AmgReuse, RestoredStateGivesTheSameBitsAfterTheNextRefresh)
{
    const SolverControl control{"bicgstab", "amg", tolerance, 200};
    const System first = poisson(0.2, 0.0, identity_numbering());
    AmgHierarchy original(first.a);
    ASSERT_GE(original.levels(), 3) << "more than one coarse level, so that all are restored";
    // The accessors the checkpoint writes from are what state() copies.
    const auto state = original.state();
    ASSERT_EQ(static_cast<int>(state.coarse_operators.size()), original.levels() - 1);
    EXPECT_EQ(state.coarse_operators[0].values, original.coarse_operator(1).values);
    EXPECT_EQ(state.prolongators[0].cols, original.prolongator(0).cols);
    EXPECT_THROW(original.coarse_operator(0), isph::InputError); // the finest is the caller's
    EXPECT_THROW(original.prolongator(original.levels() - 1), isph::InputError);
    AmgHierarchy restored(original.state());
    EXPECT_EQ(restored.levels(), original.levels());
    // No finest matrix until the refresh.
    std::vector<Real> r(first.b.size(), 1.0), z(first.b.size());
    EXPECT_THROW(restored.apply(r, z), isph::InputError);
    EXPECT_THROW(restored.level_operator(0), isph::InputError);
    EXPECT_THROW(restored.sweeps_in_parallel(0), isph::InputError);
    EXPECT_EQ(restored.level_rows(), original.level_rows());

    const auto number = scrambled_numbering();
    const System next = poisson(0.2, 0.3, number);
    const std::vector<Index> old_row = old_rows_from_identity(number);
    ASSERT_TRUE(original.refresh_finest(next.a, old_row));
    ASSERT_TRUE(restored.refresh_finest(next.a, old_row));
    std::vector<Real> z_original(next.b.size()), z_restored(next.b.size());
    original.apply(next.b, z_original);
    restored.apply(next.b, z_restored);
    EXPECT_EQ(z_original, z_restored);
    std::vector<Real> x_original(next.b.size(), 0.0), x_restored(next.b.size(), 0.0);
    const SolverReport a = isph::linsolve::solve(next.a, next.b, x_original, control, original);
    const SolverReport b = isph::linsolve::solve(next.a, next.b, x_restored, control, restored);
    ASSERT_TRUE(a.converged) << a.reason;
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_EQ(x_original, x_restored);
}

TEST(AmgReuse, InconsistentStateIsRefused)
{
    const System first = poisson(0.0, 0.0, identity_numbering());
    const AmgHierarchy amg(first.a);
    EXPECT_THROW(AmgHierarchy(isph::linsolve::AmgState{}), isph::InputError);
    auto s = amg.state();
    s.prolongators.pop_back(); // one operator without its prolongator
    EXPECT_THROW(AmgHierarchy(std::move(s)), isph::InputError);
    s = amg.state();
    s.coarse_operators[0].cols[0] = static_cast<isph::linsolve::ColumnIndex>(
        s.coarse_operators[0].columns); // a column beyond the level's rows
    EXPECT_THROW(AmgHierarchy(std::move(s)), isph::InputError);
    s = amg.state();
    s.prolongators[0].columns += 1; // does not map onto level 1
    EXPECT_THROW(AmgHierarchy(std::move(s)), isph::InputError);
}
