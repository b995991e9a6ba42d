# SPDX-License-Identifier: MIT
# Orient as a Zephyr module: add this repository to the west manifest (or ZEPHYR_EXTRA_MODULES) and set
# CONFIG_ORIENT=y in prj.conf. Options: zephyr/Kconfig. Build rules: zephyr/CMakeLists.txt.
name: orient
build:
  cmake: zephyr
  kconfig: zephyr/Kconfig
