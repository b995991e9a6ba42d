#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Build the libFuzzer harnesses (tests/fuzz/fuzz_*.c) with clang -fsanitize=fuzzer,address,undefined and run each
# for a bounded time. Usage: tests/fuzz/run.sh [SECONDS_PER_TARGET (default 30)] [TARGET...]
# Seeds are tests/fuzz/corpus/<target>/ (kept small, in git), tokens tests/fuzz/<target>.dict where present; the growing corpus and any crash inputs go to
# $FUZZ_BUILD (default build-fuzz/, ignored by git). A crash makes the script exit non-zero and names the input;
# reproduce with: build-fuzz/<target> build-fuzz/artifacts/<target>/crash-...
# CI runs a short bounded run (scripts/test.sh does not; call this from CI with e.g. 20); a longer run is
# documented in the README (e.g. tests/fuzz/run.sh 600).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
secs=${1:-30}
shift || true
out=${FUZZ_BUILD:-$root/build-fuzz}
cc=${CLANG:-clang}
command -v "$cc" >/dev/null || { echo "run.sh: $cc not found (apt-get install clang)" >&2; exit 2; }
mkdir -p "$out"

flags=(-g -O1 -std=c99 -D_POSIX_C_SOURCE=200809L -fsanitize=fuzzer,address,undefined
       -fno-sanitize-recover=all -fno-omit-frame-pointer -Wall -Wextra -Werror
       -I"$root/firmware/core/include" -I"$root/firmware/protocol/include" -I"$root/firmware/app")

# Sources each harness links (besides itself). Protocol harnesses need firmware/protocol/*.c.
sources_for() {
  case "$1" in
    fuzz_trace) echo "$root/firmware/app/trace.c $root/firmware/app/csvparse.c" ;;
    fuzz_frame|fuzz_command) ls "$root"/firmware/protocol/*.c 2>/dev/null | tr '\n' ' ' ;;
    *) echo "" ;;
  esac
}
# Longest input each target is fed (the trace reader's line limit is 4096 bytes, so go past it).
max_len_for() {
  case "$1" in
    fuzz_trace) echo 10000 ;;
    *) echo 1024 ;;
  esac
}

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for f in "$root"/tests/fuzz/fuzz_*.c; do targets+=("$(basename "$f" .c)"); done
fi

status=0
for t in "${targets[@]}"; do
  src=$(sources_for "$t")
  if [ -z "$src" ]; then
    echo "== $t: skipped (its sources are not in the tree yet)"
    continue
  fi
  echo "== $t: build"
  # shellcheck disable=SC2086
  "$cc" "${flags[@]}" "$root/tests/fuzz/$t.c" $src -lm -o "$out/$t"
  mkdir -p "$out/corpus/$t" "$out/artifacts/$t"
  seeds="$root/tests/fuzz/corpus/$t"
  [ -d "$seeds" ] || seeds=""
  dict=()
  [ -f "$root/tests/fuzz/$t.dict" ] && dict=(-dict="$root/tests/fuzz/$t.dict")
  echo "== $t: fuzz for ${secs}s"
  if ! "$out/$t" "${dict[@]}" -max_total_time="$secs" -max_len="$(max_len_for "$t")" -timeout=10 -rss_limit_mb=1024 \
        -print_final_stats=1 -artifact_prefix="$out/artifacts/$t/" "$out/corpus/$t" $seeds \
        >"$out/$t.log" 2>&1; then
    echo "!! $t: crash or failure, see $out/$t.log; inputs in $out/artifacts/$t/" >&2
    grep -a -E "ERROR|SUMMARY|Test unit written" "$out/$t.log" | head -5 >&2 || true
    status=1
  else
    grep -a -E "stat::number_of_executed_units|stat::peak_rss_mb" "$out/$t.log" | sed "s/^/   /" || true
    echo "   corpus: $(ls "$out/corpus/$t" | wc -l) inputs; no crash"
  fi
done
exit $status
