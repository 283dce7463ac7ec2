#include "isph/app/setup.hpp"

#include "isph/core/error.hpp"
#include "isph/geometry/lattice.hpp"
#include "isph/geometry/mesh_shape.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

namespace isph::app
{
namespace
{

/// A uniform number in [-1, 1) from a 64-bit key (splitmix64's finaliser): a reproducible
/// stream per (seed, particle id, component), independent of the order particles are made in.
double uniform_from_key(std::uint64_t key)
{
    std::uint64_t z = key + 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-52 - 1.0;
}

/// The case's perturbation of the initial fluid ([particles] position_jitter, velocity_jitter).
template <int Dim>
void jitter_fluid(particles::ParticleSet<Dim>& ps, const io::CaseConfig& config, Real dp)
{
    const auto seed = static_cast<std::uint64_t>(config.jitter_seed) * 0x100000001b3ULL;
    for (Index i = 0; i < ps.n_fluid; ++i)
    {
        const auto key =
            seed ^ (static_cast<std::uint64_t>(ps.id[static_cast<std::size_t>(i)]) << 8);
        for (int d = 0; d < Dim; ++d)
        {
            ps.position[static_cast<std::size_t>(i)][d] +=
                config.position_jitter * dp * uniform_from_key(key + static_cast<unsigned>(d));
            ps.velocity[static_cast<std::size_t>(i)][d] +=
                config.velocity_jitter * uniform_from_key(key + 16 + static_cast<unsigned>(d));
        }
    }
}

template <int Dim> Vec<Dim> vec_from(const std::array<Real, 3>& a)
{
    Vec<Dim> v;
    for (int d = 0; d < Dim; ++d)
        v[d] = a[static_cast<std::size_t>(d)];
    return v;
}

template <int Dim>
std::unique_ptr<geometry::Shape<Dim>>
make_shape(const std::optional<io::BoxSpec>& box, const std::optional<io::PolygonSpec>& polygon,
           const io::SourceRef& src, const std::optional<io::MeshSpec>& mesh = {})
{
    if (mesh)
    {
        // The case reader has read, placed and checked the mesh (a 2D case refuses it there).
        if constexpr (Dim == 3)
            if (mesh->mesh)
                return geometry::make_mesh_shape(*mesh->mesh);
        throw InputError(src.file, src.line, src.key + ".mesh",
                         "a mesh wall needs case.dimensions = 3 and a mesh file that was read");
    }
    if (box)
        return geometry::make_box<Dim>(vec_from<Dim>(box->min), vec_from<Dim>(box->max));
    if (!polygon)
        throw InputError(src.file, src.line, src.key, "needs a box or a polygon");
    if constexpr (Dim == 3)
        if (!polygon->extruded)
            throw InputError(src.file, src.line, src.key + ".extrude",
                             "a polygon in 3D needs extrude = { axis = \"y\", from, to }");
    // The geometry's own refusals (crossing edges, zero area, repeated vertices) know no case
    // file: name the file, line and key here.
    try
    {
        if constexpr (Dim == 2)
            return geometry::make_polygon(polygon->vertices);
        else
            return geometry::make_extruded_polygon(polygon->vertices, polygon->extrude_from,
                                                   polygon->extrude_to);
    }
    catch (const InputError& e)
    {
        if (!e.file().empty())
            throw;
        throw InputError(src.file, src.line, src.key + ".polygon", e.what());
    }
}

template <int Dim> std::string point_string(const Vec<Dim>& x)
{
    std::string s = "(";
    for (int d = 0; d < Dim; ++d)
        s += fmt::format("{}{:.4g}", d ? ", " : "", x[d]);
    return s + ")";
}

/// Gauges, probes and obstacles must lie where the fluid can be: a probe outside the domain
/// would read nan for the whole run, an obstacle outside every container never feels a force.
template <int Dim> void check_inside_domain(const io::CaseConfig& config, const Setup<Dim>& s)
{
    const auto outside = [&](const Vec<Dim>& x, int first_axis, int last_axis)
    {
        for (int d = first_axis; d <= last_axis; ++d)
            if (x[d] < s.domain_lo[d] || x[d] > s.domain_hi[d])
                return true;
        return false;
    };
    const std::string range_x = fmt::format("[{:.4g}, {:.4g}] m", s.domain_lo[0], s.domain_hi[0]);
    for (const auto& g : config.gauges)
    {
        Vec<Dim> x = Vec<Dim>::Zero();
        x[0] = g.x;
        if constexpr (Dim == 3)
            x[1] = g.y;
        if (outside(x, 0, 0))
            throw InputError(g.source.file, g.x_line, g.source.key + ".x",
                             fmt::format("gauge '{}' at x = {:g} m lies outside the domain; x "
                                         "must be in {}",
                                         g.name, g.x, range_x));
        if (Dim == 3 && outside(x, 1, 1))
            throw InputError(g.source.file, g.y_line, g.source.key + ".y",
                             fmt::format("gauge '{}' at y = {:g} m lies outside the domain; y "
                                         "must be in [{:.4g}, {:.4g}] m",
                                         g.name, g.y, s.domain_lo[1], s.domain_hi[1]));
    }
    for (const auto& p : config.probes)
    {
        const Vec<Dim> x = vec_from<Dim>(p.position);
        if (outside(x, 0, Dim - 1))
            throw InputError(p.source.file, p.position_line, p.source.key + ".position",
                             fmt::format("probe '{}' at {} lies outside the domain {} .. {}",
                                         p.name, point_string<Dim>(x),
                                         point_string<Dim>(s.domain_lo),
                                         point_string<Dim>(s.domain_hi)));
        // A point probe in a wall's solid reads the wall particles' extrapolated pressure, never
        // the water's (a wall probe, `wall = NAME`, sits on its wall's surface by design).
        if (!p.wall.empty())
            continue;
        for (std::size_t w = 0; w < config.walls.size(); ++w)
        {
            const Real sd = s.wall_shapes[w]->closest(x).signed_distance;
            const Real depth = s.wall_fluid_inside[w] ? sd : -sd;
            if (depth > 1e-9 * config.spacing)
                throw InputError(p.source.file, p.position_line, p.source.key + ".position",
                                 fmt::format("probe '{}' at {} lies {:.4g} m inside the solid of "
                                             "wall '{}'; a probe must lie in the fluid (or name "
                                             "the wall with wall = \"{}\" to read its surface)",
                                             p.name, point_string<Dim>(x), depth,
                                             config.walls[w].name, config.walls[w].name));
        }
    }
    // An obstacle thinner than the spacing holds no layer of wall particles, and the water
    // flows through it. Sampled at dp / 4 (the thickness is known to about dp / 4).
    for (std::size_t w = 0; w < config.walls.size(); ++w)
    {
        if (s.wall_fluid_inside[w])
            continue; // a container's layers lie outside its shape: wall_layers * dp thick
        const Real dp = config.spacing;
        const Real half = geometry::interior_depth<Dim>(*s.wall_shapes[w], 0.25 * dp, 0.5 * dp);
        if (half < 0.5 * dp - 0.25 * dp * std::sqrt(Real(Dim)) / 2)
        {
            // The message's thickness from a finer sampling (a thin solid is small to sample).
            const Real thick = 2 * geometry::interior_depth<Dim>(*s.wall_shapes[w], dp / 64, dp);
            const auto& src = config.walls[w].source;
            throw InputError(src.file, src.line, src.key,
                             fmt::format("obstacle '{}' is about {:.2g} m thick, thinner than the "
                                         "particle spacing dp = {:g} m: no layer of wall "
                                         "particles fits in it and the water would flow "
                                         "through; make it at least dp thick (better {:g} m, "
                                         "2 * wall_layers * dp, so that the fluid on its two "
                                         "sides never interacts)",
                                         config.walls[w].name, thick, dp,
                                         2 * config.wall_layers * dp));
        }
    }
    // An obstacle (side = "outside") must overlap a container's interior, if there is one.
    std::vector<std::pair<Vec<Dim>, Vec<Dim>>> containers;
    for (std::size_t w = 0; w < config.walls.size(); ++w)
        if (s.wall_fluid_inside[w])
        {
            Vec<Dim> lo, hi;
            s.wall_shapes[w]->bounds(lo, hi);
            containers.emplace_back(lo, hi);
        }
    if (containers.empty())
        return;
    for (std::size_t w = 0; w < config.walls.size(); ++w)
    {
        if (s.wall_fluid_inside[w])
            continue;
        Vec<Dim> lo, hi;
        s.wall_shapes[w]->bounds(lo, hi);
        // Touching counts: an obstacle flush with a container wall (e.g. the hydrostatic test's
        // right wall, a separate body so that its force is measured) is inside the tank.
        bool overlaps = false;
        for (const auto& [clo, chi] : containers)
            overlaps = overlaps ||
                       ((lo.array() <= chi.array()).all() && (hi.array() >= clo.array()).all());
        if (!overlaps)
        {
            const auto& src = config.walls[w].source;
            throw InputError(src.file, src.line, src.key,
                             fmt::format("obstacle '{}' ({} .. {}) lies outside every container "
                                         "wall; move it inside the tank or flume",
                                         config.walls[w].name, point_string<Dim>(lo),
                                         point_string<Dim>(hi)));
        }
    }
}

/// The wall sensors of the [[probe]]s that name a wall: the closest point of the wall's shape
/// and the normal of its surface element there (into the fluid). A probe farther than one
/// kernel support from that surface is refused: it would be no sensor of that wall.
template <int Dim>
std::vector<std::optional<WallProbe<Dim>>> wall_probes(const io::CaseConfig& config,
                                                       const Setup<Dim>& s)
{
    std::vector<std::optional<WallProbe<Dim>>> out(config.probes.size());
    const Real dp = config.spacing, reach = 2.0 * config.smoothing_ratio * dp;
    for (std::size_t k = 0; k < config.probes.size(); ++k)
    {
        const auto& probe = config.probes[k];
        if (probe.wall.empty())
            continue;
        std::size_t w = 0;
        while (config.walls[w].name != probe.wall)
            ++w;
        const auto& shape = *s.wall_shapes[w];
        const Vec<Dim> x = vec_from<Dim>(probe.position);
        const auto c = shape.closest(x);
        if (std::abs(c.signed_distance) > reach)
            throw InputError(probe.source.file, probe.position_line, probe.source.key + ".position",
                             fmt::format("probe '{}' at {} lies {:.4g} m from the surface of wall "
                                         "'{}'; a wall probe must lie within {:.4g} m of it (one "
                                         "kernel support)",
                                         probe.name, point_string<Dim>(x),
                                         std::abs(c.signed_distance), probe.wall, reach));
        const auto elements = shape.surface_elements(dp);
        const geometry::SurfaceElement<Dim>* nearest = nullptr;
        for (const auto& e : elements)
            if (!nearest ||
                (e.point - c.point).squaredNorm() < (nearest->point - c.point).squaredNorm())
                nearest = &e;
        WallProbe<Dim> p;
        p.wall = w;
        p.point = c.point;
        p.normal = s.wall_fluid_inside[w] ? Vec<Dim>(-nearest->normal) : nearest->normal;
        out[k] = p;
    }
    return out;
}

/// A [[wall]]'s prescribed translation (motion = "prescribed"; the reader checked its keys).
template <int Dim> bodies::PrescribedMotion<Dim> prescribed_motion(const io::WallSpec& w)
{
    using M = bodies::PrescribedMotion<Dim>;
    M m;
    m.start_time = w.motion_start;
    m.end_time = w.motion_end ? *w.motion_end : std::numeric_limits<Real>::infinity();
    if (w.motion_law == "constant_velocity")
    {
        m.law = M::Law::constant_velocity;
        m.velocity = vec_from<Dim>(*w.motion_velocity);
    }
    else if (w.motion_law == "sinusoid")
    {
        m.law = M::Law::sinusoid;
        m.amplitude = vec_from<Dim>(*w.motion_amplitude);
        m.period = *w.motion_period;
        m.phase = w.motion_phase;
    }
    else
    {
        m.law = M::Law::table;
        for (const auto& row : w.motion_table)
        {
            m.times.push_back(row[0]);
            Vec<Dim> d;
            for (int k = 0; k < Dim; ++k)
                d[k] = row[us(k) + 1];
            m.displacements.push_back(d);
        }
        m.start_time = m.times.front();
        m.end_time = m.times.back();
    }
    return m;
}

/// Lowest and highest displacement components of a motion over [t0, t1]: its table rows, or
/// its window's ends and, for the sinusoid, the amplitude's bound.
template <int Dim>
std::pair<Vec<Dim>, Vec<Dim>> swept_range(const bodies::PrescribedMotion<Dim>& m, Real t0, Real t1)
{
    Vec<Dim> lo = m.displacement(t0), hi = lo;
    const auto add = [&](const Vec<Dim>& d)
    {
        lo = lo.cwiseMin(d);
        hi = hi.cwiseMax(d);
    };
    add(m.displacement(t1));
    add(Vec<Dim>::Zero());
    for (const auto& d : m.displacements)
        add(d);
    if (m.law == bodies::PrescribedMotion<Dim>::Law::sinusoid)
    {
        const Vec<Dim> a = m.amplitude.cwiseAbs() * (1 + std::abs(std::sin(m.phase)));
        add(a);
        add(-a);
    }
    return {lo, hi};
}

} // namespace

/// The free walls' rigid bodies (docs/bodies.md): mass, centre of mass and inertia from the
/// shape and the density (or the mass), the shape's vertices as the contact hull, the supports
/// and the bed (the lowest container floor) in one rigid world.
template <int Dim> void build_free_bodies(const io::CaseConfig& config, Setup<Dim>& s)
{
    const auto to3 = [](const Vec<Dim>& v)
    {
        if constexpr (Dim == 3)
            return v;
        else
            return Vec<3>(v[0], 0, v[1]);
    };
    std::unique_ptr<bodies::RigidWorld> world;
    int substeps = 1;
    for (std::size_t w = 0; w < config.walls.size(); ++w)
    {
        const auto& spec = config.walls[w];
        if (spec.motion != "free")
            continue;
        if (!world)
        {
            Vec<3> g = Vec<3>::Zero();
            for (int k = 0; k < 3; ++k)
                g[k] = config.gravity[us(k)];
            if constexpr (Dim == 2)
                g = Vec<3>(config.gravity[0], 0, config.gravity[1]);
            world = std::make_unique<bodies::RigidWorld>(Dim == 2, g);
        }
        substeps = std::max(substeps, static_cast<int>(spec.substeps));
        const auto& shape = *s.wall_shapes[w];
        const geometry::MassProperties<Dim> m = shape.mass_properties();
        const Real mass = spec.mass ? *spec.mass : *spec.density * m.volume;
        const Real density = mass / m.volume;
        bodies::RigidBodySpec body;
        body.name = spec.name;
        body.mass = mass;
        body.centre_of_mass = to3(m.centroid);
        if constexpr (Dim == 3)
            body.inertia =
                density * (m.second_moment.trace() * Mat<3>::Identity() - m.second_moment);
        else
        {
            // A slab 1 m wide: I_yy from the section; I_xx and I_zz add the width's 1/12.
            const Real sxx = m.second_moment(0, 0), szz = m.second_moment(1, 1);
            body.inertia = Mat<3>::Zero();
            body.inertia(0, 0) = density * (szz + m.volume / 12);
            body.inertia(1, 1) = density * (sxx + szz);
            body.inertia(2, 2) = density * (sxx + m.volume / 12);
            body.inertia(0, 2) = body.inertia(2, 0) = density * m.second_moment(0, 1);
        }
        for (const Vec<Dim>& p : shape.hull_points())
        {
            if constexpr (Dim == 3)
                body.hull.push_back(p);
            else
            {
                body.hull.emplace_back(p[0], -0.5, p[1]);
                body.hull.emplace_back(p[0], 0.5, p[1]);
            }
        }
        body.friction = spec.friction;
        auto& wall = s.bodies[w];
        // Added mass of the stabilisation: three times the fluid's density times the body's
        // volume unless given (docs/theory.md, "Free bodies": once rho V left the floating box
        // unstable); its inertia the body's scaled to that mass.
        wall.added_mass = spec.added_mass ? *spec.added_mass : 3 * config.density * m.volume;
        wall.added_inertia = body.inertia * (wall.added_mass / mass);
        body.mass += wall.added_mass;
        body.inertia += wall.added_inertia;
        wall.free_index = world->add_body(body);
        wall.rotating = true;
        wall.rotation_centre = m.centroid;
        for (const auto& sp : spec.supports)
        {
            bodies::SupportSpec support;
            support.name = sp.name;
            Vec<3> lo, hi;
            for (int k = 0; k < 3; ++k)
            {
                lo[k] = sp.min[us(k)];
                hi[k] = sp.max[us(k)];
            }
            if constexpr (Dim == 2)
            {
                lo = Vec<3>(sp.min[0], -0.5, sp.min[1]);
                hi = Vec<3>(sp.max[0], 0.5, sp.max[1]);
            }
            support.centre = (lo + hi) / 2;
            support.half_extent = (hi - lo) / 2;
            support.friction = sp.friction;
            support.capacity = sp.capacity;
            world->add_support(wall.free_index, support);
        }
    }
    if (!world)
        return;
    bool bed = false;
    Real bed_z = 0;
    for (std::size_t w = 0; w < s.wall_shapes.size(); ++w)
        if (s.wall_fluid_inside[w])
        {
            Vec<Dim> lo, hi;
            s.wall_shapes[w]->bounds(lo, hi);
            bed_z = bed ? std::min(bed_z, lo[Dim - 1]) : lo[Dim - 1];
            bed = true;
        }
    if (bed)
        world->add_bed(bed_z);
    // A box container's sides and ends hold the bodies in too (slabs outside its faces, as
    // thick as its shortest side); other containers give the bed only.
    for (std::size_t w = 0; w < s.wall_shapes.size(); ++w)
    {
        if (!s.wall_fluid_inside[w] || !config.walls[w].box)
            continue;
        Vec<Dim> lo, hi;
        s.wall_shapes[w]->bounds(lo, hi);
        const Vec<Dim> size = hi - lo;
        const Real thick = size.minCoeff();
        for (int axis = 0; axis < Dim - 1; ++axis) // the horizontal axes: x (and y)
            for (const int side : {-1, 1})
            {
                Vec<Dim> centre = (lo + hi) / 2, half = size / 2 + Vec<Dim>::Constant(thick);
                centre[axis] = side < 0 ? lo[axis] - thick / 2 : hi[axis] + thick / 2;
                half[axis] = thick / 2;
                half[Dim - 1] = size[Dim - 1] / 2 + thick; // up past the top: no way over it
                centre[Dim - 1] = lo[Dim - 1] + size[Dim - 1] / 2 + thick;
                world->add_wall(to3(centre), to3(half).cwiseMax(Vec<3>::Constant(1e-3)));
            }
    }
    s.rigid_world = std::move(world);
    s.rigid_substeps = substeps;
}

/// Does x lie on the fluid side of every wall but `own` (walls removed at t = 0 do not count;
/// above an open-top container counts as its fluid side)? Points on a surface (within tol) do.
template <int Dim>
bool on_fluid_side_of_other_walls(const Setup<Dim>& s, const io::CaseConfig& config,
                                  const Vec<Dim>& x, std::size_t own, Real tol)
{
    for (std::size_t w = 0; w < s.wall_shapes.size(); ++w)
    {
        if (w == own || config.walls[w].remove_at == 0)
            continue;
        const Real sd = s.wall_shapes[w]->closest(x).signed_distance;
        if (s.wall_fluid_inside[w])
        {
            Vec<Dim> lo, hi;
            s.wall_shapes[w]->bounds(lo, hi);
            if (config.walls[w].open_top && x[Dim - 1] > hi[Dim - 1])
                continue; // above an open-top container
        }
        if ((s.wall_fluid_inside[w] ? -sd : sd) < -tol)
            return false;
    }
    return true;
}

template <int Dim> Setup<Dim> build_setup(const io::CaseConfig& config)
{
    Setup<Dim> s;
    const Real dp = config.spacing;
    const Real tol = 1e-9 * dp;
    // Shapes and bodies, one per [[wall]].
    for (const auto& w : config.walls)
    {
        s.wall_shapes.push_back(make_shape<Dim>(w.box, w.polygon, w.source, w.mesh));
        s.wall_fluid_inside.push_back(w.side == io::WallSpec::Side::inside);
        bodies::WallBody<Dim> b;
        b.name = w.name;
        b.beta_slip = w.slip_ratio >= 0 ? w.slip_ratio : config.slip_ratio;
        // A free wall's load moves it: forces.csv reports it whatever measure_force says.
        b.measure_force = w.measure_force || w.motion == "free";
        b.remove_at = w.remove_at;
        b.moment_point =
            w.moment_point ? vec_from<Dim>(*w.moment_point) : s.wall_shapes.back()->centroid();
        if (w.motion == "prescribed")
            b.motion = prescribed_motion<Dim>(w);
        s.bodies.push_back(b);
    }
    for (std::size_t w = 0; w < s.bodies.size(); ++w)
        if (!s.wall_fluid_inside[w])
            s.bodies[w].obstacle_shape = s.wall_shapes[w].get();
    build_free_bodies(config, s);
    // Fluid: lattice points of each region, on the fluid side of every wall, with the region's
    // initial velocity.
    std::vector<Vec<Dim>> fluid, fluid_velocity;
    for (std::size_t r = 0; r < config.fluid_regions.size(); ++r)
    {
        const auto& region = config.fluid_regions[r];
        auto shape = make_shape<Dim>(region.box, region.polygon, region.source);
        Vec<Dim> lo, hi;
        shape->bounds(lo, hi);
        for (const auto& x : geometry::lattice_points_in_box<Dim>(lo, hi, dp))
        {
            if (!region.box && shape->closest(x).signed_distance > tol)
                continue; // outside a polygon region
            bool keep = true;
            for (std::size_t w = 0; w < s.wall_shapes.size(); ++w)
            {
                if (config.walls[w].remove_at == 0)
                    continue; // removed at t = 0: does not exclude fluid
                const Real sd = s.wall_shapes[w]->closest(x).signed_distance;
                // Distance from the wall surface into the fluid side.
                const Real d = s.wall_fluid_inside[w] ? -sd : sd;
                if (d < -0.5 * dp + tol && region.around_obstacles && !s.wall_fluid_inside[w])
                {
                    keep = false; // inside an obstacle the region is filled around
                    break;
                }
                if (d < -0.5 * dp + tol)
                {
                    const auto& src = region.source;
                    throw InputError(
                        src.file, src.line, src.key,
                        fmt::format("fluid region overlaps wall '{}' (defined at line {}): the "
                                    "point {} lies {:.4g} m inside the wall; a fluid region must "
                                    "lie on the fluid side of every wall",
                                    config.walls[w].name, config.walls[w].source.line,
                                    point_string<Dim>(x), -d));
                }
                // The surface splits the lattice: points on the solid side are the wall's
                // (geometry::wall_layers), points on the fluid side are fluid, so fluid and walls
                // together fill the lattice with no gap. Axis-aligned walls at multiples of dp
                // leave every point dp/2 off the surface either way; dropping the fluid closer
                // than dp/2 would leave a void band along slanted faces that the fluid flows
                // into (the girder in still water: docs/theory.md, "Set-up").
                if (d <= tol)
                    keep = false;
            }
            if (keep)
            {
                fluid.push_back(x);
                fluid_velocity.push_back(vec_from<Dim>(region.velocity));
            }
            else
                ++s.dropped_near_wall;
        }
    }
    // Regions may overlap: drop duplicate lattice points.
    {
        std::map<std::array<long, 3>, bool> seen;
        std::vector<Vec<Dim>> unique, unique_velocity;
        for (std::size_t f = 0; f < fluid.size(); ++f)
        {
            std::array<long, 3> key{0, 0, 0};
            for (int d = 0; d < Dim; ++d)
                key[static_cast<std::size_t>(d)] = std::lround(fluid[f][d] / dp * 4.0);
            if (seen.emplace(key, true).second) // the first region listed keeps the point
            {
                unique.push_back(fluid[f]);
                unique_velocity.push_back(fluid_velocity[f]);
            }
        }
        fluid.swap(unique);
        fluid_velocity.swap(unique_velocity);
    }
    if (fluid.empty())
    {
        const auto& src = config.fluid_regions.empty()
                              ? io::SourceRef{config.file, 0, "fluid_region"}
                              : config.fluid_regions.front().source;
        throw InputError(src.file, src.line, src.key,
                         "the fluid is empty: no lattice point of spacing " +
                             fmt::format("{:g}", dp) +
                             " m lies inside the fluid regions and on the fluid side of the walls");
    }
    // Walls: layers of each shape, duplicates on shared lattice points resolved to the particle
    // closest to its own surface (its body owns it: force, velocity, slip). Where two walls meet,
    // e.g. a side wall flush with a tank's side, that particle's mirror image can fall inside the
    // other wall's solid (a dry marker, or one that sees the wrong fluid: the corner loses its
    // Neumann support); its geometry (normal, distance, marker) is then taken from a duplicate
    // whose marker lies on the fluid side of every wall.
    struct Candidate
    {
        geometry::WallParticle<Dim> p;
        int group;
        bool marker_in_fluid;
        std::optional<geometry::WallParticle<Dim>> geometry; ///< best duplicate in the fluid
    };
    const auto marker_in_fluid = [&](const Vec<Dim>& x_v, std::size_t own)
    { return on_fluid_side_of_other_walls(s, config, x_v, own, tol); };
    // Surface elements of the walls whose force is measured (docs/theory.md, "Fluid force on a
    // body"): cut at spacing dp, normals into the fluid (a container's fluid is inside its
    // shape); an open container has no lid, and a piece of surface inside another wall's solid
    // (e.g. a wall's face below the bed it stands on) meets no fluid.
    for (std::size_t w = 0; w < s.wall_shapes.size(); ++w)
    {
        if (!s.bodies[w].measure_force)
            continue;
        const bool container = s.wall_fluid_inside[w];
        Vec<Dim> lo, hi;
        s.wall_shapes[w]->bounds(lo, hi);
        for (auto e : s.wall_shapes[w]->surface_elements(dp))
        {
            if (container && config.walls[w].open_top && e.normal[Dim - 1] > 0.5 &&
                e.point[Dim - 1] >= hi[Dim - 1] - tol)
                continue;
            if (!on_fluid_side_of_other_walls(s, config, e.point, w, tol))
                continue;
            if (container)
                e.normal = -e.normal;
            s.bodies[w].surface.push_back(e);
        }
        if (s.bodies[w].moves())
            s.bodies[w].setup_surface = s.bodies[w].surface;
    }
    std::map<std::array<long, 3>, Candidate> walls;
    for (std::size_t w = 0; w < s.wall_shapes.size(); ++w)
    {
        const auto layers =
            geometry::wall_layers<Dim>(*s.wall_shapes[w], s.wall_fluid_inside[w],
                                       config.walls[w].open_top, config.wall_layers, dp);
        for (const auto& p : layers)
        {
            std::array<long, 3> key{0, 0, 0};
            for (int d = 0; d < Dim; ++d)
                key[static_cast<std::size_t>(d)] = std::lround(p.position[d] / dp * 4.0);
            const bool in_fluid = marker_in_fluid(p.marker, w);
            Candidate c{p, static_cast<int>(w), in_fluid, std::nullopt};
            if (in_fluid)
                c.geometry = p;
            auto it = walls.find(key);
            if (it == walls.end())
            {
                walls.emplace(key, c);
                continue;
            }
            auto& best = it->second;
            // Geometry in the fluid: the duplicate closest to its own surface.
            if (in_fluid && (!best.geometry || p.wall_distance < best.geometry->wall_distance))
                best.geometry = p;
            if (p.wall_distance < best.p.wall_distance)
            {
                best.p = p;
                best.group = static_cast<int>(w);
                best.marker_in_fluid = in_fluid;
            }
        }
    }
    // A wall particle must not sit inside another wall's fluid side closer than dp/2 to fluid:
    // drop wall particles that coincide with fluid particles (cannot happen after the fluid
    // exclusion above, kept as a check).
    auto& ps = s.ps;
    ps.resize(static_cast<Index>(fluid.size()), static_cast<Index>(walls.size()));
    for (std::size_t i = 0; i < fluid.size(); ++i)
    {
        ps.position[i] = fluid[i];
        ps.velocity[i] = fluid_velocity[i];
        ps.kind[i] = static_cast<std::uint8_t>(Kind::fluid);
        ps.id[i] = static_cast<std::int64_t>(i);
    }
    if (config.position_jitter > 0 || config.velocity_jitter > 0)
        jitter_fluid(ps, config, dp);
    std::size_t k = 0;
    for (const auto& [key, c] : walls)
    {
        const std::size_t i = fluid.size() + k;
        const auto& geometry = (!c.marker_in_fluid && c.geometry) ? *c.geometry : c.p;
        ps.position[i] = c.p.position;
        ps.kind[i] = static_cast<std::uint8_t>(Kind::wall);
        ps.id[i] = static_cast<std::int64_t>(i);
        ps.wall_normal[k] = geometry.wall_normal;
        ps.wall_distance[k] = geometry.wall_distance;
        ps.marker[k] = geometry.marker;
        ps.wall_group[k] = c.group;
        ++k;
    }
    // Domain: bounding box of all particles, widened by 4 kernel supports (3 dp each side at
    // least), and above by the initial fluid height so that splashes over open walls stay in.
    Vec<Dim> lo = ps.position[0], hi = ps.position[0];
    for (const auto& x : ps.position)
    {
        lo = lo.cwiseMin(x);
        hi = hi.cwiseMax(x);
    }
    Real zmin = fluid[0][Dim - 1], zmax = zmin, xmax = fluid[0][0];
    for (const auto& x : fluid)
    {
        zmin = std::min(zmin, x[Dim - 1]);
        zmax = std::max(zmax, x[Dim - 1]);
        xmax = std::max(xmax, x[0]);
    }
    // A moving wall's particles sweep the range of its displacement over the run.
    for (std::size_t k = 0; k < us(ps.n_wall); ++k)
    {
        const auto& body = s.bodies[us(ps.wall_group[k])];
        if (!body.motion)
            continue;
        const auto [d_lo, d_hi] =
            swept_range<Dim>(*body.motion, config.start_time, config.end_time);
        const Vec<Dim>& x = ps.position[us(ps.n_fluid) + k];
        lo = lo.cwiseMin(x + d_lo);
        hi = hi.cwiseMax(x + d_hi);
    }
    const Real margin = 4.0 * 2.0 * config.smoothing_ratio * dp;
    s.domain_lo = lo - Vec<Dim>::Constant(margin);
    s.domain_hi = hi + Vec<Dim>::Constant(margin);
    s.domain_hi[Dim - 1] += (zmax - zmin) + dp;
    s.fluid_z_min = zmin - 0.5 * dp;
    s.fluid_z_max = zmax + 0.5 * dp;
    s.front_origin_x = config.front_origin_x ? *config.front_origin_x : xmax + 0.5 * dp;
    s.wall_probes = wall_probes<Dim>(config, s);
    s.datum_z = s.fluid_z_min;
    for (std::size_t w = 0; w < s.wall_shapes.size(); ++w)
    {
        Vec<Dim> shape_lo, shape_hi;
        s.wall_shapes[w]->bounds(shape_lo, shape_hi);
        s.datum_z = w == 0 ? shape_lo[Dim - 1] : std::min(s.datum_z, shape_lo[Dim - 1]);
    }
    check_inside_domain(config, s);
    return s;
}

template <int Dim>
Real bed_elevation(const Setup<Dim>& setup, const std::vector<bodies::WallBody<Dim>>& bodies,
                   const io::CaseConfig& config, Real x, Real y, Real tol)
{
    // How deep a point lies in the deepest solid (<= 0: on the fluid side of every wall). A
    // shape is held at its set-up pose, so a moved wall is asked at the set-up point that is now
    // at p (a rigid motion keeps the distance).
    const auto depth = [&](const Vec<Dim>& p)
    {
        Real deepest = -std::numeric_limits<Real>::infinity();
        for (std::size_t w = 0; w < setup.wall_shapes.size(); ++w)
        {
            if (bodies[w].removed)
                continue;
            const Vec<Dim> q = bodies[w].to_setup(p);
            const Real sd = setup.wall_shapes[w]->closest(q).signed_distance;
            if (setup.wall_fluid_inside[w])
            {
                Vec<Dim> lo, hi;
                setup.wall_shapes[w]->bounds(lo, hi);
                if (!config.walls[w].open_top)
                    deepest = std::max(deepest, sd);
                else if (q[Dim - 1] <= hi[Dim - 1]) // above it: its fluid side
                    deepest = std::max(deepest, std::min(sd, hi[Dim - 1] - q[Dim - 1]));
            }
            else
                deepest = std::max(deepest, -sd);
        }
        return deepest;
    };
    Vec<Dim> p = setup.domain_lo;
    p[0] = x;
    if constexpr (Dim == 3)
        p[1] = y;
    // A step by the depth stays in the solid and ends on its surface when the surface above is
    // the nearest (exact at a horizontal face, geometric convergence at a slanted one). On a
    // surface, a solid that starts right above it (an obstacle standing on the floor) is
    // entered by a step of 1000 tol; its depth then doubles with each step until the face
    // above is the nearest.
    const Real probe = 1000 * tol;
    for (int iteration = 0; iteration < 100000 && p[Dim - 1] <= setup.domain_hi[Dim - 1];
         ++iteration)
    {
        const Real d = depth(p);
        if (d > tol)
        {
            p[Dim - 1] += d;
            continue;
        }
        Vec<Dim> above = p;
        above[Dim - 1] += probe;
        if (depth(above) > 0.5 * probe)
        {
            p = above;
            continue;
        }
        return p[Dim - 1];
    }
    return std::numeric_limits<Real>::quiet_NaN();
}

template <int Dim>
WallPenetration count_particles_inside_walls(const Setup<Dim>& setup,
                                             const std::vector<bodies::WallBody<Dim>>& bodies,
                                             const particles::ParticleSet<Dim>& ps, Real leak_depth)
{
    // A closest-point query per particle and wall shape: the largest serial part of the
    // measurement when it ran on one thread. The counts are integer sums, so the threads do
    // not change them.
    const std::size_t walls = setup.wall_shapes.size();
    long inside = 0;
    std::vector<long> leaked(walls, 0);
#pragma omp parallel if (ps.n_fluid >= 4096)
    {
        std::vector<long> mine(walls, 0);
#pragma omp for schedule(static) reduction(+ : inside)
        for (Index i = 0; i < ps.n_fluid; ++i)
        {
            for (std::size_t w = 0; w < walls; ++w)
            {
                if (bodies[w].removed)
                    continue;
                // The shape where its body is now: the set-up point of the particle.
                const Vec<Dim> x = bodies[w].to_setup(ps.position[static_cast<std::size_t>(i)]);
                const Real sd = setup.wall_shapes[w]->closest(x).signed_distance;
                const Real depth = setup.wall_fluid_inside[w] ? sd : -sd;
                if (depth > 0)
                {
                    // An open-top container does not hold particles above its top.
                    Vec<Dim> lo, hi;
                    setup.wall_shapes[w]->bounds(lo, hi);
                    if (setup.wall_fluid_inside[w] && x[Dim - 1] > hi[Dim - 1])
                        continue;
                    ++inside;
                    if (depth > leak_depth)
                        ++mine[w];
                    break;
                }
            }
        }
#pragma omp critical
        for (std::size_t w = 0; w < walls; ++w)
            leaked[w] += mine[w];
    }
    WallPenetration p;
    p.inside = inside;
    for (std::size_t w = 0; w < walls; ++w)
    {
        p.leaked += leaked[w];
        if (leaked[w] > 0 &&
            (p.worst_wall < 0 || leaked[w] > leaked[static_cast<std::size_t>(p.worst_wall)]))
            p.worst_wall = static_cast<int>(w);
    }
    return p;
}

template Setup<2> build_setup<2>(const io::CaseConfig&);
template Setup<3> build_setup<3>(const io::CaseConfig&);
template Real bed_elevation<2>(const Setup<2>&, const std::vector<bodies::WallBody<2>>&,
                               const io::CaseConfig&, Real, Real, Real);
template Real bed_elevation<3>(const Setup<3>&, const std::vector<bodies::WallBody<3>>&,
                               const io::CaseConfig&, Real, Real, Real);
template WallPenetration count_particles_inside_walls<2>(const Setup<2>&,
                                                         const std::vector<bodies::WallBody<2>>&,
                                                         const particles::ParticleSet<2>&, Real);
template WallPenetration count_particles_inside_walls<3>(const Setup<3>&,
                                                         const std::vector<bodies::WallBody<3>>&,
                                                         const particles::ParticleSet<3>&, Real);

} // namespace isph::app
