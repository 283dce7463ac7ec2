// bodies: the bodies of a run, the one owner of body state (docs/bodies.md, "Who owns what"):
// one WallBody per [[wall]] (motion, pose, kinematics, removal, surface) and the free bodies'
// rigid world (their dynamic state and supports). The set-up builds it, the scheme holds it and
// moves the bodies (IsphScheme::update_bodies), the outputs, checks and checkpoints read it.
#pragma once

#include "isph/bodies/rigid_world.hpp"
#include "isph/bodies/wall_body.hpp"

#include <memory>
#include <vector>

namespace isph::bodies
{

template <int Dim> class BodySet
{
public:
    BodySet() = default;
    /// The walls as set up, and the free ones' rigid world (null without free walls) with its
    /// sub-steps per fluid step. Implicit from the walls alone (no free body).
    BodySet(std::vector<WallBody<Dim>> walls, std::unique_ptr<RigidWorld> world = nullptr,
            int rigid_substeps = 20);

    std::size_t size() const { return walls_.size(); }
    bool empty() const { return walls_.empty(); }
    WallBody<Dim>& operator[](std::size_t b) { return walls_[b]; }
    const WallBody<Dim>& operator[](std::size_t b) const { return walls_[b]; }
    auto begin() { return walls_.begin(); }
    auto end() { return walls_.end(); }
    auto begin() const { return walls_.begin(); }
    auto end() const { return walls_.end(); }
    const WallBody<Dim>* data() const { return walls_.data(); }
    /// The wall bodies, in [[wall]] order.
    const std::vector<WallBody<Dim>>& walls() const { return walls_; }
    std::vector<WallBody<Dim>>& walls() { return walls_; }

    /// The free bodies' rigid world (bodies with free_index >= 0 are its bodies); null without.
    RigidWorld* rigid_world() { return rigid_world_.get(); }
    const RigidWorld* rigid_world() const { return rigid_world_.get(); }
    int rigid_substeps() const { return rigid_substeps_; }

    /// Everything of the bodies that a step changes: each wall body, and the rigid world's state
    /// and broken supports of each free body. What an abort rolls back to.
    struct State
    {
        std::vector<WallBody<Dim>> walls;
        std::vector<RigidState> rigid;         ///< per free body (free_index order)
        std::vector<std::vector<bool>> broken; ///< per free body, per support
    };
    /// Copies the state into `to` (its buffers keep their capacity).
    void save(State& to) const;
    /// Sets the state to a saved one (the wall particles are the caller's); throws
    /// std::invalid_argument for a state of other bodies.
    void restore(const State& from);

private:
    std::vector<WallBody<Dim>> walls_;
    std::unique_ptr<RigidWorld> rigid_world_;
    int rigid_substeps_ = 20;
};

} // namespace isph::bodies
