// bench/ppe_solvers: replay real PPE systems (dumped by a run with ISPH_DUMP_PPE=DIR) through
// every preconditioner of isph's linsolve::solve() and, when built with them, through the AMG
// candidates of Debian's libraries (ViennaCL 1.7.1, hypre 2.26 BoomerAMG), and print one JSON
// line per (system, solver): iterations, setup and solve seconds. Not a test; it measures.
//
//   ppe_solvers [--repeat N] [--no-warm] [--method bicgstab|gmres] [--only SOLVER]... FILE...
//   ppe_solvers --amg-profile FILE...   isph's AMG hierarchy: levels, complexity, set-up parts
//   ppe_solvers --spectral-radius FILE...   the rho(D^-1 A) each level's prolongator is smoothed
//   with
//   --amg-strength S, --amg-weight W, --amg-truncation T, --amg-sweeps PRE POST,
//   --amg-rho-iterations K: isph's AMG with other settings than AmgOptions' defaults
//
// isph's preconditioners are run from the warm start stored in the file (the previous step's
// pressure, as in the run) and from zero; the library candidates from zero (ViennaCL 1.7.1's
// solve() takes no initial guess), with their own BiCGSTAB, relative tolerance 1e-8 of ||b||.
#include "isph/linsolve/amg.hpp"
#include "isph/linsolve/solver.hpp"
#include "isph/linsolve/system_io.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib> // std::atoi, std::atof
#include <cstring>
#include <numeric>
#include <string>
#include <vector>

#ifdef ISPH_BENCH_VIENNACL
#define VIENNACL_WITH_OPENMP
#include <viennacl/compressed_matrix.hpp>
#include <viennacl/linalg/amg.hpp>
#include <viennacl/linalg/bicgstab.hpp>
#include <viennacl/linalg/norm_2.hpp>
#include <viennacl/linalg/prod.hpp>
#include <viennacl/vector.hpp>
#endif

#ifdef ISPH_BENCH_HYPRE
#include <HYPRE.h>
#include <HYPRE_parcsr_ls.h>
#include <mpi.h>
#endif

using namespace isph;

