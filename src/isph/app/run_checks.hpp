// app: the checks a run makes after every step and at every sample (docs/running.md): finite
// state, particles escaped, speed and density in range, water leaking through walls; and the
// last good state an abort checkpoints.
#pragma once

#include "isph/app/run_state.hpp"
#include "isph/app/setup.hpp"
#include "isph/io/case_config.hpp"
#include "isph/scheme/isph_scheme.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace isph::app
{

/// A failed check: its name (summary.json status_reason, RunAborted::check), the diagnosis, and
/// the particles it names (one flag per particle; empty: none flagged).
struct CheckFailure
{
    std::string check;
    std::string diagnosis;
    std::vector<std::uint8_t> offending;
};

template <int Dim> class RunChecks
{
public:
    RunChecks(const io::CaseConfig& config, const Setup<Dim>& setup);

    /// The state after a step, in the order: non-finite values, particles escaped, speed,
    /// density. The first failure, or none.
    std::optional<CheckFailure> check_state(const particles::ParticleSet<Dim>& ps,
                                            const RunStatistics& stats) const;
    /// An adaptive step below time.min_dt (a blow-up's first sign), or none.
    std::optional<CheckFailure> check_time_step(Real dt, Real max_speed) const;
    /// Count fluid particles inside walls at a sample; warns (unless quiet) the first time one
    /// has leaked through.
    void count_leaks(Real t, const particles::ParticleSet<Dim>& ps,
                     const std::vector<bodies::WallBody<Dim>>& bodies, bool quiet);
    /// summary.json's reason for completed_with_leaks (empty: nothing leaked).
    std::string leak_reason() const;

    /// checks.max_speed, or automatic: 20 sqrt(g H) with H the initial fluid height, ten times
    /// the dam-break front speed 2 sqrt(g H) (Ritter), or ten times the initial fluid's largest
    /// speed if that is more, so only a blow-up trips it.
    Real max_speed_limit() const;

    std::int64_t leaks = 0;  ///< most fluid particles on a wall's solid side at one sample
    std::int64_t leaked = 0; ///< most deeper than dp / 2 (through the wall) at one sample
    std::string leaked_wall; ///< the wall that held most of them (status_reason)

private:
    const io::CaseConfig& config_;
    const Setup<Dim>& setup_;
    Real initial_speed_ = 0; ///< m/s, largest speed of the initial fluid (from the case)
};

/// The state at the start of the current step: what an abort checkpoints, so a restart with a
/// smaller step (time.cfl, time.max_dt are safe to change) continues from before the failure.
/// Copied every step into buffers that keep their capacity (no allocation).
template <int Dim> struct LastGood
{
    bool valid = false;
    particles::ParticleSet<Dim> ps;
    Real t = 0, max_speed = 0;
    long steps = 0;
    /// The run's totals (removed particles, collisions, correction energy, PPE counters).
    RunStatistics totals;
    /// The bodies' poses, kinematics, removal and free-body state, so that the last good step's
    /// checkpoint has its walls where its wall particles are.
    typename bodies::BodySet<Dim>::State bodies, swap_buffer;

    void save(const particles::ParticleSet<Dim>& now, const RunClock& clock,
              const RunStatistics& stats, const scheme::IsphScheme<Dim>& scheme);
    /// Exchange the current state with the last good one (twice restores it).
    void swap_with(particles::ParticleSet<Dim>& now, RunClock& clock, RunStatistics& stats,
                   scheme::IsphScheme<Dim>& scheme);
};

} // namespace isph::app
