# SPDX-License-Identifier: MIT
# Register-level simulated IMUs that the real drivers talk to through orient_bus.
file(GLOB ORIENT_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
orient_library(orient_sim ${ORIENT_SIM_SOURCES})
orient_scope(orient_sim _s)
target_include_directories(orient_sim ${_s} ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(orient_sim ${_s} orient_drivers orient_core)
