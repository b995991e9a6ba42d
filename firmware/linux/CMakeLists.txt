# Linux board port: i2c-dev, libgpiod data-ready, termios serial, monotonic time.
file(GLOB ORIENT_LINUX_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
orient_library(orient_linux ${ORIENT_LINUX_SOURCES})
orient_scope(orient_linux _s)
target_include_directories(orient_linux ${_s} ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(orient_linux ${_s} _GNU_SOURCE)
target_link_libraries(orient_linux ${_s} orient_app orient_drivers orient_protocol orient_core)
