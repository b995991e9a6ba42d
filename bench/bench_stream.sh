#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Benchmark: RSS and CPU load of `orientd --imu sim` streaming 1 kHz orientation frames (all content) in real time
# to a pseudo-terminal for ~20 s, read and decoded by a reader (orient.protocol). Prints figures; asserts nothing.
#   usage: bash bench/bench_stream.sh [SECONDS]      env: ORIENT_BUILD_DIR (default build), ORIENT_VENV (.venv)
# The simulated IMU (MPU-9250 register model + AK8963) runs the real driver code, so the CPU figure includes the
# driver's register traffic over the simulated bus, calibration, the estimator, framing and the tty writes.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
secs=${1:-20}
build=${ORIENT_BUILD_DIR:-$root/build}
py=${ORIENT_VENV:-$root/.venv}/bin/python
orientd=$build/orientd
[ -x "$orientd" ] || { echo "bench_stream: $orientd not built" >&2; exit 1; }
export ORIENT_ROOT=$root
work=$(mktemp -d /tmp/orient-bench-stream.XXXXXX)
trap 'rm -rf "$work"' EXIT
trace=$work/trace1k.csv
"$py" -m imusim.cli generate random --rate 1000 --duration "$((secs + 2))" --seed 7 -o "$trace" 2>/dev/null ||
  "$root/.venv/bin/imusim" generate random --rate 1000 --duration "$((secs + 2))" --seed 7 -o "$trace" >/dev/null
link=$work/pty
"$orientd" --imu sim --trace "$trace" --realtime --port pty --pty-link "$link" --content all --mode 9d \
  --duration "$secs" 2>"$work/orientd.err" &
pid=$!
for _ in $(seq 200); do [ -L "$link" ] && break; sleep 0.02; done
[ -L "$link" ] || { echo "bench_stream: orientd did not create its pty" >&2; cat "$work/orientd.err" >&2; exit 1; }
"$py" - "$link" "$pid" "$secs" <<'PY' &
import os, select, sys, time
sys.path.insert(0, os.path.join(os.environ.get("ORIENT_ROOT", "."), "host", "src"))
from orient import protocol as P
link, pid, secs = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
fd = os.open(os.path.realpath(link), os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
dec = P.Decoder(); n = 0; nbytes = 0; t0 = time.monotonic()
while True:
    r, _, _ = select.select([fd], [], [], 0.2)
    if r:
        try:
            b = os.read(fd, 65536)
        except OSError:
            break
        if not b:
            break
        nbytes += len(b)
        n += sum(1 for m in dec.feed(b) if isinstance(m, P.Orientation))
    elif not os.path.exists("/proc/%d" % pid):
        break
wall = time.monotonic() - t0
c = dec.counters
print("reader: %d orientation frames in %.1f s (%.0f frames/s, %.0f bytes/s); rejected %d, seq gaps dropped %d"
      % (n, wall, n / wall, nbytes / wall, c.rejected, c.dropped_frames))
PY
reader=$!
hz=$(getconf CLK_TCK)
read_cpu() { awk '{print $14 + $15}' "/proc/$pid/stat"; }
sleep 2                               # skip the start-up
c0=$(read_cpu); w0=$(date +%s.%N)
sleep "$((secs - 4))"
c1=$(read_cpu); w1=$(date +%s.%N)
rss=$(awk '/^VmRSS/ {print $2}' "/proc/$pid/status")
hwm=$(awk '/^VmHWM/ {print $2}' "/proc/$pid/status")
rc=0; wait "$pid" || rc=$?
wait "$reader" || true
cpu=$(awk -v c0="$c0" -v c1="$c1" -v w0="$w0" -v w1="$w1" -v hz="$hz" 'BEGIN {printf "%.1f", 100 * (c1 - c0) / hz / (w1 - w0)}')
echo "orientd --imu sim (mpu9250+ak8963 register models, 9d, all content) at 1000 Hz, ${secs} s, exit $rc"
echo "  RSS ${rss} KiB (peak ${hwm} KiB); CPU ${cpu} % of one core (user+system, $(nproc) cores shared on this machine)"
echo "  (the simulation holds the whole trace in memory: $(($(grep -vc "^#" "$trace") - 1)) rows, 72 bytes each with its truth)"
