// bodies: a [[wall]] as a body: its boundary condition, motion and the fluid's load on it.
#pragma once

#include "isph/bodies/motion.hpp"
#include "isph/bodies/rigid_world.hpp"
#include "isph/core/types.hpp"
#include "isph/geometry/shape.hpp"

#include <limits>
#include <optional>

#include <string>
#include <vector>

namespace isph::bodies
{

/// One wall (container, obstacle, girder or gate).
template <int Dim> struct WallBody
{
    std::string name;
    Real beta_slip = 0.8;       ///< share of slip in the virtual-marker blend (paper eq. 3)
    bool measure_force = false; ///< report the fluid's force and moment on it
    /// m, set-up position of the reference point of the moment my (it moves with the body)
    Vec<Dim> moment_point = Vec<Dim>::Zero();
    Real remove_at = -1; ///< s; >= 0: the wall is removed at this time (gate opened)
    bool removed = false;
    /// m/s, velocity of the reference point rotation_centre + displacement (fixed walls: 0)
    Vec<Dim> velocity = Vec<Dim>::Zero();
    /// m/s^2 of the reference point; enters the Neumann pressure condition
    Vec<Dim> acceleration = Vec<Dim>::Zero();
    /// rad/s and rad/s^2, world axes (2D: only the y component; free bodies only)
    Vec<3> angular_velocity = Vec<3>::Zero();
    Vec<3> angular_acceleration = Vec<3>::Zero();
    /// A prescribed translation (docs/bodies.md); empty: fixed, or free if free_index >= 0.
    std::optional<PrescribedMotion<Dim>> motion;
    /// >= 0: a free body, moved by the fluid's load, gravity and its supports; its index in the
    /// scheme's bodies::RigidWorld.
    int free_index = -1;
    /// kg (2D: kg/m) and kg m^2: a free body's added-mass stabilisation (docs/theory.md, "Free
    /// bodies"): the rigid world integrates it with mass m + added_mass and inertia I +
    /// added_inertia, and the load gains added_mass (a^n - g) and added_inertia alpha^n, so that
    /// the lagged coupling of a body lighter than the water it moves stays stable.
    Real added_mass = 0;
    Mat<3> added_inertia = Mat<3>::Zero();
    /// s: since when a free body with supports has touched none of them (< 0: it touches one);
    /// the start of the first such interval that lasted left_supports_duration, or NaN.
    Real supports_lost_since = -1;
    Real left_supports_at = std::numeric_limits<Real>::quiet_NaN();
    /// The pose: a set-up point p is now at rotation (p - rotation_centre) + rotation_centre +
    /// displacement. The wall particles, markers, surface elements and exact shape follow it.
    Vec<Dim> displacement = Vec<Dim>::Zero();    ///< m, of the reference point
    Mat<Dim> rotation = Mat<Dim>::Identity();    ///< since set-up (identity unless rotating)
    Vec<Dim> rotation_centre = Vec<Dim>::Zero(); ///< m, set-up position of the reference point
    bool rotating = false; ///< the body may rotate (free bodies); false: rotation stays identity
    Vec<Dim> previous_displacement = Vec<Dim>::Zero(); ///< m, at the step's start
    Mat<Dim> previous_rotation = Mat<Dim>::Identity(); ///< at the step's start
    /// A free body's guard load of the last step (the guard runs after the body's update):
    /// force, N, and moment about the centre of mass, N m.
    Vec<Dim> lagged_guard_force = Vec<Dim>::Zero();
    Vec<3> lagged_guard_moment = Vec<3>::Zero();

    bool moves() const { return motion.has_value() || free_index >= 0; }
    /// Where the set-up point p is now (translation only: p + displacement, to the bit).
    Vec<Dim> to_world(const Vec<Dim>& p) const
    {
        return rotating
                   ? Vec<Dim>(rotation * (p - rotation_centre) + rotation_centre + displacement)
                   : Vec<Dim>(p + displacement);
    }
    /// The set-up point that is now at x (the inverse of to_world).
    Vec<Dim> to_setup(const Vec<Dim>& x) const
    {
        return rotating ? Vec<Dim>(rotation.transpose() * (x - rotation_centre - displacement) +
                                   rotation_centre)
                        : Vec<Dim>(x - displacement);
    }
    /// The same at the step's start (the pose before move_bodies).
    Vec<Dim> to_setup_previous(const Vec<Dim>& x) const
    {
        return rotating ? Vec<Dim>(previous_rotation.transpose() *
                                       (x - rotation_centre - previous_displacement) +
                                   rotation_centre)
                        : Vec<Dim>(x - previous_displacement);
    }
    /// A set-up direction (a normal) now.
    Vec<Dim> rotate(const Vec<Dim>& n) const { return rotating ? Vec<Dim>(rotation * n) : n; }
    /// m/s, the rigid velocity at the point x now: v + omega x r (r from the reference point).
    Vec<Dim> velocity_at(const Vec<Dim>& x) const;
    /// m/s^2 at x: a + alpha x r + omega x (omega x r).
    Vec<Dim> acceleration_at(const Vec<Dim>& x) const;
    /// The surface elements at the set-up position (moving bodies: surface = these + displacement).
    std::vector<geometry::SurfaceElement<Dim>> setup_surface;
    /// Wetted-surface elements for the pressure force (measure_force bodies only), normals
    /// pointing into the fluid: F_p = -sum p(x_e) n_e A_e (docs/theory.md, "Body forces").
    std::vector<geometry::SurfaceElement<Dim>> surface;
    /// An obstacle's exact shape (fluid outside it), for the wall guard at its convex corners
    /// and edges; null for containers and where no shape is known (the guard then uses the wall
    /// particles' planes). Not owned: the set-up's shape, alive for the whole run.
    const geometry::Shape<Dim>* obstacle_shape = nullptr;
};

/// s, how long a free body must touch none of its supports to have left them (a bounce or a
/// rocking lift-off is shorter).
inline constexpr Real left_supports_duration = 0.1;

/// Fluid load on a body at one step, in four parts (docs/theory.md, "Fluid force on a body").
/// In 2D per metre of width (N/m, N m/m). Moments about the y axis through moment_point,
/// r_z F_x - r_x F_z.
template <int Dim> struct BodyLoad
{
    Vec<Dim> pressure_force = Vec<Dim>::Zero(); ///< N, by [measure] force_method
    Vec<Dim> viscous_force = Vec<Dim>::Zero();  ///< N, minus the wall viscous terms on the fluid
    /// N, the fluid-wall collision impulses over dt (IsphScheme::collide_particles)
    Vec<Dim> collision_force = Vec<Dim>::Zero();
    /// N, the momentum the wall guard removes from fluid particles over dt (move_particles)
    Vec<Dim> guard_force = Vec<Dim>::Zero();
    Real pressure_moment_y = 0;  ///< N m
    Real viscous_moment_y = 0;   ///< N m
    Real collision_moment_y = 0; ///< N m
    Real guard_moment_y = 0;     ///< N m
    /// N m, the whole moment r x F of all four parts about moment_point (3D: every component;
    /// 2D: y only, the sum of the four moment_y).
    Vec<3> moment = Vec<3>::Zero();

    Vec<Dim> force() const
    {
        return pressure_force + viscous_force + collision_force + guard_force;
    }
    Real moment_y() const
    {
        return pressure_moment_y + viscous_moment_y + collision_moment_y + guard_moment_y;
    }
};

/// omega x r for a world angular velocity (2D vectors are [x, z]: only omega_y acts).
template <int Dim> inline Vec<Dim> cross_angular(const Vec<3>& omega, const Vec<Dim>& r)
{
    if constexpr (Dim == 3)
        return omega.cross(r);
    else
        return Vec<2>(omega[1] * r[1], -omega[1] * r[0]);
}

/// r x F as a 3D vector (2D: (0, r_z F_x - r_x F_z, 0)).
template <int Dim> inline Vec<3> moment_about(const Vec<Dim>& r, const Vec<Dim>& f)
{
    if constexpr (Dim == 3)
        return r.cross(f);
    else
        return Vec<3>(0, r[1] * f[0] - r[0] * f[1], 0);
}

template <int Dim> Vec<Dim> WallBody<Dim>::velocity_at(const Vec<Dim>& x) const
{
    if (!rotating)
        return velocity;
    return velocity + cross_angular<Dim>(angular_velocity, x - rotation_centre - displacement);
}

template <int Dim> Vec<Dim> WallBody<Dim>::acceleration_at(const Vec<Dim>& x) const
{
    if (!rotating)
        return acceleration;
    const Vec<Dim> r = x - rotation_centre - displacement;
    return acceleration + cross_angular<Dim>(angular_acceleration, r) +
           cross_angular<Dim>(angular_velocity, cross_angular<Dim>(angular_velocity, r));
}

/// y component of r x F (2D vectors are [x, z]): r_z F_x - r_x F_z.
template <int Dim> inline Real moment_about_y(const Vec<Dim>& r, const Vec<Dim>& f)
{
    return r[Dim - 1] * f[0] - r[0] * f[Dim - 1];
}

} // namespace isph::bodies
