# SPDX-License-Identifier: MIT
# IMU drivers: portable C behind orient_bus (bus.h); no OS calls.
file(GLOB ORIENT_DRIVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
orient_library(orient_drivers ${ORIENT_DRIVER_SOURCES})
orient_scope(orient_drivers _s)
target_include_directories(orient_drivers ${_s} ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(orient_drivers ${_s} orient_core)
