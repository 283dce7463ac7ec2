// bodies: RigidWorld on Bullet (double precision, exact MLCP contact solver). A fresh Bullet world
// is built for every advance() from the bodies' states, so that no contact cache, broadphase tree
// or solver state survives from one advance to the next: a restart (set_state, set_broken on a
// fresh RigidWorld) then reproduces the original run bit for bit.
#include "isph/bodies/rigid_world.hpp"

#include <BulletDynamics/MLCPSolvers/btDantzigSolver.h>
#include <BulletDynamics/MLCPSolvers/btMLCPSolver.h>
#include <BulletDynamics/MLCPSolvers/btSolveProjectedGaussSeidel.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <stdexcept>
#include <string>

namespace isph::bodies
{
namespace
{

/// Collision margin of every shape (m). Bullet's default (0.04 m) is most of a lab-scale body.
/// The boxes keep their outer extents (btBoxShape subtracts the margin inside); the hulls' contact
/// points come from their polyhedra (SAT and face clipping, which ignore the margin), and where
/// GJK is used the hull grows by this much, well inside the 1e-4 m the contacts are meant to be
/// exact to.
constexpr Real margin = 1e-5;
/// A support is touching when a contact point is no farther from it than this (m).
constexpr Real touch_tolerance = 1e-4;

enum class Kind
{
    free_body,
    support,
    bed,
};

/// What a Bullet collision object is (its user pointer): the friction combination reads it.
struct Tag
{
    Kind kind = Kind::free_body;
    int body = -1; ///< the free body (its own index, or the support's owner)
    Real friction = 0;
};

btVector3 bt(const Vec3& v)
{
    return {v.x(), v.y(), v.z()};
}

Vec3 eig(const btVector3& v)
{
    return {v.x(), v.y(), v.z()};
}

const Tag& tag_of(const btCollisionObject* o)
{
    return *static_cast<const Tag*>(o->getUserPointer());
}

/// The Coulomb coefficient of a contact pair, exactly as stated (Bullet would multiply the two
/// objects' coefficients): against a support, the support's; against the bed, the body's own;
/// between two free bodies, the smaller of theirs.
Real pair_friction(const Tag& a, const Tag& b)
{
    if (a.kind == Kind::support)
        return a.friction;
    if (b.kind == Kind::support)
        return b.friction;
    if (a.kind == Kind::bed)
        return b.friction;
    if (b.kind == Kind::bed)
        return a.friction;
    return std::min(a.friction, b.friction);
}

/// btDiscreteDynamicsWorld that sets every contact point's friction (and, in a planar run, its
/// friction direction) right before each solve, after the collision detection has made the points.
class ContactWorld : public btDiscreteDynamicsWorld
{
public:
    ContactWorld(btDispatcher* d, btBroadphaseInterface* b, btConstraintSolver* s,
                 btCollisionConfiguration* c, bool planar)
        : btDiscreteDynamicsWorld(d, b, s, c), planar_(planar)
    {
    }

