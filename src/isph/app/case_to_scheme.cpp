#include "isph/app/case_to_scheme.hpp"

namespace isph::app
{

template <int Dim> Vec<Dim> gravity_of(const io::CaseConfig& c)
{
    Vec<Dim> g;
    for (int d = 0; d < Dim; ++d)
        g[d] = c.gravity[static_cast<std::size_t>(d)];
    return g;
}

linsolve::PetscSettings petsc_settings(const io::CaseConfig& c)
{
    linsolve::PetscSettings s;
    s.ksp = c.petsc_ksp;
    s.pc = c.petsc_pc;
    s.options = c.petsc_options;
    s.tolerance = c.tolerance;
    s.max_iterations = c.max_iterations;
    return s;
}

template <int Dim>
scheme::SchemeParameters<Dim> parameters_of(const io::CaseConfig& c, const Setup<Dim>& s)
{
    scheme::SchemeParameters<Dim> p;
    p.rho_0 = c.density;
    p.nu = c.kinematic_viscosity;
    p.smagorinsky_constant = c.smagorinsky_constant;
    p.gravity = gravity_of<Dim>(c);
    p.dp = c.spacing;
    p.h = c.smoothing_ratio * c.spacing;
    p.kernel = sph::kernel_type_from_name(c.kernel);
    p.alpha_relax = c.relaxation;
    p.clamp_negative_pressure = c.clamp_negative_pressure;
    p.wall_free_surface = c.wall_free_surface;
    p.gradient_rho_0 = c.gradient_reference_density;
    p.consistent_laplacian = c.consistent_laplacian;
    p.relaxation_full_support_only = c.relaxation_full_support;
    p.relaxation_reference_dt = c.dt ? *c.dt : c.max_dt;
    p.free_surface_threshold = c.free_surface_threshold;
    p.free_surface_divergence = c.free_surface_divergence;
    p.physical_free_surface = c.free_surface_condition == "physical";
    p.free_surface_offset = c.free_surface_offset;
    p.wall_min_distance = c.wall_guard;
    using PG = typename scheme::SchemeParameters<Dim>::PressureGradient;
    p.pressure_gradient = c.pressure_gradient == "symmetric"    ? PG::symmetric
                          : c.pressure_gradient == "difference" ? PG::difference
                          : c.pressure_gradient == "corrected"  ? PG::corrected
                                                                : PG::hybrid;
    p.collision_distance = c.collision_distance;
    p.surface_force = c.force_method == "surface";
    p.shifting = c.shifting;
    p.shifting_coefficient = c.shifting_coefficient;
    p.shifting_max = c.shifting_max;
    p.solver.method = c.solver;
    p.solver.preconditioner = c.preconditioner;
    p.solver.tolerance = c.tolerance;
    p.solver.max_iterations = c.max_iterations;
    p.amg_reuse_steps = c.amg_reuse_steps;
    p.amg_reuse_slack = c.amg_reuse_slack;
    p.solver.amg_spectral_radius_steps = c.amg_spectral_radius_steps;
    p.single_precision_matrix = c.matrix_precision == "single";
    p.domain_lo = s.domain_lo;
    p.domain_hi = s.domain_hi;
    return p;
}

scheme::TimeStepControl time_step_control(const io::CaseConfig& c)
{
    scheme::TimeStepControl t;
    t.fixed_dt = c.dt;
    if (c.cfl)
        t.cfl = *c.cfl;
    t.max_dt = c.max_dt;
    t.nu = c.kinematic_viscosity;
    t.viscous_number = c.viscous_number;
    return t;
}

template Vec<2> gravity_of<2>(const io::CaseConfig&);
template Vec<3> gravity_of<3>(const io::CaseConfig&);
template scheme::SchemeParameters<2> parameters_of<2>(const io::CaseConfig&, const Setup<2>&);
template scheme::SchemeParameters<3> parameters_of<3>(const io::CaseConfig&, const Setup<3>&);

} // namespace isph::app
