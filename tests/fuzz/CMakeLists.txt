# libFuzzer targets for the readers of user files (docs/validation.md, "Fuzzing"): built with
# Clang when SETTLE3D_FUZZ is on (the `sanitize` preset in CMakePresets.json, which also puts
# AddressSanitizer and UndefinedBehaviorSanitizer on everything).
set(SETTLE3D_FUZZ_TARGETS fuzz_scene fuzz_pack fuzz_shape_file fuzz_metaimage)
foreach(target IN LISTS SETTLE3D_FUZZ_TARGETS)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE ${SETTLE3D_ENGINE_LIBS} Eigen3::Eigen TBB::tbb)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${target} PRIVATE ${SETTLE3D_WARNINGS} ${SETTLE3D_FP_FLAGS})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()

# The short run CI makes (about 25 s per target from a seed corpus of scenes/, a small pack, its
# STL and raw exports, scenes/shapes/); the long one is `tests/fuzz/run_fuzz.sh BUILD 3600`.
add_test(NAME Fuzz.ShortRun
         COMMAND ${PROJECT_SOURCE_DIR}/tests/fuzz/run_fuzz.sh ${CMAKE_BINARY_DIR} 25)
set_tests_properties(Fuzz.ShortRun PROPERTIES LABELS fuzz TIMEOUT 600)
