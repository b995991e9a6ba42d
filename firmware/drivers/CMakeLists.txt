# SPDX-License-Identifier: MIT
# IMU drivers: portable C behind orient_bus (orient/bus.h); no OS calls.
file(GLOB ORIENT_DRIVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
orient_library(orient_drivers PUBLIC_LIB ${ORIENT_DRIVER_SOURCES})
add_library(orient::drivers ALIAS orient_drivers)
orient_scope(orient_drivers _s)
target_include_directories(orient_drivers ${_s} $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
if(_s STREQUAL "PUBLIC")
  target_include_directories(orient_drivers PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}) # drv_util.h (internal)
endif()
target_link_libraries(orient_drivers ${_s} orient_core)
set_target_properties(orient_drivers PROPERTIES EXPORT_NAME drivers)
