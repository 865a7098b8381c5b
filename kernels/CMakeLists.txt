# Pure maths over plain values and arrays: no engine types, no allocation, no I/O.
add_library(settle3d_kernels INTERFACE)
target_include_directories(settle3d_kernels INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_options(settle3d_kernels INTERFACE ${SETTLE3D_FP_FLAGS})
