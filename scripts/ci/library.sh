#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# scripts/ci/library.sh - Orient used as a library by an outside project (issue 11), end to end:
#  1. configure + build + `cmake --install` into a temporary prefix; the expected files are there (headers under
#     orient/, libraries, CMake package, orient.pc, orientd with its systemd unit pointing at the installed binary);
#  2. tests/consumer (C++) built with find_package(orient) against that prefix, and run;
#  3. the same consumer with add_subdirectory(orient) at both precisions (ORIENT_DOUBLE OFF / ON), run: the
#     consumer fails if its sizeof(orient_real) differs from the library's, or if Orient builds tests there;
#  4. pkg-config --cflags --libs orient builds and runs it too, also after the prefix was moved (relocatable);
#     a build that overrides the precision must be caught by the consumer's check (exit 3); and a shared-library
#     build (BUILD_SHARED_LIBS=ON, install --component dev) consumed through find_package;
#  5. the PlatformIO / Arduino / Zephyr manifests are well-formed (scripts/ci/check_manifests.py), and the Zephyr
#     module's CMakeLists.txt builds and links an application at both precisions through tests/zephyr_standin/
#     (plain-CMake stand-ins of Zephyr's zephyr_library_* functions: no Zephyr SDK here);
#  6. the Arduino library package (scripts/package_arduino.sh) with its Wire bus port and example sketch compiles
#     for a Cortex-M4F with arm-none-eabi-g++ against tests/arduino_standin/ (a declaration-only stand-in of the
#     Arduino core's Wire API: the real SDK is not installable here).
# Self-contained: installs missing Debian packages; exits non-zero on the first failure. Parallelism: $JOBS (2).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$root"
jobs=${JOBS:-2}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/orient-library.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

pkgs=(cmake ninja-build g++ pkg-config python3 python3-yaml gcc-arm-none-eabi
      libnewlib-arm-none-eabi)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  echo "library.sh: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

fail() { echo "!! library.sh: $*" >&2; exit 1; }
run_log() { # log-file command...: run quietly, show the log's tail on failure
  local log=$1; shift
  "$@" >"$log" 2>&1 || { tail -30 "$log" >&2; fail "failed: $* (log: $log)"; }
}

echo "== library: build + install into a temporary prefix"
prefix=$tmp/prefix
run_log "$tmp/configure.log" cmake -S . -B "$tmp/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DORIENT_BUILD_TESTS=OFF -DORIENT_BUILD_BENCH=OFF -DCMAKE_INSTALL_PREFIX="$prefix"
run_log "$tmp/build.log" cmake --build "$tmp/build" -j "$jobs"
run_log "$tmp/install.log" cmake --install "$tmp/build"
libdir=$(sed -n 's/^CMAKE_INSTALL_LIBDIR:[A-Z]*=//p' "$tmp/build/CMakeCache.txt")
for f in include/orient.h include/orient/config.h include/orient/version.h include/orient/ahrs.h \
         include/orient/frame.h include/orient/bus.h include/orient/imu.h \
         "$libdir"/liborient_core.a "$libdir"/liborient_protocol.a "$libdir"/liborient_drivers.a \
         "$libdir"/cmake/orient/orientConfig.cmake "$libdir"/cmake/orient/orientConfigVersion.cmake \
         "$libdir"/cmake/orient/orientTargets.cmake "$libdir"/pkgconfig/orient.pc \
         bin/orientd lib/systemd/system/orientd.service lib/udev/rules.d/60-orientd.rules \
         lib/sysusers.d/orientd.conf; do
  [ -e "$prefix/$f" ] || fail "not installed: $f"
done
[ ! -e "$prefix/include/crc32.h" ] && [ ! -e "$prefix/include/bus.h" ] || fail "generic header names at the top of include/"
grep -q "^ExecStart=$prefix/bin/orientd " "$prefix/lib/systemd/system/orientd.service" \
  || fail "the installed unit's ExecStart does not name $prefix/bin/orientd"
"$prefix/bin/orientd" --version | grep -q "^orientd $(cat VERSION) " \
  || fail "installed orientd --version does not report the project version"
echo "   installed: $(cd "$prefix" && find . -type f | wc -l) files under the prefix"

consumer() { # name cmake-args...: configure, build and run tests/consumer
  local name=$1; shift
  run_log "$tmp/$name.configure.log" cmake -S tests/consumer -B "$tmp/$name" -G Ninja "$@"
  run_log "$tmp/$name.build.log" cmake --build "$tmp/$name" -j "$jobs"
  "$tmp/$name/consumer" | sed 's/^/   /' || fail "consumer ($name) failed"
}
echo "== consumer: find_package(orient) against the installed prefix"
consumer find -DCMAKE_PREFIX_PATH="$prefix"
echo "== consumer: add_subdirectory(orient), single precision"
consumer sub-float -DORIENT_SOURCE_DIR="$root"
echo "== consumer: add_subdirectory(orient), ORIENT_DOUBLE=ON"
consumer sub-double -DORIENT_SOURCE_DIR="$root" -DORIENT_DOUBLE=ON -DEXPECT_DOUBLE=ON

