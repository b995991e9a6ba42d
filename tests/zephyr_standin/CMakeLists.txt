# SPDX-License-Identifier: MIT
# COMPILE-CHECK STAND-IN, NOT ZEPHYR: plain-CMake definitions of the Zephyr build functions that zephyr/CMakeLists.txt
# calls (zephyr_library_named, zephyr_library_sources, zephyr_include_directories, zephyr_library_include_directories,
# zephyr_compile_definitions; semantics as in Zephyr's cmake/modules/extensions.cmake: "zephyr_*" settings apply to
# every Zephyr target through the zephyr_interface library, "zephyr_library_*" to the current library only), and
# CONFIG_* values as Kconfig would set them. It builds Orient's Zephyr library with the host compiler and links a
# small application (main.c) against it, so the module's source lists, include paths and the global ORIENT_DOUBLE
# are exercised without a Zephyr tree (scripts/ci/library.sh). Configure: -DCONFIG_ORIENT_DOUBLE=y|n.
cmake_minimum_required(VERSION 3.16)
project(orient_zephyr_standin LANGUAGES C)
set(CMAKE_C_STANDARD 99)

add_library(zephyr_interface INTERFACE)
function(zephyr_library_named name)
  add_library(${name} STATIC)
  target_link_libraries(${name} PUBLIC zephyr_interface)
  set(ZEPHYR_CURRENT_LIBRARY ${name} PARENT_SCOPE)
endfunction()
function(zephyr_library_sources)
  target_sources(${ZEPHYR_CURRENT_LIBRARY} PRIVATE ${ARGN})
endfunction()
function(zephyr_library_include_directories)
  target_include_directories(${ZEPHYR_CURRENT_LIBRARY} PRIVATE ${ARGN})
endfunction()
function(zephyr_include_directories)
  target_include_directories(zephyr_interface INTERFACE ${ARGN})
endfunction()
function(zephyr_compile_definitions)
  target_compile_definitions(zephyr_interface INTERFACE ${ARGN})
endfunction()

set(CONFIG_ORIENT y)
set(CONFIG_ORIENT_PROTOCOL y)
set(CONFIG_ORIENT_DRIVERS y)
if(NOT DEFINED CONFIG_ORIENT_DOUBLE)
  set(CONFIG_ORIENT_DOUBLE n)
endif()
if(CONFIG_ORIENT_DOUBLE STREQUAL "n")
  unset(CONFIG_ORIENT_DOUBLE) # Kconfig leaves an unset bool undefined
endif()
add_compile_options(-Wall -Wextra -Werror)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../../zephyr orient_module)

add_executable(zephyr_app main.c)
target_link_libraries(zephyr_app PRIVATE orient zephyr_interface m)
if(CONFIG_ORIENT_DOUBLE)
  target_compile_definitions(zephyr_app PRIVATE EXPECT_REAL_SIZE=8)
else()
  target_compile_definitions(zephyr_app PRIVATE EXPECT_REAL_SIZE=4)
endif()
