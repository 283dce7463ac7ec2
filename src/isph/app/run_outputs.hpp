// app: what a run writes as it goes: series.csv, gauges.csv, probes.csv and, when a wall moves,
// bodies.csv (a row per series interval), forces.csv (raw and filtered loads, rewritten whole), and
// the ParaView frames.
#pragma once

#include "isph/app/setup.hpp"
#include "isph/io/case_config.hpp"
#include "isph/io/files.hpp"
#include "isph/io/vtk_writer.hpp"
#include "isph/measure/gauges.hpp"
#include "isph/neighbors/cell_grid.hpp"
#include "isph/scheme/isph_scheme.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace isph::app
{

template <int Dim> class Checkpointer;

template <int Dim> class RunOutputs
{
public:
    RunOutputs(const io::CaseConfig& config, const Setup<Dim>& setup,
               const scheme::IsphScheme<Dim>& scheme, std::string out);

    /// Open series.csv, gauges.csv and probes.csv: new, or (`resume`: their byte sizes at a
    /// checkpoint) cut back to the checkpoint's rows and appended to.
    void open_series(const std::vector<std::int64_t>* resume);
    /// One row of series, gauges and probes, and one row of the loads (kept in memory).
    /// `correction_energy` (J) is the run's total so far (series.csv correction_energy_J).
    void measure(Real t, Real dt, const linsolve::SolverReport& solver,
                 const std::vector<bodies::BodyLoad<Dim>>& loads, double correction_energy);
    /// Whole rows reach the files (one write(2) each).
    void flush_series();
    /// forces.csv from the load history: raw columns, zero-phase low-pass filtered columns and
    /// the load's parts; the peaks for summary.json. Rewritten atomically.
    void write_forces();
    /// vtk/particles_<frame>.vtu (and the markers' frame), listed in particles.pvd.
    void write_frame(Real t);
    /// The particles as a .vtu; `offending` (one flag per particle) adds the field that marks
    /// the particles a failed check names (abort_<step>.vtu).
    void write_particles_vtu(const std::string& path, const std::vector<std::uint8_t>* offending);
    /// After a restart: the .pvd lists the frames written before the checkpoint.
    void reopen_frames();
    /// vtk/bodies_<frame>.vtu and bodies.pvd: the moving walls' frames (none if no wall moves).
    void write_body_frames(Real t);
    bool any_moving_body() const;

    /// Peak raw and filtered loads per measured body, from the last write_forces().
    const nlohmann::json& peaks() const { return peaks_; }
    /// s from start_time of gauge g's arrival by depth; NaN: not (or not known to have) arrived.
    Real depth_arrival_time(std::size_t g) const;
    /// s from start_time of the front reaching gauge g's x (front_* in summary.json).
    Real front_arrival_time(std::size_t g) const { return front_arrival_[g]; }
    /// m, the front at the last sample (NaN: no front).
    Real final_front() const { return final_front_; }

private:
    friend class Checkpointer<Dim>;

    void update_gauge_beds();
    std::size_t measured_bodies() const;
    /// A row of force_values_ holds per measured body: the total force and moment, then the
    /// pressure, viscous, collision and guard forces.
    static constexpr std::size_t force_values_per_body()
    {
        return static_cast<std::size_t>(5 * Dim + 1);
    }

    static constexpr Real nan_value = std::numeric_limits<Real>::quiet_NaN();

    const io::CaseConfig& config_;
    const Setup<Dim>& setup_;
    const scheme::IsphScheme<Dim>& scheme_;
    std::string out_;
    neighbors::CellGrid<Dim> measure_grid_;
    std::unique_ptr<io::CsvWriter> series_, gauges_, probes_;
    std::unique_ptr<io::CsvWriter> bodies_; ///< bodies.csv, when a wall moves
    std::unique_ptr<io::PvdSeries> pvd_, markers_pvd_, bodies_pvd_;
    int frame_ = 0;
    std::vector<double> frame_times_;
    std::vector<Real> front_arrival_; ///< s from start_time, the front reaching each gauge's x
    std::vector<measure::DepthArrival> depth_arrival_; ///< each gauge's arrival by depth
    std::vector<Real> gauge_bed_;                      ///< m, the bed under each gauge
    /// The walls' removal flags and moving walls' poses when gauge_bed_ was found.
    std::vector<Real> gauge_bed_walls_;
    Real previous_front_ = nan_value, previous_time_ = 0, final_front_ = nan_value;
    std::vector<double> force_times_;
    std::vector<std::vector<double>> force_values_;
    nlohmann::json peaks_ = nlohmann::json::object();
};

} // namespace isph::app
