find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per layer so ctest can run them side by side on CI's two cores.
function(settle3d_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main ${SETTLE3D_TEST_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${SETTLE3D_WARNINGS} ${SETTLE3D_FP_FLAGS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

set(SETTLE3D_TEST_LIBS settle3d_kernels)
settle3d_test(kernel_tests
  kernels/vertical_kernels_test.cpp
  kernels/rotation_kernels_test.cpp
  kernels/tet_quality_test.cpp
  kernels/fast_atan2_test.cpp
  kernels/triangle_normals_test.cpp
  kernels/triangle_touch_test.cpp
)

# The engine's tests see the layers' internal headers (they link the libraries themselves).
set(SETTLE3D_ENGINE_LIBS settle3d_settle settle3d_properties settle3d_solvers settle3d_diagenesis settle3d_io settle3d_mesh settle3d_analysis settle3d_pack
    settle3d_grains settle3d_core)
set(SETTLE3D_TEST_LIBS ${SETTLE3D_ENGINE_LIBS} Eigen3::Eigen TBB::tbb)
settle3d_test(engine_tests
  engine/grain_mesh_test.cpp
  engine/grain_stream_test.cpp
  engine/analysis_test.cpp
  engine/pack_file_test.cpp
  engine/sections_test.cpp
  engine/export_test.cpp
  engine/mesher_test.cpp
  engine/grain_shape_test.cpp
  engine/layers_test.cpp
  engine/diagenesis_test.cpp
  engine/shape_files_test.cpp
  engine/settled_store_test.cpp
  engine/finite_volume_grid_test.cpp
  engine/axial_index_test.cpp
  engine/properties_test.cpp
  engine/visit_stamps_test.cpp
  engine/deposit_surface_test.cpp
)
target_compile_definitions(engine_tests PRIVATE SETTLE3D_SCENES="${PROJECT_SOURCE_DIR}/scenes")

# The voxel solvers against exact and published results.
set(SETTLE3D_TEST_LIBS settle3d_solvers TBB::tbb Eigen3::Eigen)
settle3d_test(solver_tests
  solvers/conduction_test.cpp
  solvers/stokes_test.cpp
  solvers/elasticity_test.cpp
)

# Command-line tests run the real binary.
set(SETTLE3D_TEST_LIBS "")
settle3d_test(cli_tests
  cli/bad_input_test.cpp
  cli/bad_shape_test.cpp
  cli/determinism_test.cpp
  cli/pack_commands_test.cpp
  cli/resume_test.cpp
  cli/progress_test.cpp
  cli/lost_work_test.cpp
  cli/properties_test.cpp
)
add_dependencies(cli_tests settle3d)
target_compile_definitions(cli_tests PRIVATE SETTLE3D_BINARY="$<TARGET_FILE:settle3d>"
                                             SETTLE3D_SCENES="${PROJECT_SOURCE_DIR}/scenes")

# The independent reference checker's own tests.
set(SETTLE3D_TEST_LIBS ${SETTLE3D_ENGINE_LIBS})
settle3d_test(reference_tests
  reference/pack_checker_test.cpp
)

# Packs judged from their geometry by the reference checker.
set(SETTLE3D_TEST_LIBS ${SETTLE3D_ENGINE_LIBS})
settle3d_test(pack_tests
  pack/translation_pack_test.cpp
  pack/rotation_pack_test.cpp
  pack/mixed_shapes_pack_test.cpp
  pack/sweep_first_try_test.cpp
)
target_compile_definitions(pack_tests PRIVATE SETTLE3D_SCENES="${PROJECT_SOURCE_DIR}/scenes")

# The same checks on a saved pack, for the long studies (not a ctest: it needs a pack).
add_executable(pack_audit pack/audit_pack.cpp)
target_link_libraries(pack_audit PRIVATE GTest::gtest ${SETTLE3D_ENGINE_LIBS})
target_include_directories(pack_audit PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(pack_audit PRIVATE ${SETTLE3D_WARNINGS} ${SETTLE3D_FP_FLAGS})

# The hard cases of ../shared/BRIEF.md, built by hand and as whole runs.
set(SETTLE3D_TEST_LIBS ${SETTLE3D_ENGINE_LIBS} Eigen3::Eigen TBB::tbb embree)
settle3d_test(hard_case_tests
  hard_cases/hard_case_test.cpp
)
target_compile_definitions(hard_case_tests PRIVATE SETTLE3D_SCENES="${PROJECT_SOURCE_DIR}/scenes")

# The exports opened by the programs they are written for (tests/consumers/check_exports.py):
# VTK's readers, meshio, Debian's tetgen. Exit 77 = the consumer is not installed = skipped;
# scripts/test.sh installs them on Debian.
find_program(SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(SYSTEM_PYTHON3)
  foreach(consumer vtk meshio tetgen)
    add_test(NAME Consumers.${consumer}
             COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/consumers/check_exports.py ${consumer}
                     --settle3d $<TARGET_FILE:settle3d> --scenes ${PROJECT_SOURCE_DIR}/scenes
                     --work ${CMAKE_CURRENT_BINARY_DIR}/consumers/${consumer})
    set_tests_properties(Consumers.${consumer} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
  endforeach()
endif()

# settle3d's permeability against OpenFOAM's simpleFoam on the same pack image (Debian's openfoam;
# skipped, exit 77, without it): at the default voxel of a medium-sand image (0.01 mm) within 3 %,
# and the two discretisations' limits under refinement of a coarse image within 3 % as well.
if(SYSTEM_PYTHON3)
  add_test(NAME Consumers.openfoam
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/consumers/openfoam_check.py check
                   --settle3d $<TARGET_FILE:settle3d> --work ${CMAKE_CURRENT_BINARY_DIR}/consumers/openfoam
                   --voxel 0.01 --window 0,80,40,120,40,120)
  add_test(NAME Consumers.openfoam_limit
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/consumers/openfoam_check.py check
                   --settle3d $<TARGET_FILE:settle3d> --work ${CMAKE_CURRENT_BINARY_DIR}/consumers/openfoam_limit
                   --window 0,20,10,30,10,30 --refine 2,3,4)
  set_tests_properties(Consumers.openfoam Consumers.openfoam_limit PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()

# The distributed permeability (settle3d-mpi over MPI and hypre) on 1 and 2 processes against the
# shared-memory solver (skipped without MPI and hypre).
if(SYSTEM_PYTHON3 AND SETTLE3D_DISTRIBUTED)
  add_test(NAME Distributed.SameKOnOneAndTwoProcesses
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/distributed/check_distributed.py
                   --settle3d $<TARGET_FILE:settle3d> --settle3d-mpi $<TARGET_FILE:settle3d-mpi>
                   --work ${CMAKE_CURRENT_BINARY_DIR}/distributed)
  set_tests_properties(Distributed.SameKOnOneAndTwoProcesses PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)
endif()

# The sweep workflow (workflows/): its helpers, and the 4-run smoke sweep through Snakemake
# (skipped, exit 77, when snakemake is not installed; scripts/test.sh installs it).
if(SYSTEM_PYTHON3)
  add_test(NAME Workflow.SweepHelpers
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/workflow/check_sweep.py helpers --root ${PROJECT_SOURCE_DIR})
  add_test(NAME Workflow.LocalSweep
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/workflow/check_sweep.py local --root ${PROJECT_SOURCE_DIR}
                   --settle3d $<TARGET_FILE:settle3d> --work ${CMAKE_CURRENT_BINARY_DIR}/workflow)
  set_tests_properties(Workflow.LocalSweep PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
  # Through a one-node Slurm on this machine, when munge and slurm-wlm are installed (fixed ports:
  # run alone).
  add_test(NAME Workflow.SlurmSweep
           COMMAND ${SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/workflow/check_sweep.py slurm --root ${PROJECT_SOURCE_DIR}
                   --settle3d $<TARGET_FILE:settle3d> --work ${CMAKE_CURRENT_BINARY_DIR}/workflow_slurm)
  set_tests_properties(Workflow.SlurmSweep PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
endif()

# The petrophysics study's references (bench/rock_physics_references.py against values known
# independently of it), and the study itself as a smoke run (--quick: coarse voxels, a few points;
# skipped, exit 77, without numpy and matplotlib).
if(SYSTEM_PYTHON3)
  add_test(NAME Bench.RockPhysicsReferences
           COMMAND sh -c "${SYSTEM_PYTHON3} -c 'import numpy' 2>/dev/null || exit 77; ${SYSTEM_PYTHON3} ${PROJECT_SOURCE_DIR}/bench/test_rock_physics_references.py")
  add_test(NAME Bench.PetrophysicsStudyQuick
           COMMAND sh -c "${SYSTEM_PYTHON3} -c 'import numpy, matplotlib' 2>/dev/null || exit 77; rm -rf ${CMAKE_CURRENT_BINARY_DIR}/petrophysics_quick && ${SYSTEM_PYTHON3} ${PROJECT_SOURCE_DIR}/bench/petrophysics_study.py --quick --settle3d $<TARGET_FILE:settle3d> --out ${CMAKE_CURRENT_BINARY_DIR}/petrophysics_quick && test -s ${CMAKE_CURRENT_BINARY_DIR}/petrophysics_quick/study.md && test -s ${CMAKE_CURRENT_BINARY_DIR}/petrophysics_quick/petrophysics_series.png")
  set_tests_properties(Bench.RockPhysicsReferences Bench.PetrophysicsStudyQuick PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# `import settle3d` (python/), tested with Debian's pytest against the command line's output.
if(SETTLE3D_BUILD_PYTHON)
  add_test(NAME Python.Module
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python.Module PROPERTIES TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python/settle3d_pkg;SETTLE3D_BINARY=$<TARGET_FILE:settle3d>;SETTLE3D_SCENES=${PROJECT_SOURCE_DIR}/scenes")
endif()
if(SETTLE3D_BUILD_PYTHON)
  # The example script end to end, at a coarse voxel (skipped without scipy and matplotlib).
  add_test(NAME Python.Example
           COMMAND sh -c "${Python_EXECUTABLE} -c 'import scipy, matplotlib' 2>/dev/null || exit 77; ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/pore_sizes.py --voxel 0.03 -o ${CMAKE_CURRENT_BINARY_DIR}/pore_sizes.png")
  set_tests_properties(Python.Example PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python/settle3d_pkg")
endif()

# The fuzz targets (tests/fuzz/CMakeLists.txt), in the `sanitize` preset's build.
if(SETTLE3D_FUZZ)
  add_subdirectory(fuzz)
endif()