    void solveConstraints(btContactSolverInfo& info) override
    {
        btDispatcher* d = getDispatcher();
        for (int m = 0; m < d->getNumManifolds(); ++m)
        {
            btPersistentManifold* manifold = d->getManifoldByIndexInternal(m);
            const Real mu =
                pair_friction(tag_of(manifold->getBody0()), tag_of(manifold->getBody1()));
            for (int k = 0; k < manifold->getNumContacts(); ++k)
            {
                btManifoldPoint& p = manifold->getContactPoint(k);
                p.m_combinedFriction = mu;
                p.m_combinedRestitution = 0;
                if (planar_)
                {
                    // One friction row along the in-plane tangent (with friction-direction caching
                    // the solver takes it as given): Bullet's own choice for a z normal is along
                    // y, a direction the slab cannot move in, and a second row along y would be
                    // a zero row of the LCP matrix.
                    const btVector3& n = p.m_normalWorldOnB;
                    btVector3 t(n.z(), 0, -n.x());
                    const Real len = t.length();
                    if (len > 0)
                        t /= len;
                    else
                        t = btVector3(1, 0, 0);
                    p.m_lateralFrictionDir1 = t;
                    p.m_lateralFrictionDir2 = btVector3(0, 1, 0);
                    p.m_contactPointFlags |= BT_CONTACT_FLAG_LATERAL_FRICTION_INITIALIZED;
                }
            }
        }
        btDiscreteDynamicsWorld::solveConstraints(info);
    }

private:
    bool planar_;
};

/// btMLCPSolver whose velocity LCP (the contact and friction impulses) is Dantzig's, exact, and
/// whose position-correction LCP (split impulse) is projected Gauss-Seidel: Dantzig fails on
/// that second, nearly all-zero problem for a 3D box lying on a face (its pivoting stalls on the
/// redundant contacts), and the correction moves positions only, so needs no exactness.
class ContactSolver : public btMLCPSolver
{
public:
    ContactSolver() : btMLCPSolver(&dantzig_) {}

protected:
    bool solveMLCP(const btContactSolverInfo& info) override
    {
        if (m_A.rows() == 0)
            return true;
        if (info.m_splitImpulse)
        {
            const btAlignedObjectArray<int> dependencies = m_limitDependencies;
            if (!pgs_.solveMLCP(m_A, m_bSplit, m_xSplit, m_lo, m_hi, dependencies,
                                info.m_numIterations))
                return false;
        }
        return dantzig_.solveMLCP(m_A, m_b, m_x, m_lo, m_hi, m_limitDependencies,
                                  info.m_numIterations);
    }

private:
    btDantzigSolver dantzig_;
    btSolveProjectedGaussSeidel pgs_;
};

} // namespace

struct RigidWorld::Impl
{
    struct Support
    {
        SupportSpec spec;
        Tag tag;
        std::unique_ptr<btBoxShape> shape;
        std::unique_ptr<btRigidBody> rb;
    };

    struct Body
    {
        RigidBodySpec spec;
        /// The principal axes at set-up: Bullet's body frame (diagonal inertia) to world.
        Quaternion principal = Quaternion::Identity();
        Tag tag;
        std::unique_ptr<btConvexHullShape> shape;
        std::unique_ptr<btRigidBody> rb;
        RigidState state;
        Vec3 force = Vec3::Zero();
        Vec3 moment = Vec3::Zero();
        std::vector<std::unique_ptr<Support>> supports;
        std::vector<SupportContact> contacts;
    };

    bool planar;
    Vec3 gravity;
    std::unique_ptr<btDefaultCollisionConfiguration> config;
    std::vector<std::unique_ptr<Body>> bodies;
    Tag bed_tag;
    std::unique_ptr<btBoxShape> bed_shape;
    std::unique_ptr<btRigidBody> bed;
    /// Fixed boxes of the container (add_wall): solid like the bed, frictionless (a support
    /// of no body, friction 0: a flume's smooth side walls, and with friction on the wall as
    /// well as the bed Dantzig's pivoting fails on a block pushed into a corner).
    Tag wall_tag{Kind::support, -1, 0.0};
    std::vector<std::unique_ptr<btBoxShape>> wall_shapes;
    std::vector<std::unique_ptr<btRigidBody>> walls;
    int fallbacks = 0;

    Impl(bool planar_, const Vec3& g) : planar(planar_), gravity(g)
    {
        btDefaultCollisionConstructionInfo info;
        info.m_defaultMaxPersistentManifoldPoolSize = 64; // a few bodies: small pools
        info.m_defaultMaxCollisionAlgorithmPoolSize = 64;
        config = std::make_unique<btDefaultCollisionConfiguration>(info);
        bed_tag.kind = Kind::bed;
    }

    Body& body_at(int i) const
    {
        if (i < 0 || i >= static_cast<int>(bodies.size()))
            throw std::out_of_range("RigidWorld: no body " + std::to_string(i));
        return *bodies[static_cast<std::size_t>(i)];
    }

    /// Puts the Bullet body where b.state says. The basis is made from the state's quaternion
    /// here and nowhere else, so that a body after an advance and a body restored from that
    /// advance's state() hold the same bits.
    static void apply_state(Body& b)
    {
        const Quaternion q = b.state.orientation * b.principal;
        const btTransform t(btQuaternion(q.x(), q.y(), q.z(), q.w()), bt(b.state.centre_of_mass));
        b.rb->setCenterOfMassTransform(t);
        b.rb->setLinearVelocity(bt(b.state.velocity));
        b.rb->setAngularVelocity(bt(b.state.angular_velocity));
        b.rb->setInterpolationLinearVelocity(bt(b.state.velocity));
        b.rb->setInterpolationAngularVelocity(bt(b.state.angular_velocity));
        b.rb->clearForces();
    }

