// Anchoring of the PPE (IsphScheme::anchor_free_surface): a group of unknowns connected only to
// Neumann rows has no Dirichlet value, so its fluid is put on the free surface. The concurrent
// union-find must find exactly the groups a serial search finds, on any thread count.
#include "isph/app/setup.hpp"
#include "isph/io/case_file.hpp"
#include "isph/scheme/isph_scheme.hpp"
#include "scheme_test_support.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <deque>

using namespace isph;

namespace
{

// A closed tank 0.6 x 0.3 m, full: no fluid particle is on the free surface and every wall
// marker is wet, so no PPE unknown touches a Dirichlet value.
const char* full_tank = R"(
[case]
name = "anchor"
dimensions = 2
end_time = 0.01
[particles]
spacing = 0.01
[time]
dt = 0.001
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.6, 0.3] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [0.6, 0.3] }
side = "inside"
)";

/// Reference: breadth-first search from every Dirichlet node over the same graph (fluid pairs
/// from the fluid lists, wall-fluid pairs from the marker lists); unknown fluid never reached
/// is unanchored.
std::vector<std::uint8_t> reference_free_surface(const scheme::IsphScheme<2>& scheme,
                                                 const particles::ParticleSet<2>& ps,
                                                 const neighbors::NeighborList& marker_lists)
{
    const Index nf = ps.n_fluid, n = ps.size();
    auto us = [](Index i) { return static_cast<std::size_t>(i); };
    auto known = [&](Index j)
    { return j < nf ? ps.free_surface[us(j)] != 0 : scheme.wall_known()[us(j - nf)] != 0; };
    std::vector<std::vector<Index>> adjacent(us(n));
    const auto& fl = scheme.fluid_neighbors();
    for (Index i = 0; i < nf; ++i)
        for (Index a = fl.offsets[us(i)]; a < fl.offsets[us(i) + 1]; ++a)
            adjacent[us(i)].push_back(fl.indices[us(a)]);
    for (Index k = 0; k < ps.n_wall; ++k)
        for (Index a = marker_lists.offsets[us(k)]; a < marker_lists.offsets[us(k) + 1]; ++a)
        {
            const Index j = marker_lists.indices[us(a)];
            if (j < nf)
            {
                adjacent[us(nf + k)].push_back(j);
                adjacent[us(j)].push_back(nf + k);
            }
        }
    std::vector<std::uint8_t> reached(us(n), 0);
    std::deque<Index> queue;
    for (Index i = 0; i < n; ++i)
        if (known(i))
            for (const Index j : adjacent[us(i)])
                if (!known(j) && !reached[us(j)])
                {
                    reached[us(j)] = 1;
                    queue.push_back(j);
                }
    while (!queue.empty())
    {
        const Index i = queue.front();
        queue.pop_front();
        for (const Index j : adjacent[us(i)])
            if (!known(j) && !reached[us(j)])
            {
                reached[us(j)] = 1;
                queue.push_back(j);
            }
    }
    std::vector<std::uint8_t> expected(ps.free_surface.begin(), ps.free_surface.end());
    for (Index i = 0; i < nf; ++i)
        if (!known(i) && !reached[us(i)])
            expected[us(i)] = 1;
    return expected;
}

} // namespace

TEST(Anchor, FullClosedTankIsFreedUnlessOneParticleAnchorsItOnAnyThreadCount)
{
    // As found: one group without a Dirichlet value, so all its fluid goes on the free surface.
    // With one fluid particle in the middle put on the free surface first, the same group is
    // anchored through it and nothing else changes. Both against the serial reference, on 1, 2
    // and 3 threads (the unions of 1 800 fluid and 572 wall particles then race).
    const auto config = io::parse_case_string(full_tank, "anchor.toml");
    for (const bool seeded : {false, true})
    {
        std::vector<std::uint8_t> first;
        for (const int threads : {1, 2, 3})
        {
            omp_set_num_threads(threads);
            auto setup = app::build_setup<2>(config);
            auto p = test::basic_parameters<2>(setup, 0.01, 0.013);
            p.kernel = sph::KernelType::wendland_c2; // the scheme this test checks
            scheme::IsphScheme<2> scheme(p, setup.bodies);
            auto& ps = setup.ps;
            for (auto& m : ps.mass)
                m = scheme.particle_mass();
            scheme.update_neighbors(ps);
            scheme.compute_density(ps);
            scheme.detect_free_surface(ps);
            scheme.interpolate_markers(ps, false);
            Index known_before = 0;
            for (Index i = 0; i < ps.n_fluid; ++i)
                known_before += ps.free_surface[static_cast<std::size_t>(i)];
            for (Index k = 0; k < ps.n_wall; ++k)
                known_before += scheme.wall_known()[static_cast<std::size_t>(k)];
            ASSERT_EQ(known_before, 0) << "the tank must start without Dirichlet values";
            Index centre = 0;
            for (Index i = 1; i < ps.n_fluid; ++i)
                if ((ps.position[static_cast<std::size_t>(i)] - Vec<2>(0.3, 0.15)).norm() <
                    (ps.position[static_cast<std::size_t>(centre)] - Vec<2>(0.3, 0.15)).norm())
                    centre = i;
            if (seeded)
                ps.free_surface[static_cast<std::size_t>(centre)] = 1;
            // The marker lists are private: rebuilt here the same way, from the binned grid.
            const auto marker_lists = neighbors::build_neighbor_list<2>(
                scheme.grid(),
                std::span<const Vec<2>>(ps.marker.data(), static_cast<std::size_t>(ps.n_wall)),
                scheme.kernel().support(), -1);
            const auto expected = reference_free_surface(scheme, ps, marker_lists);
            scheme.anchor_free_surface(ps);
            const std::vector<std::uint8_t> got(ps.free_surface.begin(), ps.free_surface.end());
            EXPECT_EQ(got, expected) << threads << " threads, seeded " << seeded;
            Index free = 0;
            for (const auto f : got)
                free += f;
            EXPECT_EQ(free, seeded ? 1 : ps.n_fluid) << threads << " threads";
            if (threads == 1)
                first = got;
            else
                EXPECT_EQ(got, first) << threads << " threads";
        }
    }
    omp_set_num_threads(2);
}
