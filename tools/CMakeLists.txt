add_executable(settle3d settle3d_main.cpp)
target_link_libraries(settle3d PRIVATE settle3d_engine CLI11::CLI11)
target_compile_options(settle3d PRIVATE ${SETTLE3D_WARNINGS})
