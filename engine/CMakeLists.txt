# The engine owns all state: grains, scenes, the settled store and its indexes, the pathway, the
# analysis and the exports. Public headers are in include/settle3d; everything in src/ is private
# (tests may include it, tools may not).
add_library(settle3d_engine STATIC
  src/analysis.cpp
  src/atomic_file.cpp
  src/box_clip.cpp
  src/contact_cleanup.cpp
  src/contact_finder.cpp
  src/din4022.cpp
  src/export_csv.cpp
  src/export_obj.cpp
  src/export_poly.cpp
  src/export_stl.cpp
  src/export_voxels.cpp
  src/export_vtp.cpp
  src/export_vrml.cpp
  src/falling_grain.cpp
  src/finite_volume_grid.cpp
  src/grain_library.cpp
  src/grain_stream.cpp
  src/icosphere.cpp
  src/mesh.cpp
  src/pack_contacts.cpp
  src/pack_file.cpp
  src/pack_conversion.cpp
  src/pack_mesher.cpp
  src/morphology.cpp
  src/pathway.cpp
  src/porosity_regions.cpp
  src/profile_plot.cpp
  src/png_writer.cpp
  src/ray_index.cpp
  src/render.cpp
  src/report.cpp
  src/rotation_sweep.cpp
  src/scene_loader.cpp
  src/sections.cpp
  src/settled_store.cpp
  src/simulation.cpp
  src/speculative_scheduler.cpp
  src/support_polygon.cpp
  src/vertical_drop.cpp
)
target_include_directories(settle3d_engine
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(settle3d_engine
  PUBLIC settle3d_kernels
  PRIVATE Eigen3::Eigen TBB::tbb embree tomlplusplus::tomlplusplus PNG::PNG tetgen::tetgen Threads::Threads)
target_compile_options(settle3d_engine PRIVATE ${SETTLE3D_WARNINGS} ${SETTLE3D_FP_FLAGS})
target_compile_features(settle3d_engine PUBLIC cxx_std_20)
