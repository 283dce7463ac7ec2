// The 2D hydrostatic tank with the PETSc pressure backend (ppe.backend = "petsc"): the same
// checks and tolerances as with the built-in solver (tests/physics/test_hydrostatic.cpp).
#include "hydrostatic_tank.hpp"
#include "run_helpers.hpp"

#include <gtest/gtest.h>

#include <fstream>

using namespace isph;
using namespace isph::physics_test::tank;

TEST(PetscBackend, HydrostaticTank2DWithinTheBuiltInSolversTolerances)
{
    const std::string out =
        physics_test::run_case_text(tank_2d, "hydrostatic_2d_petsc", {"ppe.backend=\"petsc\""});
    expect_still_tank_2d(out);
    std::ifstream in(out + "/summary.json");
    const auto summary = nlohmann::json::parse(in);
    EXPECT_EQ(summary["build"]["petsc"].get<std::string>().rfind("PETSc", 0), 0u);
}
