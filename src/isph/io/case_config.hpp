// io: the typed, validated case (what a TOML case file says), independent of Dim.
// Each key's type, unit, default and range are in the case schema (case_schema.cpp), which also
// writes the key tables of docs/case-format.md.
#pragma once

#include "isph/core/types.hpp"

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace isph::geometry
{
struct TriangleMesh;
}

namespace isph::io
{

/// Where a value came from, so later checks (geometry) can name the file and line.
struct SourceRef
{
    std::string file;
    long line = 0;
    std::string key;
};

/// An axis-aligned box [min, max]; 2D uses the first two components ([x, z]).
struct BoxSpec
{
    std::array<Real, 3> min{0, 0, 0};
    std::array<Real, 3> max{0, 0, 0};
};

/// A polygon in the x-z plane (vertices [x, z], either orientation), optionally extruded along
/// y in 3D between `from` and `to`.
struct PolygonSpec
{
    std::vector<std::array<Real, 2>> vertices;
    bool extruded = false;
    Real extrude_from = 0; ///< m, y of the first end face (3D)
    Real extrude_to = 0;   ///< m, y of the second end face (3D)
};

/// One [[fluid_region]] table.
struct FluidRegionSpec
{
    std::optional<BoxSpec> box;
    std::optional<PolygonSpec> polygon;
    std::array<Real, 3> velocity{0, 0, 0}; ///< m/s, initial velocity of the region's fluid
    /// Fill around obstacles: lattice points inside an obstacle (a wall with side = "outside")
    /// are left out instead of refused.
    bool around_obstacles = false;
    SourceRef source;
};

/// A wall's triangle mesh (3D): the file as the case names it, and the mesh read, placed in the
/// case's frame ([[wall]] mesh_scale, mesh_rotation, mesh_translation) and checked.
struct MeshSpec
{
    std::string file;       ///< as written (relative to the case file's folder, or absolute)
    std::string path;       ///< the file read
    std::uint64_t hash = 0; ///< FNV-1a of the file's bytes (the resolved case names it)
    std::size_t shells = 0; ///< closed shells
    Real volume = 0;        ///< m^3
    std::array<Real, 3> lo{0, 0, 0}, hi{0, 0, 0};       ///< bounding box after placing, m
    std::shared_ptr<const geometry::TriangleMesh> mesh; ///< placed and checked
};

/// One [[wall.support]]: a bearing or a stopper (shear key) of a free wall, a fixed box.
struct SupportSpec
{
    std::string name;
    std::array<Real, 3> min{0, 0, 0}, max{0, 0, 0}; ///< m, the box (2D: x, z)
    Real friction = 0.5; ///< Coulomb coefficient between the wall and this support
    Real capacity = 0;   ///< N (2D: N/m); > 0: the support breaks above this normal force
    SourceRef source;
};

/// One [[wall]] table.
struct WallSpec
{
    std::string name;
    std::optional<BoxSpec> box;
    std::optional<PolygonSpec> polygon;
    std::optional<MeshSpec> mesh;
    Real mesh_scale = 1;                           ///< factor from the file's unit to metres
    std::array<Real, 3> mesh_rotation{0, 0, 0};    ///< degrees about x, then y, then z
    std::array<Real, 3> mesh_translation{0, 0, 0}; ///< m, applied after scale and rotation
    enum class Side
    {
        inside,  ///< a container: fluid inside the shape, wall particles outside it
        outside, ///< an obstacle: fluid outside the shape, wall particles inside it
    } side = Side::inside;
    bool open_top = false;      ///< container only: no lid (wall particles only below max z)
    Real slip_ratio = -1;       ///< beta in [0, 1]; < 0 means "take [boundary] slip_ratio"
    bool measure_force = false; ///< write the fluid's force on this wall to forces.csv
    /// Reference point of the moment my (default: centroid of the shape's x-z section).
    std::optional<std::array<Real, 3>> moment_point;
    /// Time [s] at which this wall is removed (gate opened at once); < 0: never.
    Real remove_at = -1;
    /// Rigid motion (docs/bodies.md): "fixed", or "prescribed" by motion_law.
    std::string motion = "fixed";
    std::string motion_law; ///< "constant_velocity", "table", "sinusoid" (prescribed only)
    std::optional<std::array<Real, 3>> motion_velocity;  ///< m/s (constant_velocity)
    Real motion_start = 0;                               ///< s
    std::optional<Real> motion_end;                      ///< s; empty: never
    std::optional<std::array<Real, 3>> motion_amplitude; ///< m (sinusoid)
    std::optional<Real> motion_period;                   ///< s (sinusoid)
    Real motion_phase = 0;                               ///< rad (sinusoid)
    /// Rows of t (s) and the displacement (m, dimensions components) of the table law.
    std::vector<std::array<Real, 4>> motion_table;
    /// The table law's rows from a CSV file instead (as written; the file read).
    std::string motion_table_file;
    std::string motion_table_path;
    /// A free wall's density (kg/m^3) or mass (kg; 2D: kg/m), exactly one of them.
    std::optional<Real> density;
    std::optional<Real> mass;
    /// kg (2D: kg/m), a free wall's added-mass stabilisation; empty: fluid density x volume
    std::optional<Real> added_mass;
    Real friction = 0.5;               ///< Coulomb coefficient of a free wall against the bed
    long long substeps = 20;           ///< rigid-body sub-steps per fluid step (free walls)
    std::vector<SupportSpec> supports; ///< [[wall.support]] (free walls)
    SourceRef source;
};

/// One [[gauge]]: vertical line at x (3D: and y) reporting the free-surface elevation.
struct GaugeSpec
{
    std::string name;
    Real x = 0;
    Real y = 0; ///< 3D only
    /// m: the gauge's arrival is the first time the water depth on its line reaches this.
    Real arrival_depth = 0.005;
    SourceRef source;
    long x_line = 0, y_line = 0; ///< lines of the keys (messages)
};

/// One [[probe]]: pressure probe at a point, or a pressure sensor on a wall's surface.
struct ProbeSpec
{
    std::string name;
    std::array<Real, 3> position{0, 0, 0};
    /// A wall's name: the probe is a sensor on that wall's surface, at the surface point
    /// nearest to `position` (the pressure as the "surface" force method reads it). Empty: the
    /// Shepard average at `position`.
    std::string wall;
    long wall_line = 0; ///< line of the key (messages)
    SourceRef source;
    long position_line = 0; ///< line of the key (messages)
};

/// Default h / dp of the cubic spline: 1.2 in 2D, 1.3 in 3D (docs/theory.md, "Kernel").
inline Real default_smoothing_ratio(int dimensions)
{
    return dimensions == 3 ? 1.3 : 1.2;
}

/// The whole case. The member initialisers are the schema's defaults of a 2D case (the unit test
/// CaseSchema.MemberInitialisersAreTheSchemaDefaults holds them to it); required keys start at a
/// placeholder.
struct CaseConfig
{
    std::string file; ///< path of the case file it was read from

