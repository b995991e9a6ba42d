#!/usr/bin/env bash
# Set up and run every Orient test: the C tests (CTest) in a normal build and in an
# AddressSanitizer + UndefinedBehaviorSanitizer build, then the Python tests (pytest).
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

echo "== Fuzzing: trace reader, frame decoder, command parser (bounded run) =="
bash tests/fuzz/run.sh "${ORIENT_FUZZ_SECONDS:-15}"

echo "== Python tests =="
ORIENT_BUILD_DIR="$root/build" .venv/bin/python -m pytest -c tests/pytest.ini tests/python "$@"
