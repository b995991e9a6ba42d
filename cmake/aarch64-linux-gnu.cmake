# SPDX-License-Identifier: MIT
# Cross toolchain for aarch64-linux-gnu (Debian's gcc-aarch64-linux-gnu). The C tests run under qemu-user:
# CMAKE_CROSSCOMPILING_EMULATOR makes ctest (and add_test commands) prefix them with qemu-aarch64 -L /usr/aarch64-linux-gnu.
# Used by scripts/cross.sh:  cmake -S . -B build-aarch64-linux-gnu -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
# C++ (only tests/cpp uses it) where Debian's g++-aarch64-linux-gnu is installed; without it that test is left out
# (the top-level CMakeLists.txt never falls back to the host's C++ compiler in a cross build).
find_program(ORIENT_CROSS_CXX aarch64-linux-gnu-g++)
if(ORIENT_CROSS_CXX)
  set(CMAKE_CXX_COMPILER ${ORIENT_CROSS_CXX})
endif()
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L /usr/aarch64-linux-gnu)
# pkg-config must see only this architecture's .pc files (Debian multiarch: libgpiod-dev:<arch> puts them under
# /usr/lib/aarch64-linux-gnu/pkgconfig); otherwise it reports the build machine's libraries and the link fails.
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
