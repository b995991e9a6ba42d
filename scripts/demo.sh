#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Orient's main job, end to end: set up, build, then track orientation.
#
# Without --port: orientd runs on the simulated IMU (the real MPU-9250 driver against a register-level
# simulated part) replaying a real recorded BROAD trial (../shared/datasets/broad, with optical truth) — or a
# generated trace with exact truth where that folder is absent — at real-time pace into a pseudo-terminal.
# The host tool logs that port, plots it live (headless: to a PNG), plots the log, and scores it against truth.
#
# With --port /dev/ttyUSB0 (or any serial device): the same host side talks to a real board instead.
#
#   bash scripts/demo.sh [--port DEV] [--baud B] [--duration S] [--trace FILE] [--out DIR]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

port=""; baud=921600; duration=30; trace=""; out="out/demo"; live=5
while [ $# -gt 0 ]; do
  case "$1" in
    --port) port=$2; shift 2 ;;
    --baud) baud=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --trace) trace=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "demo: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

bash scripts/setup.sh
py=.venv/bin
mkdir -p "$out"
rm -f "$out"/log.csv "$out"/*.png "$out"/orientd.pty

pid=""
cleanup() { if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then kill -TERM "$pid"; wait "$pid" || true; fi; }
trap cleanup EXIT

if [ -z "$port" ]; then
  broad="$root/../shared/datasets/broad/02_undisturbed_slow_rotation_B.hdf5"
  if [ -z "$trace" ]; then
    if [ -f "$broad" ]; then
      trace="$out/trace.csv"
      # The trial rests for its first 40 s: start 7 s before the motion (the estimator initializes and learns the
      # gyro bias at rest) and keep enough for the log and the live plot.
      echo "demo: importing BROAD trial $(basename "$broad") from t = 33 s (Laidig et al. 2021, doi:10.3390/data6070072, CC BY 4.0)"
      "$py/imusim" import broad "$broad" --start 33 --end $((33 + duration + live + 10)) -o "$trace"
    else
      trace="$out/trace.csv"
      echo "demo: ../shared/datasets is absent; generating a handheld trace with exact truth (imusim, calibrated MPU-9250, seed 1)"
      "$py/imusim" generate handheld --preset mpu9250-calibrated --rate 200 --duration $((duration + live + 10)) --seed 1 -o "$trace"
    fi
  fi
  port="$out/orientd.pty"
  echo "demo: starting orientd on the simulated MPU-9250, real-time pace, 9D, into a pseudo-terminal"
  ./build/orientd --imu sim --sim-part mpu9250 --trace "$trace" --realtime --mode 9d --content all \
    --port pty --pty-link "$port" --duration $((duration + live + 5)) 2> "$out/orientd.stderr" &
  pid=$!
  for _ in $(seq 100); do [ -e "$port" ] && break; sleep 0.05; done
  [ -e "$port" ] || { echo "demo: orientd did not open its pseudo-terminal:" >&2; cat "$out/orientd.stderr" >&2; exit 1; }
fi

echo "demo: orient log for ${duration} s from $port"
"$py/orient" log --port "$port" --baud "$baud" -o "$out/log.csv" --duration "$duration"
echo "demo: orient plot (live, headless) for ${live} s from $port"
MPLBACKEND=Agg "$py/orient" plot --port "$port" --baud "$baud" --duration "$live" -o "$out/live.png"
cleanup; pid=""
"$py/orient" plot "$out/log.csv" -o "$out/log.png"

echo
echo "demo: log   $out/log.csv"
echo "demo: plots $out/live.png $out/log.png"
if [ -n "$trace" ]; then
  "$py/orient" eval "$out/log.csv" "$trace" -o "$out/eval.png"
  echo "demo: error plot $out/eval.png"
fi
