#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Build and run bench/bench_math.c with x-io Fusion's FusionMath.h as a peer. Fusion's sources are fetched
# (pip download of the imufusion sdist) and unpacked under /tmp; nothing of Fusion enters the repository.
# Usage: bash bench/bench_math.sh [iterations]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
work=${FUSION_WORK:-/tmp/orient-fusion}
pip=${PIP:-"$root/.venv/bin/pip"}
mkdir -p "$work"
if [ -z "${FUSION_DIR:-}" ]; then
  FUSION_DIR=$(find "$work" -name FusionMath.h -printf '%h\n' 2>/dev/null | head -1 || true)
  if [ -z "$FUSION_DIR" ]; then
    "$pip" download --no-deps --no-binary imufusion imufusion -d "$work" >&2
    tar xzf "$work"/imufusion-*.tar.gz -C "$work"
    FUSION_DIR=$(find "$work" -name FusionMath.h -printf '%h\n' | head -1)
  fi
fi
[ -f "$FUSION_DIR/FusionMath.h" ] || { echo "bench_math.sh: FusionMath.h not found in '$FUSION_DIR'" >&2; exit 1; }
cc=${CC:-cc}
src="$root/firmware/core/src"
# The core's rotation sources only (the estimator's files are not needed). Fusion's header is included as a
# system header so that our strict warnings apply to our code, not to Fusion's.
"$cc" -std=c99 -O2 -D_POSIX_C_SOURCE=200809L -DORIENT_BENCH_FUSION -Wall -Wextra -Wconversion -Wdouble-promotion \
  -Werror -I"$root/firmware/core/include" -isystem "$FUSION_DIR" \
  "$root/bench/bench_math.c" "$src"/vec3.c "$src"/quat.c "$src"/mat3.c "$src"/euler.c "$src"/interp.c \
  "$src"/error.c -lm -o "$work/bench_math"
echo "peer 'Fusion' = $(basename "$(dirname "$FUSION_DIR")")/$(basename "$FUSION_DIR")/FusionMath.h (FUSION_USE_NORMAL_SQRT unset: fast inverse sqrt)"
"$work/bench_math" "$@"
