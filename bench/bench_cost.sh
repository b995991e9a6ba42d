#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Issue 10 benchmark 3: cost of one estimator step, Orient next to VQF (C++) and x-io Fusion (C), all built here with
# the same compiler family and the same flags, driven by the same harness (bench/bench_ahrs_cost.c), in one run:
#   instructions per sample: valgrind --tool=callgrind counting only inside the update call plus reading the
#     quaternion (orient_ahrs_update + orient_ahrs_quat; VQF::update + getQuat6D/getQuat9D; FusionAhrsUpdate* +
#     FusionAhrsGetQuaternion): repeatable, the figure the targets use;
#   ns per step (best of 3 rounds x PASSES passes; noisy on a shared machine), at the first flag set only;
#   state size (sizeof the estimator object) against the 1 KiB target.
# Two inputs: a BROAD trial (285.7 Hz, magnetometer every sample) and a phone trial (Inria, raw gyro, magnetometer
# at 25-50 Hz: rows without a field sample pass none), each at two flag sets: gcc -O2 and -O2 -march=x86-64-v2.
# Where ../shared is absent both are generated (imusim: an mpu9250-calibrated and a phone-preset trace).
# The phone trial runs twice: "phone", where a row without a field sample passes none to any estimator (how a user
# feeds a slower magnetometer), and "phone-hold", where every row gets the last measured field (how issue 10's
# figures were taken: the magnetometer path runs on every sample).
# Usage: bench/bench_cost.sh [--broad FILE.hdf5|FILE.csv] [--phone FILE.csv] [--passes N] [--quick] [--no-time]
#   --quick: the first 10000 samples of each input.
# Peers are fetched/compiled under $PEERS (default /tmp/orient-bench-peers), never committed:
#   Fusion: pip download --no-deps --no-binary imufusion imufusion (its C sources, MIT);
#   VQF: the C++ sources that the vqf wheel installs under site-packages/vqf/cpp (MIT).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
py=${PYTHON:-$root/.venv/bin/python}
peers=${PEERS:-/tmp/orient-bench-peers}
broad=$root/../shared/datasets/broad/07_undisturbed_fast_rotation_B.hdf5
phone=$root/../shared/datasets/inria/Guillaume_Nexus5_NoDist_Texting.csv
passes=10
quick=0
timing=1
usage() { echo "usage: $0 [--broad FILE.hdf5|FILE.csv] [--phone FILE.csv] [--passes N] [--quick] [--no-time]" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --broad) [ $# -ge 2 ] || usage; broad=$2; shift 2 ;;
    --phone) [ $# -ge 2 ] || usage; phone=$2; shift 2 ;;
    --passes) [ $# -ge 2 ] || usage; passes=$2; shift 2 ;;
    --quick) quick=1; shift ;;
    --no-time) timing=0; shift ;;
    *) usage ;;
  esac
done
case "$passes" in ''|*[!0-9]*) echo "bench_cost: --passes must be a positive whole number" >&2; exit 2 ;; esac
CC=${CC:-gcc}
CXX=${CXX:-g++}
FLAGSETS=("-O2" "-O2 -march=x86-64-v2")
if ! command -v valgrind >/dev/null; then
  echo "bench_cost: valgrind is not installed (apt-get install valgrind): no instruction counts" >&2
  exit 2
fi
mkdir -p "$peers"
work=$(mktemp -d /tmp/orient-cost.XXXXXX)
trap '[ -n "${KEEP_WORK:-}" ] || rm -rf "$work"' EXIT

# --- peers' sources
if ! "$py" -c 'import vqf' 2>/dev/null; then
  echo "bench_cost: the peer package vqf (its C++ sources are compiled here) is not installed in $py;" \
       "install it with '$(dirname "$py")/pip install -r $root/bench/requirements.txt'" >&2
  exit 2
fi
fusion_dir=$(ls -d "$peers"/imufusion-*/Fusion 2>/dev/null | head -1 || true)
if [ -z "$fusion_dir" ]; then
  (cd "$peers" && "$py" -m pip download -q --no-deps --no-binary imufusion "$(grep -E '^imufusion==' "$root/bench/requirements.txt")" -d . \
      && tar xzf imufusion-*.tar.gz)
  fusion_dir=$(ls -d "$peers"/imufusion-*/Fusion | head -1)
fi
vqf_dir=$("$py" -c 'import vqf, os; print(os.path.join(os.path.dirname(vqf.__file__), "cpp"))')
fusion_ver=$(basename "$(dirname "$fusion_dir")")
vqf_ver=$("$py" -c 'import importlib.metadata as m; print(m.version("vqf"))')