    // [case]
    std::string name = "case";
    int dimensions = 2;
    Real start_time = 0;       ///< s
    Real end_time = 1;         ///< s
    SourceRef end_time_source; ///< where case.end_time was given (restart message)

    // [fluid]
    Real density = 1000.0;                        ///< rho_0, kg/m^3
    Real kinematic_viscosity = 1e-6;              ///< nu, m^2/s
    std::array<Real, 3> gravity{0.0, -9.81, 0.0}; ///< m/s^2 (2D: [gx, gz]; 3D: [gx, gy, gz])
    Real smagorinsky_constant = 0.0; ///< C_s of the sub-particle-scale eddy viscosity; 0 = off

    // [particles]
    Real spacing = 0.01;        ///< dp, m
    Real smoothing_ratio = 1.2; ///< h / dp (default: default_smoothing_ratio(dimensions))
    SourceRef spacing_source;   ///< where particles.spacing was given (memory-check message)
    /// "cubic_spline" | "wendland_c2". The cubic spline at h = 1.2 dp is the kernel whose square
    /// lattice the symmetric gradient's pair repulsion leaves neutral (docs/theory.md).
    std::string kernel = "cubic_spline";
    /// Perturbation of the initial fluid (ensembles, disturbance tests): each position
    /// component moved by a uniform random amount in [-position_jitter, position_jitter] dp, each
    /// velocity component set to one in [-velocity_jitter, velocity_jitter] m/s; reproducible
    /// from jitter_seed and the particle id.
    Real position_jitter = 0;
    Real velocity_jitter = 0;
    long jitter_seed = 1;

    // [time]
    std::optional<Real> dt;      ///< s, fixed step
    std::optional<Real> cfl;     ///< adaptive: dt = cfl * h / u_max, capped by max_dt
    Real max_dt = 1e-3;          ///< s, cap of the adaptive step
    Real min_dt = 1e-7;          ///< s, an adaptive step below this aborts the run
    Real viscous_number = 0.125; ///< adaptive: dt <= viscous_number * h^2 / nu