echo "== consumer: pkg-config --cflags --libs orient"
pc() { PKG_CONFIG_PATH="$1/$libdir/pkgconfig" pkg-config "${@:2}" orient; }
flags=$(pc "$prefix" --cflags --libs) || fail "pkg-config --cflags --libs orient failed"
echo "   $flags"
# shellcheck disable=SC2086
g++ -std=c++11 -Wall -Wextra -Werror tests/consumer/main.cpp $flags -o "$tmp/consumer-pc" || fail "pkg-config build failed"
"$tmp/consumer-pc" | sed 's/^/   /' || fail "consumer (pkg-config) failed"
mv "$prefix" "$tmp/moved"
# shellcheck disable=SC2086
g++ -std=c++11 tests/consumer/main.cpp $(pc "$tmp/moved" --cflags --libs) -o "$tmp/consumer-moved" \
  || fail "pkg-config build against the moved prefix failed (orient.pc not relocatable)"
"$tmp/consumer-moved" >/dev/null || fail "consumer (moved prefix) failed"
echo "   moved prefix: ok"
# A program compiled with the other precision than the library: the consumer's check must catch it.
# shellcheck disable=SC2086
g++ -std=c++11 tests/consumer/main.cpp $(pc "$tmp/moved" --cflags) -UORIENT_DOUBLE -DORIENT_DOUBLE=1 \
  $(pc "$tmp/moved" --libs) -o "$tmp/consumer-mismatch" || fail "mismatch build failed"
set +e
"$tmp/consumer-mismatch" >"$tmp/mismatch.out" 2>&1
rc=$?
set -e
[ $rc -eq 3 ] || { cat "$tmp/mismatch.out" >&2; fail "a precision mismatch was not detected (exit $rc, expected 3)"; }
echo "   precision mismatch detected: $(grep mismatch "$tmp/mismatch.out")"

echo "== consumer: shared libraries (BUILD_SHARED_LIBS=ON), installed with --component dev, find_package"
run_log "$tmp/shared.configure.log" cmake -S . -B "$tmp/build-shared" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DBUILD_SHARED_LIBS=ON -DORIENT_BUILD_TESTS=OFF -DORIENT_BUILD_BENCH=OFF -DORIENT_BUILD_LINUX=OFF \
  -DCMAKE_INSTALL_PREFIX="$tmp/prefix-shared"
run_log "$tmp/shared.build.log" cmake --build "$tmp/build-shared" -j "$jobs"
run_log "$tmp/shared.install.log" cmake --install "$tmp/build-shared" --component dev
[ ! -e "$tmp/prefix-shared/bin/orientd" ] || fail "--component dev installed orientd"
consumer shared -DCMAKE_PREFIX_PATH="$tmp/prefix-shared"
ldd "$tmp/shared/consumer" | grep -q "liborient_core.so.0.1 => $tmp/prefix-shared/" \
  || fail "the shared consumer does not load liborient_core.so.0.1 from the prefix"
echo "   loads $(ldd "$tmp/shared/consumer" | grep -o 'liborient_[a-z]*\.so\.[0-9.]*' | sort -u | tr '\n' ' ')"

echo "== manifests: PlatformIO library.json, Arduino library.properties, Zephyr module"
python3 scripts/ci/check_manifests.py

echo "== Zephyr: the module's CMakeLists.txt through plain-CMake stand-ins of Zephyr's build functions, both precisions"
for d in n y; do
  run_log "$tmp/zephyr-$d.configure.log" cmake -S tests/zephyr_standin -B "$tmp/zephyr-$d" -G Ninja -DCONFIG_ORIENT_DOUBLE=$d
  run_log "$tmp/zephyr-$d.build.log" cmake --build "$tmp/zephyr-$d" -j "$jobs"
  "$tmp/zephyr-$d/zephyr_app" | sed 's/^/   /' || fail "Zephyr stand-in application (CONFIG_ORIENT_DOUBLE=$d) failed"
done

echo "== Arduino: library package + Wire bus port + example sketch, arm-none-eabi-g++ (Cortex-M4F)"
bash scripts/package_arduino.sh "$tmp/arduino" >/dev/null
bash tests/arduino_standin/compile_check.sh "$tmp/arduino/Orient" "$tmp/arduino-build"
echo "== library.sh: all checks passed"
