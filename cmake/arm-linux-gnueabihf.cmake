# SPDX-License-Identifier: MIT
# Cross toolchain for arm-linux-gnueabihf (Debian's gcc-arm-linux-gnueabihf). The C tests run under qemu-user:
# CMAKE_CROSSCOMPILING_EMULATOR makes ctest (and add_test commands) prefix them with qemu-arm -L /usr/arm-linux-gnueabihf.
# Used by scripts/cross.sh:  cmake -S . -B build-arm-linux-gnueabihf -DCMAKE_TOOLCHAIN_FILE=cmake/arm-linux-gnueabihf.cmake
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-linux-gnueabihf-gcc)
# C++ (only tests/cpp uses it) where Debian's g++-arm-linux-gnueabihf is installed; without it that test is left out
# (the top-level CMakeLists.txt never falls back to the host's C++ compiler in a cross build).
find_program(ORIENT_CROSS_CXX arm-linux-gnueabihf-g++)
if(ORIENT_CROSS_CXX)
  set(CMAKE_CXX_COMPILER ${ORIENT_CROSS_CXX})
endif()
set(CMAKE_FIND_ROOT_PATH /usr/arm-linux-gnueabihf)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-arm -L /usr/arm-linux-gnueabihf)
# pkg-config must see only this architecture's .pc files (Debian multiarch: libgpiod-dev:<arch> puts them under
# /usr/lib/arm-linux-gnueabihf/pkgconfig); otherwise it reports the build machine's libraries and the link fails.
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/arm-linux-gnueabihf/pkgconfig:/usr/share/pkgconfig")
# 32-bit: large-file interfaces everywhere (files > 2 GiB; no EOVERFLOW from readdir/stat on 64-bit inodes).
set(CMAKE_C_FLAGS_INIT "-D_FILE_OFFSET_BITS=64")