# --- inputs: n, then rows of t, gyr, acc, mag (float64; NaN mag where the trace has no field sample)
"$py" - "$broad" "$phone" "$work" "$quick" <<'PYEOF'
import os, sys
import numpy as np
broad, phone, work, quick = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4] == "1"

def load(path, kind):
    if os.path.exists(path):
        if path.endswith(".hdf5"):
            import h5py
            with h5py.File(path, "r") as f:
                gyr, acc, mag = (np.asarray(f[k], float) for k in ("imu_gyr", "imu_acc", "imu_mag"))
                rate = float(np.asarray(f.attrs["sampling_rate"]).reshape(-1)[0])
            return np.arange(len(gyr)) / rate, gyr, acc, mag, rate, os.path.basename(path)
        from orient.trace import read_trace
        tr = read_trace(path)
        mag = tr.mag if tr.mag is not None else np.full_like(tr.acc, np.nan)
        return tr.t, tr.gyr, tr.acc, mag, tr.rate_hz, os.path.basename(path)
    from imusim.generate import generate  # no ../shared: generated stand-ins
    if kind == "broad":
        tr = generate("random", "mpu9250-calibrated", 285.714, 200.0, 1)
        what = "generated (no ../shared): imusim random, mpu9250-calibrated, 285.714 Hz"
    else:
        tr = generate("handheld", "phone", 200.0, 150.0, 1)
        what = "generated (no ../shared): imusim handheld, phone preset, 200 Hz, mag 50 Hz"
    return tr.t, tr.gyr, tr.acc, tr.mag, tr.rate_hz, what

for kind, path, hold in (("broad", broad, False), ("phone", phone, False), ("phone-hold", phone, True)):
    t, gyr, acc, mag, rate, what = load(path, kind)
    n = len(t) if not quick else min(len(t), 10000)
    fresh = np.all(np.isfinite(mag[:n]), axis=1).mean()
    if hold:
        ok = np.all(np.isfinite(mag), axis=1)
        idx = np.maximum.accumulate(np.where(ok, np.arange(len(mag)), 0))
        idx[: int(np.argmax(ok))] = int(np.argmax(ok))
        mag = mag[idx]
        what += " (the last field on every row)"
    rows = np.column_stack([t[:n] - t[0], gyr[:n], acc[:n], mag[:n]]).astype("<f8")
    with open(os.path.join(work, kind + ".bin"), "wb") as f:
        np.array([n], "<i8").tofile(f)
        rows.tofile(f)
    with open(os.path.join(work, kind + ".txt"), "w") as f:
        f.write(f"{n} {what}, {n} samples at {rate:.4g} Hz, field on {100 * fresh:.0f} % of rows\n")
PYEOF

