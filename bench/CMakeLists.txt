# SPDX-License-Identifier: MIT
# C benchmarks (not tests): each bench/bench_*.c is an executable that prints its figures.
file(GLOB ORIENT_C_BENCH CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.c)
foreach(src ${ORIENT_C_BENCH})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_definitions(${name} PRIVATE _POSIX_C_SOURCE=200809L ORIENT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE orient_app orient_core)
endforeach()
