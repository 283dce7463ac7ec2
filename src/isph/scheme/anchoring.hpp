// scheme: the PPE's anchoring. Finds the groups of unknowns that touch no Dirichlet value
// (their pressure would be fixed only up to a constant) and puts their fluid on the free surface.
#pragma once

#include "isph/core/types.hpp"
#include "isph/neighbors/cell_grid.hpp"

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace isph::scheme
{

/// The graph of the PPE's unknowns. Particles 0 .. n_fluid - 1 are fluid, n_fluid .. n_fluid +
/// n_wall - 1 wall. Edges: fluid_lists (a list per fluid particle, of fluid and wall particles;
/// symmetric between fluid particles), fluid_wall_pairs (every (fluid i, wall j) entry of
/// fluid_lists) and marker_lists (a list per wall particle k, of the particles near its marker;
/// its fluid entries j join wall n_fluid + k and j).
struct AnchorGraph
{
    Index n_fluid = 0, n_wall = 0;
    const neighbors::NeighborList& fluid_lists;
    const std::vector<std::pair<Index, Index>>& fluid_wall_pairs;
    const neighbors::NeighborList& marker_lists;
};

/// A fluid particle is known (Dirichlet, p = 0) if free_surface[i] != 0, wall particle n_fluid + k
/// if wall_known[k] != 0; the others are unknowns. A group (a connected component of the unknowns
/// over the graph's edges) is anchored if one of its fluid particles lists a known particle in
/// its fluid list. Sets free_surface[i] = 1 for every fluid particle of a group that is not, and
/// returns how many. The result does not depend on the thread count.
Index free_unanchored_groups(const AnchorGraph& graph, std::span<const std::uint8_t> wall_known,
                             std::span<std::uint8_t> free_surface);

} // namespace isph::scheme
