#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# scripts/package_arduino.sh OUT - Orient as an Arduino library (1.5 library format): writes OUT/Orient/ and
# OUT/Orient.zip (Arduino IDE: Sketch > Include Library > Add .ZIP Library; arduino-cli lib install --zip-path).
#   Orient/library.properties          examples/arduino/library.properties (version checked against CMakeLists.txt)
#   Orient/src/orient.h, orient/*.h    the public headers of the core, protocol and drivers; orient/version.h made
#                                      from cmake/version.h.in as the CMake build makes it
#   Orient/src/{core,protocol,drivers}/  their sources (and private headers), compiled by the Arduino builder
#   Orient/src/OrientWire.{h,cpp}      the orient_bus port to TwoWire (examples/arduino/src)
#   Orient/examples/OrientIMU/         an MPU-9250 on Wire -> 9D estimate on Serial
#   Orient/LICENSE
# The package is built from the working tree each time (nothing generated is kept in the repository).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${1:?usage: package_arduino.sh OUT_DIR}
version=$(head -n1 "$root/VERSION")
[ -n "$version" ] || { echo "package_arduino.sh: no version in VERSION" >&2; exit 1; }
pver=$(sed -n 's/^version=//p' "$root/examples/arduino/library.properties")
[ "$pver" = "$version" ] || { echo "package_arduino.sh: library.properties version $pver != CMakeLists.txt $version" >&2; exit 1; }
IFS=. read -r major minor patch <<<"$version"

pkg="$out/Orient"
rm -rf "$pkg" "$out/Orient.zip"
mkdir -p "$pkg/src/orient" "$pkg/src/core" "$pkg/src/protocol" "$pkg/src/drivers" "$pkg/examples"
cp "$root/examples/arduino/library.properties" "$pkg/"
[ -e "$root/LICENSE" ] && cp "$root/LICENSE" "$pkg/"
cp "$root/firmware/core/include/orient.h" "$pkg/src/"
cp "$root"/firmware/core/include/orient/*.h "$root"/firmware/protocol/include/orient/*.h \
   "$root"/firmware/drivers/include/orient/*.h "$pkg/src/orient/"
sed -e "s/@PROJECT_VERSION_MAJOR@/$major/; s/@PROJECT_VERSION_MINOR@/$minor/; s/@PROJECT_VERSION_PATCH@/$patch/" \
    -e "s/@PROJECT_VERSION@/$version/" "$root/cmake/version.h.in" >"$pkg/src/orient/version.h"
if grep -q "@" "$pkg/src/orient/version.h"; then
  echo "package_arduino.sh: cmake/version.h.in has a placeholder this script does not fill" >&2; exit 1
fi
cp "$root"/firmware/core/src/*.c "$pkg/src/core/"
for h in "$root"/firmware/core/src/*.h; do [ -e "$h" ] && cp "$h" "$pkg/src/core/"; done
cp "$root"/firmware/protocol/*.c "$pkg/src/protocol/"
cp "$root"/firmware/drivers/*.c "$root"/firmware/drivers/*.h "$pkg/src/drivers/"
cp "$root"/examples/arduino/src/* "$pkg/src/"
cp -r "$root"/examples/arduino/examples/* "$pkg/examples/"
(cd "$out" && python3 -m zipfile -c Orient.zip Orient/)
echo "package_arduino.sh: $pkg ($(find "$pkg" -type f | wc -l) files) and $out/Orient.zip, version $version"
