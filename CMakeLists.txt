# SPDX-License-Identifier: MIT
# Orient: firmware (portable C99 core, drivers, Linux board port, orientd), simulated IMU devices, C tests.
cmake_minimum_required(VERSION 3.16)
project(orient VERSION 0.1.0 LANGUAGES C)

option(ORIENT_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(ORIENT_DOUBLE "Build the core in double precision" OFF)
option(ORIENT_WERROR "Treat warnings as errors" ON)
option(ORIENT_BUILD_LINUX "Build the Linux board port and orientd" ON)
option(ORIENT_BUILD_TESTS "Build the C tests" ON)
option(ORIENT_BUILD_BENCH "Build the C benchmarks" ON)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

# Strict warnings for every target of ours.
set(ORIENT_WARNINGS -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Wstrict-prototypes
    -Wmissing-prototypes -Wpointer-arith -Wcast-qual -Wundef)
if(ORIENT_WERROR)
  list(APPEND ORIENT_WARNINGS -Werror)
endif()
add_compile_options(${ORIENT_WARNINGS})
add_compile_definitions(ORIENT_VERSION_STRING="${PROJECT_VERSION}")
if(ORIENT_DOUBLE)
  add_compile_definitions(ORIENT_DOUBLE=1)
endif()
if(ORIENT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

enable_testing()

# A static library from a source list; while a part has no sources yet it is an empty INTERFACE library,
# so the tree configures at every stage of its growth.
function(orient_library name)
  set(srcs ${ARGN})
  if(srcs)
    add_library(${name} STATIC ${srcs})
    set(${name}_KIND PRIVATE PARENT_SCOPE)
  else()
    add_library(${name} INTERFACE)
  endif()
endfunction()
macro(orient_scope name out)
  get_target_property(_type ${name} TYPE)
  if(_type STREQUAL "INTERFACE_LIBRARY")
    set(${out} INTERFACE)
  else()
    set(${out} PUBLIC)
  endif()
endmacro()

add_subdirectory(firmware/core)     # orient_core: rotation math, estimator (no OS headers)
add_subdirectory(firmware/protocol) # orient_protocol: wire frames, commands (no OS headers)
add_subdirectory(firmware/drivers)  # orient_drivers: IMU drivers behind the bus interface (no OS calls)
add_subdirectory(sim/devices)       # orient_sim: register-level simulated IMUs
add_subdirectory(firmware/app)      # orient_app (trace reader, replay) and orientd
if(ORIENT_BUILD_TESTS)
  add_subdirectory(tests/c)
  if(ORIENT_BUILD_LINUX AND NOT CMAKE_CROSSCOMPILING)
    add_subdirectory(tests/shim) # LD_PRELOAD i2c-dev emulation (a host .so: not under a cross build's qemu)
  endif()
endif()
if(ORIENT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
