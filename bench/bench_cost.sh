#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Benchmark 4 (issue 4): cost of one estimator update, Orient next to x-io Fusion (C) and VQF (C++), all built here
# with the same compiler family and flags (gcc/g++ 12, -O2), driven by the same harness (bench/bench_ahrs_cost.c) on
# the same input (a BROAD trial, or generated data where ../shared is absent), in one run:
#   ns per update (best of several timed passes; noisy on a shared machine) and instructions per update
#   (valgrind --tool=callgrind, counting only inside the update function: repeatable), 6D and 9D, and state size.
# Usage: bench/bench_cost.sh [--trial FILE.hdf5] [--passes N] [--quick]   (--quick: first 10000 samples)
# Peers are fetched/compiled under $PEERS (default /tmp/orient-bench-peers), never committed:
#   Fusion: pip download --no-deps --no-binary imufusion imufusion (its C sources, MIT);
#   VQF: the C++ sources that the vqf wheel installs under site-packages/vqf/cpp (MIT).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
py=${PYTHON:-$root/.venv/bin/python}
peers=${PEERS:-/tmp/orient-bench-peers}
trial=$root/../shared/datasets/broad/07_undisturbed_fast_rotation_B.hdf5
passes=10
quick=0
while [ $# -gt 0 ]; do
  case "$1" in
    --trial) trial=$2; shift 2 ;;
    --passes) passes=$2; shift 2 ;;
    --quick) quick=1; shift ;;
    *) echo "usage: $0 [--trial FILE.hdf5] [--passes N] [--quick]" >&2; exit 2 ;;
  esac
done
CC=${CC:-gcc}
CXX=${CXX:-g++}
OPT=(-O2 -g) # -g only names functions for callgrind; it does not change the code
mkdir -p "$peers"
work=$(mktemp -d /tmp/orient-cost.XXXXXX)
trap 'rm -rf "$work"' EXIT

# --- peers' sources
fusion_dir=$(ls -d "$peers"/imufusion-*/Fusion 2>/dev/null | head -1 || true)
if [ -z "$fusion_dir" ]; then
  (cd "$peers" && "$py" -m pip download -q --no-deps --no-binary imufusion "$(grep -E '^imufusion==' "$root/bench/requirements.txt")" -d . \
      && tar xzf imufusion-*.tar.gz)
  fusion_dir=$(ls -d "$peers"/imufusion-*/Fusion | head -1)
fi
if ! "$py" -c 'import vqf' 2>/dev/null; then
  echo "bench_cost: the peer package vqf (its C++ sources are compiled here) is not installed in $py;" \
       "install it with '$(dirname "$py")/pip install -r $root/bench/requirements.txt'" >&2
  exit 2
fi
vqf_dir=$("$py" -c 'import vqf, os; print(os.path.join(os.path.dirname(vqf.__file__), "cpp"))')
fusion_ver=$(basename "$(dirname "$fusion_dir")")
vqf_ver=$("$py" -c 'import importlib.metadata as m; print(m.version("vqf"))')

# --- input: n, then rows of t, gyr, acc, mag (float64)
"$py" - "$trial" "$work/input.bin" "$quick" <<'PYEOF'
import sys, os, numpy as np
trial, out, quick = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
if os.path.exists(trial):
    import h5py
    with h5py.File(trial, "r") as f:
        gyr, acc, mag = (np.asarray(f[k], float) for k in ("imu_gyr", "imu_acc", "imu_mag"))
        rate = float(f.attrs["sampling_rate"])
    src = "BROAD " + os.path.basename(trial)
else:
    # No dataset: smooth random rotation at 285.714 Hz with gravity and a field seen in the body (exact, no noise).
    from orient import rotation as R  # numpy twin of the C rotation core
    rate, n = 285.714, 57000
    rng = np.random.default_rng(1)
    t = np.arange(n) / rate
    w = np.stack([np.sin(0.7 * t + 1), np.sin(1.3 * t), np.cos(0.4 * t)], 1) * 2.0
    q = np.empty((n, 4)); q[0] = (1, 0, 0, 0)
    for i in range(1, n):
        q[i] = R.quat_integrate(q[i - 1], w[i - 1], 1 / rate)
    gyr = w + rng.normal(0, 0.005, (n, 3))
    acc = R.quat_rotate(R.quat_conj(q), np.array([0, 0, 9.81])) + rng.normal(0, 0.05, (n, 3))
    mag = R.quat_rotate(R.quat_conj(q), np.array([0, 20.0, -40.0])) + rng.normal(0, 0.5, (n, 3))
    src = "generated (no ../shared)"
