# SPDX-License-Identifier: MIT
# LD_PRELOAD i2c-dev emulation for orientd's hardware path (i2c_shim.c; used by
# tests/python/test_orientd_hardware_path.py). Built only for a native Linux build (see the top-level CMakeLists.txt).
# The static libraries it links go into a shared object, so they are built position-independent.
foreach(_lib orient_sim orient_drivers orient_core)
  get_target_property(_type ${_lib} TYPE)
  if(_type STREQUAL "STATIC_LIBRARY")
    set_target_properties(${_lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
endforeach()
add_library(orient_i2c_shim SHARED ${CMAKE_CURRENT_SOURCE_DIR}/i2c_shim.c)
target_link_libraries(orient_i2c_shim PRIVATE orient_sim orient_drivers orient_core ${CMAKE_DL_LIBS} m)
# Export only the interposed libc calls: the simulator and core inside stay local, so they can never bind to (or
# be bound by) orientd's own copies of the same functions.
set(_map ${CMAKE_CURRENT_SOURCE_DIR}/i2c_shim.map)
target_link_options(orient_i2c_shim PRIVATE -Wl,--version-script=${_map} -Wl,-Bsymbolic)
set_target_properties(orient_i2c_shim PROPERTIES LINK_DEPENDS ${_map}
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
