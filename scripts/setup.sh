#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Set up a machine for Orient: system packages (Debian 12), a Python venv with the host tool and the
# simulator, and the firmware build. Idempotent: run it as often as you like.
#   ORIENT_BUILD  build folder (default: build)
#   ORIENT_VENV   virtual environment (default: .venv)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
build=${ORIENT_BUILD:-build}
venv=${ORIENT_VENV:-.venv}

# System packages: compiler, CMake, libgpiod (data-ready), Python venv, clang (fuzzing), valgrind.
pkgs=(build-essential cmake ninja-build pkg-config libgpiod-dev python3-venv python3-dev clang libclang-rt-14-dev)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

# Python: one venv with both packages (the simulator imports the host's rotation module).
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
stamp="$venv/.orient-installed"
newer=0
for f in host/pyproject.toml host/setup.py sim/pyproject.toml sim/setup.py VERSION; do
  [ -f "$stamp" ] && [ ! "$f" -nt "$stamp" ] || newer=1
done
if [ "$newer" = 1 ]; then
  "$venv/bin/pip" install -q --upgrade pip
  # editable, with the extras the tests exercise: plotting (matplotlib, tqdm) and the bridges (mcap, rosbags)
  "$venv/bin/pip" install -q -e 'host[plot,bridges]' -e 'sim[plot]' pytest scipy
  touch "$stamp"
fi

# Firmware.
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j "$(nproc)"
