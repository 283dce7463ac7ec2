#include "isph/app/case_estimate.hpp"

#include "isph/app/case_to_scheme.hpp"
#include "isph/app/resources.hpp"
#include "isph/core/error.hpp"
#include "isph/scheme/isph_scheme.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace isph::app
{
namespace
{

using std::size_t;

/// The memory model (docs/benchmarks.md, "Memory model of `isph check`"): a fixed part plus bytes
/// per fluid and per wall particle, each a per-particle part (the SoA fields and their last-good
/// copy) and a part per neighbour in a full lattice support (the neighbour list, the PPE row and
/// its AMG hierarchy; a wall particle carries its marker's list, its PPE row and interpolation
/// weights). Coefficients fitted to the peak resident memory of 17 runs (2D dam break and flume, 3D
/// dam break, 1 and 2 threads, 8 800 to 1 513 000 particles, smoothing ratio 1.3, amg with 32-bit
/// columns), with the PPE matrix in single precision; the fit's accuracy is in that section.
struct MemoryModel
{
    double fixed = 5.0e6;
    double fluid = 0, wall = 0;
};
MemoryModel memory_model(const io::CaseConfig& config)
{
    const double support = 2.0 * config.smoothing_ratio;
    const double neighbours =
        config.dimensions == 2 ? 3.14159 * support * support : 4.18879 * std::pow(support, 3);
    MemoryModel m;
    if (config.matrix_precision == "double")
    {
        m.fluid = 690 + 17 * neighbours;
        m.wall = 1000 + neighbours;
    }
    else
    {
        m.fixed = 5.7e6;
        m.fluid = 620 + 13.6 * neighbours;
        m.wall = 660 + 3 * neighbours;
    }
    return m;
}

/// Fluid particles from the regions' volumes alone (before any particle is made), so that a
/// case far too large is refused at once rather than after minutes of set-up.
double approximate_fluid_particles(const io::CaseConfig& config)
{
    double volume = 0;
    for (const auto& r : config.fluid_regions)
    {
        if (r.box)
        {
            double v = 1;
            for (int d = 0; d < config.dimensions; ++d)
                v *= std::max(0.0, r.box->max[us(d)] - r.box->min[us(d)]);
            volume += v;
        }
        else if (r.polygon)
        {
            double area = 0; // shoelace
            const auto& p = r.polygon->vertices;
            for (size_t i = 0; i < p.size(); ++i)
            {
                const auto& a = p[i];
                const auto& b = p[(i + 1) % p.size()];
                area += a[0] * b[1] - b[0] * a[1];
            }
            area = 0.5 * std::abs(area);
            volume += config.dimensions == 3
                          ? area * std::abs(r.polygon->extrude_to - r.polygon->extrude_from)
                          : area;
        }
    }
    return volume / std::pow(config.spacing, config.dimensions);
}

} // namespace

void check_memory_before_setup(const io::CaseConfig& config)
{
    CaseEstimate e;
    e.fluid_particles = static_cast<long>(approximate_fluid_particles(config));
    const auto m = memory_model(config);
    e.memory_bytes = m.fixed + m.fluid * double(e.fluid_particles);
    e.available_bytes = available_memory_bytes();
    check_memory_fits(config, e);
}

template <int Dim>
CaseEstimate estimate_from_setup(const io::CaseConfig& config, const Setup<Dim>& setup)
{
    CaseEstimate e;
    e.fluid_particles = setup.ps.n_fluid;
    e.wall_particles = setup.ps.n_wall;
    e.h = config.smoothing_ratio * config.spacing;
    e.dt = time_step<Dim>(config, e.h, 0.0);
    const sph::Kernel<Dim> kernel(sph::kernel_type_from_name(config.kernel), e.h);
    e.particle_mass = config.density * std::pow(config.spacing, Dim) /
                      scheme::lattice_kernel_sum(kernel, config.spacing);
    const auto m = memory_model(config);
    e.memory_bytes =
        m.fixed + m.fluid * double(e.fluid_particles) + m.wall * double(e.wall_particles);
    e.available_bytes = available_memory_bytes();
    e.steps_estimate = std::ceil((config.end_time - config.start_time) / e.dt);
    return e;
}

template CaseEstimate estimate_from_setup<2>(const io::CaseConfig&, const Setup<2>&);
template CaseEstimate estimate_from_setup<3>(const io::CaseConfig&, const Setup<3>&);

namespace
{

template <int Dim> CaseEstimate estimate_dim(const io::CaseConfig& config, bool check_memory)
{
    if (check_memory)
        check_memory_before_setup(config);
    return estimate_from_setup<Dim>(config, build_setup<Dim>(config));
}

} // namespace

CaseEstimate estimate_case(const io::CaseConfig& config, bool check_memory)
{
    return config.dimensions == 2 ? estimate_dim<2>(config, check_memory)
                                  : estimate_dim<3>(config, check_memory);
}

void check_memory_fits(const io::CaseConfig& config, const CaseEstimate& e)
{
    if (!e.available_bytes || e.memory_bytes <= *e.available_bytes)
        return;
    // Memory scales like dp^-dims: the spacing at which the estimate would fit.
    const double ratio = e.memory_bytes / *e.available_bytes;
    const double spacing = config.spacing * std::pow(ratio, 1.0 / config.dimensions);
    const auto& src = config.spacing_source;
    throw InputError(
        src.file.empty() ? config.file : src.file, src.line, "particles.spacing",
        fmt::format("the case needs about {} ({} particles at {:.0f} B each) but this machine "
                    "has {} available; coarsen particles.spacing from {:g} m to at least {:.3g} "
                    "m, run on a larger machine, or pass --skip-memory-check to try anyway",
                    format_bytes(e.memory_bytes), e.fluid_particles + e.wall_particles,
                    e.memory_bytes / double(e.fluid_particles + e.wall_particles),
                    format_bytes(*e.available_bytes), config.spacing, spacing * 1.001));
}

std::string explain_case(const io::CaseConfig& c, const CaseEstimate& e)
{
    std::string walls;
    for (const auto& w : c.walls)
    {
        const Real beta = w.slip_ratio >= 0 ? w.slip_ratio : c.slip_ratio;
        walls +=
            fmt::format("{}'{}' ({}, beta = {:g}{}{})", walls.empty() ? "" : ", ", w.name,
                        w.side == io::WallSpec::Side::inside ? "container" : "obstacle", beta,
                        w.measure_force ? ", force measured" : "",
                        w.remove_at >= 0 ? fmt::format(", removed at {:g} s", w.remove_at) : "");
    }
    return fmt::format(
        "Case '{}': a {}D incompressible SPH simulation (stabilised ISPH of Asai et al. 2012, "
        "relaxation alpha = {:g}) of water (rho = {:g} kg/m^3, nu = {:g} m^2/s) from t = {:g} s "
        "to {:g} s. {} fluid and {} wall particles at spacing {:g} m, smoothing length h = {:g} m "
        "({} kernel), {} time step {:g} s (about {:.15g} steps). Walls use virtual markers with "
        "the "
        "slip/no-slip blend: {}. {} gauge(s), {} probe(s). Estimated memory {:.1f} MB.",
        c.name, c.dimensions, c.relaxation, c.density, c.kinematic_viscosity, c.start_time,
        c.end_time, e.fluid_particles, e.wall_particles, c.spacing, e.h, c.kernel,
        c.dt ? "fixed" : "adaptive (cap)", e.dt, e.steps_estimate, walls, c.gauges.size(),
        c.probes.size(), e.memory_bytes / 1e6);
}

} // namespace isph::app
