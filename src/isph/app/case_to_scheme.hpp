// app: the scheme's parameters and time-step settings from a case (the one mapping of case keys
// to scheme::SchemeParameters).
#pragma once

#include "isph/app/setup.hpp"
#include "isph/io/case_config.hpp"
#include "isph/linsolve/petsc_solver.hpp"
#include "isph/scheme/isph_scheme.hpp"
#include "isph/scheme/time_step.hpp"

namespace isph::app
{

/// fluid.gravity as a vector of the case's dimension.
template <int Dim> Vec<Dim> gravity_of(const io::CaseConfig& c);

/// Every SchemeParameters field from its case key; the domain from the set-up.
template <int Dim>
scheme::SchemeParameters<Dim> parameters_of(const io::CaseConfig& c, const Setup<Dim>& s);

/// The settings of the PETSc pressure backend (ppe.backend = "petsc").
linsolve::PetscSettings petsc_settings(const io::CaseConfig& c);

/// The [time] settings of a case.
scheme::TimeStepControl time_step_control(const io::CaseConfig& c);

/// The time step of a case at the given largest fluid speed (m/s).
template <int Dim> Real time_step(const io::CaseConfig& c, Real h, Real max_speed)
{
    return scheme::time_step<Dim>(time_step_control(c), gravity_of<Dim>(c), h, max_speed);
}

} // namespace isph::app
