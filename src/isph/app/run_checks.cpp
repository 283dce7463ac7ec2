#include "isph/app/run_checks.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace isph::app
{
namespace
{

template <int Dim> std::string vec_string(const Vec<Dim>& v)
{
    std::string s;
    for (int d = 0; d < Dim; ++d)
        s += fmt::format("{}{:.4g}", d ? ", " : "", v[d]);
    return s;
}

} // namespace

template <int Dim>
RunChecks<Dim>::RunChecks(const io::CaseConfig& config, const Setup<Dim>& setup)
    : config_(config), setup_(setup)
{
    const auto& ps = setup.ps;
    for (Index i = 0; i < ps.n_fluid; ++i)
        initial_speed_ = std::max(initial_speed_, ps.velocity[us(i)].norm());
}

template <int Dim>
std::optional<CheckFailure> RunChecks<Dim>::check_state(const particles::ParticleSet<Dim>& ps,
                                                        const RunStatistics& stats) const
{
    // The particles a check names, flagged, with their count and the first one.
    const auto flag_where = [&](auto&& bad, std::vector<std::uint8_t>& flag)
    {
        Index count = 0, first = -1;
        for (Index i = 0; i < ps.n_fluid; ++i)
            if (bad(us(i)))
            {
                if (flag.empty())
                    flag.assign(us(ps.size()), 0);
                flag[us(i)] = 1;
                if (first < 0)
                    first = i;
                ++count;
            }
        return std::pair{count, first};
    };
    CheckFailure f;
    const auto [n_nan, nan_first] = flag_where(
        [&](std::size_t i)
        {
            return !ps.position[i].allFinite() || !ps.velocity[i].allFinite() ||
                   !std::isfinite(ps.pressure[i]) || !std::isfinite(ps.density[i]);
        },
        f.offending);
    if (n_nan > 0)
    {
        f.check = "non_finite";
        f.diagnosis =
            fmt::format("{} particle(s) have a non-finite position, velocity, "
                        "pressure or density (first: id {} at {}); likely cause: dt "
                        "too large for the CFL condition or a PPE solved to a poor "
                        "residual",
                        n_nan, ps.id[us(nan_first)], vec_string<Dim>(ps.position[us(nan_first)]));
        return f;
    }
    if (stats.removed_total > 0.01 * static_cast<double>(stats.initial_fluid))
        return CheckFailure{
            "particles_escaped",
            fmt::format("{} fluid particles ({:.2f} % of {}) have left the domain [{}] .. [{}]; "
                        "likely cause: leaking walls or a blow-up",
                        stats.removed_total, 100.0 * stats.removed_total / stats.initial_fluid,
                        stats.initial_fluid, vec_string<Dim>(setup_.domain_lo),
                        vec_string<Dim>(setup_.domain_hi)),
            {}};
    const Real speed_limit = max_speed_limit();
    const auto [n_fast, fast_first] =
        flag_where([&](std::size_t i) { return ps.velocity[i].norm() > speed_limit; }, f.offending);
    if (n_fast > 0)
    {
        f.check = "speed_out_of_range";
        f.diagnosis = fmt::format("{} particle(s) faster than checks.max_speed = {:.3g} m/s "
                                  "(first: id {} at {}, {:.3g} m/s); likely cause: a pressure "
                                  "spike from a time step too large (time.cfl, time.max_dt) or "
                                  "a spacing too coarse for the geometry",
                                  n_fast, speed_limit, ps.id[us(fast_first)],
                                  vec_string<Dim>(ps.position[us(fast_first)]),
                                  ps.velocity[us(fast_first)].norm());
        return f;
    }
    const Real rho_limit = config_.max_density_ratio * config_.density;
    const auto [n_dense, dense_first] =
        flag_where([&](std::size_t i) { return ps.density[i] > rho_limit; }, f.offending);
    if (n_dense > 0)
    {
        f.check = "density_out_of_range";
        f.diagnosis = fmt::format(
            "{} particle(s) denser than checks.max_density_ratio = {:g} times rho_0 (first: id "
            "{} at {}, rho / rho_0 = {:.3g}); likely cause: particles compressed against a wall "
            "(too few wall layers, or dt too large for the CFL condition)",
            n_dense, config_.max_density_ratio, ps.id[us(dense_first)],
            vec_string<Dim>(ps.position[us(dense_first)]),
            ps.density[us(dense_first)] / config_.density);
        return f;
    }
    return std::nullopt;
}

template <int Dim>
std::optional<CheckFailure> RunChecks<Dim>::check_time_step(Real dt, Real max_speed) const
{
    if (!config_.cfl || !(dt < config_.min_dt))
        return std::nullopt;
    return CheckFailure{"time_step_collapse",
                        fmt::format("the adaptive time step {:.3e} s fell below min_dt = {:.3e} "
                                    "s (max speed {:.3g} m/s); likely cause: a particle shot "
                                    "out by a pressure spike",
                                    dt, config_.min_dt, max_speed),
                        {}};
}

template <int Dim>
void RunChecks<Dim>::count_leaks(Real t, const particles::ParticleSet<Dim>& ps,
                                 const std::vector<bodies::WallBody<Dim>>& bodies, bool quiet)
{
    const auto pen = count_particles_inside_walls<Dim>(setup_, bodies, ps, 0.5 * config_.spacing);
    leaks = std::max<std::int64_t>(leaks, pen.inside);
    if (pen.leaked > leaked)
    {
        const std::string& wall = bodies[static_cast<std::size_t>(pen.worst_wall)].name;
        if (leaked == 0 && !quiet)
            std::fprintf(stderr,
                         "\nisph: warning: at t = %.6g s, %ld fluid particle(s) lie more "
                         "than dp/2 inside wall '%s': the water leaks through a wall (too "
                         "thin, or too few wall_layers for the flow); the run goes on and "
                         "summary.json's status says so\n",
                         t, pen.leaked, wall.c_str());
        leaked = pen.leaked;
        leaked_wall = wall;
    }
}

template <int Dim> std::string RunChecks<Dim>::leak_reason() const
{
    if (leaked <= 0)
        return "";
    return fmt::format(
        "up to {} fluid particle(s) lay more than dp/2 inside {} (walls."
        "max_fluid_particles_leaked): water leaked through a wall; the loads and levels near it "
        "are not to be trusted",
        leaked, leaked_wall.empty() ? "a wall" : "wall '" + leaked_wall + "'");
}

template <int Dim> Real RunChecks<Dim>::max_speed_limit() const
{
    if (config_.max_speed > 0)
        return config_.max_speed;
    Real g = 0;
    for (int d = 0; d < Dim; ++d)
        g += config_.gravity[us(d)] * config_.gravity[us(d)];
    const Real height = std::max(setup_.fluid_z_max - setup_.fluid_z_min, config_.spacing);
    return std::max(20.0 * std::sqrt(std::max(std::sqrt(g), Real(1)) * height),
                    10.0 * initial_speed_);
}

template <int Dim>
void LastGood<Dim>::save(const particles::ParticleSet<Dim>& now, const RunClock& clock,
                         const RunStatistics& stats, const scheme::IsphScheme<Dim>& scheme)
{
    ps = now;
    t = clock.t;
    max_speed = clock.max_speed;
    steps = clock.steps;
    totals = stats;
    scheme.body_set().save(bodies);
    valid = true;
}

template <int Dim>
void LastGood<Dim>::swap_with(particles::ParticleSet<Dim>& now, RunClock& clock,
                              RunStatistics& stats, scheme::IsphScheme<Dim>& scheme)
{
    using std::swap;
    swap(now, ps);
    swap(clock.t, t);
    swap(clock.max_speed, max_speed);
    swap(clock.steps, steps);
    swap(stats, totals);
    scheme.body_set().save(swap_buffer);
    scheme.body_set().restore(bodies);
    swap(bodies, swap_buffer);
}

template class RunChecks<2>;
template class RunChecks<3>;
template struct LastGood<2>;
template struct LastGood<3>;

} // namespace isph::app
