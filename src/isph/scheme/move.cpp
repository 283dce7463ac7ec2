// scheme: the move, x^{n+1} = x^n + dt u^{n+1}, with the wall guard; the bodies' update
// (prescribed and free) and the walls carried with them (docs/bodies.md); the particles that
// left the domain.
#include "isph/scheme/isph_scheme.hpp"

#include "isph/scheme/scheme_detail.hpp"

#include <algorithm>
#include <cmath>

namespace isph::scheme
{

template <int Dim> void IsphScheme<Dim>::move_particles(particles::ParticleSet<Dim>& ps, Real dt)
{
    detail::PhaseTimer timer(seconds_[move]);
    const Index nf = ps.n_fluid;
    const Real min_gap = parameters_.wall_min_distance * parameters_.dp;
    const bool guard = min_gap > 0;
    Index corrected = 0;
    Real energy = 0; // correction_energy of the guard
    // Each guard correction that removes velocity, (particle, wall particle, du), in a list per
    // thread: a static schedule gives every thread one ascending block of particles in thread
    // order, so the lists joined in thread order are in particle order whatever the thread
    // count (memory only for the few corrected particles, none per particle).
    guard_exchanges_.resize(us(omp_get_max_threads()));
    for (auto& exchanges : guard_exchanges_) // also those of threads this team may lack
        exchanges.clear();
#pragma omp parallel reduction(+ : corrected, energy)
    {
        auto& exchanges = guard_exchanges_[us(omp_get_thread_num())];
#pragma omp for schedule(static)
        for (Index i = 0; i < nf; ++i)
        {
            Vec<Dim>& x = ps.position[us(i)];
            const Vec<Dim> x_moved_from = x;
            x += dt * ps.velocity[us(i)];
            // The wall guard (wall_guard.cpp): held off a wall surface it came too close to.
            if (guard)
                hold_off_walls(ps, i, x_moved_from, min_gap, exchanges, corrected, energy);
        }
    }
    wall_guard_count_ = corrected;
    correction_energy_ += energy;
    add_guard_loads(ps, dt);
}

template <int Dim> void IsphScheme<Dim>::set_body_kinematics(Real t, Real dt)
{
    for (auto& body : bodies_)
        if (body.motion)
        {
            body.velocity = body.motion->velocity_at(t);
            body.acceleration = (body.motion->velocity_at(t + dt) - body.velocity) / dt;
        }
}

namespace
{

/// A body to its pose now: its surface elements follow (moving bodies keep their set-up
/// elements in setup_surface).
template <int Dim> void pose_surface(bodies::WallBody<Dim>& body)
{
    for (std::size_t e = 0; e < body.surface.size(); ++e)
    {
        body.surface[e].point = body.to_world(body.setup_surface[e].point);
        body.surface[e].normal = body.rotate(body.setup_surface[e].normal);
    }
}

/// Each wall particle, its marker and its normal carried from its body's previous pose to the
/// present one (translation only: moved by the change of displacement, to the bit).
template <int Dim>
void carry_walls(particles::ParticleSet<Dim>& ps, const std::vector<bodies::WallBody<Dim>>& bodies)
{
    std::vector<Vec<Dim>> change(bodies.size());
    std::vector<Mat<Dim>> turn(bodies.size());
    for (std::size_t b = 0; b < bodies.size(); ++b)
    {
        change[b] = bodies[b].displacement - bodies[b].previous_displacement;
        turn[b] = bodies[b].rotation * bodies[b].previous_rotation.transpose();
    }
    for (Index k = 0; k < ps.n_wall; ++k)
    {
        const auto b = us(ps.wall_group[us(k)]);
        const auto& body = bodies[b];
        Vec<Dim>& x = ps.position[us(ps.n_fluid + k)];
        if (body.rotating)
        {
            x = body.to_world(body.to_setup_previous(x));
            ps.marker[us(k)] = body.to_world(body.to_setup_previous(ps.marker[us(k)]));
            ps.wall_normal[us(k)] = turn[b] * ps.wall_normal[us(k)];
        }
        else if (change[b].squaredNorm() > 0)
        {
            x += change[b];
            ps.marker[us(k)] += change[b];
        }
    }
}

/// A 2D or 3D vector as a 3D one (2D [x, z] -> (x, 0, z)) and back.
template <int Dim> Vec<3> to3(const Vec<Dim>& v)
{
    if constexpr (Dim == 3)
        return v;
    else
        return Vec<3>(v[0], 0, v[1]);
}
template <int Dim> Vec<Dim> from3(const Vec<3>& v)
{
    if constexpr (Dim == 3)
        return v;
    else
        return Vec<2>(v[0], v[2]);
}
/// The rotation of a body in the solver's coordinates (2D: the x-z block of a rotation about y).
template <int Dim> Mat<Dim> rotation_of(const bodies::Quaternion& q)
{
    const Mat<3> r = q.normalized().toRotationMatrix();
    if constexpr (Dim == 3)
        return r;
    else
    {
        Mat<2> r2;
        r2 << r(0, 0), r(0, 2), r(2, 0), r(2, 2);
        return r2;
    }
}

} // namespace

template <int Dim>
void IsphScheme<Dim>::update_bodies(particles::ParticleSet<Dim>& ps, Real t, Real dt)
{
    detail::PhaseTimer timer(seconds_[move]);
    bool any = false;
    for (auto& body : bodies_)
    {
        body.previous_displacement = body.displacement;
        body.previous_rotation = body.rotation;
        if (body.motion)
        {
            // Exact positions at every step: the law's d(t + dt).
            body.displacement = body.motion->displacement(t + dt);
            pose_surface(body);
        }
        else if (body.free_index < 0)
            body.displacement += dt * body.velocity; // a body given only a velocity
        any = any || body.displacement != body.previous_displacement;
    }
    if (auto* rigid_world = bodies_.rigid_world())
    {
        // The fluid's load about each free body's centre of mass (loads_ holds this step's
        // pressure, viscous and collision parts, about the moment point).
        for (std::size_t b = 0; b < bodies_.size(); ++b)
        {
            const auto& body = bodies_[b];
            if (body.free_index < 0)
                continue;
            const auto& load = loads_[b];
            const Vec<Dim> com = body.rotation_centre + body.displacement;
            const Vec<Dim> force = load.force() + body.lagged_guard_force;
            const Vec<3> moment =
                load.moment +
                bodies::moment_about<Dim>(body.to_world(body.moment_point) - com, load.force()) +
                body.lagged_guard_moment;
            // Added-mass stabilisation (docs/theory.md, "Free bodies"; after the added-mass
            // partitioned scheme of Banks, Henshaw & Schwendeman 2014): the world carries
            // m + m_A (gravity included), so the load gains m_A (a^n - g) and I_A alpha^n; exact
            // once the motion is steady, stable for m_A > (m_a - m) / 2.
            const Vec<Dim> stabilise = body.added_mass * (body.acceleration - parameters_.gravity);
            rigid_world->set_load(body.free_index, to3<Dim>(Vec<Dim>(force + stabilise)),
                                  moment + body.added_inertia * body.angular_acceleration);
        }
        rigid_world->advance(dt, bodies_.rigid_substeps());
        for (auto& body : bodies_)
        {
            if (body.free_index < 0)
                continue;
            const bodies::RigidState state = rigid_world->state(body.free_index);
            const Vec<Dim> v = from3<Dim>(state.velocity);
            body.acceleration = (v - body.velocity) / dt;
            body.velocity = v;
            body.angular_acceleration = (state.angular_velocity - body.angular_velocity) / dt;
            body.angular_velocity = state.angular_velocity;
            body.displacement = from3<Dim>(state.centre_of_mass) - body.rotation_centre;
            body.rotation = rotation_of<Dim>(state.orientation);
            pose_surface(body);
            any = true;
            // Has it left its supports (touched none of them for left_supports_duration)?
            const auto& supports = rigid_world->supports(body.free_index);
            const bool touching = std::any_of(supports.begin(), supports.end(),
                                              [](const auto& c) { return c.touching; });
            if (supports.empty() || touching)
                body.supports_lost_since = -1;
            else
            {
                if (body.supports_lost_since < 0)
                    body.supports_lost_since = t + dt;
                if (std::isnan(body.left_supports_at) &&
                    t + dt - body.supports_lost_since >= bodies::left_supports_duration)
                    body.left_supports_at = body.supports_lost_since;
            }
        }
    }
    if (any)
        carry_walls(ps, bodies_.walls());
}

template <int Dim>
void IsphScheme<Dim>::place_bodies(particles::ParticleSet<Dim>& ps, Real t, bool carry)
{
    for (auto& body : bodies_)
    {
        body.previous_displacement = body.displacement;
        body.previous_rotation = body.rotation;
        if (body.motion)
            body.displacement = body.motion->displacement(t);
        if (body.moves())
            pose_surface(body);
    }
    if (carry)
        carry_walls(ps, bodies_.walls());
    for (auto& body : bodies_)
    {
        body.previous_displacement = body.displacement;
        body.previous_rotation = body.rotation;
    }
}

template <int Dim> Index IsphScheme<Dim>::remove_escaped(particles::ParticleSet<Dim>& ps)
{
    detail::PhaseTimer timer(seconds_[move]);
    std::vector<std::uint8_t> keep(us(ps.n_fluid), 1);
    Index removed = 0;
    for (Index i = 0; i < ps.n_fluid; ++i)
        if (!grid_.contains(ps.position[us(i)]))
        {
            keep[us(i)] = 0;
            ++removed;
        }
    if (removed > 0)
        ps.compact_fluid(keep);
    return removed;
}

template void IsphScheme<2>::move_particles(particles::ParticleSet<2>&, Real);
template void IsphScheme<2>::set_body_kinematics(Real, Real);
template void IsphScheme<2>::update_bodies(particles::ParticleSet<2>&, Real, Real);
template void IsphScheme<2>::place_bodies(particles::ParticleSet<2>&, Real, bool);
template Index IsphScheme<2>::remove_escaped(particles::ParticleSet<2>&);
template void IsphScheme<3>::move_particles(particles::ParticleSet<3>&, Real);
template void IsphScheme<3>::set_body_kinematics(Real, Real);
template void IsphScheme<3>::update_bodies(particles::ParticleSet<3>&, Real, Real);
template void IsphScheme<3>::place_bodies(particles::ParticleSet<3>&, Real, bool);
template Index IsphScheme<3>::remove_escaped(particles::ParticleSet<3>&);

} // namespace isph::scheme