    /// Reads the Bullet body into b.state, then snaps the body to that state (apply_state).
    static void read_state(Body& b)
    {
        const btTransform& t = b.rb->getCenterOfMassTransform();
        const btQuaternion r = t.getRotation();
        b.state.centre_of_mass = eig(t.getOrigin());
        b.state.orientation = Quaternion(r.w(), r.x(), r.y(), r.z()) * b.principal.conjugate();
        b.state.velocity = eig(b.rb->getLinearVelocity());
        b.state.angular_velocity = eig(b.rb->getAngularVelocity());
        apply_state(b);
    }
};

RigidWorld::RigidWorld(bool planar, const Vec3& gravity)
    : impl_(std::make_unique<Impl>(planar, gravity))
{
}

RigidWorld::~RigidWorld() = default;

int RigidWorld::add_body(const RigidBodySpec& spec)
{
    if (!(spec.mass > 0))
        throw std::invalid_argument("RigidWorld: body " + spec.name + " needs a mass > 0");
    if (spec.hull.size() < 4)
        throw std::invalid_argument("RigidWorld: body " + spec.name + " needs >= 4 hull points");
    auto b = std::make_unique<Impl::Body>();
    b->spec = spec;

    // Principal axes: Bullet wants a diagonal inertia in the body frame. A diagonal tensor keeps
    // the world axes (no reordering of the eigenvalues).
    const Mat3& inertia = spec.inertia;
    Mat3 axes = Mat3::Identity();
    Vec3 moments = inertia.diagonal();
    if (!inertia.isDiagonal(0))
    {
        Eigen::SelfAdjointEigenSolver<Mat3> es(0.5 * (inertia + inertia.transpose()));
        axes = es.eigenvectors();
        moments = es.eigenvalues();
        if (axes.determinant() < 0)
            axes.col(2) = -axes.col(2);
    }
    if (!(moments.minCoeff() > 0))
        throw std::invalid_argument("RigidWorld: body " + spec.name +
                                    " needs a positive definite inertia");
    b->principal = Quaternion(axes).normalized();

    // The hull in the principal frame about the centre of mass.
    b->shape = std::make_unique<btConvexHullShape>();
    const Mat3 to_body = b->principal.toRotationMatrix().transpose();
    for (const Vec3& p : spec.hull)
        b->shape->addPoint(bt(to_body * (p - spec.centre_of_mass)), false);
    b->shape->recalcLocalAabb();
    b->shape->setMargin(margin);
    b->shape->optimizeConvexHull();
    // Polyhedral features: SAT and face clipping give the whole contact patch (up to four points
    // of a face on a face) in one step, not one GJK point per step.
    b->shape->initializePolyhedralFeatures();

    btRigidBody::btRigidBodyConstructionInfo info(spec.mass, nullptr, b->shape.get(), bt(moments));
    info.m_friction = spec.friction;
    info.m_restitution = 0;
    info.m_linearDamping = 0;
    info.m_angularDamping = 0;
    b->rb = std::make_unique<btRigidBody>(info);
    b->rb->setActivationState(DISABLE_DEACTIVATION); // no sleeping: a resting body stays live
    b->rb->setFlags(BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_BODY);
    if (impl_->planar)
    {
        // Rotation about y alone, a principal axis: no gyroscopic term (Bullet's would only add
        // rounding to omega_y, outside the angular factor).
        b->rb->setFlags(0);
        b->rb->setLinearFactor(btVector3(1, 0, 1));
        b->rb->setAngularFactor(btVector3(0, 1, 0));
    }
    b->tag.kind = Kind::free_body;
    b->tag.body = static_cast<int>(impl_->bodies.size());
    b->tag.friction = spec.friction;
    b->rb->setUserPointer(&b->tag);

    b->state.centre_of_mass = spec.centre_of_mass;
    Impl::apply_state(*b);
    impl_->bodies.push_back(std::move(b));
    return static_cast<int>(impl_->bodies.size()) - 1;
}

int RigidWorld::add_support(int body, const SupportSpec& spec)
{
    Impl::Body& b = impl_->body_at(body);
    Vec3 half = spec.half_extent;
    if (impl_->planar)
        half.y() = std::max(half.y(), Real(0.5));
    if (!(half.minCoeff() > 0))
        throw std::invalid_argument("RigidWorld: support " + spec.name + " needs half extents > 0");
    auto s = std::make_unique<Impl::Support>();
    s->spec = spec;
    s->shape = std::make_unique<btBoxShape>(bt(half));
    s->shape->setMargin(margin); // keeps the outer extents
    s->shape->initializePolyhedralFeatures();
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, s->shape.get());
    info.m_startWorldTransform.setIdentity();
    info.m_startWorldTransform.setOrigin(bt(spec.centre));
    info.m_friction = spec.friction;
    info.m_restitution = 0;
    s->rb = std::make_unique<btRigidBody>(info);
    s->tag.kind = Kind::support;
    s->tag.body = body;
    s->tag.friction = spec.friction;
    s->rb->setUserPointer(&s->tag);
    b.supports.push_back(std::move(s));
    b.contacts.emplace_back();
    return static_cast<int>(b.supports.size()) - 1;
}

