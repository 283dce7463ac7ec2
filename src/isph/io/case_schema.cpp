// io: the case-file schema. Each key of docs/case-format.md is one entry below; the reader
// (case_file.cpp), the --set overrides, the resolved case and the documentation's key tables
// take the key's type, unit, default, range and meaning from it.
#include "isph/io/case_schema.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>

#include <fmt/format.h>

namespace isph::io::schema
{

// ---------------------------------------------------------------------------------------------
// Numbers, ranges and defaults.

namespace
{
constexpr Real inf = std::numeric_limits<Real>::infinity();

/// A number for the docs: "1e-08" written "1e-8", "1e+05" written "1e5"; a power of ten from
/// 1e4 up or 1e-3 down as "1eN".
std::string doc_number(Real v)
{
    if (v > 0)
    {
        const Real k = std::round(std::log10(v));
        if ((k >= 4 || k <= -3) && std::fabs(k) < 300 && std::pow(10.0, k) == v)
            return "1e" + std::to_string(static_cast<int>(k));
    }
    std::string s = plain_number(v);
    const auto e = s.find('e');
    if (e == std::string::npos)
        return s;
    std::string exponent = s.substr(e + 1);
    std::string sign;
    if (!exponent.empty() && (exponent[0] == '+' || exponent[0] == '-'))
    {
        sign = exponent[0] == '-' ? "-" : "";
        exponent.erase(0, 1);
    }
    exponent.erase(0, std::min(exponent.find_first_not_of('0'), exponent.size() - 1));
    return s.substr(0, e) + "e" + sign + exponent;
}
} // namespace

std::string plain_number(Real v)
{
    if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 1e15)
        return std::to_string(static_cast<long long>(v));
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general);
    return std::string(buf, res.ptr);
}

bool Range::is_any() const
{
    return lo == -inf && hi == inf;
}

bool Range::contains(Real v) const
{
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
}

std::string Range::text() const
{
    if (lo == -inf && hi == inf)
        return "must be a finite number";
    if (hi == inf)
        return std::string("must be ") + (lo_open ? "> " : ">= ") + plain_number(lo);
    if (lo == -inf)
        return std::string("must be ") + (hi_open ? "< " : "<= ") + plain_number(hi);
    return std::string("must be in ") + (lo_open ? "(" : "[") + plain_number(lo) + ", " +
           plain_number(hi) + (hi_open ? ")" : "]");
}

std::string Range::doc_text() const
{
    if (lo == -inf && hi == inf)
        return "any";
    if (hi == inf)
        return std::string(lo_open ? "> " : ">= ") + doc_number(lo);
    if (lo == -inf)
        return std::string(hi_open ? "< " : "<= ") + doc_number(hi);
    return std::string(lo_open ? "(" : "[") + doc_number(lo) + ", " + doc_number(hi) +
           (hi_open ? ")" : "]");
}

Range any_number()
{
    return {};
}
Range above(Real lo)
{
    return {lo, inf, true, false};
}
Range at_least(Real lo)
{
    return {lo, inf, false, false};
}
Range closed(Real lo, Real hi)
{
    return {lo, hi, false, false};
}
Range left_open(Real lo, Real hi)
{
    return {lo, hi, true, false};
}
Range right_open(Real lo, Real hi)
{
    return {lo, hi, false, true};
}
Range open_interval(Real lo, Real hi)
{
    return {lo, hi, true, true};
}

Default required()
{
    return {Default::Kind::required, {}, {}};
}
Default none()
{
    return {Default::Kind::none, {}, {}};
}
Default def(Real v)
{
    return {Default::Kind::value, v, v};
}
Default def(int v)
{
    return def(static_cast<long long>(v));
}
Default def(long long v)
{
    return {Default::Kind::value, v, v};
}
Default def(bool v)
{
    return {Default::Kind::value, v, v};
}
Default def(const char* v)
{
    return {Default::Kind::value, std::string(v), std::string(v)};
}
Default def(Point v)
{
    return {Default::Kind::value, v, v};
}
Default by_dimension(Value in_2d, Value in_3d)
{
    return {Default::Kind::value, std::move(in_2d), std::move(in_3d)};
}

// ---------------------------------------------------------------------------------------------
// The tables and keys.

