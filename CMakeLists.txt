cmake_minimum_required(VERSION 3.25)
project(isph VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ISPH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ISPH_TESTS "Build the tests" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenMP REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# Bullet (free bodies' dynamics and contact, src/isph/bodies/rigid_world.cpp), double precision.
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)

add_compile_options(-Wall -Wextra -Wpedantic)
# isph never reads errno after a math call: without this GCC keeps a branch and a library call
# beside every inlined sqrt (for a negative argument) and cannot drop an unused one, as in the
# neighbour search's candidate loop. It does not change any computed value (sqrt is correctly
# rounded either way).
add_compile_options(-fno-math-errno)
if(ISPH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# The commit recorded in summary.json and --version: `git describe` at every build (not at
# configure time, whose commit goes stale in binaries built later from the same build tree).
set(ISPH_GIT_DESCRIBE_CPP ${CMAKE_BINARY_DIR}/generated/git_describe.cpp)
add_custom_target(isph_git_describe ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${ISPH_GIT_DESCRIBE_CPP}
          -P ${CMAKE_SOURCE_DIR}/cmake/git_describe.cmake
  BYPRODUCTS ${ISPH_GIT_DESCRIBE_CPP}
  COMMENT "git describe")

file(GLOB_RECURSE ISPH_LIB_SOURCES CONFIGURE_DEPENDS src/isph/*.cpp)
list(FILTER ISPH_LIB_SOURCES EXCLUDE REGEX ".*/app/main\\.cpp$")
# The PETSc backend's entry points are linked per binary (below): a stub or the backend.
list(FILTER ISPH_LIB_SOURCES EXCLUDE REGEX ".*/linsolve/petsc_(backend|stub)\\.cpp$")
add_library(isph_lib STATIC ${ISPH_LIB_SOURCES} ${ISPH_GIT_DESCRIBE_CPP})
add_dependencies(isph_lib isph_git_describe)
target_include_directories(isph_lib PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(isph_lib PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus fmt::fmt
  OpenMP::OpenMP_CXX CLI11::CLI11 nlohmann_json::nlohmann_json)
# PRIVATE: only rigid_world.cpp includes Bullet (the header hides it behind a pimpl). An imported
# target's include directories are SYSTEM ones, so Bullet's headers do not warn.
target_link_libraries(isph_lib PRIVATE PkgConfig::BULLET)
target_compile_definitions(isph_lib PUBLIC
  ISPH_VERSION="${PROJECT_VERSION}"
  ISPH_BUILD_TYPE="${CMAKE_BUILD_TYPE}" ISPH_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")

# `isph` and the tests carry the PETSc backend's stub (build::petsc_backend() is false): the
# default binary needs no MPI. An OBJECT library, so its definitions precede isph_lib's uses.
add_library(isph_petsc_stub OBJECT src/isph/linsolve/petsc_stub.cpp)
target_link_libraries(isph_petsc_stub PUBLIC isph_lib)

add_executable(isph src/isph/app/main.cpp)
target_link_libraries(isph PRIVATE isph_petsc_stub isph_lib)

# isph_petsc: the same program with the PETSc pressure backend (ppe.backend = "petsc", KSP with
# hypre's BoomerAMG; docs/cluster.md), built when Debian's petsc-dev (PETSc 3.18 with hypre) is
# installed. AUTO: if found; ON: required; OFF: never. Not with the sanitizers (OpenMPI's own
# allocations are reported as leaks).
set(ISPH_PETSC AUTO CACHE STRING "Build isph_petsc with the PETSc pressure backend: AUTO, ON or OFF")
set(ISPH_PETSC_BUILT OFF)
if(NOT ISPH_PETSC STREQUAL "OFF" AND NOT ISPH_SANITIZE)
  pkg_check_modules(PETSC IMPORTED_TARGET PETSc)
  find_package(MPI COMPONENTS CXX QUIET)
  if(PETSC_FOUND AND MPI_CXX_FOUND)
    add_library(isph_petsc_backend OBJECT src/isph/linsolve/petsc_backend.cpp)
    target_link_libraries(isph_petsc_backend PUBLIC isph_lib PkgConfig::PETSC MPI::MPI_CXX)
    add_executable(isph_petsc src/isph/app/main.cpp)
    target_link_libraries(isph_petsc PRIVATE isph_petsc_backend isph_lib)
    set(ISPH_PETSC_BUILT ON)
  elseif(ISPH_PETSC STREQUAL "ON")
    message(FATAL_ERROR "ISPH_PETSC=ON: PETSc (pkg-config PETSc) or MPI not found; install "
                        "Debian's petsc-dev")
  endif()
elseif(ISPH_PETSC STREQUAL "ON")
  message(FATAL_ERROR "ISPH_PETSC=ON cannot be combined with ISPH_SANITIZE=ON")
endif()

# tools/case_format_doc: writes the key tables of docs/case-format.md from the case schema
# (the unit test CaseSchema.DocumentedTablesMatchTheSchema fails when they are out of date).
add_executable(isph_case_format_doc tools/case_format_doc.cpp)
target_link_libraries(isph_case_format_doc PRIVATE isph_petsc_stub isph_lib)

if(ISPH_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# bench/ppe_solvers: replays dumped PPE systems through every preconditioner (bench/run
# --ppe-solvers). Not built by default (`cmake --build build --target ppe_solvers`); the ViennaCL
# and hypre candidates are compiled in when their Debian packages are installed.
add_executable(ppe_solvers EXCLUDE_FROM_ALL bench/ppe_solvers.cpp)
target_link_libraries(ppe_solvers PRIVATE isph_petsc_stub isph_lib)
if(EXISTS /usr/include/viennacl/linalg/amg.hpp)
  target_compile_definitions(ppe_solvers PRIVATE ISPH_BENCH_VIENNACL)
  target_compile_options(ppe_solvers PRIVATE -Wno-unused-parameter -Wno-unused-local-typedefs -Wno-pedantic)
endif()
find_package(MPI COMPONENTS CXX QUIET)
find_library(HYPRE_LIBRARY HYPRE)
find_path(HYPRE_INCLUDE_DIR HYPRE.h PATH_SUFFIXES hypre)
if(MPI_CXX_FOUND AND HYPRE_LIBRARY AND HYPRE_INCLUDE_DIR)
  target_compile_definitions(ppe_solvers PRIVATE ISPH_BENCH_HYPRE)
  target_include_directories(ppe_solvers PRIVATE ${HYPRE_INCLUDE_DIR})
  target_link_libraries(ppe_solvers PRIVATE ${HYPRE_LIBRARY} MPI::MPI_CXX)
endif()