void RigidWorld::add_bed(Real z)
{
    // A thick box whose top is the bed (a box, not a btStaticPlaneShape, so that SAT and face
    // clipping give whole contact patches as on the supports).
    const Vec3 half(100, 100, 1);
    impl_->bed_shape = std::make_unique<btBoxShape>(bt(half));
    impl_->bed_shape->setMargin(margin);
    impl_->bed_shape->initializePolyhedralFeatures();
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, impl_->bed_shape.get());
    info.m_startWorldTransform.setIdentity();
    info.m_startWorldTransform.setOrigin(btVector3(0, 0, z - half.z()));
    info.m_restitution = 0;
    impl_->bed = std::make_unique<btRigidBody>(info);
    impl_->bed->setUserPointer(&impl_->bed_tag);
}

void RigidWorld::add_wall(const Vec3& centre, const Vec3& half_extent)
{
    if (!(half_extent.minCoeff() > 0))
        throw std::invalid_argument("RigidWorld::add_wall: needs a positive half extent");
    Vec3 half = half_extent;
    if (impl_->planar)
        half.y() = std::max<Real>(half.y(), 0.5); // the slabs' whole width
    auto shape = std::make_unique<btBoxShape>(bt(half));
    shape->setMargin(margin);
    shape->initializePolyhedralFeatures();
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, shape.get());
    info.m_startWorldTransform.setIdentity();
    info.m_startWorldTransform.setOrigin(bt(centre));
    info.m_restitution = 0;
    auto rb = std::make_unique<btRigidBody>(info);
    rb->setUserPointer(&impl_->wall_tag);
    impl_->wall_shapes.push_back(std::move(shape));
    impl_->walls.push_back(std::move(rb));
}

void RigidWorld::set_load(int body, const Vec3& force, const Vec3& moment)
{
    Impl::Body& b = impl_->body_at(body);
    b.force = force;
    b.moment = moment;
}