namespace
{

double now()
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

struct Result
{
    int iterations = 0;
    double setup = 0, solve = 0, residual = 0;
    bool converged = false;
    double initial = -1; ///< ||b - A x0|| / ||b|| (isph's solvers only; -1 = not reported)
};

void print(const std::string& file, const linsolve::LinearSystem& s, const std::string& solver,
           bool warm, const Result& r)
{
    std::printf("{\"file\": \"%s\", \"rows\": %lld, \"nonzeros\": %lld, \"solver\": \"%s\", "
                "\"warm_start\": %s, \"iterations\": %d, \"setup_s\": %.6g, \"solve_s\": %.6g, "
                "\"initial_residual\": %.3e, \"final_residual\": %.3e, \"converged\": %s}\n",
                file.c_str(), static_cast<long long>(s.a.rows),
                static_cast<long long>(s.a.nonzeros()), solver.c_str(), warm ? "true" : "false",
                r.iterations, r.setup, r.solve, r.initial, r.residual,
                r.converged ? "true" : "false");
    std::fflush(stdout);
}

/// Krylov method of isph's own solvers (--method).
std::string krylov_method = "bicgstab";
/// Settings of isph's AMG (--amg-strength, --amg-weight, --amg-truncation, --amg-sweeps): the
/// defaults of AmgOptions unless given.
linsolve::AmgOptions amg_options;

Result run_isph(const linsolve::LinearSystem& s, const std::string& preconditioner, bool warm)
{
    linsolve::SolverControl control;
    control.preconditioner = preconditioner;
    control.method = krylov_method;
    std::vector<Real> x = warm ? s.x0 : std::vector<Real>(s.b.size(), 0.0);
    const double t0 = now();
    linsolve::SolverReport report;
    if (preconditioner == "amg") // built here, so that --amg-* reach it
    {
        const linsolve::AmgHierarchy amg(s.a, amg_options);
        const double built = now() - t0;
        report = linsolve::solve(s.a, s.b, x, control, amg);
        report.setup_seconds = built;
    }
    else
        report = linsolve::solve(s.a, s.b, x, control);
    const double total = now() - t0;
    return {report.iterations,     report.setup_seconds, total - report.setup_seconds,
            report.final_residual, report.converged,     report.initial_residual};
}

/// Relative true residual ||b - A x|| / ||b||.
double true_residual(const linsolve::LinearSystem& s, const std::vector<Real>& x)
{
    std::vector<Real> ax(x.size());
    linsolve::multiply(s.a, x, ax);
    double rr = 0, bb = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
    {
        rr += (s.b[i] - ax[i]) * (s.b[i] - ax[i]);
        bb += s.b[i] * s.b[i];
    }
    return std::sqrt(rr / bb);
}

#ifdef ISPH_BENCH_VIENNACL
enum class ViennaVariant
{
    smoothed_aggregation,
    classical
};

Result run_viennacl(const linsolve::LinearSystem& s, ViennaVariant variant)
{
    const auto n = static_cast<std::size_t>(s.a.rows);
    // ViennaCL wants 32-bit indices, columns sorted in each row.
    std::vector<unsigned> rows(n + 1), cols(s.a.cols.size());
    std::vector<double> values(s.a.values.size());
    std::vector<std::size_t> order;
    for (std::size_t r = 0; r < n; ++r)
    {
        const auto b = static_cast<std::size_t>(s.a.offsets[r]);
        const auto e = static_cast<std::size_t>(s.a.offsets[r + 1]);
        order.resize(e - b);
        std::iota(order.begin(), order.end(), b);
        std::sort(order.begin(), order.end(),
                  [&](std::size_t p, std::size_t q) { return s.a.cols[p] < s.a.cols[q]; });
        for (std::size_t k = 0; k < order.size(); ++k)
        {
            cols[b + k] = static_cast<unsigned>(s.a.cols[order[k]]);
            values[b + k] = s.a.values[order[k]];
        }
        rows[r + 1] = static_cast<unsigned>(e);
    }
    viennacl::context host(viennacl::MAIN_MEMORY);
    viennacl::compressed_matrix<double> a(n, n, host);
    a.set(rows.data(), cols.data(), values.data(), n, n, values.size());
    viennacl::vector<double> b(n, host);
    viennacl::copy(s.b.begin(), s.b.end(), b.begin());

    viennacl::linalg::amg_tag tag;
    if (variant == ViennaVariant::smoothed_aggregation)
    {
        tag.set_coarsening_method(viennacl::linalg::AMG_COARSENING_METHOD_AGGREGATION);
        tag.set_interpolation_method(
            viennacl::linalg::AMG_INTERPOLATION_METHOD_SMOOTHED_AGGREGATION);
    }
    else
    {
        tag.set_coarsening_method(viennacl::linalg::AMG_COARSENING_METHOD_ONEPASS);
        tag.set_interpolation_method(viennacl::linalg::AMG_INTERPOLATION_METHOD_DIRECT);
    }
    tag.set_strong_connection_threshold(0.25);
    tag.set_jacobi_weight(0.67);
    tag.set_presmooth_steps(1);
    tag.set_postsmooth_steps(1);
    tag.set_setup_context(host);
    tag.set_target_context(host);

    tag.set_coarsening_cutoff(2000); // its default (50) stops with "no further coarsening"

    // ViennaCL's BiCGSTAB stops on its own residual measure, which on these matrices is not the
    // true residual ||b - A x|| / ||b|| (1e-5 left at a requested 1e-8): tighten its tolerance
    // tenfold until the true residual meets 1e-8 and report that run (setup counted once).
    Result r;
    r.residual = 1;
    const double t0 = now();
    try
    {
        viennacl::linalg::amg_precond<viennacl::compressed_matrix<double>> m(a, tag);
        m.setup();
        r.setup = now() - t0;
        for (double tol = 1e-8; tol >= 1e-13 && !r.converged; tol /= 10)
        {
            const double t1 = now();
            viennacl::linalg::bicgstab_tag krylov(tol, 2000);
            viennacl::vector<double> x = viennacl::linalg::solve(a, b, krylov, m);
            r.solve = now() - t1;
            r.iterations = static_cast<int>(krylov.iters());
            std::vector<Real> xs(n);
            viennacl::copy(x.begin(), x.end(), xs.begin());
            r.residual = true_residual(s, xs);
            r.converged = r.residual <= 1e-8;
        }
    }
    catch (const std::exception& e)
    {
        std::fprintf(stderr, "viennacl: %s\n", e.what());
    }
    return r;
}
#endif

#ifdef ISPH_BENCH_HYPRE
Result run_hypre(const linsolve::LinearSystem& s)
{
    const auto n = static_cast<HYPRE_BigInt>(s.a.rows);
    HYPRE_IJMatrix ij;
    HYPRE_IJMatrixCreate(MPI_COMM_WORLD, 0, n - 1, 0, n - 1, &ij);
    HYPRE_IJMatrixSetObjectType(ij, HYPRE_PARCSR);
    std::vector<HYPRE_Int> sizes(static_cast<std::size_t>(n));
    for (HYPRE_BigInt r = 0; r < n; ++r)
        sizes[static_cast<std::size_t>(r)] =
            static_cast<HYPRE_Int>(s.a.offsets[static_cast<std::size_t>(r) + 1] -
                                   s.a.offsets[static_cast<std::size_t>(r)]);
    HYPRE_IJMatrixSetRowSizes(ij, sizes.data());
    HYPRE_IJMatrixInitialize(ij);
    std::vector<HYPRE_BigInt> rows(static_cast<std::size_t>(n)),
        cols(s.a.cols.begin(), s.a.cols.end());
    std::iota(rows.begin(), rows.end(), HYPRE_BigInt(0));
    std::vector<double> values(s.a.values.begin(), s.a.values.end());
    HYPRE_IJMatrixSetValues(ij, static_cast<HYPRE_Int>(n), sizes.data(), rows.data(), cols.data(),
                            values.data());
    HYPRE_IJMatrixAssemble(ij);
    HYPRE_ParCSRMatrix a;
    HYPRE_IJMatrixGetObject(ij, reinterpret_cast<void**>(&a));

    auto make_vector = [&](const std::vector<double>& v, HYPRE_IJVector& iv)
    {
        HYPRE_IJVectorCreate(MPI_COMM_WORLD, 0, n - 1, &iv);
        HYPRE_IJVectorSetObjectType(iv, HYPRE_PARCSR);
        HYPRE_IJVectorInitialize(iv);
        std::vector<double> copy(v);
        HYPRE_IJVectorSetValues(iv, static_cast<HYPRE_Int>(n), rows.data(), copy.data());
        HYPRE_IJVectorAssemble(iv);
        HYPRE_ParVector pv;
        HYPRE_IJVectorGetObject(iv, reinterpret_cast<void**>(&pv));
        return pv;
    };
    HYPRE_IJVector ib, ix;
    HYPRE_ParVector b = make_vector(s.b, ib);
    HYPRE_ParVector x = make_vector(std::vector<double>(static_cast<std::size_t>(n), 0.0), ix);

    HYPRE_Solver amg, krylov;
    HYPRE_BoomerAMGCreate(&amg);
    HYPRE_BoomerAMGSetCoarsenType(amg, 10); // HMIS
    HYPRE_BoomerAMGSetInterpType(amg, 6);   // extended+i
    HYPRE_BoomerAMGSetPMaxElmts(amg, 4);
    HYPRE_BoomerAMGSetAggNumLevels(amg, 1);
    HYPRE_BoomerAMGSetRelaxType(amg, 6); // hybrid symmetric Gauss-Seidel
    HYPRE_BoomerAMGSetStrongThreshold(amg, 0.25);
    HYPRE_BoomerAMGSetMaxIter(amg, 1);
    HYPRE_BoomerAMGSetTol(amg, 0.0);
    HYPRE_BoomerAMGSetPrintLevel(amg, 0);
    HYPRE_ParCSRBiCGSTABCreate(MPI_COMM_WORLD, &krylov);
    HYPRE_ParCSRBiCGSTABSetTol(krylov, 1e-8);
    HYPRE_ParCSRBiCGSTABSetMaxIter(krylov, 2000);
    HYPRE_ParCSRBiCGSTABSetPrecond(krylov, HYPRE_BoomerAMGSolve, HYPRE_BoomerAMGSetup, amg);

    Result r;
    const double t0 = now();
    HYPRE_ParCSRBiCGSTABSetup(krylov, a, b, x);
    const double t1 = now();
    HYPRE_ParCSRBiCGSTABSolve(krylov, a, b, x);
    r.solve = now() - t1;
    r.setup = t1 - t0;
    HYPRE_Int its = 0;
    HYPRE_ParCSRBiCGSTABGetNumIterations(krylov, &its);
    r.iterations = static_cast<int>(its);
    std::vector<double> xs(static_cast<std::size_t>(n));
    HYPRE_IJVectorGetValues(ix, static_cast<HYPRE_Int>(n), rows.data(), xs.data());
    r.residual = true_residual(s, xs);
    r.converged = r.residual <= 1e-8 * 1.0001;
    HYPRE_ParCSRBiCGSTABDestroy(krylov);
    HYPRE_BoomerAMGDestroy(amg);
    HYPRE_IJVectorDestroy(ib);
    HYPRE_IJVectorDestroy(ix);
    HYPRE_IJMatrixDestroy(ij);
    return r;
}
#endif

} // namespace