namespace
{
/// WallSpec::side as the strings "inside" / "outside".
Binding wall_side()
{
    return {Owner::wall,
            [](const void* o) -> Value
            {
                return std::string(static_cast<const WallSpec*>(o)->side == WallSpec::Side::inside
                                       ? "inside"
                                       : "outside");
            },
            [](void* o, const Value& v)
            {
                static_cast<WallSpec*>(o)->side = std::get<std::string>(v) == "inside"
                                                      ? WallSpec::Side::inside
                                                      : WallSpec::Side::outside;
            }};
}

using TK = TableSpec::Kind;

std::vector<Key> make_keys()
{
    using C = CaseConfig;
    using R = Resolved;
    return {
        // [case]
        {.table = "case",
         .key = "name",
         .type = Type::name,
         .def = required(),
         .bind = bind<&C::name>(),
         .doc = "name of the case, used in outputs"},
        {.table = "case",
         .key = "dimensions",
         .type = Type::integer,
         .def = required(),
         .choices = {"2", "3"},
         .bind = bind<&C::dimensions>(),
         .doc = "2D (x-z plane) or 3D"},
        {.table = "case",
         .key = "start_time",
         .unit = "s",
         .def = def(0.0),
         .range = at_least(0),
         .bind = bind<&C::start_time>(),
         .doc = "simulation time of the first step"},
        {.table = "case",
         .key = "end_time",
         .unit = "s",
         .def = required(),
         .range = any_number(),
         .bind = bind<&C::end_time>(),
         .doc = "simulation time at which the run ends",
         .doc_range = "> `start_time`"},

        // [fluid]
        {.table = "fluid",
         .key = "density",
         .unit = "kg/m^3",
         .def = def(1000.0),
         .range = left_open(0, 1e5),
         .bind = bind<&C::density>(),
         .doc = "reference density rho_0"},
        {.table = "fluid",
         .key = "kinematic_viscosity",
         .unit = "m^2/s",
         .def = def(1e-6),
         .range = closed(0, 1),
         .bind = bind<&C::kinematic_viscosity>(),
         .doc = "kinematic viscosity nu"},
        {.table = "fluid",
         .key = "gravity",
         .type = Type::point,
         .unit = "m/s^2",
         .def = by_dimension(Point{0, -9.81, 0}, Point{0, 0, -9.81}),
         .bind = bind<&C::gravity>(),
         .doc = "gravitational acceleration"},
        {.table = "fluid",
         .key = "smagorinsky_constant",
         .def = def(0.0),
         .range = closed(0, 0.5),
         .bind = bind<&C::smagorinsky_constant>(),
         .doc = "C_s of the sub-particle-scale eddy viscosity; 0 turns it off"},

        // [particles]
        {.table = "particles",
         .key = "spacing",
         .unit = "m",
         .def = required(),
         .range = above(0),
         .bind = bind<&C::spacing>(),
         .doc = "initial particle spacing dp"},
        {.table = "particles",
         .key = "smoothing_ratio",
         .unit = "h / spacing",
         .def = by_dimension(default_smoothing_ratio(2), default_smoothing_ratio(3)),
         .range = closed(1.0, 2.5),
         .bind = bind<&C::smoothing_ratio>(),
         .doc = "smoothing length h / dp; the defaults are where the default scheme keeps "
                "still-water loads within 1 % (docs/theory.md, \"Kernel\")"},
        {.table = "particles",
         .key = "kernel",
         .type = Type::choice,
         .def = def("cubic_spline"),
         .choices = {"wendland_c2", "cubic_spline"},
         .bind = bind<&C::kernel>(),
         .doc = "smoothing kernel"},
        // The perturbation is written only when one is asked for (a case without one hashes as
        // it would without the keys).
        {.table = "particles",
         .key = "position_jitter",
         .unit = "dp",
         .def = def(0.0),
         .range = closed(0, 0.1),
         .bind = bind<&C::position_jitter>(),
         .resolved = R::by_code,
         .doc = "each component of every initial fluid position moved by a uniform random "
                "amount in [-`position_jitter`, `position_jitter`] dp (ensembles of perturbed "
                "runs, `bench/loads_study.py`)"},
        {.table = "particles",
         .key = "velocity_jitter",
         .unit = "m/s",
         .def = def(0.0),
         .range = closed(0, 10),
         .bind = bind<&C::velocity_jitter>(),
         .resolved = R::by_code,
         .doc = "a uniform random value in [-`velocity_jitter`, `velocity_jitter`] added to each "
                "component of every initial fluid velocity (disturbance tests)"},
        {.table = "particles",
         .key = "jitter_seed",
         .type = Type::integer,
         .def = def(1),
         .min = 0,
         .max = 2147483647,
         .bind = bind<&C::jitter_seed>(),
         .resolved = R::by_code,
         .doc = "seed of both perturbations; the same seed gives the same perturbation, whatever "
                "the thread count (drawn per particle id)"},

        // [time]
        {.table = "time",
         .key = "dt",
         .unit = "s",
         .def = none(),
         .range = above(0),
         .bind = bind<&C::dt>(),
         .resolved = R::if_set,
         .doc = "fixed time step"},
        {.table = "time",
         .key = "cfl",
         .def = none(),
         .range = left_open(0, 1),
         .bind = bind<&C::cfl>(),
         .resolved = R::if_set,
         .doc = "adaptive step: dt = cfl * h / u_max, capped by `max_dt`; what a larger value "
                "costs: docs/theory.md, \"Choosing `cfl`\""},
        {.table = "time",
         .key = "max_dt",
         .unit = "s",
         .def = def(1e-3),
         .range = above(0),
         .bind = bind<&C::max_dt>(),
         .resolved = R::by_code,
         .doc = "upper bound of the adaptive step. Only valid with `cfl`: an error with `dt`",
         .doc_range_more = ", >= `min_dt`"},
        {.table = "time",
         .key = "min_dt",
         .unit = "s",
         .def = def(1e-7),
         .range = above(0),
         .bind = bind<&C::min_dt>(),
         .doc = "the run aborts if the adaptive step would fall below this"},
        {.table = "time",
         .key = "viscous_number",
         .def = def(0.125),
         .range = left_open(0, 0.5),
         .bind = bind<&C::viscous_number>(),
         .doc = "adaptive step: dt <= viscous_number * h^2 / nu"},

        // [ppe]
        {.table = "ppe",
         .key = "relaxation",
         .def = def(0.05),
         .range = closed(0, 1),
         .bind = bind<&C::relaxation>(),
         .doc = "alpha of the relaxed density-invariance source term (Asai et al. 2012); default "
                "from the pre-analysis in docs/theory.md"},
        {.table = "ppe",
         .key = "free_surface_threshold",
         .def = def(0.95),
         .range = open_interval(0, 1),
         .bind = bind<&C::free_surface_threshold>(),
         .doc = "a particle with rho_i / rho_0 below this is on the free surface (p = 0)"},
        {.table = "ppe",
         .key = "tolerance",
         .def = def(1e-8),
         .range = left_open(0, 1e-2),
         .bind = bind<&C::tolerance>(),
         .doc = "relative residual at which the pressure Poisson solve stops"},
        {.table = "ppe",
         .key = "max_iterations",
         .type = Type::integer,
         .def = def(2000),
         .min = 1,
         .max = 1000000,
         .bind = bind<&C::max_iterations>(),
         .doc = "iteration limit of the solver"},
        {.table = "ppe",
         .key = "solver",
         .type = Type::choice,
         .def = def("bicgstab"),
         .choices = {"bicgstab", "gmres"},
         .bind = bind<&C::solver>(),
         .doc = "Krylov solver (docs/linsolve.md)"},
        {.table = "ppe",
         .key = "preconditioner",
         .type = Type::choice,
         .def = def("amg"),
         .choices = {"none", "jacobi", "ilu0", "amg"},
         .bind = bind<&C::preconditioner>(),
         .doc = "preconditioner of the PPE solve (docs/linsolve.md); `\"amg\"` (smoothed-"
                "aggregation algebraic multigrid) keeps the iteration count nearly flat in "
                "resolution and is the fastest measured (docs/benchmarks.md)"},
        {.table = "ppe",
         .key = "pressure_gradient",
         .type = Type::choice,
         .def = def("symmetric"),
         .choices = {"corrected", "hybrid", "symmetric", "difference"},
         .bind = bind<&C::pressure_gradient>(),
         .doc = "pressure gradient of the corrector (docs/theory.md, \"Pressure gradient\"): "
                "`symmetric` = `sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad W`, "
                "momentum-conserving and the energy conjugate of the SPH divergence (the "
                "default: no step adds energy); `hybrid` = `corrected` at free-surface particles, "
                "`symmetric` elsewhere; `corrected` = difference form with kernel-gradient "
                "correction (exact for linear pressure; injects energy in violent flow and needs "
                "`[collision]`); `difference` = uncorrected difference form"},
        {.table = "ppe",
         .key = "clamp_negative_pressure",
         .type = Type::boolean,
         .def = def(true),
         .bind = bind<&C::clamp_negative_pressure>(),
         .doc = "set negative gauge pressure to zero after each PPE solve (docs/theory.md)"},
        // The free-surface consistency keys are written only where they differ from their
        // defaults: the hash of a case that does not use them does not depend on them.
        {.table = "ppe",
         .key = "wall_free_surface",
         .type = Type::boolean,
         .def = def(true),
         .bind = bind<&C::wall_free_surface>(),
         .resolved = R::unless_default,
         .doc = "contact line (docs/theory.md): a wall particle whose marker lies on the free "
                "surface by the fluid's own criterion (`sum_j m_j W(x_v - x_j) < "
                "free_surface_threshold * density`, fluid and walls) gets p = 0, and the "
                "corrected gradient leaves out wall particles with p = 0 given"},
        {.table = "ppe",
         .key = "gradient_reference_density",
         .type = Type::boolean,
         .def = def(true),
         .bind = bind<&C::gradient_reference_density>(),
         .resolved = R::unless_default,
         .doc = "the corrected and difference gradients divide by `density` (rho_0) instead of "
                "the particle's summation density"},
        {.table = "ppe",
         .key = "consistent_laplacian",
         .type = Type::boolean,
         .def = def(true),
         .bind = bind<&C::consistent_laplacian>(),
         .resolved = R::unless_default,
         .doc = "the PPE Laplacian of a particle with a free-surface neighbour is made exact for "
                "linear pressure (same stencil; docs/theory.md)"},
        {.table = "ppe",
         .key = "relaxation_full_support",
         .type = Type::boolean,
         .def = def(false),
         .bind = bind<&C::relaxation_full_support>(),
         .resolved = R::unless_default,
         .doc = "`true`: the density-relaxation term only for particles without a free-surface "
                "neighbour; `false`: for every PPE row (Asai et al. 2012's scheme; it halves the "
                "still tank's pressure noise, docs/theory.md)"},
        {.table = "ppe",
         .key = "amg_reuse_steps",
         .type = Type::integer,
         .def = def(16),
         .min = 1,
         .max = 100,
         .bind = bind<&C::amg_reuse_steps>(),
         .resolved = R::unless_default,
         .written_last = true,
         .doc = "with `\"amg\"`: the hierarchy is kept for up to this many PPE solves and "
                "refreshed to each new matrix, rebuilt early when a solve takes more than "
                "`amg_reuse_slack` iterations above the fresh one (docs/linsolve.md, \"Reuse "
                "across steps\"); 1 builds it every step. Changes the pressure only within "
                "`tolerance`; may change on a restart; a checkpoint holds the kept hierarchy"},
        {.table = "ppe",
         .key = "amg_reuse_slack",
         .type = Type::integer,
         .def = def(4),
         .min = 0,
         .max = 1000,
         .bind = bind<&C::amg_reuse_slack>(),
         .resolved = R::unless_default,
         .written_last = true,
         .doc = "with `\"amg\"`: a kept hierarchy is rebuilt for the next solve when a solve took "
                "more than this many BiCGSTAB iterations above the solve that built it; 0 "
                "rebuilds at the first extra iteration, a large value leaves it to "
                "`amg_reuse_steps`. Changes the pressure only within `tolerance`; may change on "
                "a restart"},
        {.table = "ppe",
         .key = "amg_spectral_radius_steps",
         .type = Type::integer,
         .def = def(12),
         .min = 0,
         .max = 200,
         .bind = bind<&C::amg_spectral_radius_steps>(),
         .resolved = R::unless_default,
         .written_last = true,
         .doc = "with `\"amg\"`: Arnoldi steps estimating each level's spectral radius rho of "
                "D^-1 A, the smoothed prolongator's omega = (4/3) / rho (docs/linsolve.md, "
                "\"AMG\"); 0 takes rho's Gershgorin bound, which on SPH stencils lies far above "
                "rho and costs BiCGSTAB iterations. Changes the pressure only within "
                "`tolerance`; may change on a restart"},
        // The backend keys are written only where they differ from their defaults: the hash of
        // a case that does not use them does not depend on them.
        {.table = "ppe",
         .key = "backend",
         .type = Type::choice,
         .def = def("builtin"),
         .choices = {"builtin", "petsc"},
         .bind = bind<&C::ppe_backend>(),
         .resolved = R::unless_default,
         .written_last = true,
         .doc = "who solves the PPE: `\"builtin\"`, isph's own Krylov solvers and AMG "
                "(`solver`, `preconditioner`); `\"petsc\"`, a PETSc KSP (`petsc_ksp`, "
                "`petsc_pc`, `petsc_options`) to `tolerance` within `max_iterations`, only in "
                "`isph_petsc` (docs/cluster.md). Changes the pressure only within `tolerance`; "
                "may change on a restart"},
        {.table = "ppe",
         .key = "petsc_ksp",
         .type = Type::choice,
         .def = def("bcgs"),
         .choices = {"bcgs", "bcgsl", "gmres", "fgmres"},
         .bind = bind<&C::petsc_ksp>(),
         .resolved = R::unless_default,
         .written_last = true,
         .doc = "with `backend = \"petsc\"`: the Krylov method (PETSc's KSPType; the PPE matrix "
                "is not symmetric), right-preconditioned, stopped on the true residual"},
        {.table = "ppe",
         .key = "petsc_pc",
         .type = Type::choice,
         .def = def("hypre"),
         .choices = {"hypre", "gamg", "jacobi", "ilu", "none"},
         .bind = bind<&C::petsc_pc>(),
         .resolved = R::unless_default,
         .written_last = true,
         .doc = "with `backend = \"petsc\"`: the preconditioner (PETSc's PCType); `\"hypre\"` is "
                "hypre's BoomerAMG with HMIS coarsening, ext+i interpolation (at most 4 a row), "
                "one aggressive level and strength 0.25 unless `petsc_options` say otherwise"},
        {.table = "ppe",
         .key = "petsc_options",
         .type = Type::text,
         .def = def(""),
         .bind = bind<&C::petsc_options>(),
         .resolved = R::unless_default,
         .written_last = true,
         .doc = "with `backend = \"petsc\"`: PETSc options passed through, e.g. `\"-ksp_monitor "
                "-pc_hypre_boomeramg_strong_threshold 0.5\"` (they override the defaults above; "
                "PETSC_OPTIONS in the environment is read too)"},
        // Written unless "double": a case that does not set it hashes as "double".
        {.table = "ppe",
         .key = "matrix_precision",
         .type = Type::choice,
         .def = def("single"),
         .choices = {"single", "double"},
         .bind = bind<&C::matrix_precision>(),
         .resolved = R::by_code,
         .written_last = true,
         .doc = "stored precision of the PPE matrix's values; every product, sum and solve is "
                "double either way, and the AMG's coarse levels are always double. `\"single\"` "
                "rounds each coefficient to 24 bits (6e-8 relative, far below the SPH "
                "discretisation's error) and takes about 15 % off the 3D memory peak "
                "(docs/linsolve.md, \"Precision of the stored matrices\")"},
        {.table = "ppe",
         .key = "free_surface_divergence",
         .def = def(0.75),
         .range = right_open(0, 1),
         .bind = bind<&C::free_surface_divergence>(),
         .doc = "a particle is also on the free surface where its position divergence `-sum_j "
                "V_j r_ij . grad W` (D with a full support) is below this fraction of D (Lee et "
                "al. 2008): catches sparse, one-sided supports whose summation density still "
                "reads near rho_0 (splash); 0 turns it off"},
        {.table = "ppe",
         .key = "free_surface_condition",
         .type = Type::choice,
         .def = def("physical"),
         .choices = {"physical", "particle"},
         .bind = bind<&C::free_surface_condition>(),
         .doc = "`physical`: p = 0 on the physical surface `free_surface_offset` dp outside each "
                "free-surface particle along its outward normal, a Robin row `p_i + d n . "
                "grad(p)_i = 0` (still water reads rho g (H - z) with H the filled depth); "
                "`particle`: the Dirichlet p = 0 on the free-surface particles themselves (the "
                "surface then sits dp/2 below the filled height)"},
        {.table = "ppe",
         .key = "free_surface_offset",
         .unit = "dp",
         .def = def(0.5),
         .range = left_open(0, 1),
         .bind = bind<&C::free_surface_offset>(),
         .doc = "`physical`: distance d of the surface from a free-surface particle's centre"},

        // [collision]
        {.table = "collision",
         .key = "distance",
         .unit = "dp",
         .def = def(0.0),
         .range = right_open(0, 1),
         .bind = bind<&C::collision_distance>(),
         .doc = "pairs closer than `distance * particles.spacing` collide; 0 turns collision "
                "off, 0.8 is the still-water set's value"},

        // [shifting]
        {.table = "shifting",
         .key = "enabled",
         .type = Type::boolean,
         .def = def(false),
         .bind = bind<&C::shifting>(),
         .doc = "shift the fluid particles after each move"},
        {.table = "shifting",
         .key = "coefficient",
         .def = def(2.0),
         .range = left_open(0, 10),
         .bind = bind<&C::shifting_coefficient>(),
         .doc = "A in `D = A h \\|u\\| dt`"},
        {.table = "shifting",
         .key = "max_shift",
         .unit = "dp",
         .def = def(0.1),
         .range = left_open(0, 0.5),
         .bind = bind<&C::shifting_max>(),
         .doc = "largest shift of a particle in one step, in units of the spacing"},

        // [boundary]
        {.table = "boundary",
         .key = "slip_ratio",
         .def = def(0.8),
         .range = closed(0, 1),
         .bind = bind<&C::slip_ratio>(),
         .doc = "beta, the default slip ratio of every wall (0 = no-slip, 1 = free slip)"},
        {.table = "boundary",
         .key = "wall_layers",
         .type = Type::integer,
         .def = def(3),
         .min = 1,
         .max = 8,
         .bind = bind<&C::wall_layers>(),
         .doc = "number of layers of wall particles. The layers must fill the kernel support "
                "(radius 2 h): 3 up to `smoothing_ratio` 1.5 (the defaults are 1.2 and 1.3), 4 "
                "above; fewer are refused, naming both keys",
         .doc_range = "[ceil(2 h / dp), 8]"},
        {.table = "boundary",
         .key = "wall_guard",
         .unit = "dp",
         .def = def(0.25),
         .range = closed(0, 0.5),
         .bind = bind<&C::wall_guard>(),
         .doc = "a fluid particle may not come closer than this to a wall surface (it is held "
                "there and loses its velocity into the wall; docs/theory.md, step 9), against "
                "each wall near it; its momentum is the guard part of the body load, its energy "
                "is in series.csv `correction_energy_J`; 0 turns the guard off"},

        // [[fluid_region]]
        {.table = "fluid_region",
         .key = "box",
         .type = Type::shape,
         .unit = "m",
         .resolved = R::by_code,
         .doc = "axis-aligned box",
         .doc_type = "inline table `{ min = [..], max = [..] }`",
         .doc_range = "`min` < `max` in every component. Each array has `dimensions` numbers"},
        {.table = "fluid_region",
         .key = "polygon",
         .type = Type::shape,
         .unit = "m",
         .resolved = R::by_code,
         .doc = "polygon in the x-z plane",
         .doc_type = "array of `[x, z]`",
         .doc_range = "at least 3 vertices, non-zero area"},
        {.table = "fluid_region",
         .key = "extrude",
         .type = Type::shape,
         .unit = "m",
         .resolved = R::by_code,
         .doc = "y extent of a polygon. **Required in 3D for a polygon**. An error in 2D and "
                "with a box",
         .doc_type = "inline table `{ axis = \"y\", from = .., to = .. }`",
         .doc_range = "3D only. `axis` must be `\"y\"` (the default), `from` < `to`"},
        {.table = "fluid_region",
         .key = "velocity",
         .type = Type::point,
         .unit = "m/s",
         .def = def(Point{0, 0, 0}),
         .bind = bind<&FluidRegionSpec::velocity>(),
         .resolved = R::unless_default,
         .doc = "initial velocity of the region's fluid (a lattice point in two regions takes "
                "the first region's)",
         .doc_default = "zero"},
        {.table = "fluid_region",
         .key = "around_obstacles",
         .type = Type::boolean,
         .def = def(false),
         .bind = bind<&FluidRegionSpec::around_obstacles>(),
         .resolved = R::unless_default,
         .doc = "fill the region around the obstacles inside it (walls with `side = "
                "\"outside\"`, e.g. a submerged body): their solid is left out. `false`: a "
                "region overlapping a wall is refused"},

        // [[wall]]
        {.table = "wall",
         .key = "name",
         .type = Type::name,
         .def = required(),
         .bind = bind<&WallSpec::name>(),
         .doc = "name used in forces.csv and in `--set wall.<name>.key`",
         .doc_range_more = ", unique among walls"},
        {.table = "wall",
         .key = "box",
         .type = Type::shape,
         .unit = "m",
         .resolved = R::by_code,
         .doc = "shape of the wall: a box",
         .doc_type = "see `[[fluid_region]]`",
         .doc_range = "exactly one of `box`, `polygon` and `mesh`"},
        {.table = "wall",
         .key = "polygon",
         .type = Type::shape,
         .unit = "m",
         .resolved = R::by_code,
         .doc = "shape of the wall: a polygon",
         .doc_type = "see `[[fluid_region]]`",
         .doc_range = "exactly one of `box`, `polygon` and `mesh`"},
        {.table = "wall",
         .key = "extrude",
         .type = Type::shape,
         .unit = "m",
         .resolved = R::by_code,
         .doc = "y extent of a polygon wall",
         .doc_type = "see `[[fluid_region]]`",
         .doc_range = "3D only, with a `polygon`"},
        {.table = "wall",
         .key = "mesh",
         .type = Type::shape,
         .resolved = R::by_code,
         .doc = "shape of the wall: a closed triangle mesh file (binary or ASCII STL, OBJ), "
                "placed by `mesh_scale`, then `mesh_rotation`, then `mesh_translation`; checked "
                "to bound a solid (docs/geometry.md). **3D only**",
         .doc_type = "string (a file name, relative to the case file)",
         .doc_range = "exactly one of `box`, `polygon` and `mesh`; `.stl` or `.obj`"},
        {.table = "wall",
         .key = "mesh_scale",
         .def = def(1.0),
         .range = above(0),
         .bind = bind<&WallSpec::mesh_scale>(),
         .resolved = R::by_code,
         .doc = "factor from the mesh file's unit to metres (0.001 for a file in millimetres)",
         .doc_range_more = ", with a `mesh`"},
        {.table = "wall",
         .key = "mesh_rotation",
         .type = Type::point,
         .unit = "deg",
         .def = def(Point{0, 0, 0}),
         .bind = bind<&WallSpec::mesh_rotation>(),
         .resolved = R::by_code,
         .doc = "rotation of the scaled mesh about the x, y and z axes through the origin, "
                "applied in that order (x first)",
         .doc_default = "`[0, 0, 0]`",
         .doc_range = "any, with a `mesh`"},
        {.table = "wall",
         .key = "mesh_translation",
         .type = Type::point,
         .unit = "m",
         .def = def(Point{0, 0, 0}),
         .bind = bind<&WallSpec::mesh_translation>(),
         .resolved = R::by_code,
         .doc = "translation of the scaled, rotated mesh",
         .doc_default = "`[0, 0, 0]`",
         .doc_range = "any, with a `mesh`"},
        {.table = "wall",
         .key = "side",
         .type = Type::choice,
         .def = required(),
         .choices = {"inside", "outside"},
         .bind = wall_side(),
         .doc = "`\"inside\"`: a container (fluid inside the shape, wall particles outside it). "
                "`\"outside\"`: an obstacle (fluid outside the shape, wall particles inside it); "
                "an obstacle thinner than `particles.spacing` holds no layer of wall particles "
                "and is refused"},
        {.table = "wall",
         .key = "open_top",
         .type = Type::boolean,
         .def = def(false),
         .bind = bind<&WallSpec::open_top>(),
         .resolved = R::by_code,
         .doc = "container without a lid (wall particles only below max z)",
         .doc_range = "`true` only with `side = \"inside\"`"},
        {.table = "wall",
         .key = "slip_ratio",
         .def = def(-1.0),
         .range = closed(0, 1),
         .bind = bind<&WallSpec::slip_ratio>(),
         .resolved = R::by_code,
         .doc = "beta of this wall",
         .doc_default = "`boundary.slip_ratio` (stored as -1)"},
        {.table = "wall",
         .key = "measure_force",
         .type = Type::boolean,
         .def = def(false),
         .bind = bind<&WallSpec::measure_force>(),
         .doc = "write the fluid's force (and moment) on this wall to forces.csv"},
        {.table = "wall",
         .key = "moment_point",
         .type = Type::point,
         .unit = "m",
         .def = none(),
         .bind = bind<&WallSpec::moment_point>(),
         .resolved = R::if_set,
         .note = "centroid of the shape's x-z section",
         .doc = "reference point of the moment"},
        {.table = "wall",
         .key = "remove_at",
         .unit = "s",
         .def = def(-1.0),
         .range = at_least(0),
         .bind = bind<&WallSpec::remove_at>(),
         .resolved = R::unless_default,
         .note = "never",
         .doc = "time at which the wall is removed (e.g. a gate opened at once)",
         .doc_default = "never (stored as -1)"},
        {.table = "wall",
         .key = "motion",
         .type = Type::choice,
         .def = def("fixed"),
         .choices = {"fixed", "prescribed", "free"},
         .bind = bind<&WallSpec::motion>(),
         .resolved = R::unless_default,
         .doc = "`\"fixed\"`; `\"prescribed\"`: the wall translates rigidly by `motion_law`; "
                "`\"free\"`: a rigid body (an obstacle) moved by the fluid's load, gravity and "
                "its `[[wall.support]]` entries (docs/bodies.md); fluid never passes it"},
        {.table = "wall",
         .key = "motion_law",
         .type = Type::choice,
         .def = none(),
         .choices = {"constant_velocity", "table", "sinusoid"},
         .bind = bind<&WallSpec::motion_law>(),
         .resolved = R::if_set,
         .doc = "the prescribed translation: `motion_velocity` from `motion_start` to "
                "`motion_end`; piecewise linear between the rows of `motion_table`; or "
                "`motion_amplitude` (sin(2 pi (t - motion_start) / motion_period + motion_phase) "
                "- sin(motion_phase)), a piston wave maker",
         .doc_range_more = "; required with `motion = \"prescribed\"`"},
        {.table = "wall",
         .key = "motion_velocity",
         .type = Type::point,
         .unit = "m/s",
         .def = none(),
         .bind = bind<&WallSpec::motion_velocity>(),
         .resolved = R::if_set,
         .doc = "velocity of `motion_law = \"constant_velocity\"`",
         .doc_default = "required with that law"},
        {.table = "wall",
         .key = "motion_start",
         .unit = "s",
         .def = def(0.0),
         .range = at_least(0),
         .bind = bind<&WallSpec::motion_start>(),
         .resolved = R::unless_default,
         .doc = "time the constant-velocity or sinusoidal motion starts (at rest before)"},
        {.table = "wall",
         .key = "motion_end",
         .unit = "s",
         .def = none(),
         .range = above(0),
         .bind = bind<&WallSpec::motion_end>(),
         .resolved = R::if_set,
         .doc = "time the constant-velocity or sinusoidal motion ends (at rest where it stopped "
                "after)",
         .doc_default = "never",
         .doc_range_more = ", > `motion_start`"},
        {.table = "wall",
         .key = "motion_amplitude",
         .type = Type::point,
         .unit = "m",
         .def = none(),
         .bind = bind<&WallSpec::motion_amplitude>(),
         .resolved = R::if_set,
         .doc = "amplitude of `motion_law = \"sinusoid\"`",
         .doc_default = "required with that law"},
        {.table = "wall",
         .key = "motion_period",
         .unit = "s",
         .def = none(),
         .range = above(0),
         .bind = bind<&WallSpec::motion_period>(),
         .resolved = R::if_set,
         .doc = "period of `motion_law = \"sinusoid\"`",
         .doc_default = "required with that law"},
        {.table = "wall",
         .key = "motion_phase",
         .unit = "rad",
         .def = def(0.0),
         .range = any_number(),
         .bind = bind<&WallSpec::motion_phase>(),
         .resolved = R::unless_default,
         .doc = "phase of `motion_law = \"sinusoid\"`"},
        {.table = "wall",
         .key = "motion_table",
         .type = Type::shape,
         .unit = "s, m",
         .resolved = R::by_code,
         .doc = "rows `[t, dx, dz]` (3D: `[t, dx, dy, dz]`) of `motion_law = \"table\"`: the "
                "displacement from the set-up position at time t, times strictly increasing, at "
                "least two rows; at rest at the first row's displacement before it and at the "
                "last's after it",
         .doc_type = "array of arrays of 1 + `dimensions` floats",
         .doc_range = "required with that law"},

        {.table = "wall",
         .key = "motion_table_file",
         .type = Type::shape,
         .resolved = R::by_code,
         .doc = "the rows of `motion_law = \"table\"` from a CSV file (relative to the case "
                "file's folder): a row of t, dx, dz (3D: t, dx, dy, dz) per line, `#` comments "
                "and one header line allowed; the resolved case holds its rows",
         .doc_type = "string (a file name)",
         .doc_range = "with that law, instead of `motion_table`"},
        {.table = "wall",
         .key = "density",
         .unit = "kg/m^3",
         .def = none(),
         .range = above(0),
         .bind = bind<&WallSpec::density>(),
         .resolved = R::if_set,
         .doc = "a free wall's density: its mass, centre of mass and inertia follow from its "
                "shape",
         .doc_default = "give `density` or `mass` with `motion = \"free\"`"},
        {.table = "wall",
         .key = "mass",
         .unit = "kg (2D: kg/m)",
         .def = none(),
         .range = above(0),
         .bind = bind<&WallSpec::mass>(),
         .resolved = R::if_set,
         .doc = "a free wall's mass (centre of mass and inertia those of its shape filled "
                "uniformly)",
         .doc_default = "give `density` or `mass` with `motion = \"free\"`"},
        {.table = "wall",
         .key = "added_mass",
         .unit = "kg (2D: kg/m)",
         .def = none(),
         .range = at_least(0),
         .bind = bind<&WallSpec::added_mass>(),
         .resolved = R::if_set,
         .doc = "a free wall's added-mass stabilisation of the fluid-body coupling "
                "(docs/theory.md, \"Free bodies\"): stable when it exceeds half the excess of "
                "the body's true added mass over its mass; 0 turns it off",
         .doc_default = "3 x fluid density x the wall's volume"},
        {.table = "wall",
         .key = "friction",
         .def = def(0.5),
         .range = at_least(0),
         .bind = bind<&WallSpec::friction>(),
         .resolved = R::unless_default,
         .doc = "a free wall's Coulomb friction coefficient against the bed (its supports have "
                "their own)"},
        {.table = "wall",
         .key = "substeps",
         .type = Type::integer,
         .def = def(20),
         .min = 1,
         .max = 10000,
         .bind = bind<&WallSpec::substeps>(),
         .resolved = R::unless_default,
         .doc = "rigid-body sub-steps per fluid step of a free wall (contact and friction); the "
                "largest over the free walls is taken"},
        {.table = "wall",
         .key = "support",
         .type = Type::shape,
         .resolved = R::by_code,
         .doc = "`[[wall.support]]` entries of a free wall: its bearings and stoppers (table "
                "`support` below)",
         .doc_type = "array of tables",
         .doc_range = "free walls only"},

        // [[wall.support]]
        {.table = "support",
         .key = "name",
         .type = Type::name,
         .def = required(),
         .bind = bind<&SupportSpec::name>(),
         .resolved = R::always,
         .doc = "the support's name (unique within its wall; bodies.csv columns)"},
        {.table = "support",
         .key = "min",
         .type = Type::point,
         .unit = "m",
         .def = required(),
         .bind = bind<&SupportSpec::min>(),
         .resolved = R::always,
         .doc = "lowest corner of the support's box"},
        {.table = "support",
         .key = "max",
         .type = Type::point,
         .unit = "m",
         .def = required(),
         .bind = bind<&SupportSpec::max>(),
         .resolved = R::always,
         .doc = "highest corner of the support's box (2D: the box spans the whole width)"},
        {.table = "support",
         .key = "friction",
         .def = def(0.5),
         .range = at_least(0),
         .bind = bind<&SupportSpec::friction>(),
         .resolved = R::always,
         .doc = "Coulomb friction coefficient between the wall and this support"},
        {.table = "support",
         .key = "capacity",
         .unit = "N (2D: N/m)",
         .def = def(0.0),
         .range = at_least(0),
         .bind = bind<&SupportSpec::capacity>(),
         .resolved = R::unless_default,
         .doc = "normal force above which the support breaks (a shear key's capacity); 0: it "
                "never breaks"},

        // [[gauge]]
        {.table = "gauge",
         .key = "name",
         .type = Type::name,
         .def = required(),
         .bind = bind<&GaugeSpec::name>(),
         .doc = "column name in gauges.csv",
         .doc_range_more = ", unique among gauges"},
        {.table = "gauge",
         .key = "x",
         .unit = "m",
         .def = required(),
         .range = any_number(),
         .bind = bind<&GaugeSpec::x>(),
         .doc = "x of the line"},
        {.table = "gauge",
         .key = "y",
         .unit = "m",
         .def = required(),
         .range = any_number(),
         .bind = bind<&GaugeSpec::y>(),
         .resolved = R::by_code,
         .doc = "y of the line",
         .doc_default = "required in 3D",
         .doc_range = "any. **An error in 2D**"},
        {.table = "gauge",
         .key = "arrival_depth",
         .unit = "m",
         .def = def(0.005),
         .range = above(0),
         .bind = bind<&GaugeSpec::arrival_depth>(),
         .resolved = R::unless_default,
         .doc = "the gauge's arrival (`arrival_time_s` in summary.json) is the first time the "
                "water depth on its line, the level above the bed, reaches this "
                "(docs/outputs.md)",
         .doc_range = "(0, H), H the domain's height: the lowest to the highest z of the walls "
                      "and fluid regions"},

        // [[probe]]
        {.table = "probe",
         .key = "name",
         .type = Type::name,
         .def = required(),
         .bind = bind<&ProbeSpec::name>(),
         .doc = "column name in probes.csv",
         .doc_range_more = ", unique among probes"},
        {.table = "probe",
         .key = "position",
         .type = Type::point,
         .unit = "m",
         .def = required(),
         .bind = bind<&ProbeSpec::position>(),
         .doc = "point where the pressure is sampled",
         .doc_range = "in the domain, not inside a wall's solid (unless `wall` is given)"},
        {.table = "probe",
         .key = "wall",
         .type = Type::name,
         .def = none(),
         .bind = bind<&ProbeSpec::wall>(),
         .resolved = R::if_set,
         .doc = "a pressure sensor on that wall: the pressure at the wall's surface point "
                "nearest to `position`, read as the `\"surface\"` force method reads it (the "
                "marker interpolation dp/2 into the fluid carried to the wall by the Neumann "
                "condition; docs/theory.md, \"Fluid force on a body\"). Without it the probe is "
                "the Shepard average over fluid and wall particles at `position`",
         .doc_default = "none",
         .doc_range = "the name of a `[[wall]]`; `position` within one kernel support (2h) of "
                      "its surface"},

        // [measure]
        {.table = "measure",
         .key = "filter_cutoff_hz",
         .unit = "Hz",
         .def = def(15.0),
         .range = left_open(0, 1e4),
         .bind = bind<&C::filter_cutoff_hz>(),
         .doc = "cut-off of the zero-phase Butterworth low-pass filter applied to forces"},
        {.table = "measure",
         .key = "filter_order",
         .type = Type::integer,
         .def = def(2),
         .min = 1,
         .max = 8,
         .bind = bind<&C::filter_order>(),
         .doc = "Butterworth order (applied forward and backward)"},
        {.table = "measure",
         .key = "front_min_depth",
         .unit = "m",
         .def = def(-1.0),
         .range = above(0),
         .bind = bind<&C::front_min_depth>(),
         .resolved = R::by_code,
         .written_last = true,
         .doc = "the bore front (series.csv `front_x_m`, summary.json `front_arrival_time_s`) is "
                "where the water depth exceeds this",
         .doc_default = "2 * `particles.spacing` (stored as -1)"},
        {.table = "measure",
         .key = "front_origin_x",
         .unit = "m",
         .def = none(),
         .range = any_number(),
         .bind = bind<&C::front_origin_x>(),
         .resolved = R::if_set,
         .written_last = true,
         .note = "max x of the initial fluid",
         .doc = "x from which the front speed is measured"},
        {.table = "measure",
         .key = "force_method",
         .type = Type::choice,
         .def = def("surface"),
         .choices = {"surface", "pairs"},
         .bind = bind<&C::force_method>(),
         .doc = "pressure part of the force on walls with `measure_force`: `\"surface\"` "
                "integrates the pressure, interpolated at the wall's exact surface, over surface "
                "elements of size dp; `\"pairs\"` sums the fluid-wall pair terms of the "
                "symmetric gradient, the momentum the fluid exchanges with the wall "
                "(docs/theory.md, \"Fluid force on a body\", says where they differ)"},

        // [output]
        {.table = "output",
         .key = "vtk_interval",
         .unit = "s",
         .def = def(0.02),
         .range = at_least(0),
         .bind = bind<&C::vtk_interval>(),
         .doc = "interval between VTK frames; 0 writes no frames"},
        {.table = "output",
         .key = "series_interval",
         .unit = "s",
         .def = def(1e-3),
         .range = above(0),
         .bind = bind<&C::series_interval>(),
         .doc = "interval between the rows of the series, gauges, probes and forces CSV files"},
        {.table = "output",
         .key = "write_markers",
         .type = Type::boolean,
         .def = def(false),
         .bind = bind<&C::write_markers>(),
         .doc = "also write markers.pvd"},
        {.table = "output",
         .key = "checkpoint_interval",
         .unit = "s",
         .def = def(0.0),
         .range = at_least(0),
         .bind = bind<&C::checkpoint_interval>(),
         .doc = "interval of simulated time between checkpoints (docs/running.md); 0 writes none"},
        {.table = "output",
         .key = "checkpoint_wall_interval",
         .unit = "s",
         .def = def(0.0),
         .range = at_least(0),
         .bind = bind<&C::checkpoint_wall_interval>(),
         .doc = "wall-clock interval between checkpoints; 0 writes none"},
        {.table = "output",
         .key = "checkpoint_keep",
         .type = Type::integer,
         .def = def(3),
         .min = 0,
         .max = 1000000,
         .bind = bind<&C::checkpoint_keep>(),
         .doc = "newest checkpoints kept on disk; older ones are deleted after each new one",
         .doc_range_more = "; 0 keeps all"},

        // [checks]
        {.table = "checks",
         .key = "max_speed",
         .unit = "m/s",
         .def = def(0.0),
         .range = at_least(0),
         .bind = bind<&C::max_speed>(),
         .resolved = R::unless_default,
         .note = "automatic, 20 sqrt(g H) with H the initial fluid height",
         .doc = "a fluid particle faster than this aborts the run",
         .doc_default = "20 sqrt(g H), H the initial fluid height (stored as 0)",
         .doc_range_more = "; 0 = automatic"},
        // 3, not lower: density summation at a fluid particle pressed into a concave wall corner
        // reaches 1.53 rho_0 in a healthy run (the flume's girder corner at t = 3.8 s).
        {.table = "checks",
         .key = "max_density_ratio",
         .def = def(3.0),
         .range = left_open(1, 100),
         .bind = bind<&C::max_density_ratio>(),
         .doc = "a fluid particle with rho / rho_0 above this aborts the run (density summation "
                "reaches 1.5 at concave wall corners in healthy runs, hence 3)"},

        // box = { min, max } and extrude = { axis, from, to } inside a fluid region or wall
        {.table = "box",
         .key = "min",
         .type = Type::point,
         .unit = "m",
         .def = required(),
         .doc = "lowest corner"},
        {.table = "box",
         .key = "max",
         .type = Type::point,
         .unit = "m",
         .def = required(),
         .doc = "highest corner"},
        {.table = "extrude",
         .key = "axis",
         .type = Type::choice,
         .def = def("y"),
         .choices = {"y"},
         .doc = "axis of the extrusion"},
        {.table = "extrude",
         .key = "from",
         .unit = "m",
         .def = required(),
         .range = any_number(),
         .doc = "y of the first end face"},
        {.table = "extrude",
         .key = "to",
         .unit = "m",
         .def = required(),
         .range = any_number(),
         .doc = "y of the second end face"},
    };
}
} // namespace

