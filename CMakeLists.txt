# SPDX-License-Identifier: MIT
# Orient: firmware (portable C99 core, drivers, Linux board port, orientd), simulated IMU devices, C tests.
# As a library: add_subdirectory(orient) or find_package(orient) (installed by `cmake --install`), then link
# orient::core, orient::protocol, orient::drivers; pkg-config: orient.pc. See docs/LIBRARY.md.
cmake_minimum_required(VERSION 3.16)
# The one version number of Orient is the VERSION file (also read by both Python distributions and the manifests).
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/VERSION" ORIENT_VERSION_FILE LIMIT_COUNT 1)
project(orient VERSION ${ORIENT_VERSION_FILE} LANGUAGES C)

# Tests, benchmarks, -Werror and the Linux port are for Orient's own build; inside a parent project
# (add_subdirectory, FetchContent) they default OFF. PROJECT_IS_TOP_LEVEL needs CMake 3.21, hence the comparison.
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(ORIENT_TOP_LEVEL ON)
else()
  set(ORIENT_TOP_LEVEL OFF)
endif()

option(ORIENT_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(ORIENT_DOUBLE "Build the core in double precision (consumers inherit it: PUBLIC definition, orient.pc)" OFF)
option(ORIENT_WERROR "Treat warnings as errors" ${ORIENT_TOP_LEVEL})
option(ORIENT_BUILD_LINUX "Build the Linux board port and orientd" ${ORIENT_TOP_LEVEL})
option(ORIENT_BUILD_TESTS "Build the C (and, with a C++ compiler, C++) tests" ${ORIENT_TOP_LEVEL})
option(ORIENT_BUILD_BENCH "Build the C benchmarks" ${ORIENT_TOP_LEVEL})
option(ORIENT_INSTALL "Generate install rules (headers, libraries, CMake package, orient.pc, orientd + unit)" ON)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(ORIENT_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
include(GNUInstallDirs)

# Strict warnings for every C target of ours (directory scope: a parent project's targets never see them).
set(ORIENT_WARNINGS -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Wstrict-prototypes
    -Wmissing-prototypes -Wpointer-arith -Wcast-qual -Wundef)
if(ORIENT_WERROR)
  list(APPEND ORIENT_WARNINGS -Werror)
endif()
add_compile_options("$<$<COMPILE_LANGUAGE:C>:${ORIENT_WARNINGS}>")
if(ORIENT_DOUBLE)
  set(ORIENT_DOUBLE_VALUE 1)
else()
  set(ORIENT_DOUBLE_VALUE 0)
endif()
if(ORIENT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# orient/version.h (ORIENT_VERSION_MAJOR/MINOR/PATCH/STRING) from project(VERSION) above: the one version number of
# the C side. It lives in the build tree (include/orient/) and is installed next to the other headers.
set(ORIENT_GENERATED_INCLUDE_DIR ${PROJECT_BINARY_DIR}/include)
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.h.in ${ORIENT_GENERATED_INCLUDE_DIR}/orient/version.h @ONLY)

if(ORIENT_BUILD_TESTS)
  enable_testing()
endif()

# A library from a source list; while a part has no sources yet it is an empty INTERFACE library, so the tree
# configures at every stage of its growth. PUBLIC_LIB: a library a consumer links (static unless
# BUILD_SHARED_LIBS); otherwise an internal one, always static.
function(orient_library name)
  cmake_parse_arguments(PARSE_ARGV 1 _ol "PUBLIC_LIB" "" "")
  set(kind STATIC)
  if(_ol_PUBLIC_LIB)
    set(kind "")
  endif()
  if(_ol_UNPARSED_ARGUMENTS)
    add_library(${name} ${kind} ${_ol_UNPARSED_ARGUMENTS})
    # A shared build's soname: 0.x releases may change the ABI with the minor version (liborient_core.so.0.1).
    set_target_properties(${name} PROPERTIES VERSION ${PROJECT_VERSION}
                          SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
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

add_subdirectory(firmware/core)     # orient_core (orient::core): rotation math, estimator (no OS headers)
add_subdirectory(firmware/protocol) # orient_protocol (orient::protocol): wire frames, commands (no OS headers)
add_subdirectory(firmware/drivers)  # orient_drivers (orient::drivers): IMU drivers behind the bus interface
if(ORIENT_BUILD_LINUX OR ORIENT_BUILD_TESTS OR ORIENT_BUILD_BENCH)
  add_subdirectory(sim/devices)     # orient_sim: register-level simulated IMUs (tests, demo mode)
  add_subdirectory(firmware/app)    # orient_app (trace reader, replay) and orientd (with ORIENT_BUILD_LINUX)
endif()
if(ORIENT_BUILD_TESTS)
  add_subdirectory(tests/c)
  if(ORIENT_BUILD_LINUX AND NOT CMAKE_CROSSCOMPILING)
    add_subdirectory(tests/shim) # LD_PRELOAD i2c-dev emulation (a host .so: not under a cross build's qemu)
  endif()
  # The C++ check of the public headers (extern "C", C++-clean declarations): only where a C++ compiler exists,
  # so a C-only toolchain still builds everything else.
  # A cross build uses the C++ compiler its toolchain file names, or none (never the host's).
  if(NOT CMAKE_CROSSCOMPILING)
    include(CheckLanguage)
    check_language(CXX)
  endif()
  if(CMAKE_CXX_COMPILER)
    enable_language(CXX)
    add_subdirectory(tests/cpp)
  else()
    message(STATUS "orient: no C++ compiler: tests/cpp (C++ use of the public headers) not built")
  endif()
endif()
if(ORIENT_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(ORIENT_INSTALL)
  include(cmake/install.cmake)
endif()
