#include "isph/app/checkpointer.hpp"

#include "isph/core/error.hpp"
#include "isph/io/case_file.hpp"
#include "isph/io/checkpoint.hpp"
#include "isph/io/files.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

namespace isph::app
{
namespace
{

constexpr Real nan_value = std::numeric_limits<Real>::quiet_NaN();

/// Checkpoint blobs of one field; vector fields are stored as their Dim doubles per particle.
template <int Dim, class T>
void put_field(io::Checkpoint& c, const std::string& name, const std::vector<T>& v)
{
    if constexpr (std::is_same_v<T, Vec<Dim>>)
    {
        std::vector<double> flat(v.size() * Dim);
        for (std::size_t i = 0; i < v.size(); ++i)
            for (int d = 0; d < Dim; ++d)
                flat[i * Dim + static_cast<std::size_t>(d)] = v[i][d];
        c.put(name, flat);
    }
    else
        c.put(name, v);
}
template <int Dim, class T>
void get_field(const io::Checkpoint& c, const std::string& name, std::vector<T>& v)
{
    if constexpr (std::is_same_v<T, Vec<Dim>>)
    {
        const auto flat = c.get<double>(name);
        v.resize(flat.size() / Dim);
        for (std::size_t i = 0; i < v.size(); ++i)
            for (int d = 0; d < Dim; ++d)
                v[i][d] = flat[i * Dim + static_cast<std::size_t>(d)];
    }
    else
        v = c.get<T>(name);
}

} // namespace

template <int Dim>
Checkpointer<Dim>::Checkpointer(const io::CaseConfig& config, std::string out)
    : config_(config), out_(std::move(out))
{
}

/// Everything needed to continue bit-identically (docs/running.md).
template <int Dim> void Checkpointer<Dim>::write(const RunParts<Dim>& run, bool with_preconditioner)
{
    const auto& ps = run.setup.ps;
    io::Checkpoint c;
    c.header.dimensions = Dim;
    c.header.step = run.clock.steps;
    c.header.time = run.clock.t;
    c.header.fluid = static_cast<std::uint64_t>(ps.n_fluid);
    c.header.wall = static_cast<std::uint64_t>(ps.n_wall);
    c.header.case_hash = io::restart_hash(config_);
    // The hashed text itself, so that a refused restart names the keys that differ.
    const std::string restart_case = io::restart_case_toml(config_);
    c.put("restart_case", std::vector<char>(restart_case.begin(), restart_case.end()));
    // for_each_*_field visits mutable fields; the checkpoint only reads them.
    auto& mps = run.setup.ps;
    int field = 0;
    mps.for_each_particle_field([&](auto& v)
                                { put_field<Dim>(c, "particle_" + std::to_string(field++), v); });
    field = 0;
    mps.for_each_wall_field([&](auto& v)
                            { put_field<Dim>(c, "wall_" + std::to_string(field++), v); });
    std::vector<std::uint8_t> removed;
    for (const auto& b : run.scheme.bodies())
        removed.push_back(b.removed ? 1 : 0);
    c.put("bodies_removed", removed);
    // Free bodies: pose, velocity, the step's kinematics and lagged guard load, broken supports.
    if (const auto* world = run.scheme.rigid_world())
    {
        std::vector<double> state;
        std::vector<std::uint8_t> broken;
        for (const auto& b : run.scheme.bodies())
        {
            if (b.free_index < 0)
                continue;
            const bodies::RigidState r = world->state(b.free_index);
            const auto& q = r.orientation;
            state.insert(state.end(),
                         {r.centre_of_mass[0], r.centre_of_mass[1], r.centre_of_mass[2], q.w(),
                          q.x(), q.y(), q.z(), r.velocity[0], r.velocity[1], r.velocity[2],
                          r.angular_velocity[0], r.angular_velocity[1], r.angular_velocity[2]});
            for (int d = 0; d < Dim; ++d)
                state.insert(state.end(), {b.displacement[d], b.velocity[d], b.acceleration[d],
                                           b.lagged_guard_force[d]});
            for (int d = 0; d < Dim * Dim; ++d)
                state.push_back(b.rotation.data()[d]);
            for (int a = 0; a < 3; ++a)
                state.insert(state.end(), {b.angular_velocity[a], b.angular_acceleration[a],
                                           b.lagged_guard_moment[a]});
            state.insert(state.end(), {b.supports_lost_since, b.left_supports_at});
            for (const auto& sc : world->supports(b.free_index))
                broken.push_back(sc.broken ? 1 : 0);
        }
        c.put("free_bodies", state);
        c.put("free_bodies_broken", broken);
    }
    c.put("arrival", run.outputs.front_arrival_);
    // The gauges' arrival by depth (format 4): arrival, previous sample time and depth per
    // gauge, and the two flags (bit 0 history unknown, bit 1 missed).
    std::vector<double> depth_state;
    std::vector<std::uint8_t> depth_flags;
    for (const auto& a : run.outputs.depth_arrival_)
    {
        depth_state.insert(depth_state.end(), {a.arrival_time, a.previous_time, a.previous_depth});
        depth_flags.push_back(
            static_cast<std::uint8_t>((a.history_unknown ? 1 : 0) | (a.missed ? 2 : 0)));
    }
    c.put("gauge_depth_state", depth_state);
    c.put("gauge_depth_flags", depth_flags);
    c.put("force_times", run.outputs.force_times_);
    std::vector<double> flat;
    for (const auto& row : run.outputs.force_values_)
        flat.insert(flat.end(), row.begin(), row.end());
    c.put("force_values", flat);
    c.put_value("force_row_size", run.outputs.force_values_.empty()
                                      ? std::uint64_t{0}
                                      : std::uint64_t{run.outputs.force_values_[0].size()});
    c.put("frame_times", run.outputs.frame_times_);
    c.put_value("correction_energy", run.stats.correction_energy_total);
    c.put("scalars", std::vector<double>{run.clock.max_speed, run.clock.next_series,
                                         run.clock.next_vtk, run.clock.next_checkpoint,
                                         run.outputs.previous_front_, run.outputs.previous_time_,
                                         run.outputs.final_front_, run.stats.initial_mass});
    c.put("counters",
          std::vector<std::int64_t>{
              static_cast<std::int64_t>(run.outputs.frame_), run.stats.ppe_iterations_sum,
              static_cast<std::int64_t>(run.stats.ppe_iterations_max), run.stats.removed_total,
              run.stats.initial_fluid, run.checks.leaks, run.stats.collisions_total,
              run.stats.ppe_preconditioner_builds, run.checks.leaked});
    std::vector<std::int64_t> csv_bytes{run.outputs.series_->bytes_written(),
                                        run.outputs.gauges_->bytes_written(),
                                        run.outputs.probes_->bytes_written()};
    if (run.outputs.bodies_)
        csv_bytes.push_back(run.outputs.bodies_->bytes_written());
    c.put("csv_bytes", csv_bytes);
    // The AMG hierarchy kept for the next step (format version 3): with it a checkpoint
    // can be written after any step and still restart to the same bits.
    const auto pre = with_preconditioner ? run.scheme.preconditioner_view()
                                         : typename scheme::IsphScheme<Dim>::PreconditionerView{};
    if (pre.hierarchy)
    {
        const auto& h = *pre.hierarchy;
        c.put("amg_counters",
              std::vector<std::int64_t>{pre.age, pre.fresh_iterations, pre.last_iterations,
                                        static_cast<std::int64_t>(h.levels() - 1)});
        c.put("amg_unknown_of_id", *pre.unknown_of_id);
        auto put_matrix = [&](const std::string& name, const linsolve::CsrMatrix& m)
        {
            c.put(name + "_shape", std::vector<std::int64_t>{m.rows, m.columns});
            c.put(name + "_offsets", m.offsets);
            c.put(name + "_cols", m.cols);
            c.put(name + "_values", m.values);
        };
        for (int k = 0; k + 1 < h.levels(); ++k)
        {
            put_matrix(fmt::format("amg_operator_{}", k + 1), h.coarse_operator(k + 1));
            put_matrix(fmt::format("amg_prolongator_{}", k), h.prolongator(k));
        }
    }
    io::make_directories(out_ + "/checkpoints");
    const std::string name = fmt::format("checkpoint_{:09d}.bin", run.clock.steps);
    c.write(out_ + "/checkpoints/" + name);
    // `latest` names the newest complete checkpoint (written after it, atomically).
    io::write_file_atomic(out_ + "/checkpoints/latest", name + "\n");
    prune(name);
}

template <int Dim> void Checkpointer<Dim>::prune(const std::string& current)
{
    if (config_.checkpoint_keep <= 0)
        return;
    // checkpoint_<step>.bin, the step zero-padded to at least 9 digits (checkpoint_name).
    std::vector<std::pair<long long, std::string>> steps_and_names;
    std::error_code ec;
    const std::string prefix = "checkpoint_", suffix = ".bin";
    for (const auto& e : std::filesystem::directory_iterator(out_ + "/checkpoints", ec))
    {
        const std::string f = e.path().filename().string();
        if (f == current || f.size() <= prefix.size() + suffix.size() || f.rfind(prefix, 0) != 0 ||
            !f.ends_with(suffix))
            continue;
        const std::string digits =
            f.substr(prefix.size(), f.size() - prefix.size() - suffix.size());
        if (digits.find_first_not_of("0123456789") != std::string::npos)
            continue;
        steps_and_names.emplace_back(std::stoll(digits), f);
    }
    std::sort(steps_and_names.begin(), steps_and_names.end()); // oldest first
    const std::size_t keep = us(config_.checkpoint_keep) - 1;  // `current` is one of them
    for (std::size_t i = 0; i + keep < steps_and_names.size(); ++i)
        std::filesystem::remove(out_ + "/checkpoints/" + steps_and_names[i].second, ec);
}

template <int Dim>
void Checkpointer<Dim>::restore(const std::string& where, const RunParts<Dim>& run, bool quiet)
{
    std::string path = where;
    if (std::filesystem::is_directory(path))
        path += "/latest";
    if (std::filesystem::path(path).filename() == "latest")
    {
        std::ifstream in(path);
        std::string name;
        if (!(in >> name))
            throw InputError(path, 0, "", "cannot read the name of the latest checkpoint");
        path = (std::filesystem::path(path).parent_path() / name).string();
    }
    const auto c = io::Checkpoint::read(path);
    if (c.header.dimensions != static_cast<std::uint32_t>(Dim))
        throw InputError(
            path, 0, "",
            fmt::format("checkpoint is {}D, the case is {}D", c.header.dimensions, Dim));
    if (c.header.case_hash != io::restart_hash(config_))
    {
        std::string keys;
        if (c.has("restart_case"))
        {
            const auto text = c.get<char>("restart_case");
            const auto diff = io::differing_keys(std::string(text.begin(), text.end()),
                                                 io::restart_case_toml(config_));
            for (std::size_t k = 0; k < diff.size() && k < 12; ++k)
                keys += "\n  " + diff[k];
            if (diff.size() > 12)
                keys += fmt::format("\n  ... and {} more", diff.size() - 12);
        }
        throw InputError(
            path, 0, "",
            "the case differs from the one that wrote this checkpoint (restart hash " +
                io::restart_hash(config_) + " against " + c.header.case_hash +
                "); only case.end_time, output.vtk_interval, output.write_markers, "
                "output.checkpoint_*, time.dt, time.cfl, time.max_dt, time.min_dt, "
                "ppe.max_iterations, ppe.amg_reuse_steps, ppe.amg_reuse_slack, "
                "ppe.amg_spectral_radius_steps, ppe.backend, "
                "ppe.petsc_* and checks.* "
                "may change on a restart (docs/running.md)" +
                (keys.empty() ? std::string() : "; keys that differ (checkpoint -> case):" + keys));
    }
    // An end time equal to the checkpoint's (a finished run continued) has nothing to do.
    if (!(config_.end_time >= c.header.time))
        throw InputError(config_.end_time_source.file, config_.end_time_source.line,
                         "case.end_time",
                         fmt::format("end_time = {:.9g} s is before the checkpoint's time "
                                     "t = {:.9g} s ({}); give a later end time to continue",
                                     config_.end_time, c.header.time, path));
    auto& ps = run.setup.ps;
    ps.resize(static_cast<Index>(c.header.fluid), static_cast<Index>(c.header.wall));
    int field = 0;
    ps.for_each_particle_field([&](auto& v)
                               { get_field<Dim>(c, "particle_" + std::to_string(field++), v); });
    field = 0;
    ps.for_each_wall_field([&](auto& v)
                           { get_field<Dim>(c, "wall_" + std::to_string(field++), v); });
    const auto removed = c.get<std::uint8_t>("bodies_removed");
    for (std::size_t b = 0; b < removed.size() && b < run.scheme.bodies().size(); ++b)
        run.scheme.bodies()[b].removed = removed[b] != 0;
    if (auto* world = run.scheme.rigid_world())
    {
        if (!c.has("free_bodies"))
            throw InputError(path, 0, "", "the checkpoint holds no free-body state");
        const auto state = c.get<double>("free_bodies");
        const auto broken = c.get<std::uint8_t>("free_bodies_broken");
        const std::size_t per_body = 13 + 4 * Dim + Dim * Dim + 9 + 2;
        std::size_t at = 0, at_broken = 0;
        for (auto& b : run.scheme.bodies())
        {
            if (b.free_index < 0)
                continue;
            if (state.size() < at + per_body)
                throw InputError(path, 0, "", "the checkpoint's free-body state is malformed");
            const double* v = state.data() + at;
            bodies::RigidState r;
            r.centre_of_mass = Vec<3>(v[0], v[1], v[2]);
            r.orientation = bodies::Quaternion(v[3], v[4], v[5], v[6]);
            r.velocity = Vec<3>(v[7], v[8], v[9]);
            r.angular_velocity = Vec<3>(v[10], v[11], v[12]);
            world->set_state(b.free_index, r);
            v += 13;
            for (int d = 0; d < Dim; ++d, v += 4)
            {
                b.displacement[d] = v[0];
                b.velocity[d] = v[1];
                b.acceleration[d] = v[2];
                b.lagged_guard_force[d] = v[3];
            }
            for (int d = 0; d < Dim * Dim; ++d)
                b.rotation.data()[d] = *v++;
            for (int a = 0; a < 3; ++a, v += 3)
            {
                b.angular_velocity[a] = v[0];
                b.angular_acceleration[a] = v[1];
                b.lagged_guard_moment[a] = v[2];
            }
            b.supports_lost_since = v[0];
            b.left_supports_at = v[1];
            at += per_body;
            const std::size_t n_supports = world->supports(b.free_index).size();
            if (broken.size() < at_broken + n_supports)
                throw InputError(path, 0, "", "the checkpoint's free-body supports are malformed");
            std::vector<bool> flags;
            for (std::size_t k = 0; k < n_supports; ++k)
                flags.push_back(broken[at_broken + k] != 0);
            world->set_broken(b.free_index, flags);
            at_broken += n_supports;
        }
    }
    run.outputs.front_arrival_ = c.get<Real>("arrival");
    if (run.outputs.front_arrival_.size() != config_.gauges.size())
        throw InputError(path, 0, "", "the checkpoint's gauge arrivals are malformed");
    run.outputs.depth_arrival_.assign(config_.gauges.size(), measure::DepthArrival{});
    if (c.has("gauge_depth_state"))
    {
        const auto state = c.get<double>("gauge_depth_state");
        const auto flags = c.get<std::uint8_t>("gauge_depth_flags");
        if (state.size() != 3 * run.outputs.depth_arrival_.size() ||
            flags.size() != run.outputs.depth_arrival_.size())
            throw InputError(path, 0, "", "the checkpoint's gauge depth state is malformed");
        for (std::size_t g = 0; g < run.outputs.depth_arrival_.size(); ++g)
        {
            auto& a = run.outputs.depth_arrival_[g];
            a.arrival_time = state[3 * g];
            a.previous_time = state[3 * g + 1];
            a.previous_depth = state[3 * g + 2];
            a.history_unknown = (flags[g] & 1) != 0;
            a.missed = (flags[g] & 2) != 0;
        }
    }
    else // format 2 and 3: the samples before the checkpoint are unknown
        for (auto& a : run.outputs.depth_arrival_)
            a.history_unknown = true;
    run.outputs.force_times_ = c.get<double>("force_times");
    const auto flat = c.get<double>("force_values");
    const auto row = static_cast<std::size_t>(c.get_value<std::uint64_t>("force_row_size"));
    // Rows of format 2 and 3 lack the collision and guard parts: they read as NaN.
    const std::size_t bodies = run.outputs.measured_bodies(),
                      per_body = RunOutputs<Dim>::force_values_per_body();
    const std::size_t old_per_body = static_cast<std::size_t>(3 * Dim + 1);
    if (row != 0 && row != bodies * per_body && row != bodies * old_per_body)
        throw InputError(path, 0, "", "the checkpoint's force history is malformed");
    run.outputs.force_values_.clear();
    for (std::size_t r = 0; row > 0 && r < run.outputs.force_times_.size(); ++r)
    {
        const auto begin = flat.begin() + static_cast<std::ptrdiff_t>(r * row);
        if (row == bodies * per_body)
        {
            run.outputs.force_values_.emplace_back(begin, begin + static_cast<std::ptrdiff_t>(row));
            continue;
        }
        std::vector<double> values;
        for (std::size_t b = 0; b < bodies; ++b)
        {
            const auto part = begin + static_cast<std::ptrdiff_t>(b * old_per_body);
            values.insert(values.end(), part, part + static_cast<std::ptrdiff_t>(old_per_body));
            values.insert(values.end(), per_body - old_per_body, nan_value);
        }
        run.outputs.force_values_.push_back(std::move(values));
    }
    run.outputs.frame_times_ = c.get<double>("frame_times");
    run.stats.correction_energy_total =
        c.has("correction_energy") ? c.get_value<double>("correction_energy") : 0.0;
    const auto sc = c.get<double>("scalars");
    run.clock.max_speed = sc[0];
    run.clock.next_series = sc[1];
    run.clock.next_vtk = sc[2];
    run.clock.next_checkpoint = sc[3];
    run.outputs.previous_front_ = sc[4];
    run.outputs.previous_time_ = sc[5];
    run.outputs.final_front_ = sc[6];
    run.stats.initial_mass = sc[7];
    const auto ct = c.get<std::int64_t>("counters");
    run.outputs.frame_ = static_cast<int>(ct[0]);
    run.stats.ppe_iterations_sum = ct[1];
    run.stats.ppe_iterations_max = static_cast<int>(ct[2]);
    run.stats.removed_total = ct[3];
    run.stats.initial_fluid = ct[4];
    run.checks.leaks = ct[5];
    run.stats.collisions_total = ct.size() > 6 ? ct[6] : 0; // checkpoints before the collision step
    // Checkpoints before AMG reuse built the preconditioner at every step.
    run.stats.ppe_preconditioner_builds =
        ct.size() > 7 ? ct[7] : static_cast<std::int64_t>(c.header.step);
    run.checks.leaked = ct.size() > 8 ? ct[8] : 0; // checkpoints before the leak count
    run.clock.t = c.header.time;
    run.clock.steps = c.header.step;
    run.clock.first_time = run.clock.t;
    run.clock.first_step = run.clock.steps;
    const auto bytes = c.get<std::int64_t>("csv_bytes");
    run.outputs.open_series(&bytes);
    // A kept AMG hierarchy, if the checkpoint has one (version 3 written before a step
    // that reuses it; version 2 files were written only before a fresh build).
    typename scheme::IsphScheme<Dim>::PreconditionerState pre;
    if (c.has("amg_counters"))
    {
        const auto counters = c.get<std::int64_t>("amg_counters");
        if (counters.size() != 4 || counters[3] < 1 || counters[3] > 64)
            throw InputError(path, 0, "", "the checkpoint's AMG hierarchy is malformed");
        pre.age = static_cast<int>(counters[0]);
        pre.fresh_iterations = static_cast<int>(counters[1]);
        pre.last_iterations = static_cast<int>(counters[2]);
        pre.unknown_of_id = c.get<Index>("amg_unknown_of_id");
        auto get_matrix = [&](const std::string& name)
        {
            linsolve::CsrMatrix m;
            const auto shape = c.get<std::int64_t>(name + "_shape");
            if (shape.size() != 2)
                throw InputError(path, 0, "",
                                 "the checkpoint's AMG matrix " + name + " is malformed");
            m.rows = shape[0];
            m.columns = shape[1];
            m.offsets = c.get<Index>(name + "_offsets");
            const auto cols = c.get<linsolve::ColumnIndex>(name + "_cols");
            const auto values = c.get<Real>(name + "_values");
            m.cols.assign(cols.begin(), cols.end());
            m.values.assign(values.begin(), values.end());
            return m;
        };
        linsolve::AmgState h;
        for (std::int64_t k = 0; k < counters[3]; ++k)
        {
            h.coarse_operators.push_back(get_matrix(fmt::format("amg_operator_{}", k + 1)));
            h.prolongators.push_back(get_matrix(fmt::format("amg_prolongator_{}", k)));
        }
        pre.hierarchy = std::move(h);
        try
        {
            run.scheme.restore_preconditioner_state(std::move(pre));
        }
        catch (const InputError& e)
        {
            throw InputError(path, 0, "", e.what());
        }
    }
    else
        run.scheme.restore_preconditioner_state({});
    // The .pvd lists the frames written before the checkpoint; later ones are rewritten.
    run.outputs.reopen_frames();
    if (!quiet)
        std::fprintf(stderr, "isph: restarting from %s (step %ld, t = %.6g s)\n", path.c_str(),
                     static_cast<long>(run.clock.steps), run.clock.t);
}

template class Checkpointer<2>;
template class Checkpointer<3>;

} // namespace isph::app
