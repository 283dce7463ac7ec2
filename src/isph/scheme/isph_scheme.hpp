// scheme: one time step of the stabilised ISPH (Asai, Aly, Sonoda, Sakai 2012) with the
// virtual-marker wall of the founding paper. step() reads like the paper's algorithm.
#pragma once

#include "isph/bodies/body_set.hpp"
#include "isph/bodies/rigid_world.hpp"
#include "isph/bodies/wall_body.hpp"
#include "isph/linsolve/pressure_solver.hpp"
#include "isph/linsolve/solver.hpp"
#include "isph/neighbors/cell_grid.hpp"
#include "isph/particles/particle_set.hpp"
#include "isph/sph/kernels.hpp"

#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace isph::scheme
{

/// Standard gravity along -z (the last axis: z in 3D, the vertical of the x-z plane in 2D).
template <int Dim> Vec<Dim> standard_gravity()
{
    Vec<Dim> g = Vec<Dim>::Zero();
    g[Dim - 1] = -9.81;
    return g;
}

/// Physical and numerical parameters of the scheme (SI). Each default is the one a case file
/// gets for the key it is read from (app/simulation.cpp, parameters_of; docs/case-format.md).
template <int Dim> struct SchemeParameters
{
    Real rho_0 = 1000;                          ///< kg/m^3
    Real nu = 1e-6;                             ///< m^2/s, laminar kinematic viscosity
    Real smagorinsky_constant = 0;              ///< C_s; 0 = no eddy viscosity
    Vec<Dim> gravity = standard_gravity<Dim>(); ///< m/s^2
    Real dp = 0.01;                             ///< m
    Real h = (Dim == 3 ? 1.3 : 1.2) * 0.01;     ///< m; h / dp 1.2 in 2D, 1.3 in 3D
    sph::KernelType kernel = sph::KernelType::cubic_spline;
    Real alpha_relax = 0.05;          ///< Asai 2012 relaxation coefficient
    Real relaxation_reference_dt = 0; ///< s; the fixed dt or max_dt (0: the step's own dt)
    /// Gauge pressure below zero set to zero after the solve (free-surface flows; docs/theory.md).
    bool clamp_negative_pressure = true;
    Real free_surface_threshold = 0.95; ///< rho_i / rho_0 below this: free surface
    /// Also free surface where the position divergence div(r)_i = -sum_j dp^D r_ij . grad_w_ij
    /// (lattice-normalised: Dim with a full support) is below this fraction of Dim (Lee et al.
    /// 2008; Lind et al. 2012): catches sparse, one-sided supports whose summation density
    /// still reads near rho_0 (splash and jet particles). 0: off.
    Real free_surface_divergence = 0.75;
    /// Free-surface condition (docs/theory.md, "Free surface"): true, p = 0 on the physical
    /// surface free_surface_offset * dp outside a free-surface particle along its outward
    /// normal, p_i + d n . grad(p)_i = 0 (a Robin row per free-surface particle); false, the
    /// Dirichlet p = 0 on the free-surface particles themselves.
    bool physical_free_surface = true;
    Real free_surface_offset = 0.5; ///< d / dp
    Real marker_min_support = 0.1;  ///< Shepard sum below this: dry marker
    /// Marker interpolation (docs/theory.md): linear-consistent (first-order moving least
    /// squares) where the moment matrix is well conditioned, Shepard otherwise; false: Shepard.
    bool linear_marker_interpolation = true;
    /// Linear weights only where det(A / sum psi) exceeds this fraction of a full support's.
    Real marker_min_determinant = 0.05;
    /// Air share of a marker's support below this is ignored (p = 0 point not added).
    Real marker_air_min_share = 0.02;
    /// Contact line (docs/theory.md): a wall particle whose marker lies on the free surface by
    /// the fluid's own criterion (sum_j m_j W(x_v - x_j) < free_surface_threshold rho_0, fluid
    /// and walls) gets the Dirichlet p = 0, and the corrected gradient of free-surface particles
    /// leaves out wall particles with p = 0 given (dry or free-surface markers).
    bool wall_free_surface = true;
    /// Difference and corrected gradients divide by rho_0 (the projection's density) instead of
    /// the summation density rho_i (docs/theory.md, "surface layer").
    bool gradient_rho_0 = true;
    /// PPE Laplacian made exact for linear fields where a free-surface neighbour truncates the
    /// support (docs/theory.md): c'_ij = c_ij + V_j M_i . B_i^-1 grad_w_ij, M_i = sum_j c_ij r_ij.
    bool consistent_laplacian = true;
    /// The density relaxation term only for particles without a free-surface neighbour (their
    /// summation density is truncated, not compressed).
    bool relaxation_full_support_only = false;
    /// Wall rows of the PPE in flux form, p_w = p_v + (rho_0/dt)(u*_v - u_wall).(x_w - x_v), with
    /// the marker's u* on the wall particles in div(u*) (docs/theory.md); false: the hydrostatic
    /// offset rho_0 (g - a).(x_w - x_v) with the mirrored wall velocity in div(u*).
    bool wall_flux_neumann = true;
    /// Kernel-gradient correction only where det(B) exceeds this (a well-filled support);
    /// otherwise the plain, lattice-normalised gradient.
    Real min_correction_determinant = 0.1;
    Real wall_min_distance = 0.25; ///< wall guard: closest approach to a wall surface, in dp; 0 off
    /// Corrector's pressure gradient (docs/theory.md).
    enum class PressureGradient
    {
        corrected,  ///< difference form with kernel-gradient correction (Bonet & Lok 1999)
        symmetric,  ///< momentum-conserving symmetric form
        difference, ///< plain difference form
        hybrid,     ///< corrected at free-surface particles, symmetric elsewhere
    } pressure_gradient = PressureGradient::symmetric;
    /// Particle collision (docs/theory.md, "Particle collision"): an approaching pair closer than
    /// collision_distance * dp loses its approach velocity along the line of centres (a perfectly
    /// inelastic normal collision; momentum conserved; a wall particle counts as an infinite mass
    /// moving with its body). 0: off. It stands in for the pairwise repulsion the corrected
    /// gradient lacks and is inactive on any lattice of spacing dp.
    Real collision_distance = 0;
    /// Pressure force on bodies with surface elements (docs/theory.md, "Body forces"): true, the
    /// integral -sum p(x_e) n_e A_e of the pressure interpolated at the surface; false, the
    /// symmetric fluid-wall pair terms.
    bool surface_force = true;
    /// Fickian particle shifting after each move (docs/theory.md): delta r = -D grad C,
    /// D = shifting_coefficient h |u_i| dt, tangential only at and next to the free surface.
    bool shifting = false;
    Real shifting_coefficient = 2.0; ///< A (dimensionless)
    Real shifting_max = 0.1;         ///< cap on |delta r| per step, in dp
    linsolve::SolverControl solver;
    /// PPE matrix values stored in single precision (ppe.matrix_precision = "single"); every
    /// product and sum is still double (docs/linsolve.md, "Precision of the stored matrices").
    bool single_precision_matrix = true;
    /// AMG hierarchy kept for up to this many PPE solves (1: built every step); a kept one is
    /// refreshed to the new matrix and rebuilt early when its solve took more than
    /// amg_reuse_slack iterations above the fresh one's (linsolve::ReusingAmgSolver,
    /// docs/linsolve.md).
    int amg_reuse_steps = 16;
    int amg_reuse_slack = 4;
    Vec<Dim> domain_lo = Vec<Dim>::Zero(); ///< m, particles outside are removed and counted
    Vec<Dim> domain_hi = Vec<Dim>::Zero();
};

/// Names of the timed phases (timing in summary.json).
/// corrector: the projection's velocity update and the pressure loads; move: the collision step,
/// the bodies' update, the move with the wall guard, shifting and the removal of escaped
/// particles.
inline constexpr std::array<const char*, 10> phase_names{"neighbor_search",
                                                         "density_free_surface",
                                                         "marker_interpolation",
                                                         "predictor",
                                                         "ppe_assembly",
                                                         "ppe_solve",
                                                         "corrector",
                                                         "move",
                                                         "measurement",
                                                         "output"};
enum Phase
{
    neighbor_search,
    density_free_surface,
    marker_interpolation,
    predictor,
    ppe_assembly,
    ppe_solve,
    corrector,
    move,
    measurement,
    output
};

/// What one step produced.
template <int Dim> struct StepReport
{
    linsolve::SolverReport solver;
    Index ppe_unknowns = 0;
    Index ppe_nonzeros = 0;    ///< entries of the PPE matrix
    Index fluid_particles = 0; ///< after the step
    Index wall_particles = 0;
    /// Entries of the step's neighbour lists: fluid particles' (fluid and wall neighbours) and
    /// markers' (the work of the pair loops; bench/profile_3d.py's traffic model).
    Index fluid_neighbor_entries = 0;
    Index marker_neighbor_entries = 0;
    Index free_surface_count = 0;
    Index removed_particles = 0;      ///< left the domain this step
    Index wall_guard_corrections = 0; ///< particles put back by the wall guard this step
    Index collisions = 0;             ///< approaching pairs corrected by the collision step
    Index unanchored_particles = 0;   ///< fluid put on the free surface: no Dirichlet contact
    std::vector<bodies::BodyLoad<Dim>> loads; ///< per body, at the end of the step
    Real max_speed = 0;                       ///< m/s after the step
    Real max_shift = 0;                       ///< m, largest shifting displacement this step
    /// J (2D: J/m), change of E_kin + E_pot made this step by the corrections outside the
    /// projection (wall guard, collision, shifting): zero or negative unless one adds energy.
    Real correction_energy = 0;
};

/// The stabilised ISPH scheme over a particle set.
template <int Dim> class IsphScheme
{
public:
    /// The scheme takes over the bodies (their only owner from then on).
    IsphScheme(const SchemeParameters<Dim>& parameters, bodies::BodySet<Dim> bodies);

    /// Advance the particles by dt from time t (Asai 2012 projection step).
    StepReport<Dim> step(particles::ParticleSet<Dim>& ps, Real t, Real dt);

    // The step's parts, in order (public for tests and for measurement on a fresh state).
    void remove_walls_due(particles::ParticleSet<Dim>& ps, Real t);
    void update_neighbors(particles::ParticleSet<Dim>& ps);
    void compute_density(particles::ParticleSet<Dim>& ps);
    void detect_free_surface(particles::ParticleSet<Dim>& ps);
    void interpolate_markers(particles::ParticleSet<Dim>& ps, bool use_predicted);
    void predict_velocity(particles::ParticleSet<Dim>& ps, Real dt);
    void anchor_free_surface(particles::ParticleSet<Dim>& ps);
    void assemble_ppe(particles::ParticleSet<Dim>& ps, Real dt);
    template <class Matrix>
    void assemble_ppe_into(Matrix& matrix, particles::ParticleSet<Dim>& ps, Real dt);
    /// This step's PPE matrix (single or double values, parameters.single_precision_matrix).
    linsolve::CsrMatrixRef ppe_matrix() const;
    linsolve::SolverReport solve_ppe(particles::ParticleSet<Dim>& ps);
    /// Writes the PPE system about to be solved if ISPH_DUMP_PPE is set (see the definition).
    void dump_ppe();
    void correct_velocity(particles::ParticleSet<Dim>& ps, Real dt);
    /// Particle collision of approaching close pairs (no-op if collision_distance is 0); the
    /// impulse on wall particles goes into the body loads.
    void collide_particles(particles::ParticleSet<Dim>& ps, Real dt);
    /// Prescribed bodies (docs/bodies.md): their velocity for the step from t, and the
    /// acceleration that makes v + dt a their velocity at t + dt (the walls' Neumann condition).
    /// Free bodies keep the velocity and acceleration of their last update.
    void set_body_kinematics(Real t, Real dt);
    /// The bodies to t + dt (docs/bodies.md): prescribed ones to their law's pose; free ones by
    /// the rigid world under gravity, contacts and this step's fluid load (pressure, viscous and
    /// collision parts of this step, the guard part of the last). Wall particles, markers,
    /// normals and surface elements carried by the change of pose, the exact shape by the pose.
    void update_bodies(particles::ParticleSet<Dim>& ps, Real t, Real dt);
    /// Prescribed bodies at their displacement at t (a restart, or a start after the motion
    /// began); `carry_walls` also moves the wall particles and markers there from the set-up
    /// position (a fresh start; a checkpoint holds them where they are).
    void place_bodies(particles::ParticleSet<Dim>& ps, Real t, bool carry_walls);
    void move_particles(particles::ParticleSet<Dim>& ps, Real dt);
    /// Fickian shifting of the fluid particles (no-op unless parameters().shifting); the
    /// velocity is carried to the new position by a first-order Taylor correction.
    void shift_particles(particles::ParticleSet<Dim>& ps, Real dt);
    Index remove_escaped(particles::ParticleSet<Dim>& ps);

    const SchemeParameters<Dim>& parameters() const { return parameters_; }
    /// The wall bodies, in [[wall]] order (body_set(): with the free bodies' rigid world).
    const std::vector<bodies::WallBody<Dim>>& bodies() const { return bodies_.walls(); }
    std::vector<bodies::WallBody<Dim>>& bodies() { return bodies_.walls(); }
    const bodies::BodySet<Dim>& body_set() const { return bodies_; }
    bodies::BodySet<Dim>& body_set() { return bodies_; }
    const sph::Kernel<Dim>& kernel() const { return kernel_; }
    const neighbors::CellGrid<Dim>& grid() const { return grid_; }
    const neighbors::NeighborList& fluid_neighbors() const { return fluid_neighbors_; }
    /// Accumulated wall time per phase, s.
    const std::array<double, phase_names.size()>& phase_seconds() const { return seconds_; }
    std::array<double, phase_names.size()>& phase_seconds() { return seconds_; }
    /// Particle mass that makes the summation density of a full lattice equal rho_0.
    Real particle_mass() const { return mass_; }
    /// Lattice normalisation factors of the gradient and the Laplacian (docs/theory.md).
    Real gradient_scale() const { return gradient_scale_; }
    Real laplacian_scale() const { return laplacian_scale_; }
    /// Lattice kernel sum sum_j dp^D W_ij of a particle with full support.
    Real lattice_kernel_sum() const { return lattice_sum_; }
    /// Per wall particle (index k): 1 if its pressure is the Dirichlet p = 0 this step.
    const std::vector<std::uint8_t>& wall_known() const { return wall_known_; }
    /// Loads on the bodies accumulated so far this step (reset by predict_velocity).
    const std::vector<bodies::BodyLoad<Dim>>& loads() const { return loads_; }
    /// The pressure solution vector of the last step (warm start of the next).
    const std::vector<Real>& ppe_solution() const { return x_; }

    /// The solver of the PPE (linsolve::make_pressure_solver of the parameters unless replaced):
    /// it owns what is kept between steps (the AMG hierarchy) and its checkpoint state.
    const linsolve::PressureSolver& pressure_solver() const { return *pressure_solver_; }
    /// Replaces the PPE solver (another backend); what the old one kept is dropped.
    void set_pressure_solver(std::unique_ptr<linsolve::PressureSolver> solver)
    {
        pressure_solver_ = std::move(solver);
    }
    /// The free bodies' rigid world (bodies with free_index >= 0 are its bodies); null without.
    bodies::RigidWorld* rigid_world() { return bodies_.rigid_world(); }
    const bodies::RigidWorld* rigid_world() const { return bodies_.rigid_world(); }
    /// True if the next step's PPE solve builds its preconditioner afresh (so the state after
    /// this step depends on nothing the scheme keeps between steps). Always true without AMG
    /// reuse.
    bool preconditioner_fresh_next_step() const { return pressure_solver_->fresh_next_solve(); }

    /// The kept AMG hierarchy and its reuse counters, by reference, for a checkpoint
    /// (linsolve::PreconditionerView; empty where the next solve builds afresh).
    using PreconditionerView = linsolve::PreconditionerView;
    PreconditionerView preconditioner_view() const
    {
        return pressure_solver_->preconditioner_view();
    }
    /// What a checkpoint gives back (linsolve::PreconditionerState).
    using PreconditionerState = linsolve::PreconditionerState;
    /// Takes over a state read from a checkpoint (throws InputError for an inconsistent
    /// hierarchy, see linsolve::AmgHierarchy).
    void restore_preconditioner_state(PreconditionerState state)
    {
        pressure_solver_->restore(std::move(state));
    }

private:
    /// What a point's kernel support holds: the fluid and wall shares sum V_j W, the density
    /// sum m_j W (fluid and walls) and the first moment sum V_j W (x_j - x_v).
    struct MarkerSupport
    {
        Real sum_fluid = 0, sum_wall = 0, density = 0;
        Vec<Dim> moment = Vec<Dim>::Zero();
    };
    /// Pressure interpolation weights at a wetted marker-like point x_v (a marker, or a body's
    /// surface probe) from its fluid neighbours x_nb, psi (kernel weights V_j W): s_j for each
    /// of them, the air at p = 0 joining as one more point (docs/theory.md, "Marker
    /// interpolation"). Returns false if x_v lies on the free surface (p = 0 given).
    bool marker_on_free_surface(const MarkerSupport& support) const;
    /// Whether the air (1 - S_fluid - S_wall > marker_air_min_share) joins the pressure weights.
    bool marker_air_point(const MarkerSupport& support) const;
    /// Marker k's support, its fluid neighbours' positions and kernel weights (list order).
    MarkerSupport marker_support_of(const particles::ParticleSet<Dim>& ps, Index k,
                                    std::vector<Vec<Dim>>& x_nb, std::vector<Real>& psi) const;
    /// Each marker's support, velocity weights (into marker_weights_), class and wall_known_.
    void weigh_markers(particles::ParticleSet<Dim>& ps);
    bool pressure_weights(const Vec<Dim>& x_v, const MarkerSupport& support,
                          std::vector<Vec<Dim>>& x_nb, std::vector<Real>& psi,
                          std::vector<Real>& s) const;
    /// Interpolation weights s_j at x_v from the points x, psi (kernel weights V_j W):
    /// linear-consistent where the moment matrix is well conditioned (Shepard otherwise), or
    /// Shepard, psi_j / shepard_sum, with linear_marker_interpolation off.
    void interpolation_weights(const Vec<Dim>& x_v, std::span<const Vec<Dim>> x,
                               std::span<const Real> psi, Real shepard_sum,
                               std::span<Real> s) const;
    /// The wall rows' pressure change from the marker x_v to a point x of the wall side (its
    /// wall particle, or a surface point): the flux form of the Neumann condition,
    /// (rho_0 / dt) (u*_v - u_wall^{n+1}) . (x - x_v), or the hydrostatic offset
    /// (docs/theory.md, "Wall rows").
    Real wall_pressure_change(const Vec<Dim>& u_star_v, const bodies::WallBody<Dim>& body,
                              const Vec<Dim>& x, const Vec<Dim>& x_v, Real dt) const;

public:
    /// Per-thread buffers of surface_pressure.
    struct SurfaceScratch
    {
        std::vector<Index> nb;
        std::vector<Vec<Dim>> x_nb;
        std::vector<Real> psi, s;
    };
    /// Pressure on a wall's surface at x_e, n_e its unit normal into the fluid (the "surface"
    /// force method's element pressure, a wall pressure sensor): the marker interpolation at
    /// x_e + (dp/2) n_e carried to x_e by the wall rows' Neumann condition with this step's u*,
    /// clamped at 0 like the particle pressures; 0 where that point is on the free surface,
    /// nullopt where it is dry. `grid` must be binned with the particles' current positions.
    std::optional<Real> surface_pressure(const particles::ParticleSet<Dim>& ps,
                                         const neighbors::CellGrid<Dim>& grid, const Vec<Dim>& x_e,
                                         const Vec<Dim>& n_e, const bodies::WallBody<Dim>& body,
                                         Real dt, SurfaceScratch& scratch) const;

private:
    /// The PPE's free-surface particles with a physical-surface row (surface_row[i] = 1) and
    /// their B_i^-T n_i (surface_row_normal_); none with physical_free_surface off.
    void mark_surface_rows(const particles::ParticleSet<Dim>& ps,
                           std::vector<std::uint8_t>& surface_row);
    /// unknown_ of every particle; returns the number of unknowns.
    Index number_unknowns(const particles::ParticleSet<Dim>& ps,
                          const std::vector<std::uint8_t>& surface_row);
    /// The PPE matrix's shape, row offsets and storage for m unknowns.
    template <class Matrix>
    void size_rows(Matrix& matrix, const particles::ParticleSet<Dim>& ps,
                   const std::vector<std::uint8_t>& surface_row, Index m);
    /// Row `row` of the PPE, of particle i, after its diagonal's column: a physical-surface row,
    /// a fluid row (the stabilised Poisson equation) or a wall row (Neumann through the marker).
    template <class Matrix>
    void fill_surface_row(Matrix& matrix, const particles::ParticleSet<Dim>& ps, Index i,
                          Index row);
    template <class Matrix>
    void fill_fluid_row(Matrix& matrix, const particles::ParticleSet<Dim>& ps, Index i, Index row,
                        Real dt);
    template <class Matrix>
    void fill_wall_row(Matrix& matrix, const particles::ParticleSet<Dim>& ps, Index i, Index row,
                       Real dt);
    /// What step() reports after its last part.
    StepReport<Dim> step_report(const particles::ParticleSet<Dim>& ps,
                                const linsolve::SolverReport& solver, Index removed) const;
    /// Adds a force per wall particle (index k) to its body's load: `force` and the moment
    /// about the body's moment point into `moment_y`, in wall order (fixed bits).
    void add_wall_loads(const particles::ParticleSet<Dim>& ps, std::span<const Vec<Dim>> wall_force,
                        Vec<Dim> bodies::BodyLoad<Dim>::*force,
                        Real bodies::BodyLoad<Dim>::*moment_y);
    /// Adds r x f, r from body b's moment point to x, to its moment and its moment_y part.
    void add_moment(std::size_t b, const Vec<Dim>& x, const Vec<Dim>& f,
                    Real bodies::BodyLoad<Dim>::*moment_y);
    /// Viscous force on the bodies, minus the wall terms of the predictor's viscous sum, with
    /// each fluid particle's effective viscosity nu_eff.
    void add_viscous_loads(const particles::ParticleSet<Dim>& ps, std::span<const Real> nu_eff);
    /// Pressure force on the bodies from the symmetric fluid-wall pair terms (every body, or
    /// with surface_force those without surface elements).
    void add_pair_pressure_loads(const particles::ParticleSet<Dim>& ps);
    /// Pressure force and moment on each body with surface elements (the "surface" method):
    /// p interpolated at a probe dp/2 off each element into the fluid, carried to the surface
    /// by the wall rows' Neumann condition.
    void add_surface_pressure_loads(const particles::ParticleSet<Dim>& ps, Real dt);
    /// Call f(i, j, r_ij, grad_w_ij) for every fluid particle i and wall neighbour j, serially
    /// in memory order (fixed summation order for the body loads).
    template <class F> void for_each_fluid_wall_pair(const particles::ParticleSet<Dim>& ps, F&& f)
    {
        // Serial, in list order, so that sums into shared wall or body entries have fixed bits;
        // over the compact pair list, not the whole fluid list (collect_fluid_wall_pairs).
        for (const auto& [i, j] : fluid_wall_pairs_)
        {
            const Vec<Dim> r_ij =
                ps.position[static_cast<std::size_t>(i)] - ps.position[static_cast<std::size_t>(j)];
            f(i, j, r_ij, kernel_.gradient(r_ij, r_ij.norm()));
        }
    }
    /// fluid_wall_pairs_ from fluid_neighbors_: every (fluid i, wall j) entry, i ascending and
    /// in list order within i.
    void collect_fluid_wall_pairs(Index n_fluid);
    std::vector<std::pair<Index, Index>> fluid_wall_pairs_;

    SchemeParameters<Dim> parameters_;
    bodies::BodySet<Dim> bodies_;
    sph::Kernel<Dim> kernel_;
    Real mass_ = 0;
    Real lattice_sum_ = 1;
    Real eta2_ = 0;
    Real gradient_scale_ = 1;  ///< 1 / lattice first moment of the kernel gradient
    Real laplacian_scale_ = 1; ///< 2 Dim / lattice Laplacian of |x|^2
    neighbors::CellGrid<Dim> grid_;
    neighbors::NeighborList fluid_neighbors_;  ///< fluid i -> fluid and wall neighbours
    neighbors::NeighborList marker_neighbors_; ///< marker k -> binned neighbours (fluid used)
    /// Pressure interpolation weight s_j of each marker's fluid neighbours, in list order: marker
    /// k's are [marker_weight_offsets_[k], marker_weight_offsets_[k + 1]). The wall rows of the
    /// PPE use them. Only the fluid neighbours, not the whole list: in 3D the walls are half of
    /// a marker's list, and weights for all of it are a large share of the memory peak
    /// (docs/benchmarks.md).
    std::vector<Real> marker_weights_;
    std::vector<Index> marker_weight_offsets_;
    /// How a marker's pressure is found (weigh_markers): dry (p = 0, the wall's velocity), on the
    /// free surface (p = 0), with its velocity weights, or with the air point joining.
    enum class MarkerClass : std::uint8_t
    {
        dry,
        surface,
        velocity_weights,
        air
    };
    std::vector<MarkerClass> marker_class_;
    /// Particle volume V_j = m_j / rho_j of the step (compute_density).
    std::vector<Real> volume_;
    /// Per fluid particle: the position divergence of the free-surface test (compute_density).
    std::vector<Real> position_divergence_;
    /// marker_weights_ holds the velocity weights of the current positions (weigh_markers ran
    /// since the last neighbour search and the pressure has not replaced any of them).
    bool marker_weights_velocity_ = false;
    /// Per wall particle: 1 if its pressure is the Dirichlet p = 0 (dry or free-surface marker).
    std::vector<std::uint8_t> wall_known_;
    Real lattice_moment_det_ = 1; ///< moment determinant of a full lattice support
    Index wall_guard_count_ = 0;
    Index collision_count_ = 0;
    Real correction_energy_ = 0;         ///< this step's correction_energy (StepReport)
    std::vector<Vec<Dim>> collision_du_; ///< per fluid particle, this step's collision change
    /// A wall-guard correction that removed velocity: fluid particle, wall particle (from 0),
    /// the velocity change du of the fluid particle.
    struct GuardExchange
    {
        Index fluid = 0;
        Index wall = 0;
        Vec<Dim> du = Vec<Dim>::Zero();
    };
    std::vector<std::vector<GuardExchange>> guard_exchanges_; ///< per thread, this step's
    /// The wall guard of fluid particle i just moved from x_moved_from (move_particles): held
    /// off each wall body's surface at min_gap, or at its gap before the move where that was
    /// smaller; counts its corrections into `corrected` and their energy into `energy`, and each
    /// loss of velocity into the wall into `exchanges`.
    void hold_off_walls(particles::ParticleSet<Dim>& ps, Index i, const Vec<Dim>& x_moved_from,
                        Real min_gap, std::vector<GuardExchange>& exchanges, Index& corrected,
                        Real& energy) const;
    /// The guard's momentum exchanges of this step as the guard part of the body loads.
    void add_guard_loads(const particles::ParticleSet<Dim>& ps, Real dt);
    Index unanchored_count_ = 0;
    Real max_shift_ = 0;
    std::vector<Index> unknown_; ///< particle -> PPE unknown, -1 if p is known
    /// Per fluid particle on the free surface with a physical-surface row this step: the
    /// corrected-gradient weights' transpose applied to the outward normal, B_i^-T n_i (zero
    /// where the row falls back to the Dirichlet p = 0: degenerate support).
    std::vector<Vec<Dim>> surface_row_normal_;
    linsolve::CsrMatrixSingle matrix_single_; ///< the PPE matrix, single_precision_matrix
    linsolve::CsrMatrix matrix_double_;       ///< or in double (the other one is empty)
    std::vector<Real> rhs_, x_;
    long ppe_solves_ = 0; ///< solve_ppe() calls so far (numbering of ISPH_DUMP_PPE files)
    std::unique_ptr<linsolve::PressureSolver> pressure_solver_;
    std::vector<bodies::BodyLoad<Dim>> loads_;
    std::array<double, phase_names.size()> seconds_{};
};

/// Lattice kernel sum sum_j dp^D W(|x_j|) over the infinite lattice (self included).
template <int Dim> Real lattice_kernel_sum(const sph::Kernel<Dim>& kernel, Real dp);

} // namespace isph::scheme
