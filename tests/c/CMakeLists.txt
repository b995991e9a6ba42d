# SPDX-License-Identifier: MIT
# Every tests/c/test_*.c is one CTest test, linked against all Orient libraries.
file(GLOB ORIENT_C_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
if(NOT TARGET orient_linux)
  list(REMOVE_ITEM ORIENT_C_TESTS ${CMAKE_CURRENT_SOURCE_DIR}/test_linux_port.c)
endif()
foreach(src ${ORIENT_C_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE ORIENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             ORIENT_BINARY_DIR="${PROJECT_BINARY_DIR}")
  target_link_libraries(${name} PRIVATE orient_app orient_sim orient_drivers orient_protocol orient_core)
  if(TARGET orient_linux)
    target_link_libraries(${name} PRIVATE orient_linux)
  endif()
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endforeach()
