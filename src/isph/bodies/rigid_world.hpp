// bodies: the free rigid bodies' dynamics, supports and contact, on the Bullet physics engine
// (docs/bodies.md, "Supports and contact"). The fluid's load is applied as an external force and
// moment over each fluid step; Bullet integrates gravity, the load and the contacts in sub-steps.
// SI units throughout; vectors are 3D world coordinates (x along the flume, y across, z up). A 2D
// run's bodies are slabs 1 m wide (y in [-0.5, 0.5]) constrained to the x-z plane and to rotation
// about y, so that their mass (kg per metre of width) and the fluid's load (N per metre) keep the
// solver's per-metre units.
#pragma once

#include "isph/core/types.hpp"

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

namespace isph::bodies
{

using Vec3 = Vec<3>;
using Mat3 = Mat<3>;
using Quaternion = Eigen::Quaternion<Real>;

/// A free body's pose and velocity: what a checkpoint holds and a restart restores. advance()
/// depends only on this state, the load and the supports' state (no contact cache is carried
/// from one advance to the next), so a restart is bit-identical.
struct RigidState
{
    Vec3 centre_of_mass = Vec3::Zero();              ///< m, world
    Quaternion orientation = Quaternion::Identity(); ///< body to world since set-up
    Vec3 velocity = Vec3::Zero();                    ///< m/s of the centre of mass
    Vec3 angular_velocity = Vec3::Zero();            ///< rad/s, world axes
};

/// A free body as set up (world coordinates at t = 0, orientation identity).
struct RigidBodySpec
{
    std::string name;
    Real mass = 0;                      ///< kg (2D: kg per metre of width), > 0
    Vec3 centre_of_mass = Vec3::Zero(); ///< m
    Mat3 inertia = Mat3::Zero();        ///< kg m^2 about the centre of mass, world axes
    std::vector<Vec3> hull;             ///< m, points whose convex hull is the collision shape
    Real friction = 0.5;                ///< Coulomb coefficient against supports and bed
};

/// A bearing (a support) or a stopper (a shear key): a fixed box the body can rest on, slide on,
/// lift off or push against. Its friction is the body's coefficient against it.
struct SupportSpec
{
    std::string name;
    Vec3 centre = Vec3::Zero();      ///< m
    Vec3 half_extent = Vec3::Zero(); ///< m, > 0 (2D: y half extent is ignored, set to 0.5)
    Real friction = 0.5;             ///< Coulomb coefficient mu between body and this support
    /// N (2D: N per metre); > 0: the support breaks (is removed) when the normal force the body
    /// puts on it exceeds this; 0: never breaks.
    Real capacity = 0;
};

/// One support's state after an advance.
struct SupportContact
{
    bool touching = false;                ///< the body touches it at the advance's end
    bool broken = false;                  ///< removed after its capacity was exceeded
    Vec3 normal_force = Vec3::Zero();     ///< N on the body, mean over the advance
    Vec3 tangential_force = Vec3::Zero(); ///< N on the body (friction), mean over the advance
};

/// The free bodies, their supports and the bed, in one Bullet world (exact LCP solver).
class RigidWorld
{
public:
    /// planar: 2D run (x-z motion, rotation about y only). gravity: m/s^2, world.
    RigidWorld(bool planar, const Vec3& gravity);
    ~RigidWorld();
    RigidWorld(const RigidWorld&) = delete;
    RigidWorld& operator=(const RigidWorld&) = delete;

    /// Adds a free body; returns its index (0, 1, ... in order of adding).
    int add_body(const RigidBodySpec& spec);
    /// Adds a support or stopper against body `body`; returns its index within that body's.
    int add_support(int body, const SupportSpec& spec);
    /// A fixed horizontal bed at height z (m) that no body passes through, with the body's own
    /// friction coefficient.
    void add_bed(Real z);
    /// A fixed, frictionless box (m; a container's side or end wall) no body passes through
    /// (2D: its y half extent is at least 0.5).
    void add_wall(const Vec3& centre, const Vec3& half_extent);

    /// The fluid's load on body `body` over the next advance: force (N) and moment (N m) about
    /// its centre of mass, world axes (2D: per metre; only x, z of the force and y of the
    /// moment are used).
    void set_load(int body, const Vec3& force, const Vec3& moment);
    /// Advances every body by dt (s) in `substeps` equal sub-steps under gravity, its load and
    /// the contacts. Supports whose capacity is exceeded break.
    void advance(Real dt, int substeps);

    RigidState state(int body) const;
    void set_state(int body, const RigidState& state); ///< a restart
    const std::vector<SupportContact>& supports(int body) const;
    /// Restores which supports are broken (a restart).
    void set_broken(int body, const std::vector<bool>& broken);
    int body_count() const;
    /// How many contact solves fell back from the exact LCP (Dantzig) to Bullet's iterative
    /// solver since construction (0 in a healthy run).
    int solver_fallbacks() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace isph::bodies
