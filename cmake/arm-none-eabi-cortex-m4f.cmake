# SPDX-License-Identifier: MIT
# Bare-metal toolchain for a Cortex-M4F (Debian's gcc-arm-none-eabi + libnewlib-arm-none-eabi): single-precision
# FPU, hard-float ABI. Builds Orient's portable libraries (orient::core, orient::protocol, orient::drivers) for a
# microcontroller project that uses CMake; the Linux port, tests and benchmarks are host things, so turn them off:
#   cmake -S . -B build-m4f/lib -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi-cortex-m4f.cmake \
#         -DORIENT_BUILD_LINUX=OFF -DORIENT_BUILD_TESTS=OFF -DORIENT_BUILD_BENCH=OFF
# scripts/cross.sh m4f does this, then links the core's unit tests and a trace run against these libraries and
# runs them under qemu-system-arm (tests/mcu/). Another Cortex-M: copy this file and change ORIENT_MCU_FLAGS.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_AR arm-none-eabi-ar)
set(CMAKE_RANLIB arm-none-eabi-ranlib)
# No OS to link a test program against: CMake's compiler checks build a static library instead.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
set(ORIENT_MCU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -ffunction-sections -fdata-sections")
set(CMAKE_C_FLAGS_INIT "${ORIENT_MCU_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT "${ORIENT_MCU_FLAGS}")
set(CMAKE_FIND_ROOT_PATH /usr/lib/arm-none-eabi)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
