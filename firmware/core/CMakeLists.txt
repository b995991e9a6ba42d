# SPDX-License-Identifier: MIT
# The portable core: only <math.h>, <stdint.h>, <stddef.h>, <stdbool.h> may be included here.
file(GLOB ORIENT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)
orient_library(orient_core ${ORIENT_CORE_SOURCES})
orient_scope(orient_core _s)
target_include_directories(orient_core ${_s} ${CMAKE_CURRENT_SOURCE_DIR}/include)
if(_s STREQUAL "PUBLIC")
  target_compile_options(orient_core PRIVATE -Wfloat-equal)
endif()
find_library(ORIENT_LIBM m)
if(ORIENT_LIBM)
  target_link_libraries(orient_core ${_s} ${ORIENT_LIBM})
endif()
