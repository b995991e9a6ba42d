# SPDX-License-Identifier: MIT
# Wire protocol: COBS framing, CRC-32, message encode/decode, command parser (portable, no OS headers).
file(GLOB ORIENT_PROTOCOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
orient_library(orient_protocol PUBLIC_LIB ${ORIENT_PROTOCOL_SOURCES})
add_library(orient::protocol ALIAS orient_protocol)
orient_scope(orient_protocol _s)
target_include_directories(orient_protocol ${_s} $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(orient_protocol ${_s} orient_core)
set_target_properties(orient_protocol PROPERTIES EXPORT_NAME protocol)
