#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# scripts/ci/bridges.sh - the bridges of issue 13 (docs/BRIDGES.md), end to end, none skipped:
#  - orient convert to MCAP and to a ROS 2 bag, read back with the mcap reader and rosbags (PyPI: mcap, rosbags);
#  - orient log --format mcap; imusim import sensorlogger;
#  - orient log --mqtt against a real mosquitto broker on 127.0.0.1 that goes away and comes back
#    (Debian: mosquitto, mosquitto-clients; coreutils' stdbuf).
# Self-contained and idempotent: installs what is missing (apt, and pip into the venv, default .venv), then runs
# tests/python/test_bridges_*.py and fails if any test there failed or was skipped.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$root"
venv=${ORIENT_VENV:-.venv}

pkgs=(mosquitto mosquitto-clients coreutils)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  echo "bridges.sh: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
# The broker is started by the tests on a free port; the Debian package's own service is not needed.
if command -v systemctl >/dev/null 2>&1 && systemctl is-active --quiet mosquitto 2>/dev/null; then
  echo "bridges.sh: note: a system mosquitto service is running (the tests use their own broker and port)"
fi

if [ ! -x "$venv/bin/python" ]; then
  bash scripts/setup.sh
fi
"$venv/bin/python" -c "import mcap, rosbags" 2>/dev/null || "$venv/bin/pip" install -q "mcap>=1.1" "rosbags>=0.10"

out=$(mktemp "${TMPDIR:-/tmp}/orient-bridges.XXXXXX")
trap 'rm -f "$out"' EXIT
set +e
ORIENT_BUILD_DIR="${ORIENT_BUILD_DIR:-$root/build}" "$venv/bin/python" -m pytest -c tests/pytest.ini -rs -q \
  tests/python/test_bridges_convert.py tests/python/test_bridges_sensorlogger.py tests/python/test_bridges_mqtt.py \
  2>&1 | tee "$out"
rc=${PIPESTATUS[0]}
set -e
if [ "$rc" -ne 0 ]; then
  echo "!! bridges.sh: bridge tests failed (exit $rc)" >&2
  exit 1
fi
if grep -q "SKIPPED" "$out"; then
  echo "!! bridges.sh: bridge tests were skipped although their packages were installed (see above)" >&2
  exit 1
fi
echo "bridges.sh: all bridge tests passed"
