// bodies: a [[wall]] as a body: its boundary condition, motion and the fluid's load on it.
#pragma once

#include "isph/bodies/motion.hpp"
#include "isph/core/types.hpp"
#include "isph/geometry/shape.hpp"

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
    Vec<Dim> moment_point = Vec<Dim>::Zero(); ///< m, reference point of the moment my
    Real remove_at = -1; ///< s; >= 0: the wall is removed at this time (gate opened)
    bool removed = false;
    Vec<Dim> velocity = Vec<Dim>::Zero();     ///< m/s, rigid translation (fixed walls: 0)
    Vec<Dim> acceleration = Vec<Dim>::Zero(); ///< m/s^2, enters the Neumann pressure condition
    /// A prescribed translation (docs/bodies.md); empty: the wall is fixed.
    std::optional<PrescribedMotion<Dim>> motion;
    /// m, the body's translation from its set-up position now: its wall particles, markers,
    /// surface elements and exact shape are the set-up ones moved by it.
    Vec<Dim> displacement = Vec<Dim>::Zero();
    Vec<Dim> previous_displacement = Vec<Dim>::Zero(); ///< m, at the step's start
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

    Vec<Dim> force() const
    {
        return pressure_force + viscous_force + collision_force + guard_force;
    }
    Real moment_y() const
    {
        return pressure_moment_y + viscous_moment_y + collision_moment_y + guard_moment_y;
    }
};

/// y component of r x F (2D vectors are [x, z]): r_z F_x - r_x F_z.
template <int Dim> inline Real moment_about_y(const Vec<Dim>& r, const Vec<Dim>& f)
{
    return r[Dim - 1] * f[0] - r[0] * f[Dim - 1];
}

} // namespace isph::bodies