# --- build the three drivers per flag set
drv=$root/bench/bench_ahrs_cost.c
build() { # $1 = flag set index
  local d=$work/f$1 flags
  read -r -a flags <<<"${FLAGSETS[$1]}"
  flags+=(-g) # -g only names functions for callgrind; it does not change the code
  mkdir -p "$d"
  $CC "${flags[@]}" -std=c99 -D_POSIX_C_SOURCE=200809L -I"$root/firmware/core/include" "$drv" \
      "$root"/firmware/core/src/*.c -lm -o "$d/cost_orient"
  $CC "${flags[@]}" -std=c99 -D_POSIX_C_SOURCE=200809L -DCOST_PEER_FUSION -I"$fusion_dir" "$drv" \
      "$fusion_dir"/*.c -lm -o "$d/cost_fusion"
  $CXX "${flags[@]}" -std=c++11 -DCOST_PEER_VQF -I"$vqf_dir" -x c++ "$drv" -x none "$vqf_dir/vqf.cpp" \
      -o "$d/cost_vqf"
}
for i in "${!FLAGSETS[@]}"; do build "$i"; done
echo "compilers: $($CC --version | head -1) / $($CXX --version | head -1); flag sets: ${FLAGSETS[0]} | ${FLAGSETS[1]} (with -g)"
echo "peers: Fusion $fusion_ver (C, float), VQF $vqf_ver (C++, double: the package's default); Orient as orient/config.h builds it"
for kind in broad phone phone-hold; do echo "input $kind: $(cut -d' ' -f2- "$work/$kind.txt")"; done

# --- instructions per sample: callgrind, collecting only inside the update call and the quaternion read
declare -A fns=([orient.6d]="orient_ahrs_update orient_ahrs_quat" [orient.9d]="orient_ahrs_update orient_ahrs_quat"
                [fusion.6d]="FusionAhrsUpdateNoMagnetometer FusionAhrsGetQuaternion"
                [fusion.9d]="FusionAhrsUpdate FusionAhrsGetQuaternion"
                [vqf.6d]="VQF::update(* VQF::getQuat6D(*" [vqf.9d]="VQF::update(* VQF::getQuat9D(*")
declare -A ir state ns
for i in "${!FLAGSETS[@]}"; do
  for kind in broad phone phone-hold; do
    n=$(cut -d' ' -f1 "$work/$kind.txt")
    for e in orient vqf fusion; do
      for m in 6d 9d; do
        out=$work/cg.$i.$kind.$e.$m
        toggles=()
        for f in ${fns[$e.$m]}; do toggles+=("--toggle-collect=$f"); done
        valgrind --tool=callgrind --callgrind-out-file="$out" "${toggles[@]}" \
          "$work/f$i/cost_$e" "$work/$kind.bin" $m 0 >"$out.stdout" 2>"$out.log"
        read -r _ _ _ bytes _ <"$out.stdout"
        state[$e]=$bytes
        for f in ${fns[$e.$m]}; do # a function callgrind never saw was inlined: the count would miss it
          if ! grep -qF "${f%%(*}" "$out"; then
            echo "bench_cost: callgrind saw no call of $f in $e ($m, ${FLAGSETS[$i]}): inlined? counts are wrong" >&2
            exit 1
          fi
        done
        total=$(grep -E '^(summary|totals):' "$out" | tail -1 | awk '{print $2}')
        ir[$i.$kind.$e.$m]=$(awk "BEGIN{printf \"%.0f\", $total / $n}")
      done
    done
  done
done

# --- time (first flag set): interleave the estimators, best of 3 rounds
if [ "$timing" = 1 ] && [ "$passes" -gt 0 ]; then
  for round in 1 2 3; do
    for kind in broad phone phone-hold; do
      for e in orient vqf fusion; do
        for m in 6d 9d; do
          read -r _ _ v _ _ < <("$work/f0/cost_$e" "$work/$kind.bin" $m "$passes")
          key=$kind.$e.$m
          if [ -z "${ns[$key]:-}" ] || awk "BEGIN{exit !($v < ${ns[$key]})}"; then ns[$key]=$v; fi
        done
      done
    done
  done
fi

printf '\n%-22s %-10s %-8s %9s %9s %11s %11s %8s %8s\n' flags input estimator "instr 6D" "instr 9D" "/VQF 6D" "/VQF 9D" \
  "ns 6D" "ns 9D"
for i in "${!FLAGSETS[@]}"; do
  for kind in broad phone phone-hold; do
    for e in orient vqf fusion; do
      r6=$(awk "BEGIN{printf \"%.3f\", ${ir[$i.$kind.$e.6d]} / ${ir[$i.$kind.vqf.6d]}}")
      r9=$(awk "BEGIN{printf \"%.3f\", ${ir[$i.$kind.$e.9d]} / ${ir[$i.$kind.vqf.9d]}}")
      t6=-; t9=-
      if [ "$i" = 0 ]; then t6=${ns[$kind.$e.6d]:--}; t9=${ns[$kind.$e.9d]:--}; fi
      printf '%-22s %-10s %-8s %9s %9s %11s %11s %8s %8s\n' "${FLAGSETS[$i]}" "$kind" "$e" "${ir[$i.$kind.$e.6d]}" \
        "${ir[$i.$kind.$e.9d]}" "$r6" "$r9" "$t6" "$t9"
    done
  done
done
echo
worst=$(for i in "${!FLAGSETS[@]}"; do for kind in broad phone phone-hold; do for m in 6d 9d; do
  awk "BEGIN{printf \"%.3f\n\", ${ir[$i.$kind.orient.$m]} / ${ir[$i.$kind.vqf.$m]}}"; done; done; done | sort -n | tail -1)
echo "Orient / VQF instructions per sample, worst of 3 inputs x 2 flag sets x 6D/9D: $worst (target <= 0.5:" \
     "$(awk "BEGIN{print ($worst <= 0.5) ? \"met\" : \"NOT met\"}"))"
echo "state: sizeof(orient_ahrs) ${state[orient]} B (target <= 1024: $([ "${state[orient]}" -le 1024 ] && echo met || echo 'NOT met')), sizeof(VQF) ${state[vqf]} B (holds its parameters and filter coefficients), sizeof(FusionAhrs) ${state[fusion]} B"
echo "(instr: callgrind Ir inside the update call + the quaternion read, per sample; ns: best of 3 rounds x $passes passes," \
     "${FLAGSETS[0]} only, noisy on a shared machine)"