void RigidWorld::advance(Real dt, int substeps)
{
    if (!(dt > 0) || substeps < 1)
        throw std::invalid_argument("RigidWorld::advance: needs dt > 0 and substeps >= 1");
    Impl& im = *impl_;
    const Real h = dt / substeps;

    // A fresh world: nothing of the previous advance (manifolds, pair cache, broadphase tree,
    // solver) is carried over. Only the pools of the collision configuration are kept.
    btCollisionDispatcher dispatcher(im.config.get());
    btDbvtBroadphase broadphase;
    // Dantzig: the exact LCP solver for box-bounded friction (Coulomb's bound mu times the
    // normal impulse, ODE's formulation). Bullet's Lemke solver takes fixed bounds only (it
    // ignores the friction-to-normal dependency), so cannot do Coulomb friction.
    ContactSolver solver;
    ContactWorld world(&dispatcher, &broadphase, &solver, im.config.get(), im.planar);
    world.setGravity(bt(im.gravity));
    world.getDispatchInfo().m_enableSatConvex = true;
    btContactSolverInfo& si = world.getSolverInfo();
    si.m_minimumSolverBatchSize = 1; // one LCP per island, as the MLCP solver wants
    si.m_numIterations = 100;        // only for the Gauss-Seidel fallback
    // A regularization of 1e-8 of the heaviest body's inverse mass on the LCP matrix's diagonal
    // (it adds m_globalCfm / h): a box's four corner contacts on a face are redundant (a
    // singular matrix, on which Dantzig's pivoting fails); the contacts yield by 1e-8 of the
    // sub-step's velocity change, a creep of ~1e-12 m/s.
    Real heaviest = 0;
    for (const auto& b : im.bodies)
        heaviest = std::max(heaviest, b->spec.mass);
    si.m_globalCfm = heaviest > 0 ? 1e-8 * h / heaviest : 0;
    // Penetration is removed by position correction only (split impulse, for any penetration):
    // folding it into the velocity (Baumgarte) would throw a body off after an impact.
    si.m_splitImpulse = true;
    si.m_splitImpulsePenetrationThreshold = 0;
    // Planar: one friction row along the in-plane tangent that ContactWorld sets. 3D: two rows,
    // the first along the slip (Bullet's velocity-dependent direction): a sliding contact gets
    // Coulomb's friction exactly, a sticking one a box of half-width mu N (at least the cone).
    si.m_solverMode =
        SOLVER_USE_WARMSTARTING |
        (im.planar ? SOLVER_ENABLE_FRICTION_DIRECTION_CACHING : SOLVER_USE_2_FRICTION_DIRECTIONS);

    for (auto& b : im.bodies)
    {
        b->rb->clearForces();
        world.addRigidBody(b->rb.get());
    }
    for (auto& b : im.bodies)
    {
        for (std::size_t k = 0; k < b->supports.size(); ++k)
        {
            b->contacts[k] =
                SupportContact{false, b->contacts[k].broken, Vec3::Zero(), Vec3::Zero()};
            if (!b->contacts[k].broken)
                world.addRigidBody(b->supports[k]->rb.get());
        }
    }
    if (im.bed)
        world.addRigidBody(im.bed.get());
    for (auto& w : im.walls)
        world.addRigidBody(w.get());

    // Impulses on the body (N s) from each support over the advance and over one sub-step.
    struct Sum
    {
        Vec3 normal = Vec3::Zero();
        Vec3 tangential = Vec3::Zero();
        Vec3 step_normal = Vec3::Zero();
    };
    std::vector<std::vector<Sum>> sums(im.bodies.size());
    for (std::size_t i = 0; i < im.bodies.size(); ++i)
        sums[i].resize(im.bodies[i]->supports.size());

    // The support k of body i that a manifold joins to body i, or -1.
    auto support_of = [&](const btPersistentManifold* m, int& i, bool& body_is_0) -> int
    {
        const Tag& t0 = tag_of(m->getBody0());
        const Tag& t1 = tag_of(m->getBody1());
        const Tag* free = nullptr;
        const btCollisionObject* other = nullptr;
        if (t0.kind == Kind::free_body && t1.kind == Kind::support && t1.body == t0.body)
        {
            free = &t0;
            other = m->getBody1();
            body_is_0 = true;
        }
        else if (t1.kind == Kind::free_body && t0.kind == Kind::support && t0.body == t1.body)
        {
            free = &t1;
            other = m->getBody0();
            body_is_0 = false;
        }
        if (!free)
            return -1;
        i = free->body;
        const auto& sup = im.bodies[static_cast<std::size_t>(i)]->supports;
        for (std::size_t k = 0; k < sup.size(); ++k)
            if (sup[k]->rb.get() == other)
                return static_cast<int>(k);
        return -1;
    };

    for (int step = 0; step < substeps; ++step)
    {
        // The load as a velocity kick at the start of each sub-step, h F / m and h I^-1 M (the
        // linear and angular factors drop its out-of-plane parts in 2D), as Bullet's own
        // integration of an applied force would give it. Not applyTorque: Bullet keeps an
        // applied torque's velocity out of the friction rows' relative velocity
        // (setupFrictionConstraint), so a body resting under a moment would slide at
        // h M r / I however large the friction.
        for (auto& b : im.bodies)
        {
            btRigidBody& rb = *b->rb;
            rb.setLinearVelocity(rb.getLinearVelocity() +
                                 bt(b->force) * rb.getLinearFactor() * (rb.getInvMass() * h));
            rb.setAngularVelocity(rb.getAngularVelocity() +
                                  rb.getInvInertiaTensorWorld() *
                                      (bt(b->moment) * rb.getAngularFactor()) * h);
        }
        // One fixed step of h: no internal sub-stepping, no interpolation.
        world.stepSimulation(h, 0, h);

        for (auto& per_body : sums)
            for (Sum& s : per_body)
                s.step_normal.setZero();
        for (int m = 0; m < dispatcher.getNumManifolds(); ++m)
        {
            const btPersistentManifold* manifold = dispatcher.getManifoldByIndexInternal(m);
            int i = -1;
            bool body_is_0 = true;
            const int k = support_of(manifold, i, body_is_0);
            if (k < 0)
                continue;
            // The impulses act on body 0 along the normal on body 1 and the friction
            // directions; body 1 gets the opposite.
            const Real sign = body_is_0 ? 1 : -1;
            Sum& s = sums[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)];
            for (int c = 0; c < manifold->getNumContacts(); ++c)
            {
                const btManifoldPoint& p = manifold->getContactPoint(c);
                const Vec3 n = sign * p.m_appliedImpulse * eig(p.m_normalWorldOnB);
                Vec3 t = sign * p.m_appliedImpulseLateral1 * eig(p.m_lateralFrictionDir1);
                if (!im.planar)
                    t += sign * p.m_appliedImpulseLateral2 * eig(p.m_lateralFrictionDir2);
                s.normal += n;
                s.step_normal += n;
                s.tangential += t;
            }
        }
        // A support whose capacity the sub-step's mean normal force exceeds breaks.
        for (std::size_t i = 0; i < im.bodies.size(); ++i)
        {
            Impl::Body& b = *im.bodies[i];
            for (std::size_t k = 0; k < b.supports.size(); ++k)
            {
                const Real capacity = b.supports[k]->spec.capacity;
                if (!b.contacts[k].broken && capacity > 0 &&
                    sums[i][k].step_normal.norm() / h > capacity)
                {
                    world.removeRigidBody(b.supports[k]->rb.get());
                    b.contacts[k].broken = true;
                }
            }
        }
    }

    // Contact state at the end: the collision detection at the final poses.
    world.performDiscreteCollisionDetection();
    for (int m = 0; m < dispatcher.getNumManifolds(); ++m)
    {
        const btPersistentManifold* manifold = dispatcher.getManifoldByIndexInternal(m);
        int i = -1;
        bool body_is_0 = true;
        const int k = support_of(manifold, i, body_is_0);
        if (k < 0)
            continue;
        for (int c = 0; c < manifold->getNumContacts(); ++c)
            if (manifold->getContactPoint(c).getDistance() <= touch_tolerance)
                im.bodies[static_cast<std::size_t>(i)]
                    ->contacts[static_cast<std::size_t>(k)]
                    .touching = true;
    }
    for (std::size_t i = 0; i < im.bodies.size(); ++i)
    {
        Impl::Body& b = *im.bodies[i];
        for (std::size_t k = 0; k < b.supports.size(); ++k)
        {
            b.contacts[k].normal_force = sums[i][k].normal / dt;
            b.contacts[k].tangential_force = sums[i][k].tangential / dt;
        }
    }
    im.fallbacks += solver.getNumFallbacks();

    // Take every object out before the world goes; the bodies keep only their states.
    for (int o = world.getNumCollisionObjects() - 1; o >= 0; --o)
    {
        btCollisionObject* obj = world.getCollisionObjectArray()[o];
        if (btRigidBody* rb = btRigidBody::upcast(obj))
            world.removeRigidBody(rb);
        else
            world.removeCollisionObject(obj);
    }
    for (auto& b : im.bodies)
        Impl::read_state(*b);
}

RigidState RigidWorld::state(int body) const
{
    return impl_->body_at(body).state;
}

void RigidWorld::set_state(int body, const RigidState& state)
{
    Impl::Body& b = impl_->body_at(body);
    b.state = state;
    Impl::apply_state(b);
}

const std::vector<SupportContact>& RigidWorld::supports(int body) const
{
    return impl_->body_at(body).contacts;
}

void RigidWorld::set_broken(int body, const std::vector<bool>& broken)
{
    Impl::Body& b = impl_->body_at(body);
    if (broken.size() != b.contacts.size())
        throw std::invalid_argument("RigidWorld::set_broken: one flag per support");
    for (std::size_t k = 0; k < broken.size(); ++k)
        b.contacts[k].broken = broken[k];
}

int RigidWorld::body_count() const
{
    return static_cast<int>(impl_->bodies.size());
}

int RigidWorld::solver_fallbacks() const
{
    return impl_->fallbacks;
}

} // namespace isph::bodies
