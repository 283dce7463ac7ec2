find_package(GTest REQUIRED)
include(GoogleTest)

# Fast unit tests (mirror src/isph/).
file(GLOB_RECURSE ISPH_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(isph_unit_tests ${ISPH_UNIT_TESTS})
target_link_libraries(isph_unit_tests PRIVATE isph_petsc_stub isph_lib GTest::gtest_main)
target_compile_definitions(isph_unit_tests PRIVATE
  ISPH_SOURCE_DIR="${CMAKE_SOURCE_DIR}" ISPH_REFDATA_DIR="${CMAKE_SOURCE_DIR}/validation/data")
gtest_discover_tests(isph_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# Physics tests against analytic solutions and measured data (slower).
file(GLOB_RECURSE ISPH_PHYSICS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/physics/*.cpp)
if(ISPH_PHYSICS_TESTS)
  add_executable(isph_physics_tests ${ISPH_PHYSICS_TESTS})
  target_link_libraries(isph_physics_tests PRIVATE isph_petsc_stub isph_lib GTest::gtest_main)
  target_compile_definitions(isph_physics_tests PRIVATE
    ISPH_SOURCE_DIR="${CMAKE_SOURCE_DIR}" ISPH_REFDATA_DIR="${CMAKE_SOURCE_DIR}/validation/data")
  gtest_discover_tests(isph_physics_tests PROPERTIES LABELS physics TIMEOUT 1200 DISCOVERY_TIMEOUT 60)
endif()

# Command-line regression tests: shell scripts in regression/, each given the isph binary.
file(GLOB ISPH_REGRESSION_SCRIPTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/regression/*.sh)
foreach(script ${ISPH_REGRESSION_SCRIPTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME regression.${name}
    COMMAND bash ${script} $<TARGET_FILE:isph> ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/regression_out/${name})
  # Exit 77: the script cannot run here (e.g. no way to mount a small disk): skipped, not passed.
  set_tests_properties(regression.${name} PROPERTIES LABELS regression TIMEOUT 900 SKIP_RETURN_CODE 77)
endforeach()

# The PETSc backend's tests (tests/petsc/), linked with the backend, when isph_petsc is built.
if(ISPH_PETSC_BUILT)
  file(GLOB ISPH_PETSC_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/petsc/*.cpp)
  add_executable(isph_petsc_tests ${ISPH_PETSC_TESTS})
  target_include_directories(isph_petsc_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/physics)
  target_link_libraries(isph_petsc_tests PRIVATE isph_petsc_backend isph_lib GTest::gtest_main)
  target_compile_definitions(isph_petsc_tests PRIVATE
    ISPH_SOURCE_DIR="${CMAKE_SOURCE_DIR}" ISPH_REFDATA_DIR="${CMAKE_SOURCE_DIR}/validation/data")
  gtest_discover_tests(isph_petsc_tests PROPERTIES LABELS petsc TIMEOUT 1200 DISCOVERY_TIMEOUT 60)
endif()