int main(int argc, char** argv)
{
#ifdef ISPH_BENCH_HYPRE
    // Debian's hypre links OpenMPI and needs MPI even on one process.
    int initialised = 0, provided = 0;
    MPI_Initialized(&initialised);
    if (!initialised)
        MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    HYPRE_Init();
#endif
    int repeat = 1;
    bool warm = true;
    bool profile = false;
    bool spectral = false;
    std::vector<std::string> only;
    std::vector<std::string> files;
    for (int i = 1; i < argc; ++i)
    {
        const std::string arg = argv[i];
        if (arg == "--method" && i + 1 < argc)
            krylov_method = argv[++i];
        else if (arg == "--repeat" && i + 1 < argc)
            repeat = std::max(1, std::atoi(argv[++i]));
        else if (arg == "--amg-profile")
            profile = true;
        else if (arg == "--amg-strength" && i + 1 < argc)
            amg_options.strength = std::atof(argv[++i]);
        else if (arg == "--amg-weight" && i + 1 < argc)
            amg_options.prolongation_weight = std::atof(argv[++i]);
        else if (arg == "--amg-truncation" && i + 1 < argc)
            amg_options.truncation = std::atof(argv[++i]);
        else if (arg == "--amg-sweeps" && i + 2 < argc)
        {
            amg_options.pre_sweeps = std::atoi(argv[++i]);
            amg_options.post_sweeps = std::atoi(argv[++i]);
        }
        else if (arg == "--amg-rho-iterations" && i + 1 < argc)
            amg_options.spectral_radius_iterations = std::atoi(argv[++i]);
        else if (arg == "--spectral-radius")
            spectral = true;
        else if (arg == "--no-warm")
            warm = false;
        else if (arg == "--only" && i + 1 < argc)
            only.push_back(argv[++i]);
        else if (arg == "-h" || arg == "--help" || arg.starts_with("-"))
        {
            std::fprintf(arg.starts_with("-h") || arg == "--help" ? stdout : stderr,
                         "usage: ppe_solvers [--method bicgstab|gmres] [--repeat N] [--no-warm] "
                         "[--only NAME]... [--amg-profile] [--spectral-radius]\n"
                         "  [--amg-strength S] [--amg-weight W] [--amg-truncation T]\n"
                         "  [--amg-sweeps PRE POST] [--amg-rho-iterations K] SYSTEM.bin...\n"
                         "  SYSTEM.bin: PPE systems dumped by isph run with ISPH_DUMP_PPE=DIR\n");
            return arg == "-h" || arg == "--help" ? 0 : 2;
        }
        else
            files.push_back(arg);
    }
    if (files.empty())
    {
        std::fprintf(stderr, "ppe_solvers: no system file given (--help for usage)\n");
        return 2;
    }
    auto wanted = [&](const std::string& name)
    { return only.empty() || std::find(only.begin(), only.end(), name) != only.end(); };
    for (const auto& file : files)
    {
        linsolve::LinearSystem s;
        try
        {
            s = linsolve::read_system(file);
        }
        catch (const std::exception& e)
        {
            std::fprintf(stderr, "ppe_solvers: %s\n", e.what());
            return 2;
        }
        if (spectral)
        {
            // The estimate each level's prolongator is smoothed with (--amg-rho-iterations).
            const linsolve::AmgHierarchy amg(s.a, amg_options);
            std::string rho;
            for (int k = 0; k + 1 < amg.levels(); ++k)
                rho +=
                    fmt::format("{}{:.4f}", k == 0 ? "" : ", ", amg.smoothing_spectral_radius(k));
            std::printf("{\"file\": \"%s\", \"rho_dinv_a\": [%s]}\n", file.c_str(), rho.c_str());
            continue;
        }
        if (profile)
        {
            const double t0 = now();
            const linsolve::AmgHierarchy amg(s.a, amg_options);
            const double total = now() - t0;
            const auto& t = amg.setup_times();
            std::string rows;
            for (const auto r : amg.level_rows())
                rows += (rows.empty() ? "" : ", ") + std::to_string(r);
            // One V-cycle against one product with A (the unit of a Jacobi iteration's cost).
            std::vector<Real> z(s.b.size());
            const int reps = 20;
            double t1 = now();
            for (int k = 0; k < reps; ++k)
                amg.apply(s.b, z);
            const double apply = (now() - t1) / reps;
            t1 = now();
            for (int k = 0; k < reps; ++k)
                linsolve::multiply(s.a, s.b, z);
            const double product = (now() - t1) / reps;
            std::printf("{\"file\": \"%s\", \"levels\": [%s], \"operator_complexity\": %.3f, "
                        "\"setup_s\": %.6g, \"aggregation_s\": %.6g, \"prolongator_s\": %.6g, "
                        "\"galerkin_s\": %.6g, \"coarse_s\": %.6g, \"apply_s\": %.6g, "
                        "\"product_s\": %.6g}\n",
                        file.c_str(), rows.c_str(), amg.operator_complexity(), total, t.aggregation,
                        t.prolongator, t.galerkin, t.coarse, apply, product);
            continue;
        }
        for (int k = 0; k < repeat; ++k)
        {
            for (const char* p : {"jacobi", "ilu0", "amg"})
            {
                if (!wanted(p))
                    continue;
                print(file, s, p, false, run_isph(s, p, false));
                if (warm)
                    print(file, s, p, true, run_isph(s, p, true));
            }
#ifdef ISPH_BENCH_VIENNACL
            if (wanted("viennacl_sa"))
                print(file, s, "viennacl_sa", false,
                      run_viennacl(s, ViennaVariant::smoothed_aggregation));
            if (wanted("viennacl_rs"))
                print(file, s, "viennacl_rs", false, run_viennacl(s, ViennaVariant::classical));
#endif
#ifdef ISPH_BENCH_HYPRE
            if (wanted("hypre_boomeramg"))
                print(file, s, "hypre_boomeramg", false, run_hypre(s));
#endif
        }
    }
#ifdef ISPH_BENCH_HYPRE
    HYPRE_Finalize();
    int finalised = 0;
    MPI_Finalized(&finalised);
    if (!finalised)
        MPI_Finalize();
#endif
    return 0;
}