n = len(gyr) if not quick else min(len(gyr), 10000)
t = np.arange(n) / rate
rows = np.column_stack([t, gyr[:n], acc[:n], mag[:n]]).astype("<f8")
with open(out, "wb") as f:
    np.array([n], "<i8").tofile(f)
    rows.tofile(f)
print(f"input: {src}, {n} samples at {rate:g} Hz")
PYEOF
n=$("$py" -c "import numpy as np,sys; print(int(np.fromfile(sys.argv[1], '<i8', 1)[0]))" "$work/input.bin")

# --- build the three drivers
drv=$root/bench/bench_ahrs_cost.c
$CC "${OPT[@]}" -std=c99 -D_POSIX_C_SOURCE=200809L -I"$root/firmware/core/include" "$drv" \
    "$root"/firmware/core/src/*.c -lm -o "$work/cost_orient"
$CC "${OPT[@]}" -std=c99 -D_POSIX_C_SOURCE=200809L -DCOST_PEER_FUSION -I"$fusion_dir" "$drv" \
    "$fusion_dir"/*.c -lm -o "$work/cost_fusion"
$CXX "${OPT[@]}" -std=c++11 -DCOST_PEER_VQF -I"$vqf_dir" -x c++ "$drv" -x none "$vqf_dir/vqf.cpp" \
    -o "$work/cost_vqf"
echo "compilers: $($CC --version | head -1) / $($CXX --version | head -1), flags ${OPT[*]}"
echo "peers: Fusion $fusion_ver (C, float), VQF $vqf_ver (C++, double: the package's default)"

# --- time: interleave the estimators, best of several rounds
declare -A ns state
for round in 1 2 3; do
  for e in orient fusion vqf; do
    for m in 6d 9d; do
      read -r _ _ v bytes _ < <("$work/cost_$e" "$work/input.bin" $m "$passes")
      key=$e.$m
      if [ -z "${ns[$key]:-}" ] || awk "BEGIN{exit !($v < ${ns[$key]})}"; then ns[$key]=$v; fi
      state[$e]=$bytes
    done
  done
done

# --- instructions per update: callgrind, collecting only inside the update function
declare -A fn6=([orient]=orient_ahrs_update [fusion]=FusionAhrsUpdateNoMagnetometer [vqf]='VQF::update(*')
declare -A fn9=([orient]=orient_ahrs_update [fusion]=FusionAhrsUpdate [vqf]='VQF::update(*')
declare -A ir
if command -v valgrind >/dev/null; then
  for e in orient fusion vqf; do
    for m in 6d 9d; do
      if [ $m = 6d ]; then f=${fn6[$e]}; else f=${fn9[$e]}; fi
      out=$work/cg.$e.$m
      valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect="$f" \
        "$work/cost_$e" "$work/input.bin" $m 0 >/dev/null 2>"$out.log"
      total=$(grep -E '^(summary|totals):' "$out" | tail -1 | awk '{print $2}')
      ir[$e.$m]=$(awk "BEGIN{printf \"%.0f\", $total / $n}")
    done
  done
else
  echo "valgrind not found: no instruction counts (apt-get install valgrind)"
fi

printf '\n%-8s %10s %10s %12s %12s %8s %10s %10s\n' estimator "ns 6D" "ns 9D" "instr 6D" "instr 9D" "state B" "instr/VQF" "(6D/9D)"
for e in orient fusion vqf; do
  r6=$(awk "BEGIN{printf \"%.2f\", ${ir[$e.6d]:-0} / ${ir[vqf.6d]:-1}}")
  r9=$(awk "BEGIN{printf \"%.2f\", ${ir[$e.9d]:-0} / ${ir[vqf.9d]:-1}}")
  printf '%-8s %10s %10s %12s %12s %8s %10s %10s\n' "$e" "${ns[$e.6d]}" "${ns[$e.9d]}" "${ir[$e.6d]:--}" \
    "${ir[$e.9d]:--}" "${state[$e]}" "$r6" "$r9"
done
echo "(ns: best of 3 rounds x $passes passes over $n samples; instr: callgrind Ir inside the update call / $n)"
echo "(state B: sizeof(orient_ahrs), sizeof(FusionAhrs), sizeof(VQF) - VQF's object holds its parameters and filter coefficients)"
