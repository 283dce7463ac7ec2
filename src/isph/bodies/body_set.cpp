#include "isph/bodies/body_set.hpp"

#include <stdexcept>

namespace isph::bodies
{

template <int Dim>
BodySet<Dim>::BodySet(std::vector<WallBody<Dim>> walls, std::unique_ptr<RigidWorld> world,
                      int rigid_substeps)
    : walls_(std::move(walls)), rigid_world_(std::move(world)), rigid_substeps_(rigid_substeps)
{
}

template <int Dim> void BodySet<Dim>::save(State& to) const
{
    to.walls = walls_;
    const int n = rigid_world_ ? rigid_world_->body_count() : 0;
    to.rigid.resize(static_cast<std::size_t>(n));
    to.broken.resize(static_cast<std::size_t>(n));
    for (int b = 0; b < n; ++b)
    {
        const auto k = static_cast<std::size_t>(b);
        to.rigid[k] = rigid_world_->state(b);
        const auto& supports = rigid_world_->supports(b);
        to.broken[k].resize(supports.size());
        for (std::size_t s = 0; s < supports.size(); ++s)
            to.broken[k][s] = supports[s].broken;
    }
}

template <int Dim> void BodySet<Dim>::restore(const State& from)
{
    const auto free = static_cast<std::size_t>(rigid_world_ ? rigid_world_->body_count() : 0);
    if (from.walls.size() != walls_.size() || from.rigid.size() != free)
        throw std::invalid_argument("BodySet::restore: a state of other bodies");
    walls_ = from.walls;
    for (std::size_t b = 0; b < free; ++b)
    {
        rigid_world_->set_state(static_cast<int>(b), from.rigid[b]);
        rigid_world_->set_broken(static_cast<int>(b), from.broken[b]);
    }
}

template class BodySet<2>;
template class BodySet<3>;

} // namespace isph::bodies
