# SPDX-License-Identifier: MIT
# Wire protocol: COBS framing, CRC-32, message encode/decode, command parser (portable, no OS headers).
file(GLOB ORIENT_PROTOCOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
orient_library(orient_protocol ${ORIENT_PROTOCOL_SOURCES})
orient_scope(orient_protocol _s)
target_include_directories(orient_protocol ${_s} ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(orient_protocol ${_s} orient_core)