const std::vector<TableSpec>& tables()
{
    static const std::vector<TableSpec> list{
        {"case", TK::plain, false},         {"fluid", TK::plain, false},
        {"particles", TK::plain, false},    {"time", TK::plain, false},
        {"ppe", TK::plain, false},          {"collision", TK::plain, false},
        {"shifting", TK::plain, true},      {"boundary", TK::plain, false},
        {"fluid_region", TK::array, false}, {"wall", TK::array, false},
        {"gauge", TK::array, false},        {"probe", TK::array, false},
        {"measure", TK::plain, false},      {"output", TK::plain, false},
        {"checks", TK::plain, false},       {"box", TK::sub, false},
        {"extrude", TK::sub, false},        {"support", TK::sub, false},
    };
    return list;
}

const std::vector<Key>& keys()
{
    static const std::vector<Key> list = make_keys();
    return list;
}

const std::vector<const Key*>& keys_of(std::string_view table)
{
    static const std::map<std::string, std::vector<const Key*>, std::less<>> by_table = []
    {
        std::map<std::string, std::vector<const Key*>, std::less<>> m;
        for (const auto& t : tables())
            m[std::string(t.name)];
        for (const auto& k : keys())
            m[std::string(k.table)].push_back(&k);
        return m;
    }();
    static const std::vector<const Key*> empty;
    const auto it = by_table.find(table);
    return it == by_table.end() ? empty : it->second;
}

