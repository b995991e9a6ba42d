#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Set up and run every Orient test: the C tests (CTest) in a normal build and in an
# AddressSanitizer + UndefinedBehaviorSanitizer build, a clang build, a build with the core in
# double precision, a bounded fuzzing run, the ARM cross-builds with their
# C tests under qemu-user, then the Python tests (pytest). Extra arguments go to pytest.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
bash scripts/setup.sh

echo "== C tests (RelWithDebInfo) =="
ctest --test-dir build --output-on-failure -j "$(nproc)"

echo "== C tests (ASan + UBSan) =="
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DORIENT_SANITIZE=ON -DORIENT_BUILD_BENCH=OFF >/dev/null
cmake --build build-asan -j "$(nproc)"
ctest --test-dir build-asan --output-on-failure -j "$(nproc)"

echo "== C tests (clang) =="
CC=clang cmake -S . -B build-clang -G Ninja -DORIENT_BUILD_BENCH=OFF >/dev/null
cmake --build build-clang -j "$(nproc)"
ctest --test-dir build-clang --output-on-failure -j "$(nproc)"

echo "== C tests (core in double precision: ORIENT_DOUBLE=ON) =="
cmake -S . -B build-double -G Ninja -DORIENT_DOUBLE=ON -DORIENT_BUILD_BENCH=OFF >/dev/null
cmake --build build-double -j "$(nproc)"
ctest --test-dir build-double --output-on-failure -j "$(nproc)"

echo "== Fuzzing: trace reader, frame decoder, command parser (bounded run) =="
bash tests/fuzz/run.sh "${ORIENT_FUZZ_SECONDS:-15}"

echo "== Cross-builds: aarch64 and armhf (C tests under qemu-user), Cortex-M4F size =="
cross=(gcc-aarch64-linux-gnu gcc-arm-linux-gnueabihf gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-user qemu-system-arm file)
missing=()
for p in "${cross[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi
bash scripts/cross.sh

# Each scripts/ci/*.sh is one more self-contained check (installs what it needs, exits non-zero on failure).
for step in scripts/ci/*.sh; do
  [ -e "$step" ] || continue
  echo "== $step =="
  bash "$step"
done

echo "== Python tests =="
ORIENT_BUILD_DIR="$root/build" .venv/bin/python -m pytest -c tests/pytest.ini tests/python "$@"
