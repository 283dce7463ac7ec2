#include "isph/app/run_outputs.hpp"

#include "isph/app/case_to_scheme.hpp"
#include "isph/measure/lowpass_filter.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace isph::app
{
namespace
{

/// Append ",<value>" to a CSV line.
void append_field(std::string& text, double value)
{
    text.push_back(',');
    text.append(io::format_number(value));
}

/// series.csv's columns. In 2D the energies and the volume are per metre of width: the columns
/// named in 3D units keep their names (users' scripts read them) and the same values follow
/// under the 2D units.
template <int Dim> std::vector<std::string> series_columns()
{
    std::vector<std::string> columns{"time_s",
                                     "dt_s",
                                     "ppe_iterations",
                                     "ppe_residual",
                                     "kinetic_energy_J",
                                     "fluid_volume_m3",
                                     "max_speed_m_s",
                                     "front_x_m",
                                     "free_surface_particles",
                                     "fluid_particles",
                                     "potential_energy_J",
                                     "correction_energy_J"};
    if constexpr (Dim == 2)
        columns.insert(columns.end(), {"kinetic_energy_J_per_m", "fluid_volume_m2",
                                       "potential_energy_J_per_m", "correction_energy_J_per_m"});
    return columns;
}

} // namespace

template <int Dim>
RunOutputs<Dim>::RunOutputs(const io::CaseConfig& config, const Setup<Dim>& setup,
                            const scheme::IsphScheme<Dim>& scheme, std::string out)
    : config_(config), setup_(setup), scheme_(scheme), out_(std::move(out)),
      measure_grid_(setup.domain_lo, setup.domain_hi, scheme.kernel().support())
{
}

template <int Dim> void RunOutputs<Dim>::open_series(const std::vector<std::int64_t>* resume)
{
    auto at = [&](std::size_t k)
    { return resume && k < resume->size() ? static_cast<long>((*resume)[k]) : -1L; };
    const std::string per = Dim == 2 ? " (2D: per metre of width)" : "";
    series_ = std::make_unique<io::CsvWriter>(
        out_ + "/series.csv",
        std::vector<std::string>{
            "isph series: one row per series_interval" + per,
            "front_x_m: leading edge of the water connected to the bulk",
            fmt::format("potential_energy_J: -sum m g.(x - x_datum), datum z = {:.9g} m (the "
                        "lowest wall surface)",
                        setup_.datum_z),
            "correction_energy_J: change of kinetic + potential energy made since the start "
            "by the wall guard, collision and shifting steps (<= 0: they only remove "
            "energy)" +
                std::string(Dim == 2 ? "\n2D: kinetic_energy_J, fluid_volume_m3, "
                                       "potential_energy_J and correction_energy_J hold values "
                                       "per metre of width, repeated under their 2D units in "
                                       "the last four columns"
                                     : "")},
        series_columns<Dim>(), at(0));
    std::vector<std::string> gauge_cols{"time_s"};
    for (const auto& g : config_.gauges)
        gauge_cols.push_back(g.name + "_level_m");
    gauges_ = std::make_unique<io::CsvWriter>(
        out_ + "/gauges.csv",
        std::vector<std::string>{"free-surface elevation z at each gauge (m); nan = dry"},
        gauge_cols, at(1));
    std::vector<std::string> probe_cols{"time_s"};
    for (const auto& p : config_.probes)
        probe_cols.push_back(p.name + "_Pa");
    probes_ = std::make_unique<io::CsvWriter>(
        out_ + "/probes.csv",
        std::vector<std::string>{
            "gauge pressure (Pa, atmosphere = 0): a point probe's Shepard average over fluid "
            "and wall particles, nan = dry (fluid support below 0.25); a wall probe's "
            "pressure on the wall's surface (docs/theory.md, \"Fluid force on a body\"), "
            "nan = dry"},
        probe_cols, at(2));
    // bodies.csv: the pose and velocity of every wall that moves (docs/outputs.md).
    static const char* const axes2[] = {"x", "z"};
    static const char* const axes3[] = {"x", "y", "z"};
    std::vector<std::string> body_cols{"time_s"};
    const std::string fu = Dim == 2 ? "N_per_m" : "N";
    for (const auto& b : scheme_.bodies())
    {
        if (!b.moves())
            continue;
        for (int d = 0; d < Dim; ++d)
            body_cols.push_back(b.name + "_" + (Dim == 2 ? axes2 : axes3)[d] + "_m");
        body_cols.push_back(b.name + "_rot_y_rad");
        for (int d = 0; d < Dim; ++d)
            body_cols.push_back(b.name + "_v" + (Dim == 2 ? axes2 : axes3)[d] + "_m_s");
        if (b.free_index < 0)
            continue;
        // A free body: its orientation (3D: a quaternion), angular velocity and supports.
        if constexpr (Dim == 3)
            for (const char* q : {"qw", "qx", "qy", "qz"})
                body_cols.push_back(b.name + "_" + q);
        if constexpr (Dim == 3)
            for (const char* a : {"x", "y", "z"})
                body_cols.push_back(b.name + "_omega_" + a + "_rad_s");
        else
            body_cols.push_back(b.name + "_omega_y_rad_s");
        for (const auto& sp : config_.walls[us(&b - scheme_.bodies().data())].supports)
        {
            const std::string n = b.name + "_" + sp.name + "_";
            body_cols.push_back(n + "normal_" + fu);
            body_cols.push_back(n + "friction_" + fu);
            body_cols.push_back(n + "contact");
        }
    }
    if (body_cols.size() > 1)
        bodies_ = std::make_unique<io::CsvWriter>(
            out_ + "/bodies.csv",
            std::vector<std::string>{
                "pose and velocity of each moving wall: its reference point (moment_point, by "
                "default the centroid of its shape) where the wall is now, its rotation about y "
                "(prescribed walls translate only: 0) and the velocity of that point; a free "
                "wall's orientation quaternion (3D), angular velocity, and per support the "
                "normal and friction force magnitudes it puts on the wall (mean over the step) "
                "and its state (1 touching, 0 not, -1 broken)"},
            body_cols, at(3));
    if (!resume)
    {
        front_arrival_.assign(config_.gauges.size(), nan_value);
        depth_arrival_.assign(config_.gauges.size(), measure::DepthArrival{});
    }
}

template <int Dim> void RunOutputs<Dim>::flush_series()
{
    series_->flush();
    gauges_->flush();
    probes_->flush();
    if (bodies_)
        bodies_->flush();
}

template <int Dim>
void RunOutputs<Dim>::measure(Real t, Real dt, const linsolve::SolverReport& solver,
                              const std::vector<bodies::BodyLoad<Dim>>& loads,
                              double correction_energy)
{
    const auto& ps = setup_.ps;
    measure_grid_.bin(std::span<const Vec<Dim>>(ps.position.data(), us(ps.size())));
    Real ke = 0, pe = 0, volume = 0, vmax = 0;
    Index surface = 0;
    const Vec<Dim> g = gravity_of<Dim>(config_);
    Vec<Dim> datum = Vec<Dim>::Zero();
    datum[Dim - 1] = setup_.datum_z;
    for (Index i = 0; i < ps.n_fluid; ++i)
    {
        ke += 0.5 * ps.mass[us(i)] * ps.velocity[us(i)].squaredNorm();
        pe -= ps.mass[us(i)] * g.dot(ps.position[us(i)] - datum);
        volume += ps.mass[us(i)] / ps.density[us(i)];
        vmax = std::max(vmax, ps.velocity[us(i)].norm());
        surface += ps.free_surface[us(i)];
    }
    const Real min_depth =
        config_.front_min_depth > 0 ? config_.front_min_depth : 2.0 * config_.spacing;
    const Real front =
        measure::front_position<Dim>(ps, config_.spacing, min_depth, setup_.front_origin_x);
    std::vector<double> row{t,
                            dt,
                            static_cast<double>(solver.iterations),
                            solver.final_residual,
                            ke,
                            volume,
                            vmax,
                            front,
                            static_cast<double>(surface),
                            static_cast<double>(ps.n_fluid),
                            pe,
                            correction_energy};
    if constexpr (Dim == 2)
        row.insert(row.end(), {ke, volume, pe, correction_energy});
    series_->row(row);
    final_front_ = front;
    // Gauges: level; arrival by the water depth on the gauge's line (level above the bed)
    // and arrival of the front at the gauge's x (both interpolated between samples).
    std::vector<double> gauge_row{t};
    update_gauge_beds();
    for (std::size_t g = 0; g < config_.gauges.size(); ++g)
    {
        const auto& spec = config_.gauges[g];
        const Real level = measure::gauge_level<Dim>(ps, measure_grid_, scheme_.kernel(), spec.x,
                                                     spec.y, setup_.domain_lo[Dim - 1],
                                                     setup_.domain_hi[Dim - 1], config_.spacing);
        gauge_row.push_back(level);
        depth_arrival_[g].sample(t, measure::gauge_depth(level, gauge_bed_[g]), spec.arrival_depth);
        if (std::isnan(front_arrival_[g]) && !std::isnan(front) && front >= spec.x)
        {
            Real ta = t;
            if (!std::isnan(previous_front_) && front > previous_front_ && previous_front_ < spec.x)
                ta = previous_time_ +
                     (t - previous_time_) * (spec.x - previous_front_) / (front - previous_front_);
            front_arrival_[g] = ta - config_.start_time;
        }
    }
    gauges_->row(gauge_row);
    previous_front_ = front;
    previous_time_ = t;
    std::vector<double> probe_row{t};
    typename scheme::IsphScheme<Dim>::SurfaceScratch scratch;
    for (std::size_t k = 0; k < config_.probes.size(); ++k)
    {
        const auto& p = config_.probes[k];
        if (const auto& sensor = setup_.wall_probes[k])
        {
            // A sensor on a wall: the pressure at its surface point, as the surface force
            // method reads it; nan when dry. Before the first step no pressure exists yet.
            if (!(dt > 0))
            {
                probe_row.push_back(0.0);
                continue;
            }
            // A moving wall carries its sensor along (and turns its normal with it).
            const auto& body = scheme_.bodies()[sensor->wall];
            const auto value =
                scheme_.surface_pressure(ps, measure_grid_, body.to_world(sensor->point),
                                         body.rotate(sensor->normal), body, dt, scratch);
            probe_row.push_back(value ? *value : nan_value);
            continue;
        }
        Vec<Dim> x;
        for (int d = 0; d < Dim; ++d)
            x[d] = p.position[static_cast<std::size_t>(d)];
        probe_row.push_back(
            measure::probe_pressure<Dim>(ps, measure_grid_, scheme_.kernel(), x, 0.25));
    }
    probes_->row(probe_row);
    if (bodies_)
    {
        std::vector<double> body_row{t};
        for (const auto& b : scheme_.bodies())
        {
            if (!b.moves())
                continue;
            const Vec<Dim> x = b.to_world(b.moment_point);
            const Vec<Dim> v = b.motion ? b.motion->velocity_at(t) : b.velocity_at(x);
            for (int d = 0; d < Dim; ++d)
                body_row.push_back(x[d]);
            // The rotation about y: the angle of the x-z block (2D: the whole rotation).
            const Mat<Dim>& r = b.rotation;
            body_row.push_back(std::atan2(r(0, Dim - 1), r(0, 0)));
            for (int d = 0; d < Dim; ++d)
                body_row.push_back(v[d]);
            if (b.free_index < 0)
                continue;
            const auto* world = scheme_.rigid_world();
            const bodies::RigidState state = world->state(b.free_index);
            if constexpr (Dim == 3)
                for (const Real q : {state.orientation.w(), state.orientation.x(),
                                     state.orientation.y(), state.orientation.z()})
                    body_row.push_back(q);
            if constexpr (Dim == 3)
                for (int a = 0; a < 3; ++a)
                    body_row.push_back(state.angular_velocity[a]);
            else
                body_row.push_back(state.angular_velocity[1]);
            for (const auto& c : world->supports(b.free_index))
            {
                body_row.push_back(c.normal_force.norm());
                body_row.push_back(c.tangential_force.norm());
                body_row.push_back(c.broken ? -1.0 : (c.touching ? 1.0 : 0.0));
            }
        }
        bodies_->row(body_row);
    }
    // Body loads (in memory; forces.csv is rewritten with raw and filtered columns).
    force_times_.push_back(t);
    std::vector<double> values;
    for (std::size_t b = 0; b < scheme_.bodies().size(); ++b)
    {
        if (!scheme_.bodies()[b].measure_force)
            continue;
        const bodies::BodyLoad<Dim> load = b < loads.size() ? loads[b] : bodies::BodyLoad<Dim>{};
        const Vec<Dim> f = load.force();
        for (int d = 0; d < Dim; ++d)
            values.push_back(f[d]);
        values.push_back(load.moment_y());
        for (int d = 0; d < Dim; ++d)
            values.push_back(load.pressure_force[d]);
        for (int d = 0; d < Dim; ++d)
            values.push_back(load.viscous_force[d]);
        for (int d = 0; d < Dim; ++d)
            values.push_back(load.collision_force[d]);
        for (int d = 0; d < Dim; ++d)
            values.push_back(load.guard_force[d]);
    }
    force_values_.push_back(values);
}

template <int Dim> void RunOutputs<Dim>::update_gauge_beds()
{
    // The bed is found again whenever a wall is removed or a moving wall's pose has changed: a
    // gauge over a girder that has fallen onto the bed reads its level above the girder.
    std::vector<Real> walls;
    for (const auto& b : scheme_.bodies())
    {
        walls.push_back(b.removed ? 1 : 0);
        if (!b.moves())
            continue;
        walls.insert(walls.end(), b.displacement.data(), b.displacement.data() + Dim);
        walls.insert(walls.end(), b.rotation.data(), b.rotation.data() + Dim * Dim);
    }
    if (gauge_bed_.size() == config_.gauges.size() && walls == gauge_bed_walls_)
        return;
    gauge_bed_.clear();
    for (const auto& g : config_.gauges)
        gauge_bed_.push_back(bed_elevation<Dim>(setup_, scheme_.bodies(), config_, g.x, g.y,
                                                1e-9 * config_.spacing));
    gauge_bed_walls_ = std::move(walls);
}

template <int Dim> Real RunOutputs<Dim>::depth_arrival_time(std::size_t g) const
{
    return depth_arrival_[g].arrival_time - config_.start_time;
}

template <int Dim> std::size_t RunOutputs<Dim>::measured_bodies() const
{
    std::size_t n = 0;
    for (const auto& b : scheme_.bodies())
        n += b.measure_force ? 1 : 0;
    return n;
}

template <int Dim> void RunOutputs<Dim>::write_forces()
{
    std::vector<std::string> comp_names = Dim == 2 ? std::vector<std::string>{"fx", "fz"}
                                                   : std::vector<std::string>{"fx", "fy", "fz"};
    const std::string fu = Dim == 2 ? "N_per_m" : "N";
    const std::string mu = Dim == 2 ? "Nm_per_m" : "Nm";
    const std::string lp = fmt::format("lp{:g}", config_.filter_cutoff_hz);
    std::vector<std::string> header{"time_s"};
    std::vector<std::string> bodies;
    for (const auto& b : scheme_.bodies())
        if (b.measure_force)
            bodies.push_back(b.name);
    if (bodies.empty())
        return;
    const std::size_t per_body = force_values_per_body();
    for (const auto& name : bodies)
    {
        for (const auto& c : comp_names)
            header.push_back(name + "_" + c + "_" + fu);
        header.push_back(name + "_my_" + mu);
        for (const auto& c : comp_names)
            header.push_back(name + "_" + c + "_" + lp + "_" + fu);
        header.push_back(name + "_my_" + lp + "_" + mu);
        for (const auto& c : comp_names)
            header.push_back(name + "_" + c + "_pressure_" + fu);
        for (const auto& c : comp_names)
            header.push_back(name + "_" + c + "_viscous_" + fu);
    }
    for (const auto& name : bodies)
    {
        for (const auto& c : comp_names)
            header.push_back(name + "_" + c + "_collision_" + fu);
        for (const auto& c : comp_names)
            header.push_back(name + "_" + c + "_guard_" + fu);
    }
    const std::size_t n = force_times_.size();
    // Filtered columns: resample onto the uniform series grid, filter forward and
    // backward (zero phase), interpolate back to the row times.
    std::vector<std::vector<Real>> filtered(bodies.size() * static_cast<std::size_t>(Dim + 1),
                                            std::vector<Real>(n, nan_value));
    const Real fs = 1.0 / config_.series_interval;
    const bool can_filter = n >= 8 && config_.filter_cutoff_hz < 0.5 * fs;
    if (can_filter)
    {
        const auto filter =
            measure::design_butterworth_lowpass(config_.filter_order, config_.filter_cutoff_hz, fs);
        for (std::size_t b = 0; b < bodies.size(); ++b)
            for (std::size_t c = 0; c < static_cast<std::size_t>(Dim + 1); ++c)
            {
                std::vector<Real> raw(n);
                for (std::size_t r = 0; r < n; ++r)
                    raw[r] = force_values_[r][b * per_body + c];
                // Row times are strictly increasing; resample uniformly from the first.
                const auto uniform = measure::resample_uniform(
                    force_times_, raw, force_times_.front(), config_.series_interval);
                const auto smooth = measure::filtfilt(filter, uniform);
                for (std::size_t r = 0; r < n; ++r)
                {
                    const Real u =
                        (force_times_[r] - force_times_.front()) / config_.series_interval;
                    const std::size_t k = std::min(static_cast<std::size_t>(std::floor(u)),
                                                   smooth.empty() ? 0 : smooth.size() - 1);
                    const Real frac = u - static_cast<Real>(k);
                    filtered[b * static_cast<std::size_t>(Dim + 1) + c][r] =
                        (k + 1 < smooth.size()) ? smooth[k] * (1 - frac) + smooth[k + 1] * frac
                                                : smooth[k];
                }
            }
    }
    std::string text = fmt::format(
        "# fluid force on each body with measure_force = true{}\n"
        "# raw: pressure + viscous + collision + guard; pressure: {}; viscous: minus the wall "
        "terms that act on the fluid; collision: the fluid-wall collision impulses over dt; "
        "guard: the momentum the wall guard takes from fluid particles held off the wall, "
        "over dt; my: moment about the y axis through the body's moment_point, r_z F_x - r_x "
        "F_z\n"
        "# {}: zero-phase Butterworth low-pass, cut-off {:g} Hz, order {} applied forward "
        "and backward (effective order {}), on the series resampled at {:g} Hz\n",
        Dim == 2 ? " (2D: per metre of width)" : "",
        config_.force_method == "surface"
            ? "-sum p n A over the wall's surface, p interpolated there (force_method = "
              "surface)"
            : "the fluid-wall pair terms (force_method = pairs)",
        lp, config_.filter_cutoff_hz, config_.filter_order, 2 * config_.filter_order, fs);
    for (std::size_t c = 0; c < header.size(); ++c)
        text += (c ? "," : "") + header[c];
    text += "\n";
    for (std::size_t r = 0; r < n; ++r)
    {
        text += io::format_number(force_times_[r]);
        for (std::size_t b = 0; b < bodies.size(); ++b)
        {
            const double* v = force_values_[r].data() + b * per_body;
            for (int c = 0; c <= Dim; ++c)
                append_field(text, v[c]);
            for (int c = 0; c <= Dim; ++c)
                append_field(text, filtered[b * static_cast<std::size_t>(Dim + 1) +
                                            static_cast<std::size_t>(c)][r]);
            for (int c = 0; c < 2 * Dim; ++c)
                append_field(text, v[Dim + 1 + c]);
        }
        for (std::size_t b = 0; b < bodies.size(); ++b)
        {
            const double* v = force_values_[r].data() + b * per_body;
            for (int c = 0; c < 2 * Dim; ++c)
                append_field(text, v[3 * Dim + 1 + c]);
        }
        text += "\n";
    }
    io::write_file_atomic(out_ + "/forces.csv", text);
    // Peaks for summary.json.
    peaks_ = nlohmann::json::object();
    for (std::size_t b = 0; b < bodies.size(); ++b)
    {
        nlohmann::json body;
        for (std::size_t c = 0; c <= static_cast<std::size_t>(Dim); ++c)
        {
            const std::string name = c < static_cast<std::size_t>(Dim) ? comp_names[c] : "my";
            const std::string unit = c < static_cast<std::size_t>(Dim) ? fu : mu;
            Real best_raw = 0, t_raw = nan_value, best_f = 0, t_f = nan_value;
            for (std::size_t r = 0; r < n; ++r)
            {
                const Real v = force_values_[r][b * per_body + c];
                if (std::abs(v) > std::abs(best_raw))
                {
                    best_raw = v;
                    t_raw = force_times_[r];
                }
                const Real fv = filtered[b * static_cast<std::size_t>(Dim + 1) + c][r];
                if (!std::isnan(fv) && std::abs(fv) > std::abs(best_f))
                {
                    best_f = fv;
                    t_f = force_times_[r];
                }
            }
            body[name + "_peak_" + unit] = best_raw;
            body[name + "_peak_time_s"] = t_raw;
            body[name + "_" + lp + "_peak_" + unit] = best_f;
            body[name + "_" + lp + "_peak_time_s"] = t_f;
        }
        peaks_[bodies[b]] = body;
    }
}

template <int Dim>
void RunOutputs<Dim>::write_particles_vtu(const std::string& path,
                                          const std::vector<std::uint8_t>* offending)
{
    const auto& ps = setup_.ps;
    const std::size_t n = us(ps.size());
    std::vector<double> points(3 * n, 0.0);
    io::VtkField vel{"velocity_m_s", 3, {}, {}, {}}, normal{"wall_normal", 3, {}, {}, {}};
    io::VtkField pressure{"pressure_Pa", 1, {}, {}, {}}, density{"density_kg_m3", 1, {}, {}, {}};
    io::VtkField kind{"kind", 1, {}, {}, {}}, surface{"free_surface", 1, {}, {}, {}};
    io::VtkField id{"id", 1, {}, {}, {}};
    vel.float64.resize(3 * n, 0.0);
    normal.float64.resize(3 * n, 0.0);
    for (std::size_t i = 0; i < n; ++i)
    {
        // 2D [x, z] is written as (x, 0, z) so that 2D and 3D results line up.
        const auto& x = ps.position[i];
        const auto& v = ps.velocity[i];
        points[3 * i] = x[0];
        points[3 * i + 2] = x[Dim - 1];
        vel.float64[3 * i] = v[0];
        vel.float64[3 * i + 2] = v[Dim - 1];
        if constexpr (Dim == 3)
        {
            points[3 * i + 1] = x[1];
            vel.float64[3 * i + 1] = v[1];
        }
        if (static_cast<Index>(i) >= ps.n_fluid)
        {
            const auto& nn = ps.wall_normal[i - us(ps.n_fluid)];
            normal.float64[3 * i] = nn[0];
            normal.float64[3 * i + 2] = nn[Dim - 1];
            if constexpr (Dim == 3)
                normal.float64[3 * i + 1] = nn[1];
        }
        pressure.float64.push_back(ps.pressure[i]);
        density.float64.push_back(ps.density[i]);
        kind.uint8.push_back(ps.kind[i]);
        surface.uint8.push_back(ps.free_surface[i]);
        id.int32.push_back(static_cast<std::int32_t>(ps.id[i]));
    }
    std::vector<io::VtkField> fields;
    for (auto* f : {&vel, &pressure, &density, &kind, &surface, &normal, &id})
        fields.push_back(std::move(*f));
    if (offending)
        fields.push_back(io::VtkField{"offending", 1, {}, {}, *offending});
    io::write_vtu(path, points, fields);
}

template <int Dim> void RunOutputs<Dim>::write_frame(Real t)
{
    const auto& ps = setup_.ps;
    io::make_directories(out_ + "/vtk");
    const std::string file = fmt::format("vtk/particles_{:06d}.vtu", frame_);
    write_particles_vtu(out_ + "/" + file, nullptr);
    if (!pvd_)
        pvd_ = std::make_unique<io::PvdSeries>(out_ + "/particles.pvd");
    pvd_->add(t, file);
    if (frame_times_.size() <= static_cast<std::size_t>(frame_))
        frame_times_.resize(static_cast<std::size_t>(frame_) + 1);
    frame_times_[static_cast<std::size_t>(frame_)] = t;
    if (config_.write_markers)
    {
        std::vector<double> mpoints(3 * us(ps.n_wall), 0.0);
        io::VtkField mv{"marker_velocity_m_s", 3, {}, {}, {}};
        io::VtkField mp{"marker_pressure_Pa", 1, {}, {}, {}};
        io::VtkField ms{"marker_support", 1, {}, {}, {}};
        mv.float64.resize(3 * us(ps.n_wall), 0.0);
        for (std::size_t k = 0; k < us(ps.n_wall); ++k)
        {
            mpoints[3 * k] = ps.marker[k][0];
            mpoints[3 * k + 2] = ps.marker[k][Dim - 1];
            mv.float64[3 * k] = ps.marker_velocity[k][0];
            mv.float64[3 * k + 2] = ps.marker_velocity[k][Dim - 1];
            if constexpr (Dim == 3)
            {
                mpoints[3 * k + 1] = ps.marker[k][1];
                mv.float64[3 * k + 1] = ps.marker_velocity[k][1];
            }
            mp.float64.push_back(ps.marker_pressure[k]);
            ms.float64.push_back(ps.marker_support[k]);
        }
        const std::string mfile = fmt::format("vtk/markers_{:06d}.vtu", frame_);
        io::write_vtu(out_ + "/" + mfile, mpoints, {mv, mp, ms});
        if (!markers_pvd_)
            markers_pvd_ = std::make_unique<io::PvdSeries>(out_ + "/markers.pvd");
        markers_pvd_->add(t, mfile);
    }
    write_body_frames(t);
    ++frame_;
}

template <int Dim> bool RunOutputs<Dim>::any_moving_body() const
{
    return std::any_of(scheme_.bodies().begin(), scheme_.bodies().end(),
                       [](const auto& b) { return b.moves(); });
}

template <int Dim> void RunOutputs<Dim>::write_body_frames(Real t)
{
    // The moving bodies' frames (docs/outputs.md): a point per moving wall at its reference
    // point with its axes (the columns of its rotation since set-up), velocity and angular
    // velocity, for glyphs in ParaView beside the particles.
    if (!any_moving_body())
        return;
    const auto to3 = [](const Vec<Dim>& v)
    {
        if constexpr (Dim == 3)
            return Vec<3>(v);
        else
            return Vec<3>(v[0], 0, v[1]);
    };
    std::vector<double> points;
    io::VtkField velocity{"velocity_m_s", 3, {}, {}, {}};
    io::VtkField omega{"angular_velocity_rad_s", 3, {}, {}, {}};
    io::VtkField axis_x{"axis_x", 3, {}, {}, {}}, axis_z{"axis_z", 3, {}, {}, {}};
    io::VtkField index{"wall_index", 1, {}, {}, {}};
    for (std::size_t b = 0; b < scheme_.bodies().size(); ++b)
    {
        const auto& body = scheme_.bodies()[b];
        if (!body.moves())
            continue;
        const Vec<Dim> x = body.to_world(body.moment_point);
        const Vec<Dim> v = body.motion ? body.motion->velocity_at(t) : body.velocity_at(x);
        for (const auto& [field, value] :
             {std::pair{&velocity, to3(v)}, std::pair{&omega, body.angular_velocity},
              std::pair{&axis_x, to3(body.rotation.col(0))},
              std::pair{&axis_z, to3(body.rotation.col(Dim - 1))}})
            field->float64.insert(field->float64.end(), {value[0], value[1], value[2]});
        const Vec<3> p = to3(x);
        points.insert(points.end(), {p[0], p[1], p[2]});
        index.float64.push_back(static_cast<double>(b));
    }
    const std::string file = fmt::format("vtk/bodies_{:06d}.vtu", frame_);
    io::write_vtu(out_ + "/" + file, points, {velocity, omega, axis_x, axis_z, index});
    if (!bodies_pvd_)
        bodies_pvd_ = std::make_unique<io::PvdSeries>(out_ + "/bodies.pvd");
    bodies_pvd_->add(t, file);
}

template <int Dim> void RunOutputs<Dim>::reopen_frames()
{
    pvd_ = std::make_unique<io::PvdSeries>(out_ + "/particles.pvd");
    if (any_moving_body())
        bodies_pvd_ = std::make_unique<io::PvdSeries>(out_ + "/bodies.pvd");
    for (int f = 0; f < frame_ && f < static_cast<int>(frame_times_.size()); ++f)
    {
        pvd_->add(frame_times_[static_cast<std::size_t>(f)],
                  fmt::format("vtk/particles_{:06d}.vtu", f));
        if (bodies_pvd_)
            bodies_pvd_->add(frame_times_[static_cast<std::size_t>(f)],
                             fmt::format("vtk/bodies_{:06d}.vtu", f));
    }
}

template class RunOutputs<2>;
template class RunOutputs<3>;

} // namespace isph::app
