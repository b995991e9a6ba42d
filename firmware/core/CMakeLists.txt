# SPDX-License-Identifier: MIT
# The portable core: only <math.h>, <stdint.h>, <stddef.h>, <stdbool.h> may be included here.
file(GLOB ORIENT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)
orient_library(orient_core PUBLIC_LIB ${ORIENT_CORE_SOURCES})
add_library(orient::core ALIAS orient_core)
orient_scope(orient_core _s)
target_include_directories(orient_core ${_s} $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<BUILD_INTERFACE:${ORIENT_GENERATED_INCLUDE_DIR}>
                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The precision is part of the ABI (sizeof(orient_real) sizes every struct): PUBLIC, so every target that links
# the core (in this tree, in a parent project, or through the installed package) compiles with the same value.
target_compile_definitions(orient_core ${_s} ORIENT_DOUBLE=${ORIENT_DOUBLE_VALUE})
set_target_properties(orient_core PROPERTIES EXPORT_NAME core)
if(_s STREQUAL "PUBLIC")
  target_compile_options(orient_core PRIVATE -Wfloat-equal)
endif()
# libm by name (not a found path), so the exported target and orient.pc stay valid on another machine.
find_library(ORIENT_LIBM m)
mark_as_advanced(ORIENT_LIBM)
if(ORIENT_LIBM)
  target_link_libraries(orient_core ${_s} m)
  set(ORIENT_PC_LIBM "-lm" PARENT_SCOPE)
endif()