    // [ppe]
    Real relaxation = 0.05; ///< alpha of Asai et al. 2012, [0, 1] (pre-analysis: docs/theory.md)
    Real free_surface_threshold = 0.95; ///< rho_i / rho_0 below this: free surface, p = 0
    Real tolerance = 1e-8;              ///< relative residual of the PPE solve
    int max_iterations = 2000;
    std::string solver = "bicgstab";    ///< "bicgstab"
    std::string preconditioner = "amg"; ///< "none" | "jacobi" | "ilu0" | "amg"
    /// amg: the hierarchy is kept for up to this many PPE solves (1: built every step)
    int amg_reuse_steps = 16;
    /// amg: a kept hierarchy is rebuilt after a solve that took more than this many iterations
    /// above the solve that built it
    int amg_reuse_slack = 4;
    /// amg: Arnoldi steps estimating the spectral radius the prolongator is smoothed with (0: the
    /// Gershgorin bound)
    int amg_spectral_radius_steps = 12;
    /// "builtin" | "petsc": who solves the PPE (petsc: only in isph_petsc, docs/cluster.md)
    std::string ppe_backend = "builtin";
    std::string petsc_ksp = "bcgs"; ///< PETSc KSPType of the petsc backend
    std::string petsc_pc = "hypre"; ///< PETSc PCType of the petsc backend
    std::string petsc_options;      ///< PETSc options passed through ("-ksp_monitor ...")
    /// "single" | "double": stored precision of the PPE matrix values (sums stay double).
    std::string matrix_precision = "single";
    std::string pressure_gradient =
        "symmetric";                     ///< "symmetric" | "hybrid" | "corrected" | "difference"
    bool clamp_negative_pressure = true; ///< gauge pressure < 0 set to 0 after each solve
    // Free-surface consistency of the still state (docs/theory.md, "contact line" and
    // "surface layer"):
    bool wall_free_surface = true;          ///< wall images of free-surface markers: p = 0
    bool gradient_reference_density = true; ///< corrected/difference gradient over rho_0
    bool consistent_laplacian = true;       ///< PPE Laplacian exact for linear p
    bool relaxation_full_support = false;   ///< density relaxation off next to the surface
    /// Free surface also where the position divergence is below this fraction of the dimension
    /// (docs/theory.md, "Free surface"); 0: the density criterion alone.
    Real free_surface_divergence = 0.75;
    /// "physical": p = 0 on the surface free_surface_offset dp outside the surface particles;
    /// "particle": p = 0 on the free-surface particles (docs/theory.md, "Free surface").
    std::string free_surface_condition = "physical";
    Real free_surface_offset = 0.5; ///< dp

    // [collision] (docs/theory.md, "Particle collision")
    Real collision_distance = 0.0; ///< in dp: approaching pairs closer than this collide; 0 off

    // [shifting] (Fickian particle shifting, docs/theory.md)
    bool shifting = false;           ///< shift particles down the concentration gradient
    Real shifting_coefficient = 2.0; ///< A in D = A h |u| dt, (0, 10]
    Real shifting_max = 0.1;         ///< cap on the shift per step, in dp, (0, 0.5]

    // [boundary]
    Real slip_ratio = 0.8; ///< beta, default for every wall
    int wall_layers = 3;   ///< layers of wall particles; must fill the kernel support
    /// Wall guard: a fluid particle may not come closer than this to a wall surface, in dp
    /// (docs/theory.md, step 9); 0: off.
    Real wall_guard = 0.25;

    std::vector<FluidRegionSpec> fluid_regions;
    std::vector<WallSpec> walls;
    std::vector<GaugeSpec> gauges;
    std::vector<ProbeSpec> probes;

    // [measure]
    Real filter_cutoff_hz = 15.0; ///< zero-phase Butterworth low-pass cut-off of forces
    int filter_order = 2;         ///< Butterworth order (applied forward and backward)
    /// Pressure force on measured walls (docs/theory.md, "Body forces"): "surface" integrates the
    /// interpolated pressure over the wall's exact surface; "pairs" sums the fluid-wall pair terms.
    std::string force_method = "surface";
    /// Front position (series.csv front_x_m, the gauges' front_arrival_time_s): the front is
    /// where the water depth exceeds this, m.
    Real front_min_depth = -1; ///< < 0: 2 * spacing
    /// x from which the front speed is measured (default: max x of the initial fluid), m.
    std::optional<Real> front_origin_x;

    // [output]
    Real vtk_interval = 0.02;          ///< s; 0 = no VTK frames
    Real series_interval = 1e-3;       ///< s, rows of series/gauges/probes/forces.csv
    bool write_markers = false;        ///< also write markers.pvd
    Real checkpoint_interval = 0;      ///< s of simulated time between checkpoints; 0 = none
    Real checkpoint_wall_interval = 0; ///< s of wall-clock time between checkpoints; 0 = none
    int checkpoint_keep = 3; ///< newest checkpoints kept on disk (older ones deleted); 0 = all

    // [checks] (every step; a failed check aborts with exit 3, docs/running.md)
    Real max_speed = 0;           ///< m/s; 0 = automatic, 20 sqrt(g H_fluid)
    Real max_density_ratio = 3.0; ///< abort when rho / rho_0 exceeds this anywhere
};

} // namespace isph::io