const Key& key(std::string_view table, std::string_view key)
{
    for (const Key* k : keys_of(table))
        if (k->key == key)
            return *k;
    throw std::logic_error("case schema: no key " + std::string(table) + "." + std::string(key));
}

// ---------------------------------------------------------------------------------------------
// TOML text.

std::string toml_real(Real v)
{
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general);
    std::string s(buf, res.ptr);
    if (s.find_first_of(".eEn") == std::string::npos)
        s += ".0";
    return s;
}

std::string toml_string(std::string_view s)
{
    std::string out = "\"";
    for (const char c : s)
    {
        switch (c)
        {
        case '"':
            out += "\\\"";
            break;
        case '\\':
            out += "\\\\";
            break;
        case '\n':
            out += "\\n";
            break;
        case '\t':
            out += "\\t";
            break;
        case '\r':
            out += "\\r";
            break;
        default:
            if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
            {
                char buf[8];
                std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
                out += buf;
            }
            else
                out += c;
        }
    }
    return out + "\"";
}

std::string toml_text(const Value& v, int dimensions)
{
    if (const auto* r = std::get_if<Real>(&v))
        return toml_real(*r);
    if (const auto* i = std::get_if<long long>(&v))
        return std::to_string(*i);
    if (const auto* b = std::get_if<bool>(&v))
        return *b ? "true" : "false";
    if (const auto* s = std::get_if<std::string>(&v))
        return toml_string(*s);
    if (const auto* p = std::get_if<Point>(&v))
    {
        // fmt rather than operator+ chains: GCC 12 reports a false -Wrestrict in those.
        if (dimensions == 3)
            return fmt::format("[{}, {}, {}]", toml_real((*p)[0]), toml_real((*p)[1]),
                               toml_real((*p)[2]));
        return fmt::format("[{}, {}]", toml_real((*p)[0]), toml_real((*p)[1]));
    }
    return "";
}

