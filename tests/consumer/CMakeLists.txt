# SPDX-License-Identifier: MIT
# A C++ program that uses Orient the way an outside project does (scripts/ci/library.sh builds it three ways):
#   installed:        cmake -S tests/consumer -B B -DCMAKE_PREFIX_PATH=PREFIX          (find_package(orient))
#   as a subproject:  cmake -S tests/consumer -B B -DORIENT_SOURCE_DIR=/path/to/orient [-DORIENT_DOUBLE=ON]
# EXPECT_DOUBLE=ON makes the program also check that the double-precision build reached it.
cmake_minimum_required(VERSION 3.16)
project(orient_consumer LANGUAGES CXX)

set(ORIENT_SOURCE_DIR "" CACHE PATH "Orient's source tree: use add_subdirectory instead of find_package")
option(EXPECT_DOUBLE "The Orient linked is built with ORIENT_DOUBLE=ON" OFF)

if(ORIENT_SOURCE_DIR)
  add_subdirectory(${ORIENT_SOURCE_DIR} orient)
  # Inside a parent project Orient builds its libraries only: no tests, benchmarks, -Werror or Linux port.
  foreach(_t orientd orient_linux test_rotation test_cpp_headers bench_math)
    if(TARGET ${_t})
      message(FATAL_ERROR "orient as a subproject defined '${_t}': tests/bench/Linux port must default OFF there")
    endif()
  endforeach()
  if(ORIENT_WERROR)
    message(FATAL_ERROR "orient as a subproject turned on ORIENT_WERROR by default")
  endif()
else()
  find_package(orient 0.1 REQUIRED COMPONENTS core protocol drivers)
  message(STATUS "consumer: orient ${orient_VERSION} from ${orient_DIR} (double: ${orient_DOUBLE})")
endif()

add_executable(consumer main.cpp)
set_target_properties(consumer PROPERTIES CXX_STANDARD 11 CXX_STANDARD_REQUIRED ON)
target_compile_options(consumer PRIVATE -Wall -Wextra -Werror)
target_link_libraries(consumer PRIVATE orient::drivers orient::protocol orient::core)
if(EXPECT_DOUBLE)
  target_compile_definitions(consumer PRIVATE CONSUMER_EXPECT_DOUBLE=1)
endif()
enable_testing()
add_test(NAME consumer COMMAND consumer)
