# SPDX-License-Identifier: MIT
# Hosted (stdio) parts shared by orientd and the tests: trace reader, replay. orientd.c holds main().
file(GLOB ORIENT_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
list(REMOVE_ITEM ORIENT_APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/orientd.c)
orient_library(orient_app ${ORIENT_APP_SOURCES})
orient_scope(orient_app _s)
target_include_directories(orient_app ${_s} ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(orient_app ${_s} _POSIX_C_SOURCE=200809L)
target_link_libraries(orient_app ${_s} orient_sim orient_drivers orient_protocol orient_core)
if(ORIENT_BUILD_LINUX AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/orientd.c)
  add_subdirectory(${PROJECT_SOURCE_DIR}/firmware/linux ${PROJECT_BINARY_DIR}/firmware/linux)
  add_executable(orientd ${CMAKE_CURRENT_SOURCE_DIR}/orientd.c)
  target_link_libraries(orientd PRIVATE orient_app orient_linux)
  set_target_properties(orientd PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endif()
# orient_capi: a shared build of the core plus the settings-by-name table (ahrs_params.c) and the CSV parser
# (csvparse.c: orient.csvio's fast path), for the Python API:
# host/src/orient/estimator.py loads it with ctypes as $ORIENT_BUILD_DIR/liborient_capi.so (orient/batch.h is
# the interface). Same sources, definitions (precision) and flags as orient_core and orientd, so the numbers match.
get_property(_orient_shared GLOBAL PROPERTY TARGET_SUPPORTS_SHARED_LIBS)
if(_orient_shared AND NOT CMAKE_CROSSCOMPILING)
  get_target_property(_orient_core_sources orient_core SOURCES)
  add_library(orient_capi SHARED ${_orient_core_sources} ${CMAKE_CURRENT_SOURCE_DIR}/ahrs_params.c
              ${CMAKE_CURRENT_SOURCE_DIR}/csvparse.c)
  target_include_directories(orient_capi PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                             $<TARGET_PROPERTY:orient_core,INTERFACE_INCLUDE_DIRECTORIES>)
  target_compile_definitions(orient_capi PRIVATE $<TARGET_PROPERTY:orient_core,INTERFACE_COMPILE_DEFINITIONS>)
  target_link_libraries(orient_capi PRIVATE $<TARGET_PROPERTY:orient_core,INTERFACE_LINK_LIBRARIES>)
  set_target_properties(orient_capi PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endif()
