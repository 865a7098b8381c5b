# settle3d: one file per subcommand (tools/command.h), the main file parses and dispatches.
add_executable(settle3d settle3d_main.cpp interrupts.cpp
  run_command.cpp validate_command.cpp analyze_command.cpp export_command.cpp render_command.cpp
  mesh_command.cpp diagenesis_command.cpp properties_command.cpp)
target_link_libraries(settle3d PRIVATE settle3d_engine CLI11::CLI11)
target_compile_options(settle3d PRIVATE ${SETTLE3D_WARNINGS})

# Across MPI processes (docs/petrophysics.md, "Larger images"), when MPI and hypre were found.
if(SETTLE3D_DISTRIBUTED)
  add_executable(settle3d-mpi settle3d_mpi_main.cpp)
  target_link_libraries(settle3d-mpi PRIVATE settle3d_distributed settle3d_engine CLI11::CLI11 MPI::MPI_CXX)
  target_compile_options(settle3d-mpi PRIVATE ${SETTLE3D_WARNINGS})
endif()