// ---------------------------------------------------------------------------------------------
// Documentation.

namespace
{
std::string doc_value(const Value& v, int dimensions)
{
    if (const auto* r = std::get_if<Real>(&v))
        return doc_number(*r);
    if (const auto* i = std::get_if<long long>(&v))
        return std::to_string(*i);
    if (const auto* b = std::get_if<bool>(&v))
        return *b ? "`true`" : "`false`";
    if (const auto* s = std::get_if<std::string>(&v))
        return "`" + toml_string(*s) + "`";
    if (const auto* p = std::get_if<Point>(&v))
    {
        std::string s = "`[";
        for (int i = 0; i < dimensions; ++i)
            s += (i == 0 ? "" : ", ") + doc_number((*p)[static_cast<std::size_t>(i)]);
        return s + "]`";
    }
    return "–";
}

std::string doc_type(const Key& k)
{
    if (!k.doc_type.empty())
        return std::string(k.doc_type);
    switch (k.type)
    {
    case Type::real:
        return "float";
    case Type::integer:
        return "integer";
    case Type::boolean:
        return "bool";
    case Type::choice:
    case Type::name:
    case Type::text:
        return "string";
    case Type::point:
        return "array of `dimensions` floats";
    case Type::shape:
        break;
    }
    return "–";
}

std::string doc_default(const Key& k)
{
    if (!k.doc_default.empty())
        return std::string(k.doc_default);
    switch (k.def.kind)
    {
    case Default::Kind::required:
        return "required";
    case Default::Kind::none:
        return k.note.empty() ? "–" : std::string(k.note);
    case Default::Kind::value:
        break;
    }
    if (k.def.in_2d == k.def.in_3d && !std::holds_alternative<Point>(k.def.in_2d))
        return doc_value(k.def.in_2d, 2);
    return doc_value(k.def.in_2d, 2) + " (2D), " + doc_value(k.def.in_3d, 3) + " (3D)";
}

std::string doc_range(const Key& k)
{
    if (!k.doc_range.empty())
        return std::string(k.doc_range) + std::string(k.doc_range_more);
    std::string s;
    switch (k.type)
    {
    case Type::real:
        s = k.range.doc_text();
        break;
    case Type::integer:
        if (!k.choices.empty())
            for (const auto c : k.choices)
                s += (s.empty() ? "" : " or ") + std::string(c);
        else
            s = "[" + std::to_string(k.min) + ", " + std::to_string(k.max) + "]";
        break;
    case Type::boolean:
        s = "`true`, `false`";
        break;
    case Type::choice:
        for (const auto c : k.choices)
            s += (s.empty() ? "`" : ", `") + toml_string(c) + "`";
        break;
    case Type::name:
        s = "`[A-Za-z0-9_-]+`";
        break;
    case Type::text:
        s = "any";
        break;
    case Type::point:
        s = "any";
        break;
    case Type::shape:
        s = "–";
        break;
    }
    return s + std::string(k.doc_range_more);
}

constexpr std::string_view begin_marker = "<!-- schema-table: ";
constexpr std::string_view end_marker = "<!-- end schema-table -->";
} // namespace

