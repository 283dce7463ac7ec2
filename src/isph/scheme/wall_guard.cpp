// scheme: the wall guard (docs/theory.md, algorithm step 9): a moved fluid particle is held off the
// wall surfaces it came too close to, and the momentum it loses there goes to the body loads.
#include "isph/scheme/isph_scheme.hpp"

#include "isph/scheme/scheme_detail.hpp"

#include <algorithm>

namespace isph::scheme
{

template <int Dim>
void IsphScheme<Dim>::hold_off_walls(particles::ParticleSet<Dim>& ps, Index i,
                                     const Vec<Dim>& x_moved_from, Real min_gap,
                                     std::vector<GuardExchange>& exchanges, Index& corrected,
                                     Real& energy) const
{
    Vec<Dim>& x = ps.position[us(i)];
    // Wall guard (docs/theory.md): the pressure keeps fluid off the walls, except where
    // particles carry no pressure (thin jets, spray), which nothing would stop.
    // A particle may not move closer than min_gap to the surface of its nearest wall
    // particle, nor, if it already was closer, any closer than it was; if it would, it is
    // held at that gap and loses its velocity into the wall (relative to the wall). It is
    // never pushed away: a particle that starts within min_gap (a lattice cut by a slanted
    // or off-lattice face) stays where the set-up put it.
    Index nearest_of_body[8];
    const int bodies_near = detail::nearest_wall_particle_per_body(
        ps, fluid_neighbors_, i, x, parameters_.dp, nearest_of_body, 8);
    for (int w = 0; w < bodies_near; ++w)
    {
        const Index nearest = nearest_of_body[w];
        const Vec<Dim> x_before = x_moved_from;
        const auto k = us(nearest);
        Vec<Dim> n = ps.wall_normal[k];
        Real gap = detail::gap_to_wall_surface(ps, k, x);
        Real gap_before = detail::gap_to_wall_surface(ps, k, x_before);
        // An obstacle's exact shape where known: a wall particle carries one face's plane,
        // and at a convex corner or edge (the girder's deck edges, the ends of a 3D girder)
        // no wall particle may carry the face a fluid particle is really next to.
        const auto& body = bodies_[us(ps.wall_group[k])];
        if (const auto* shape = body.obstacle_shape)
        {
            // The shape at its set-up position, queried at the set-up point of x (a moving
            // body's pose maps it back; the normal is carried forward).
            const Vec<Dim> x_setup = body.to_setup(x);
            const auto s = shape->closest(x_setup);
            const Vec<Dim> away = x_setup - s.point;
            const Real len = away.norm();
            if (len > 1e-9 * parameters_.dp)
            {
                gap = s.signed_distance;
                n = body.rotate((s.signed_distance >= 0 ? 1.0 : -1.0) * away / len);
                gap_before = shape->closest(body.to_setup_previous(x_before)).signed_distance;
            }
        }
        const Real floor = gap_before < 0 ? min_gap : std::min(min_gap, gap_before);
        if (gap < floor)
        {
            const Vec<Dim> u_before = ps.velocity[us(i)];
            x += (floor - gap) * n;
            const Vec<Dim> u_wall = body.velocity_at(x);
            const Real un = (ps.velocity[us(i)] - u_wall).dot(n);
            if (un < 0)
            {
                ps.velocity[us(i)] -= un * n;
                exchanges.push_back({i, nearest, -un * n});
            }
            ++corrected;
            // Its energy: the velocity removed, and the height the push back changed.
            energy +=
                0.5 * ps.mass[us(i)] * (ps.velocity[us(i)].squaredNorm() - u_before.squaredNorm()) -
                ps.mass[us(i)] * parameters_.gravity.dot((floor - gap) * n);
        }
    }
}

template <int Dim>
void IsphScheme<Dim>::add_guard_loads(const particles::ParticleSet<Dim>& ps, Real dt)
{
    // The guard's momentum exchange with the wall: -m_i du_i / dt on the body of the wall the
    // particle was held off (only the velocity change; moving the particle exchanges no
    // momentum). Moments about the wall particle's position, as for the collision part.
    for (auto& body : bodies_)
    {
        body.lagged_guard_force.setZero();
        body.lagged_guard_moment.setZero();
    }
    for (const auto& exchanges : guard_exchanges_)
        for (const auto& e : exchanges)
        {
            const auto b = us(ps.wall_group[us(e.wall)]);
            const Vec<Dim> force = -ps.mass[us(e.fluid)] * e.du / dt;
            const Vec<Dim>& x_wall = ps.position[us(ps.n_fluid + e.wall)];
            loads_[b].guard_force += force;
            add_moment(b, x_wall, force, &bodies::BodyLoad<Dim>::guard_moment_y);
            // A free body takes it in its next update, about its centre of mass.
            auto& body = bodies_[b];
            if (body.free_index >= 0)
            {
                body.lagged_guard_force += force;
                body.lagged_guard_moment += bodies::moment_about<Dim>(
                    x_wall - body.rotation_centre - body.displacement, force);
            }
        }
}

template void IsphScheme<2>::hold_off_walls(particles::ParticleSet<2>&, Index, const Vec<2>&, Real,
                                            std::vector<GuardExchange>&, Index&, Real&) const;
template void IsphScheme<2>::add_guard_loads(const particles::ParticleSet<2>&, Real);
template void IsphScheme<3>::hold_off_walls(particles::ParticleSet<3>&, Index, const Vec<3>&, Real,
                                            std::vector<GuardExchange>&, Index&, Real&) const;
template void IsphScheme<3>::add_guard_loads(const particles::ParticleSet<3>&, Real);

} // namespace isph::scheme
