# SPDX-License-Identifier: MIT
# Install rules (included by the top-level CMakeLists.txt when ORIENT_INSTALL is ON). GNUInstallDirs layout:
#   include/orient.h, include/orient/*.h (core, protocol, drivers, generated version.h)
#   lib*/liborient_{core,protocol,drivers}.a        lib*/cmake/orient/ (find_package)   lib*/pkgconfig/orient.pc
#   bin/orientd, lib/systemd/system/orientd.service, lib/udev/rules.d/60-orientd.rules,
#   lib/sysusers.d/orientd.conf                       (with ORIENT_BUILD_LINUX; component "daemon")
# Components: "dev" (headers, libraries, CMake package, orient.pc) and "daemon" (orientd and its system files).
include(CMakePackageConfigHelpers)
set(ORIENT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/orient CACHE STRING
    "Where orientConfig.cmake is installed (relative to the prefix)")
mark_as_advanced(ORIENT_CMAKE_DIR)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/firmware/core/include/ ${PROJECT_SOURCE_DIR}/firmware/protocol/include/
                  ${PROJECT_SOURCE_DIR}/firmware/drivers/include/ ${ORIENT_GENERATED_INCLUDE_DIR}/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev FILES_MATCHING PATTERN "*.h")
install(TARGETS orient_core orient_protocol orient_drivers EXPORT orientTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT dev
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT orientTargets NAMESPACE orient:: DESTINATION ${ORIENT_CMAKE_DIR} COMPONENT dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/orientConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cmake/orientConfig.cmake INSTALL_DESTINATION ${ORIENT_CMAKE_DIR})
# 0.x: a minor release may change the API, so only the same major.minor is compatible.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/orientConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/orientConfig.cmake ${PROJECT_BINARY_DIR}/cmake/orientConfigVersion.cmake
        DESTINATION ${ORIENT_CMAKE_DIR} COMPONENT dev)

# orient.pc: prefix relative to the file's own directory (${pcfiledir}), so an installed tree can be moved.
set(ORIENT_PKGCONFIG_DIR ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
file(RELATIVE_PATH ORIENT_PC_RELPREFIX /${ORIENT_PKGCONFIG_DIR} /)
string(REGEX REPLACE "/$" "" ORIENT_PC_RELPREFIX "${ORIENT_PC_RELPREFIX}")
configure_file(${PROJECT_SOURCE_DIR}/cmake/orient.pc.in ${PROJECT_BINARY_DIR}/orient.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/orient.pc DESTINATION ${ORIENT_PKGCONFIG_DIR} COMPONENT dev)

if(TARGET orientd)
  # Relative defaults: they follow the prefix (systemd, udev and sysusers also read /usr/local/lib/...);
  # packagers for /usr pass nothing, or absolute paths.
  set(ORIENT_SYSTEMD_UNIT_DIR lib/systemd/system CACHE STRING "Where orientd.service is installed")
  set(ORIENT_UDEV_RULES_DIR lib/udev/rules.d CACHE STRING "Where 60-orientd.rules is installed")
  set(ORIENT_SYSUSERS_DIR lib/sysusers.d CACHE STRING "Where the orientd sysusers.d file is installed")
  mark_as_advanced(ORIENT_SYSTEMD_UNIT_DIR ORIENT_UDEV_RULES_DIR ORIENT_SYSUSERS_DIR)
  install(TARGETS orientd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT daemon)
  # The unit's ExecStart names the installed binary: rewritten at install time for the actual prefix
  # (cmake --install --prefix may differ from CMAKE_INSTALL_PREFIX at configure time).
  set(_unit_in ${PROJECT_SOURCE_DIR}/firmware/linux/orientd.service)
  set(_unit_out ${PROJECT_BINARY_DIR}/firmware/linux/orientd.service)
  if(IS_ABSOLUTE "${CMAKE_INSTALL_BINDIR}")
    set(_bindir "${CMAKE_INSTALL_BINDIR}")
  else()
    set(_bindir "\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}")
  endif()
  install(CODE "
    file(READ \"${_unit_in}\" _unit)
    string(REGEX REPLACE \"ExecStart=[^ \\n]*orientd\" \"ExecStart=${_bindir}/orientd\" _unit \"\${_unit}\")
    file(WRITE \"${_unit_out}\" \"\${_unit}\")" COMPONENT daemon)
  install(FILES ${_unit_out} DESTINATION ${ORIENT_SYSTEMD_UNIT_DIR} COMPONENT daemon)
  install(FILES ${PROJECT_SOURCE_DIR}/firmware/linux/60-orientd.rules DESTINATION ${ORIENT_UDEV_RULES_DIR}
          COMPONENT daemon)
  install(FILES ${PROJECT_SOURCE_DIR}/firmware/linux/orientd.sysusers.conf DESTINATION ${ORIENT_SYSUSERS_DIR}
          RENAME orientd.conf COMPONENT daemon)
endif()