std::string markdown_table(std::string_view table)
{
    std::string s = "| key | type | unit | default | valid range | meaning |\n"
                    "|---|---|---|---|---|---|\n";
    for (const Key* k : keys_of(table))
        s += fmt::format("| `{}` | {} | {} | {} | {} | {} |\n", k->key, doc_type(*k),
                         k->unit.empty() ? "–" : std::string(k->unit), doc_default(*k),
                         doc_range(*k), k->doc);
    return s;
}

std::string with_generated_tables(const std::string& doc)
{
    std::string out;
    std::size_t pos = 0;
    while (true)
    {
        const std::size_t b = doc.find(begin_marker, pos);
        if (b == std::string::npos)
            break;
        const std::size_t name_begin = b + begin_marker.size();
        const std::size_t name_end = doc.find(" -->", name_begin);
        const std::size_t e = doc.find(end_marker, name_begin);
        if (name_end == std::string::npos || e == std::string::npos || name_end > e)
            throw std::runtime_error("unterminated \"" + std::string(begin_marker) + "\" block");
        const std::string name = doc.substr(name_begin, name_end - name_begin);
        if (keys_of(name).empty())
            throw std::runtime_error("\"" + std::string(begin_marker) + name +
                                     " -->\": no such table in the case schema");
        const std::size_t line_end = doc.find('\n', name_end);
        out += doc.substr(pos, line_end + 1 - pos);
        out += markdown_table(name);
        pos = e;
        out += doc.substr(pos, end_marker.size());
        pos += end_marker.size();
    }
    return out + doc.substr(pos);
}

} // namespace isph::io::schema
