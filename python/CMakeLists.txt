# `import settle3d` (docs/python.md): a pybind11 module over the public engine API, like tools/.
# NO_EXTRAS: no link-time optimisation or stripping (the engine is built without either).
pybind11_add_module(settle3d_python NO_EXTRAS settle3d_module.cpp)
set_target_properties(settle3d_python PROPERTIES OUTPUT_NAME settle3d
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/settle3d_pkg)
target_link_libraries(settle3d_python PRIVATE settle3d_engine tomlplusplus::tomlplusplus)
target_compile_options(settle3d_python PRIVATE ${SETTLE3D_WARNINGS})
# The type stubs beside the module, for editors and `help()`-readers.
configure_file(settle3d.pyi ${CMAKE_CURRENT_BINARY_DIR}/settle3d_pkg/settle3d.pyi COPYONLY)
install(TARGETS settle3d_python LIBRARY DESTINATION ${SETTLE3D_PYTHON_INSTALL_DIR})
install(FILES settle3d.pyi DESTINATION ${SETTLE3D_PYTHON_INSTALL_DIR})
